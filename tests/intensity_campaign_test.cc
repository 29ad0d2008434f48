// The intensity measure of a campaign (docs/intensity.md) from the YAML to the jobs: keys and
// their faults, the periods of sa_avg, each record scaled to its level, the measure in the
// campaign's identity and job ids, and a version-2 database migrated.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>

#include "config/campaign_config.h"
#include "engine/motion/intensity.h"
#include "engine/motion/spectrum.h"
#include "scheduler/campaign.h"
#include "store/reads.h"
#include "store/store.h"
#include "tests/raw_sql.h"

namespace vida {
namespace {

namespace fs = std::filesystem;

std::string DemoText() {
  std::ifstream in(std::string(VIDA_SOURCE_DIR) + "/configs/demo.yaml");
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// The demo campaign with its intensity line replaced (and 2 short records, for speed).
std::string WithIntensity(const std::string& intensity) {
  std::string text = DemoText();
  const std::string line = "intensity: {measure: sa_t1}";
  text.replace(text.find(line), line.size(), intensity);
  const std::string count = "count: 4";
  text.replace(text.find(count), count.size(), "count: 2");
  const std::string duration = "duration: 30 ";
  text.replace(text.find(duration), duration.size(), "duration: 6 ");
  return text;
}

std::string ConfigPath() {
  return (fs::temp_directory_path() / ("vida-im-" + std::to_string(::getpid()) + ".yaml")).string();
}

Expected<scheduler::PreparedCampaign> PrepareText(const std::string& text) {
  auto spec = config::ParseCampaign(text, ConfigPath());
  if (!spec) return Error{spec.error()};
  return scheduler::Prepare(*spec);
}

std::vector<store::JobRow> Jobs(
    const scheduler::PreparedCampaign& c,
    scheduler::DesignLevels levels = scheduler::DesignLevels::kDecimal) {
  std::vector<store::JobRow> out;
  scheduler::ForEachJobChunk(
      c, 1000, [&](std::vector<store::JobRow>& j) { out.insert(out.end(), j.begin(), j.end()); },
      levels);
  return out;
}

TEST(IntensityCampaign, DefaultConfigKeepsItsJobIds) {
  // The first jobs of configs/demo.yaml as vida wrote them before the intensity measures (main
  // at 2763712: `vida run configs/demo.yaml`, `SELECT id FROM jobs ORDER BY seq LIMIT 3`). With
  // `sa_t1` the default, and the levels as computed in a campaign created before decimal
  // levels, every campaign's ids (and so its stored results) stay valid.
  auto spec = config::LoadCampaign(std::string(VIDA_SOURCE_DIR) + "/configs/demo.yaml");
  ASSERT_TRUE(spec) << spec.error();
  auto c = scheduler::Prepare(*spec);
  ASSERT_TRUE(c) << c.error();
  const std::vector<store::JobRow> jobs = Jobs(*c, scheduler::DesignLevels::kAsComputed);
  ASSERT_EQ(jobs.size(), 60u);
  EXPECT_EQ(jobs[0].id, "06b6fab5f66ba2873a8aefba29252d13");
  EXPECT_EQ(jobs[1].id, "d624b1acb98a8a8c3f22352a3fb6a0a5");
  EXPECT_EQ(jobs[2].id, "6cecc3e1e628d8664a57e8ae81fbeff8");
  EXPECT_EQ(c->row.im_measure, "sa_t1");
  EXPECT_EQ(c->row.im_unit, "g");
  // The section left out is the same campaign, ids included.
  std::string text = DemoText();
  text.erase(text.find("intensity: {measure: sa_t1}"), 27);
  auto bare = PrepareText(text);
  ASSERT_TRUE(bare) << bare.error();
  EXPECT_EQ(Jobs(*bare, scheduler::DesignLevels::kAsComputed)[0].id, jobs[0].id);
}

TEST(IntensityCampaign, DesignLevelsAreTheDecimalsWrittenAndOldCampaignsKeepTheirIds) {
  // The demo's CCD (gap [0.04, 0.08], COR [0.01, 0.99], Sa [0.6, 3.4]) in a new database: every
  // level is the decimal it stands for, so an equality finds it.
  const std::string path =
      (fs::temp_directory_path() / ("vida-levels-" + std::to_string(::getpid()) + ".db")).string();
  fs::remove(path);
  auto c = PrepareText(WithIntensity("intensity: {measure: sa_t1}"));
  ASSERT_TRUE(c) << c.error();
  const std::vector<store::JobRow> computed = Jobs(*c, scheduler::DesignLevels::kAsComputed);
  ASSERT_EQ(computed[0].gap_m, 0.5 * (0.04 + 0.08) - 0.5 * (0.08 - 0.04));
  ASSERT_NE(computed[0].gap_m, 0.04);  // what the arithmetic gives
  const auto count = [&](const std::string& where) {
    std::string e;
    auto r = testing::RawRows(path, "SELECT count(*) FROM jobs WHERE " + where, &e);
    EXPECT_EQ(e, "");
    return r.empty() ? -1 : std::stol(r[0][0]);
  };
  {
    auto st = store::Store::Open(path);
    ASSERT_TRUE(st) << st.error();
    auto added = scheduler::Install(**st, *c);
    ASSERT_TRUE(added) << added.error();
    EXPECT_EQ(*added, 30);
    auto decimal = (*st)->DecimalDesignLevels();
    ASSERT_TRUE(decimal && *decimal);
  }
  // 15 points x 2 records: 9 with each extreme gap, 5 Sa levels of 0.6, 2.0 and 3.4 each.
  EXPECT_EQ(count("gap_m = 0.04"), 10);
  EXPECT_EQ(count("gap_m = 0.06"), 10);
  EXPECT_EQ(count("gap_m = 0.08"), 10);
  EXPECT_EQ(count("cor = 0.5"), 10);
  EXPECT_EQ(count("sa_g = 0.6") + count("sa_g = 2.0") + count("sa_g = 3.4"), 30);
  // A campaign created before decimal levels (meta.design_levels absent) keeps its levels as
  // computed and its ids: resumed, it finds every job it has and adds none.
  ASSERT_EQ(testing::RawSql(path, "DELETE FROM meta WHERE key = 'design_levels'; DELETE FROM jobs"),
            "");
  {
    auto st = store::Store::Open(path);
    ASSERT_TRUE(st) << st.error();
    auto decimal = (*st)->DecimalDesignLevels();
    ASSERT_TRUE(decimal && !*decimal);
    auto added = scheduler::Install(**st, *c);
    ASSERT_TRUE(added) << added.error();
    EXPECT_EQ(*added, 30);
    added = scheduler::Install(**st, *c);
    ASSERT_TRUE(added) << added.error();
    EXPECT_EQ(*added, 0);
  }
  EXPECT_EQ(count("gap_m = 0.04"), 0);
  std::string e;
  auto ids = testing::RawRows(path, "SELECT id FROM jobs ORDER BY seq", &e);
  ASSERT_EQ(ids.size(), computed.size()) << e;
  for (size_t i = 0; i < ids.size(); ++i) EXPECT_EQ(ids[i][0], computed[i].id) << i;
  fs::remove(path);
}

TEST(IntensityCampaign, SaAvgDefaultsToTenPeriodsFromPoint2To3T1) {
  auto c = PrepareText(WithIntensity("intensity: {measure: sa_avg}"));
  ASSERT_TRUE(c) << c.error();
  const double t1 = c->row.t1_s;
  ASSERT_EQ(c->intensity.periods.size(), 10u);
  EXPECT_DOUBLE_EQ(c->intensity.periods.front(), 0.2 * t1);
  EXPECT_DOUBLE_EQ(c->intensity.periods.back(), 3 * t1);
  EXPECT_EQ(c->row.period_s, t1);  // records' sa_period_g stays Sa(T1)
  // Each record's IM is the geometric mean of its Sa there, by hand: (prod Sa_i)^(1/10).
  for (const scheduler::LoadedRecord& r : c->records) {
    double product = 1;
    for (int i = 0; i < 10; ++i)
      product *= motion::PseudoSpectralAcceleration(r.record, 0.2 * t1 * std::pow(15.0, i / 9.0)) /
                 motion::kStandardGravity;
    ASSERT_TRUE(r.row.im);
    EXPECT_NEAR(*r.row.im / std::pow(product, 0.1), 1.0, 1e-12) << r.row.name;
  }
  // Given periods: count of them, log-spaced over [from, to].
  auto given = PrepareText(
      WithIntensity("intensity: {measure: sa_avg, periods: {from: 0.1, to: 0.9, count: 3}}"));
  ASSERT_TRUE(given) << given.error();
  ASSERT_EQ(given->intensity.periods.size(), 3u);
  EXPECT_NEAR(given->intensity.periods[1], 0.3, 1e-15);
  // Stored as a JSON list that reads back to the same doubles.
  EXPECT_EQ(nlohmann::json::parse(*given->row.im_periods_json).get<std::vector<double>>(),
            given->intensity.periods);
}

TEST(IntensityCampaign, EachRecordIsScaledToItsLevel) {
  for (const char* measure : {"pga", "pgv", "sa_avg", "sa, period: 0.5"}) {
    auto c = PrepareText(WithIntensity(std::string("intensity: {measure: ") + measure + "}"));
    ASSERT_TRUE(c) << c.error();
    const std::vector<store::JobRow> jobs = Jobs(*c);
    ASSERT_EQ(jobs.size(), 30u);
    for (const store::JobRow& j : jobs) {
      const auto r = std::find_if(c->records.begin(), c->records.end(),
                                  [&](const auto& x) { return x.row.hash == j.record_hash; });
      ASSERT_NE(r, c->records.end());
      // The scaled record itself, measured again: its IM is the level (PGA in g for pga).
      const double im =
          motion::IntensityOf(motion::Scaled(r->record, j.scale_factor), c->intensity);
      EXPECT_NEAR(im / j.sa_g, 1.0, 1e-12) << measure;
      ASSERT_TRUE(j.im);
      EXPECT_NEAR(*j.im / j.sa_g, 1.0, 1e-14) << measure;
    }
    if (std::string(measure) == "pga") {
      const auto& r = c->records[0];
      EXPECT_NEAR(motion::PeakAbs(motion::Scaled(r.record, 1.3 / *r.row.im).accel) /
                      motion::kStandardGravity,
                  1.3, 1e-12);
    }
  }
}

TEST(IntensityCampaign, TheMeasureIsInTheIdentityAndTheJobIds) {
  auto sa = PrepareText(WithIntensity("intensity: {measure: sa_t1}"));
  auto avg = PrepareText(WithIntensity("intensity: {measure: sa_avg}"));
  auto avg5 = PrepareText(WithIntensity("intensity: {measure: sa_avg, periods: {count: 5}}"));
  auto pga = PrepareText(WithIntensity("intensity: {measure: pga}"));
  ASSERT_TRUE(sa && avg && avg5 && pga);
  const auto d = scheduler::IdentityDifferences(scheduler::Identity(*sa), scheduler::Identity(*avg),
                                                "a.db", "b.yaml");
  ASSERT_EQ(d.size(), 2u);
  EXPECT_EQ(d[0], "intensity.measure: (absent) in a.db, sa_avg in b.yaml");
  EXPECT_EQ(d[1].rfind("intensity.periods_s: (absent) in a.db, [", 0), 0u) << d[1];
  EXPECT_FALSE(scheduler::IdentityDifferences(scheduler::Identity(*avg), scheduler::Identity(*avg5),
                                              "a.db", "b.yaml")
                   .empty());
  // sa_t1 with a period is sa at that period: the same campaign.
  auto sa_at = PrepareText(WithIntensity("intensity: {measure: sa_t1, period: 0.5}"));
  auto sa_p = PrepareText(WithIntensity("intensity: {measure: sa, period: 0.5}"));
  ASSERT_TRUE(sa_at && sa_p);
  EXPECT_EQ(Jobs(*sa_at)[0].id, Jobs(*sa_p)[0].id);
  EXPECT_EQ(sa_at->row.im_measure, "sa");
  // Every measure its own ids, even where a level and a scale coincide.
  std::set<std::string> first;
  for (const auto* c : {&*sa, &*avg, &*avg5, &*pga, &*sa_p}) first.insert(Jobs(*c)[0].id);
  EXPECT_EQ(first.size(), 5u);
  // A store holding the Sa(T1) campaign refuses the PGA one, naming the measure.
  auto st = store::Store::Open(":memory:");
  ASSERT_TRUE(st);
  ASSERT_TRUE(scheduler::Install(**st, *sa));
  auto refused = scheduler::Install(**st, *pga);
  ASSERT_FALSE(refused);
  EXPECT_NE(refused.error().find("intensity.measure: (absent) in :memory:, pga in"),
            std::string::npos)
      << refused.error();
}

TEST(IntensityCampaign, BadKeysAndValuesNameTheirKey) {
  const std::pair<const char*, const char*> cases[] = {
      {"intensity: {measure: sa_avgg}", "intensity.measure: must be sa_t1, sa, sa_avg, pga or pgv"},
      {"intensity: {measure: sa}", "intensity.period: is required when measure is sa"},
      {"intensity: {measure: sa_avg, period: 0.5}",
       "intensity.period: is not used by measure sa_avg"},
      {"intensity: {measure: pga, periods: {count: 4}}",
       "intensity.periods: is used by measure sa_avg only"},
      {"intensity: {measure: sa_avg, periods: {count: 1}}",
       "intensity.periods.count: must be in 2..100"},
      {"intensity: {measure: sa_avg, periods: {from: 0.5, to: 0.2}}",
       "intensity.periods.to: must be greater"},
      {"intensity: {measure: sa_avg, periods: {from: -1}}",
       "intensity.periods.from: must be in (0, 10] s"},
      {"intensity: {measure: sa_avg, periods: {form: 0.1}}", "intensity.periods.form: unknown key"},
      {"intensity: {measure: pgv, damping: 0.02}", "intensity.damping: only 5 %"},
      {"intensity: {measure: sa, period: 12}", "intensity.period: must be in (0, 10] s"},
  };
  for (const auto& [yaml, message] : cases) {
    auto c = config::ParseCampaign(WithIntensity(yaml), ConfigPath());
    ASSERT_FALSE(c) << yaml;
    EXPECT_NE(c.error().find(message), std::string::npos) << yaml << "\n" << c.error();
    EXPECT_NE(c.error().find(ConfigPath() + ":"), std::string::npos) << c.error();  // file:line
  }
  // A from above the default to (3 T1) is caught once T1 is known, naming the key.
  auto late = PrepareText(WithIntensity("intensity: {measure: sa_avg, periods: {from: 2}}"));
  ASSERT_FALSE(late);
  EXPECT_NE(late.error().find("intensity.periods: from 2 s must be below to"), std::string::npos)
      << late.error();
}

TEST(IntensityCampaign, AVersion2DatabaseOpensAndKeepsItsCampaign) {
  const std::string path =
      (fs::temp_directory_path() / ("vida-im-v2-" + std::to_string(::getpid()) + ".db")).string();
  fs::remove(path);
  auto c = PrepareText(WithIntensity("intensity: {measure: sa_t1}"));
  ASSERT_TRUE(c) << c.error();
  {
    auto st = store::Store::Open(path);
    ASSERT_TRUE(st) << st.error();
    ASSERT_TRUE(scheduler::Install(**st, *c));
  }
  // Back to version 2: the views that name the new columns, then the columns, then the version.
  ASSERT_EQ(testing::RawSql(path,
                            "DROP VIEW design_means; DROP VIEW ida_curves; DROP VIEW results_view;"
                            " ALTER TABLE campaign DROP COLUMN im_measure;"
                            " ALTER TABLE campaign DROP COLUMN im_unit;"
                            " ALTER TABLE campaign DROP COLUMN im_periods_json;"
                            " ALTER TABLE records DROP COLUMN im; ALTER TABLE jobs DROP COLUMN im;"
                            " UPDATE meta SET value = '2' WHERE key = 'schema_version'"),
            "");
  {
    // Read-only, as vida status and vida report open it: no migration, no im.
    auto ro = store::Store::OpenReadOnly(path);
    ASSERT_TRUE(ro) << ro.error();
    EXPECT_EQ((*ro)->schema_version(), 2);
    auto row = (*ro)->Campaign();
    ASSERT_TRUE(row && *row) << (row ? "none" : row.error());
    EXPECT_FALSE((**row).im_measure);
    auto im = store::CampaignIntensity(**row);
    ASSERT_TRUE(im);
    EXPECT_EQ(im->measure, motion::Measure::kSaT1);
    auto recs = store::Records(**ro);
    ASSERT_TRUE(recs);
    ASSERT_EQ(recs->size(), 2u);
    EXPECT_FALSE((*recs)[0].im);
    // A stage job on it scales by Sa(period): the same job as before the migration.
    const store::JobRow j = scheduler::StageJob(scheduler::JobIdPrefix(**row), **row, "ida", 0,
                                                "ida", (*recs)[0], 0.04, 0.5, 1.25);
    EXPECT_EQ(j.scale_factor, 1.25 / (*recs)[0].sa_period_g);
    EXPECT_FALSE(j.im);
  }
  auto st = store::Store::Open(path);
  ASSERT_TRUE(st) << st.error();
  EXPECT_EQ((*st)->schema_version(), store::kSchemaVersion);
  std::string error;
  EXPECT_EQ(testing::RawRows(path, "SELECT value FROM meta WHERE key = 'schema_version'", &error),
            (std::vector<std::vector<std::string>>{{std::to_string(store::kSchemaVersion)}}));
  // Its rows keep NULL where nothing was stored; the views have the columns.
  EXPECT_EQ(testing::RawRows(path,
                             "SELECT count(*), count(im), (SELECT count(im_measure) FROM campaign)"
                             " FROM jobs",
                             &error),
            (std::vector<std::vector<std::string>>{{"30", "0", "0"}}))
      << error;
  EXPECT_EQ(
      testing::RawRows(path, "SELECT count(*) FROM results_view WHERE im IS NOT NULL", &error),
      (std::vector<std::vector<std::string>>{{"0"}}))
      << error;
  // The same config is the same campaign: nothing differs, no job is new.
  auto d = scheduler::DifferencesFromStored(**st, *c);
  ASSERT_TRUE(d) << d.error();
  EXPECT_TRUE(d->empty()) << (*d)[0];
  auto added = scheduler::Install(**st, *c);
  ASSERT_TRUE(added) << added.error();
  EXPECT_EQ(*added, 0);
  st->reset();
  fs::remove(path);
  fs::remove(path + "-wal");
  fs::remove(path + "-shm");
}

}  // namespace
}  // namespace vida
