// The typed reads (store/reads.h) and stage tables (store/stage_tables.h) on small databases
// built through the store's own writers: values round-trip, NULL stays std::nullopt, and a
// failing read (a dropped table, a damaged value, a write to a read-only database) is an
// error, never an empty result.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <functional>
#include <sstream>

#include "store/export.h"
#include "store/reads.h"
#include "store/results_table.h"
#include "store/rows.h"
#include "store/stage_tables.h"
#include "store/statement.h"
#include "store/store.h"
#include "tests/raw_sql.h"

namespace vida::store {
namespace {

// A campaign with two records (b.AT2 stored first, so "by name" is not insertion order).
std::unique_ptr<Store> Campaign(const std::string& path = ":memory:") {
  auto s = Store::Open(path);
  EXPECT_TRUE(s) << s.error();
  CampaignRow c;
  c.name = "reads";
  c.model_json = c.integrator_json = "{}";
  c.t1_s = c.period_s = 0.23;
  EXPECT_TRUE((*s)->CreateCampaign(c));
  EXPECT_TRUE(
      (*s)->PutRecord({"hb", "b.AT2", "b.txt", "second", 0.01, 3, 0.02, 0.3, 0.6}, {1, 2, 3}));
  EXPECT_TRUE(
      (*s)->PutRecord({"ha", "a.AT2", "a.txt", "first", 0.005, 4, 0.015, 0.2, 0.4}, {1, 2, 3, 4}));
  EXPECT_TRUE((*s)->Flush());
  return std::move(s).value();
}

JobRow Job(const std::string& id, const std::string& stage, long point, const std::string& record,
           double gap, double cor, double sa) {
  JobRow j;
  j.id = id;
  j.stage = stage;
  j.design_point = point;
  j.point_kind = stage == "ida" ? "ida" : "factorial";
  j.record_hash = record;
  j.gap_m = gap;
  j.cor = cor;
  j.sa_g = sa;
  return j;
}

// Inserts the job and stores its result; returns its seq.
long Done(Store& st, const JobRow& j, long n_imp, double o1, double disp, double cpu,
          const std::string& worker) {
  EXPECT_EQ(*st.InsertJobs({j}), 1);
  const long seq = *st.JobSeq(j.id);
  ResultRow r;
  r.job_seq = seq;
  r.job_id = j.id;
  r.n_imp = n_imp;
  r.o1 = o1;
  r.max_abs_disp = disp;
  r.cpu_s = cpu;
  r.worker = worker;
  r.attempts = 1;
  EXPECT_TRUE(*st.Complete(r));
  EXPECT_TRUE(st.Flush());
  return seq;
}

// A fresh database file for the cases that need a second connection (to damage it).
std::string File(const std::string& name) {
  const std::string d = ::testing::TempDir() + "/store_reads_" + name;
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d + "/c.db";
}

TEST(StoreReads, DesignMeansAndResultsRoundTrip) {
  auto s = Campaign();
  Done(*s, Job("j0", "campaign", 0, "ha", 0.04, 0.5, 1.3), 10, 0.25, 0.01, 0.1, "w");
  Done(*s, Job("j1", "campaign", 0, "hb", 0.04, 0.5, 1.3), 20, 0.75, 0.03, 0.1, "w");
  Done(*s, Job("j2", "campaign", 1, "ha", 0.06, 0.3, 2.0), 5, 0.5, 0.02, 0.1, "w");
  Done(*s, Job("j3", "ida", 0, "ha", 0.06, 0.3, 2.0), 99, 0.9, 0.09, 0.1, "w");  // another stage
  auto m = DesignMeans(*s, "campaign");
  ASSERT_TRUE(m) << m.error();
  ASSERT_EQ(m->size(), 2u);
  const DesignMean& p0 = (*m)[0];
  EXPECT_EQ(p0.design_point, 0);
  EXPECT_EQ(p0.point_kind, "factorial");
  EXPECT_EQ(p0.gap_m, 0.04);
  EXPECT_EQ(p0.cor, 0.5);
  EXPECT_EQ(p0.sa_g, 1.3);
  EXPECT_EQ(p0.records, 2);
  EXPECT_EQ(p0.mean_o1, 0.5);
  EXPECT_EQ(p0.mean_n_imp, 15.0);
  EXPECT_DOUBLE_EQ(p0.mean_max_abs_disp_m, 0.02);
  EXPECT_EQ(p0.min_n_imp, 10);
  EXPECT_EQ(p0.max_n_imp, 20);
  EXPECT_EQ((*m)[1].design_point, 1);
  auto r = StageResults(*s, "campaign");
  ASSERT_TRUE(r) << r.error();
  ASSERT_EQ(r->size(), 3u);
  EXPECT_EQ((*r)[0].record, "a.AT2");  // by design point, then record name
  EXPECT_EQ((*r)[1].record, "b.AT2");
  EXPECT_EQ((*r)[1].n_imp, 20);
  EXPECT_EQ((*r)[1].o1, 0.75);
  EXPECT_EQ((*r)[1].max_abs_disp_m, 0.03);
  EXPECT_EQ((*r)[2].design_point, 1);
}

TEST(StoreReads, AResultWithoutARecordHasNoRecordName) {
  auto s = Campaign();
  JobRow b = Job("bench", "campaign", 0, "", 0, 0, 0);
  b.kind = "benchmark";
  b.point_kind = "benchmark";
  Done(*s, b, 0, 0, 0, 0.2, "w");
  auto r = StageResults(*s, "campaign");
  ASSERT_TRUE(r) << r.error();
  ASSERT_EQ(r->size(), 1u);
  EXPECT_EQ((*r)[0].record, std::nullopt);
}

TEST(StoreReads, RecordsByNameWithTheirMetadata) {
  auto s = Campaign();
  auto r = Records(*s);
  ASSERT_TRUE(r) << r.error();
  ASSERT_EQ(r->size(), 2u);
  const RecordRow& a = (*r)[0];
  EXPECT_EQ(a.hash, "ha");
  EXPECT_EQ(a.name, "a.AT2");
  EXPECT_EQ(a.source, "a.txt");
  EXPECT_EQ(a.description, "first");
  EXPECT_EQ(a.dt_s, 0.005);
  EXPECT_EQ(a.npts, 4);
  EXPECT_EQ(a.duration_s, 0.015);
  EXPECT_EQ(a.pga_g, 0.2);
  EXPECT_EQ(a.sa_period_g, 0.4);
  EXPECT_EQ((*r)[1].name, "b.AT2");
  // What is known of the earthquake comes back with it (the report's legends name the event and
  // its magnitude), and none of it for a record that has none.
  RecordRow m{"hm", "m.AT2", "m.txt", "third", 0.01, 3, 0.02, 0.3, 0.6};
  m.event = "Northridge";
  m.event_year = 1994;
  m.station = "Sylmar";
  m.magnitude = 6.69;
  m.metadata_source = "AT2 header";
  ASSERT_TRUE(s->PutRecord(m, {1, 2, 3}));
  ASSERT_TRUE(s->Flush());
  r = Records(*s);
  ASSERT_TRUE(r) << r.error();
  ASSERT_EQ(r->size(), 3u);
  const RecordRow& got = (*r)[2];
  EXPECT_EQ(got.event, std::optional<std::string>("Northridge"));
  EXPECT_EQ(got.event_year, std::optional<long>(1994));
  EXPECT_EQ(got.station, std::optional<std::string>("Sylmar"));
  EXPECT_EQ(got.magnitude, std::optional<double>(6.69));
  EXPECT_EQ(got.metadata_source, std::optional<std::string>("AT2 header"));
  EXPECT_EQ((*r)[0].event, std::nullopt);
  EXPECT_EQ((*r)[0].magnitude, std::nullopt);
}

TEST(StoreReads, IdaCurvesAndOpenJobs) {
  auto s = Campaign();
  ASSERT_TRUE(ReplaceIdaDesigns(*s, {{0, 0.05, 0.4, "config"}, {1, 0.07, 0.2, "config"}}));
  Done(*s, Job("i2", "ida", 0, "ha", 0.05, 0.4, 2.0), 7, 0.7, 0.07, 0.1, "w");
  Done(*s, Job("i1", "ida", 0, "ha", 0.05, 0.4, 1.0), 3, 0.3, 0.03, 0.1, "w");
  Done(*s, Job("i3", "ida", 0, "hb", 0.05, 0.4, 1.0), 4, 0.4, 0.04, 0.1, "w");
  Done(*s, Job("i4", "ida", 1, "ha", 0.07, 0.2, 1.0), 1, 0.1, 0.01, 0.1, "w");
  ASSERT_EQ(*s->InsertJobs({Job("open", "ida", 0, "ha", 0.05, 0.4, 3.0),
                            Job("other", "ida", 1, "hb", 0.07, 0.2, 3.0)}),
            2);
  ASSERT_TRUE(s->Lease(*s->JobSeq("other"), "w", 1e12, 1));
  ASSERT_TRUE(s->Flush());
  auto all = IdaCurves(*s);
  ASSERT_TRUE(all) << all.error();
  ASSERT_EQ(all->size(), 4u);      // done runs only
  EXPECT_EQ((*all)[0].sa_g, 1.0);  // design 0, a.AT2, by Sa
  EXPECT_EQ((*all)[1].sa_g, 2.0);
  EXPECT_EQ((*all)[1].n_imp, 7);
  EXPECT_EQ((*all)[1].o1, 0.7);
  EXPECT_EQ((*all)[1].max_abs_disp_m, 0.07);
  EXPECT_EQ((*all)[1].gap_m, 0.05);
  EXPECT_EQ((*all)[1].cor, 0.4);
  EXPECT_EQ((*all)[2].record, "b.AT2");
  EXPECT_EQ((*all)[2].record_hash, "hb");
  EXPECT_EQ((*all)[3].design, 1);
  auto one = IdaCurve(*s, 0.05, 0.4, "ha");
  ASSERT_TRUE(one) << one.error();
  ASSERT_EQ(one->size(), 2u);
  EXPECT_EQ((*one)[0].n_imp, 3);
  EXPECT_EQ((*one)[1].n_imp, 7);
  EXPECT_EQ(*OpenIdaJobs(*s, 0.05, 0.4, "ha"), 1);  // pending
  EXPECT_EQ(*OpenIdaJobs(*s, 0.07, 0.2, "hb"), 1);  // leased
  EXPECT_EQ(*OpenIdaJobs(*s, 0.05, 0.4, "hb"), 0);  // done only
  ASSERT_EQ(*s->InsertJobs({Job("camp", "campaign", 0, "ha", 0.05, 0.4, 3.0)}), 1);
  EXPECT_EQ(*OpenIdaJobs(*s, 0.05, 0.4, "ha"), 1);  // a campaign job is not an IDA job
}

// A design is its (gap, COR), not its position: after the designs are replaced, the runs of
// the old design planned at the same position (design_point 0) are not in the new curves, and
// a kept design that moved to another position brings its own runs with it.
TEST(StoreReads, IdaCurvesFollowTheDesignsByGapAndCor) {
  auto s = Campaign();
  ASSERT_TRUE(ReplaceIdaDesigns(*s, {{0, 0.05, 0.4, "config"}, {1, 0.07, 0.2, "config"}}));
  Done(*s, Job("old0", "ida", 0, "ha", 0.05, 0.4, 1.0), 11, 0.1, 0.01, 0.1, "w");
  Done(*s, Job("old1", "ida", 1, "ha", 0.07, 0.2, 1.0), 12, 0.1, 0.01, 0.1, "w");
  ASSERT_TRUE(*s->InsertJobs({Job("oldopen", "ida", 0, "hb", 0.05, 0.4, 2.0)}));
  // The new designs: the old design 1 moves to position 0, a new design takes position 1.
  ASSERT_TRUE(ReplaceIdaDesigns(*s, {{0, 0.07, 0.2, "config"}, {1, 0.09, 0.6, "config"}}));
  Done(*s, Job("new1", "ida", 1, "ha", 0.09, 0.6, 1.0), 21, 0.2, 0.02, 0.1, "w");
  ASSERT_TRUE(s->Flush());
  auto all = IdaCurves(*s);
  ASSERT_TRUE(all) << all.error();
  ASSERT_EQ(all->size(), 2u);  // old0 belongs to no current design
  EXPECT_EQ((*all)[0].design, 0);
  EXPECT_EQ((*all)[0].gap_m, 0.07);
  EXPECT_EQ((*all)[0].cor, 0.2);
  EXPECT_EQ((*all)[0].n_imp, 12);  // planned as design 1, now design 0
  EXPECT_EQ((*all)[1].design, 1);
  EXPECT_EQ((*all)[1].gap_m, 0.09);
  EXPECT_EQ((*all)[1].n_imp, 21);
  auto old = IdaCurve(*s, 0.05, 0.4, "ha");
  ASSERT_TRUE(old) << old.error();
  EXPECT_TRUE(old->empty());  // not a current design
  auto kept = IdaCurve(*s, 0.07, 0.2, "ha");
  ASSERT_TRUE(kept) << kept.error();
  ASSERT_EQ(kept->size(), 1u);
  EXPECT_EQ((*kept)[0].n_imp, 12);
  EXPECT_EQ(*OpenIdaJobs(*s, 0.07, 0.2, "hb"), 0);  // old design 0's open job is not this one's
  EXPECT_EQ(*OpenIdaJobs(*s, 0.05, 0.4, "hb"), 1);
}

// A database of schema version 1, made before designs were matched by (gap, COR): the results
// table without the columns of version 2, and the ida_curves view below (as main's vida wrote
// it). Read-only, it reads as it is (the demand measures none); opening it read-write migrates
// it: the stored jobs, results and designs stay, the new columns come (n_imp_all = n_imp, the
// others NULL), and a new design 0 no longer shows the old design 0's runs.
TEST(StoreReads, OpenReplacesThePositionJoinOfAnOlderDatabase) {
  const std::string p = File("old_ida_view");
  {
    auto s = Campaign(p);
    ASSERT_TRUE(ReplaceIdaDesigns(*s, {{0, 0.05, 0.4, "config"}}));
    Done(*s, Job("old", "ida", 0, "ha", 0.05, 0.4, 1.0), 11, 0.1, 0.01, 0.1, "w");
    ASSERT_TRUE(ReplaceIdaDesigns(*s, {{0, 0.09, 0.6, "config"}}));
    Done(*s, Job("new", "ida", 0, "ha", 0.09, 0.6, 1.0), 21, 0.2, 0.02, 0.1, "w");
    ASSERT_TRUE(s->Flush());
  }
  std::string to_v1 =
      "DROP VIEW ida_curves; DROP VIEW design_means; DROP VIEW results_view; UPDATE meta SET value "
      "= '1' WHERE key = 'schema_version'; ";
  for (const ResultColumn& c : ResultColumns())
    if (c.since > 1) to_v1 += "ALTER TABLE results DROP COLUMN " + c.name + "; ";
  ASSERT_EQ(testing::RawSql(p, to_v1 + R"SQL(
CREATE VIEW ida_curves AS
  SELECT j.design_point AS design, d.gap, d.cor, rec.name AS record, j.record_hash, j.sa_g AS sa,
         r.n_imp, r.max_abs_disp_m AS max_abs_disp, r.o1, j.id AS job_id
  FROM jobs j JOIN results r ON r.job_seq = j.seq JOIN ida_designs d ON d.design = j.design_point
       LEFT JOIN records rec ON rec.hash = j.record_hash
  WHERE j.stage = 'ida')SQL"),
            "");
  {
    auto old = Store::OpenReadOnly(p);
    ASSERT_TRUE(old) << old.error();
    EXPECT_EQ((*old)->schema_version(), 1);
    auto mixed = IdaCurves(**old);
    ASSERT_TRUE(mixed) << mixed.error();
    EXPECT_EQ(mixed->size(), 2u);  // the bug, as the old view has it
    EXPECT_FALSE((*mixed)[0].max_bending_stress);
  }
  auto s = Store::Open(p);
  ASSERT_TRUE(s) << s.error();
  EXPECT_EQ((*s)->schema_version(), kSchemaVersion);
  std::string error;
  EXPECT_EQ(testing::RawRows(p, "SELECT value FROM meta WHERE key = 'schema_version'", &error),
            (std::vector<std::vector<std::string>>{{std::to_string(kSchemaVersion)}}));
  // Version 1 counted every rebound above v_min as n_imp: n_imp_all; the rest was not measured.
  EXPECT_EQ(testing::RawRows(p,
                             "SELECT n_imp, n_imp_all, coalesce(max_bending_stress_pa, 'NULL') "
                             "FROM results ORDER BY n_imp",
                             &error),
            (std::vector<std::vector<std::string>>{{"11", "11", "NULL"}, {"21", "21", "NULL"}}))
      << error;
  auto all = IdaCurves(**s);
  ASSERT_TRUE(all) << all.error();
  ASSERT_EQ(all->size(), 1u);
  EXPECT_EQ((*all)[0].gap_m, 0.09);
  EXPECT_EQ((*all)[0].n_imp, 21);
  auto designs = IdaDesigns(**s);
  ASSERT_TRUE(designs) << designs.error();
  ASSERT_EQ(designs->size(), 1u);
  auto counts = (*s)->Counts();
  ASSERT_TRUE(counts) << counts.error();
  EXPECT_EQ(counts->done, 2);  // both runs kept: a return to the old design reuses its run
  // Once migrated, an open writes nothing: SQLite's schema cookie stays.
  auto cookie = [](Store& st) {
    auto q = Statement::Read(st, "PRAGMA schema_version", "reading the schema cookie");
    EXPECT_TRUE(q) << q.error();
    return FirstRow(q.value(), [](Statement& r) { return r.Int(0); }).value().value_or(-1);
  };
  const long migrated = cookie(**s);
  s->reset();
  auto reopened = Store::Open(p);
  ASSERT_TRUE(reopened) << reopened.error();
  EXPECT_EQ(cookie(**reopened), migrated);
  EXPECT_EQ(IdaCurves(**reopened)->size(), 1u);
}

TEST(StoreReads, BifurcationSamples) {
  auto s = Campaign();
  JobRow j = Job("h0", "campaign", 4, "", 0.02, 0.6, 0);
  j.kind = "harmonic";
  j.point_kind = "bifurcation";
  j.harmonic = HarmonicJob{1.5, 4.25, 128, 30, 2};
  ASSERT_EQ(*s->InsertJobs({j}), 1);
  ResultRow r;
  r.job_seq = *s->JobSeq("h0");
  r.job_id = "h0";
  r.worker = "w";
  r.attempts = 1;
  r.harmonic = HarmonicOutcome{2, 9, {0.01, 0.1, -0.02, -0.2}};
  ASSERT_TRUE(*s->Complete(r));
  ASSERT_TRUE(s->Flush());
  auto b = BifurcationSamples(*s);
  ASSERT_TRUE(b) << b.error();
  ASSERT_EQ(b->size(), 2u);
  const BifurcationSample& x = (*b)[1];
  EXPECT_EQ(x.point, 4);
  EXPECT_EQ(x.amplitude_ms2, 1.5);
  EXPECT_EQ(x.frequency_hz, 4.25);
  EXPECT_EQ(x.gap_m, 0.02);
  EXPECT_EQ(x.cor, 0.6);
  EXPECT_EQ(x.k, 1);
  EXPECT_EQ(x.disp_m, -0.02);
  EXPECT_EQ(x.vel_ms, -0.2);
  EXPECT_EQ(x.orbit_period, 2);
  EXPECT_EQ(x.n_imp_kept, 9);
}

TEST(StoreReads, StatusWithoutResultsHasNoTimes) {
  auto s = Store::Open(":memory:");
  ASSERT_TRUE(s);
  auto created = CampaignCreatedAt(**s);
  ASSERT_TRUE(created) << created.error();
  EXPECT_EQ(*created, std::nullopt);  // no campaign yet
  auto t = Totals(**s);
  ASSERT_TRUE(t) << t.error();
  EXPECT_EQ(t->results, 0);
  EXPECT_EQ(t->cpu_s, 0.0);
  EXPECT_EQ(t->first_received_s, std::nullopt);
  EXPECT_EQ(t->last_received_s, std::nullopt);
  EXPECT_TRUE(StageTotals(**s)->empty());
  ASSERT_TRUE((*s)->UpsertWorker("idle", "host-1", 42, 8, "connected"));
  ASSERT_TRUE((*s)->Flush());
  auto w = Workers(**s);
  ASSERT_TRUE(w) << w.error();
  ASSERT_EQ(w->size(), 1u);
  EXPECT_EQ((*w)[0].jobs_done, 0);
  EXPECT_EQ((*w)[0].jobs_per_s, std::nullopt);
  EXPECT_EQ((*w)[0].cpu_s, 0.0);
}

TEST(StoreReads, StatusTotalsWorkersAndFailures) {
  auto s = Campaign();
  ASSERT_TRUE(s->UpsertWorker("w1", "rack-01", 7, 16, "connected"));
  ASSERT_TRUE(s->UpsertWorker("w0", "rack-00", 6, 4, "left"));
  Done(*s, Job("a", "campaign", 0, "ha", 0.04, 0.5, 1.3), 10, 0, 0, 0.25, "w1");
  Done(*s, Job("b", "campaign", 1, "ha", 0.04, 0.5, 1.3), 20, 0, 0, 0.5, "w1");
  Done(*s, Job("c", "ida", 0, "hb", 0.04, 0.5, 1.3), 3, 0, 0, 1.0, "w0");
  std::vector<JobRow> failing;
  for (const char* id : {"f0", "f1", "f2"})
    failing.push_back(Job(id, "campaign", 5, "hb", 0.08, 0.1, 2.5));
  failing[0].record_hash.clear();
  ASSERT_EQ(*s->InsertJobs(failing), 3);
  for (const char* id : {"f0", "f1", "f2"})
    ASSERT_TRUE(s->Fail(*s->JobSeq(id), 3, std::string("lost ") + id));
  ASSERT_TRUE(s->Flush());
  auto t = Totals(*s);
  ASSERT_TRUE(t) << t.error();
  EXPECT_EQ(t->results, 3);
  EXPECT_EQ(t->cpu_s, 1.75);
  ASSERT_TRUE(t->first_received_s && t->last_received_s);
  EXPECT_LE(*t->first_received_s, *t->last_received_s);
  auto stages = StageTotals(*s);
  ASSERT_TRUE(stages) << stages.error();
  ASSERT_EQ(stages->size(), 2u);
  EXPECT_EQ((*stages)[0].stage, "campaign");  // its first result came first
  EXPECT_EQ((*stages)[0].results, 2);
  EXPECT_EQ((*stages)[0].cpu_s, 0.75);
  EXPECT_EQ((*stages)[0].impacts, 30);
  EXPECT_EQ((*stages)[1].impacts, 3);
  auto w = Workers(*s);
  ASSERT_TRUE(w) << w.error();
  ASSERT_EQ(w->size(), 2u);
  EXPECT_EQ((*w)[0].id, "w0");  // by id
  EXPECT_EQ((*w)[0].host, "rack-00");
  EXPECT_EQ((*w)[0].threads, 4);
  EXPECT_EQ((*w)[0].status, "left");
  EXPECT_EQ((*w)[0].jobs_done, 1);
  EXPECT_EQ((*w)[0].jobs_per_s, std::nullopt);  // one result: no rate
  EXPECT_EQ((*w)[0].cpu_s, 1.0);
  EXPECT_EQ((*w)[1].jobs_done, 2);
  EXPECT_EQ((*w)[1].cpu_s, 0.75);
  EXPECT_GT((*w)[1].last_seen_s, 1.7e9);  // s since the epoch
  auto f = Failures(*s, 2);
  ASSERT_TRUE(f) << f.error();
  ASSERT_EQ(f->size(), 2u);  // the limit
  auto all = Failures(*s, 10);
  ASSERT_EQ(all->size(), 3u);
  for (size_t i = 1; i < all->size(); ++i)
    EXPECT_LE(*(*all)[i - 1].updated_at_s, *(*all)[i].updated_at_s);
  for (const FailedJob& x : *all) {
    EXPECT_EQ(x.stage, "campaign");
    EXPECT_EQ(x.gap_m, 0.08);
    EXPECT_EQ(x.cor, 0.1);
    EXPECT_EQ(x.sa_g, 2.5);
    EXPECT_EQ(x.attempts, 3);
    EXPECT_EQ(x.error, "lost " + x.job_id);
    EXPECT_EQ(x.worker, std::nullopt);  // never leased
    EXPECT_EQ(x.record, x.job_id == "f0" ? std::nullopt : std::optional<std::string>("b.AT2"));
  }
  auto created = CampaignCreatedAt(*s);
  ASSERT_TRUE(created && *created);
  EXPECT_GT(**created, 1.7e9);
}

TEST(StageTables, SurrogateModelRoundTripsExactly) {
  auto s = Campaign();
  SurrogateModelRow m;
  m.output = "o1";
  m.trend = "linear";
  m.kernel = "gauss";
  m.theta = {0.1, 1.0 / 3.0, 7e-9};
  m.nugget = 1e-10;
  m.sigma2 = 2.5;
  m.beta = {1.0, -0.2};
  m.lower = {0.04, 0.1, 0.25};
  m.upper = {0.08, 0.9, 4.0};
  m.inputs = {{0.04, 0.1, 0.25}, {0.08, 0.9, 4.0}};
  m.outputs = {0.1 + 0.2, 0.7};
  m.neg_log_likelihood = -12.5;
  m.loo_mse = 0.003;
  m.q2 = 0.97;
  m.points = 2;
  SurrogateModelRow other = m;
  other.output = "o2";
  ASSERT_TRUE(ReplaceSurrogateModels(*s, {m, other}));
  ASSERT_TRUE(s->Flush());
  auto got = SurrogateModel(*s, "o1");
  ASSERT_TRUE(got) << got.error();
  ASSERT_TRUE(got->has_value());
  const SurrogateModelRow& g = **got;
  EXPECT_EQ(g.output, "o1");
  EXPECT_EQ(g.trend, "linear");
  EXPECT_EQ(g.kernel, "gauss");
  EXPECT_EQ(g.theta, m.theta);  // bit for bit: JSON keeps 17 digits
  EXPECT_EQ(g.nugget, m.nugget);
  EXPECT_EQ(g.sigma2, m.sigma2);
  EXPECT_EQ(g.beta, m.beta);
  EXPECT_EQ(g.lower, m.lower);
  EXPECT_EQ(g.upper, m.upper);
  EXPECT_EQ(g.inputs, m.inputs);
  EXPECT_EQ(g.outputs, m.outputs);
  EXPECT_EQ(g.neg_log_likelihood, m.neg_log_likelihood);
  EXPECT_EQ(g.loo_mse, m.loo_mse);
  EXPECT_EQ(g.q2, m.q2);
  EXPECT_EQ(g.points, 2);
  // A re-run replaces the table: o2 is gone.
  ASSERT_TRUE(ReplaceSurrogateModels(*s, {m}));
  ASSERT_TRUE(s->Flush());
  auto gone = SurrogateModel(*s, "o2");
  ASSERT_TRUE(gone) << gone.error();
  EXPECT_FALSE(gone->has_value());
}

TEST(StageTables, ParetoGridAndFronts) {
  auto s = Campaign();
  ASSERT_TRUE(ReplaceParetoGrid(*s, {{0.08, 0.1, 2.0, 1, 2, 0.1, 0.2},
                                     {0.04, 0.9, 0.5, 3, 4, 0.3, 0.4},
                                     {0.04, 0.1, 2.0, 5, 6, 0.5, 0.6}}));
  ASSERT_TRUE(
      ReplaceParetoFronts(*s, {{FrontKind::kSa, 2.0, 1, 0.08, 0.1, 2.0, 1, 2},
                               {FrontKind::kSa, 2.0, 0, 0.04, 0.1, 2.0, 5, 6},
                               {FrontKind::kSa, 0.5, 0, 0.04, 0.9, 0.5, 3, 4},
                               {FrontKind::kGlobal, std::nullopt, 0, 0.04, 0.9, 0.5, 3, 4}}));
  ASSERT_TRUE(s->Flush());
  auto g = ParetoGrid(*s);
  ASSERT_TRUE(g) << g.error();
  ASSERT_EQ(g->size(), 3u);
  EXPECT_EQ((*g)[0].sa_g, 0.5);  // by Sa, gap, COR
  EXPECT_EQ((*g)[1].gap_m, 0.04);
  EXPECT_EQ((*g)[2].gap_m, 0.08);
  EXPECT_EQ((*g)[1].o1, 5);
  EXPECT_EQ((*g)[1].o2, 6);
  EXPECT_EQ((*g)[1].o1_var, 0.5);
  EXPECT_EQ((*g)[1].o2_var, 0.6);
  auto f = ParetoFronts(*s);
  ASSERT_TRUE(f) << f.error();
  ASSERT_EQ(f->size(), 4u);
  EXPECT_EQ((*f)[0].front, FrontKind::kGlobal);
  EXPECT_EQ((*f)[0].sa_level, std::nullopt);
  EXPECT_EQ((*f)[1].front, FrontKind::kSa);
  EXPECT_EQ((*f)[1].sa_level, 0.5);
  EXPECT_EQ((*f)[2].sa_level, 2.0);
  EXPECT_EQ((*f)[2].rank, 0);
  EXPECT_EQ((*f)[2].o1, 5);
  EXPECT_EQ((*f)[3].rank, 1);
  EXPECT_EQ((*f)[3].gap_m, 0.08);
  ASSERT_TRUE(ReplaceParetoFronts(*s, {}));
  EXPECT_TRUE(ParetoFronts(*s)->empty());
}

FragilityRow Fit(long design, double threshold, std::optional<double> median,
                 std::optional<double> beta, long used, long censored) {
  FragilityRow f;
  f.design = design;
  f.threshold = threshold;
  f.method = "mle";
  f.median_sa = median;
  f.beta = beta;
  f.used = used;
  f.censored = censored;
  return f;
}

FragilitySurfaceRow Cell(long design, double threshold, double sa, std::optional<double> p,
                         std::optional<double> observed) {
  FragilitySurfaceRow c;
  c.design = design;
  c.threshold = threshold;
  c.sa_g = sa;
  c.p = p;
  c.observed = observed;
  return c;
}

DesignChoiceRow Choice(long design, double gap, double cor, std::optional<double> volume,
                       bool chosen, double coverage) {
  DesignChoiceRow c;
  c.design = design;
  c.gap_m = gap;
  c.cor = cor;
  c.fitted_volume = volume;
  c.chosen = chosen;
  c.coverage = coverage;
  return c;
}

// One CSV line's cells (RFC 4180: quoted cells may hold commas), written here to read the
// pelicun export back as pelicun would.
std::vector<std::string> CsvCells(const std::string& line) {
  std::vector<std::string> out(1);
  bool quoted = false;
  for (size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted && c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
      out.back() += '"';
      ++i;
    } else if (c == '"') {
      quoted = !quoted;
    } else if (c == ',' && !quoted) {
      out.emplace_back();
    } else {
      out.back() += c;
    }
  }
  return out;
}

// The fits as pelicun's damage-model table: one component per design with a fit, its fitted
// thresholds as limit states in order (a threshold without a fit left out), Theta_0 the median
// Sa, Theta_1 beta.
TEST(StageTables, FragilityAsAPelicunDamageModel) {
  auto s = Campaign();
  ASSERT_TRUE(ReplaceFragilityFits(
      *s, {Fit(0, 100, 0.75, 0.3, 4, 0), Fit(0, 200, 1.25, 0.3, 4, 0),
           Fit(0, 400, std::nullopt, std::nullopt, 1, 3), Fit(1, 100, 0.5, 0.45, 4, 0)}));
  ASSERT_TRUE(ReplaceDesignChoice(
      *s, {Choice(0, 0.05, 0.4, 1.5, false, 0.8), Choice(1, 0.07, 0.2, 0.9, false, 0.3)}));
  ASSERT_TRUE(s->Flush());
  auto csv = PelicunFragilityCsv(*s, "n_imp");
  ASSERT_TRUE(csv) << csv.error();
  std::istringstream in(*csv);
  std::string line;
  std::vector<std::vector<std::string>> rows;
  while (std::getline(in, line)) rows.push_back(CsvCells(line));
  ASSERT_EQ(rows.size(), 3u);
  const std::vector<std::string> header = {"ID",          "Incomplete",    "Demand-Type",
                                           "Demand-Unit", "Demand-Offset", "Demand-Directional",
                                           "LS1-Family",  "LS1-Theta_0",   "LS1-Theta_1",
                                           "LS2-Family",  "LS2-Theta_0",   "LS2-Theta_1",
                                           "Comment"};
  EXPECT_EQ(rows[0], header);
  for (const auto& r : rows) ASSERT_EQ(r.size(), header.size());
  EXPECT_EQ(rows[1][0], "vida.design-0");
  EXPECT_EQ(rows[1][2], "Spectral Acceleration");
  EXPECT_EQ(rows[1][3], "g");
  EXPECT_EQ(rows[1][6], "lognormal");
  EXPECT_DOUBLE_EQ(std::stod(rows[1][7]), 0.75);
  EXPECT_DOUBLE_EQ(std::stod(rows[1][8]), 0.3);
  EXPECT_DOUBLE_EQ(std::stod(rows[1][10]), 1.25);
  EXPECT_EQ(rows[1][12], "gap 0.05 m, COR 0.4; LS1: n_imp >= 100 LS2: n_imp >= 200");
  EXPECT_EQ(rows[2][0], "vida.design-1");
  EXPECT_DOUBLE_EQ(std::stod(rows[2][7]), 0.5);
  EXPECT_EQ(rows[2][9], "");  // one limit state only
  // No fit at all: an error, not an empty table.
  ASSERT_TRUE(ReplaceFragilityFits(*s, {Fit(0, 400, std::nullopt, std::nullopt, 1, 3)}));
  EXPECT_FALSE(PelicunFragilityCsv(*s, "n_imp"));
}

TEST(StageTables, IdaDesignsFragilityAndChoice) {
  auto s = Campaign();
  ASSERT_TRUE(
      ReplaceIdaDesigns(*s, {{1, 0.07, 0.2, "pareto front"}, {0, 0.05, 0.4, "pareto front"}}));
  FragilityRow with_intervals = Fit(0, 200, 1.25, 0.4, 4, 0);
  with_intervals.median_lo = 1.0;
  with_intervals.median_hi = 1.5;
  with_intervals.beta_lo = 0.3;
  with_intervals.beta_hi = 0.5;
  ASSERT_TRUE(ReplaceFragilityFits(*s, {with_intervals, Fit(0, 100, 0.75, 0.3, 4, 0),
                                        Fit(1, 100, std::nullopt, std::nullopt, 1, 3)}));
  ASSERT_TRUE(ReplaceFragilitySurface(*s, {Cell(0, 100, 2.0, 0.9, 1.0), Cell(0, 100, 1.0, 0.4, 0.5),
                                           Cell(1, 100, 1.0, std::nullopt, 0.25)}));
  DesignChoiceRow c0 = Choice(0, 0.05, 0.4, 1.5, false, 0.8);
  c0.volume_lo = 1.2;
  c0.volume_hi = 1.9;
  c0.resamples = 200;
  c0.overlaps = true;
  c0.smallest_share = 0.25;
  const DesignChoiceRow c1 = Choice(1, 0.07, 0.2, std::nullopt, true, 0.0);
  ASSERT_TRUE(ReplaceDesignChoice(*s, {c0, c1}));
  ASSERT_TRUE(s->Flush());
  auto d = IdaDesigns(*s);
  ASSERT_TRUE(d) << d.error();
  ASSERT_EQ(d->size(), 2u);
  EXPECT_EQ((*d)[0].design, 0);
  EXPECT_EQ((*d)[0].gap_m, 0.05);
  EXPECT_EQ((*d)[0].cor, 0.4);
  EXPECT_EQ((*d)[0].source, "pareto front");
  auto fits = FragilityFits(*s);
  ASSERT_TRUE(fits) << fits.error();
  ASSERT_EQ(fits->size(), 3u);
  EXPECT_EQ((*fits)[0].threshold, 100);  // by design, threshold
  EXPECT_EQ((*fits)[0].method, "mle");
  EXPECT_EQ((*fits)[0].median_sa, 0.75);
  EXPECT_EQ((*fits)[0].beta, 0.3);
  EXPECT_EQ((*fits)[0].used, 4);
  EXPECT_EQ((*fits)[0].median_lo, std::nullopt);
  EXPECT_EQ((*fits)[1].threshold, 200);
  EXPECT_EQ((*fits)[1].median_lo, 1.0);
  EXPECT_EQ((*fits)[1].median_hi, 1.5);
  EXPECT_EQ((*fits)[1].beta_lo, 0.3);
  EXPECT_EQ((*fits)[1].beta_hi, 0.5);
  EXPECT_EQ((*fits)[2].median_sa, std::nullopt);  // no fit: NULL, not 0
  EXPECT_EQ((*fits)[2].beta, std::nullopt);
  EXPECT_EQ((*fits)[2].used, 1);
  EXPECT_EQ((*fits)[2].censored, 3);
  auto surface = FragilitySurface(*s);
  ASSERT_TRUE(surface) << surface.error();
  ASSERT_EQ(surface->size(), 3u);
  EXPECT_EQ((*surface)[0].sa_g, 1.0);  // by design, threshold, Sa
  EXPECT_EQ((*surface)[0].p, 0.4);
  EXPECT_EQ((*surface)[0].observed, 0.5);
  EXPECT_EQ((*surface)[2].design, 1);
  EXPECT_EQ((*surface)[2].p, std::nullopt);  // no fit: NULL, not 0
  EXPECT_EQ((*surface)[2].observed, 0.25);
  auto choice = DesignChoices(*s);
  ASSERT_TRUE(choice) << choice.error();
  ASSERT_EQ(choice->size(), 2u);
  EXPECT_FALSE((*choice)[0].chosen);
  EXPECT_EQ((*choice)[0].fitted_volume, 1.5);
  EXPECT_EQ((*choice)[0].coverage, 0.8);
  EXPECT_EQ((*choice)[0].volume_lo, 1.2);
  EXPECT_EQ((*choice)[0].volume_hi, 1.9);
  EXPECT_EQ((*choice)[0].resamples, 200);
  EXPECT_EQ((*choice)[0].overlaps, true);
  EXPECT_EQ((*choice)[0].smallest_share, 0.25);
  EXPECT_TRUE((*choice)[1].chosen);
  EXPECT_EQ((*choice)[1].fitted_volume, std::nullopt);
  EXPECT_EQ((*choice)[1].coverage, 0.0);
  EXPECT_EQ((*choice)[1].volume_lo, std::nullopt);
  EXPECT_EQ((*choice)[1].overlaps, std::nullopt);
  EXPECT_EQ((*choice)[1].smallest_share, std::nullopt);
  EXPECT_EQ((*choice)[1].gap_m, 0.07);
}

// The fragility tables as an older vida made them (no fit intervals): P = 0 stored where no fit
// exists.
void MakeOldFragilityTables(const std::string& p) {
  ASSERT_EQ(testing::RawSql(
                p,
                "DROP TABLE fragility; DROP TABLE fragility_surface; DROP TABLE design_choice;"
                " CREATE TABLE fragility (design INTEGER NOT NULL, threshold REAL NOT NULL,"
                " method TEXT NOT NULL, median_sa REAL, beta REAL, used INTEGER NOT NULL,"
                " censored INTEGER NOT NULL, PRIMARY KEY (design, threshold));"
                " CREATE TABLE fragility_surface (design INTEGER NOT NULL, threshold REAL NOT"
                " NULL, sa REAL NOT NULL, probability REAL NOT NULL);"
                " CREATE TABLE design_choice (design INTEGER PRIMARY KEY, gap REAL NOT NULL,"
                " cor REAL NOT NULL, volume REAL NOT NULL, chosen INTEGER NOT NULL);"
                " INSERT INTO fragility VALUES (0, 100, 'moments', 1.5, 0.4, 5, 0),"
                " (0, 200, 'moments', NULL, NULL, 1, 4);"
                " INSERT INTO fragility_surface VALUES (0, 100, 1.0, 0.25), (0, 200, 1.0, 0.0);"
                " INSERT INTO design_choice VALUES (0, 0.05, 0.4, 12.5, 1)"),
            "");
}

void ExpectOldFragilityRead(Store& s) {
  auto fits = FragilityFits(s);
  ASSERT_TRUE(fits) << fits.error();
  ASSERT_EQ(fits->size(), 2u);
  EXPECT_EQ((*fits)[0].median_sa, 1.5);
  EXPECT_EQ((*fits)[0].median_lo, std::nullopt);
  auto surface = FragilitySurface(s);
  ASSERT_TRUE(surface) << surface.error();
  ASSERT_EQ(surface->size(), 2u);
  EXPECT_EQ((*surface)[0].p, 0.25);
  EXPECT_EQ((*surface)[1].p, std::nullopt) << "the old P = 0 of a threshold without a fit";
  EXPECT_EQ((*surface)[1].observed, std::nullopt);
  auto choice = DesignChoices(s);
  ASSERT_TRUE(choice) << choice.error();
  ASSERT_EQ(choice->size(), 1u);
  EXPECT_EQ((*choice)[0].fitted_volume, 12.5);
  EXPECT_TRUE((*choice)[0].chosen);
  EXPECT_EQ((*choice)[0].coverage, std::nullopt);  // not known
  EXPECT_EQ((*choice)[0].volume_lo, std::nullopt);
}

TEST(StageTables, AnOlderDatabasesFragilityTablesAreReadAndMigrated) {
  const std::string p = File("oldfragility");
  Campaign(p).reset();
  MakeOldFragilityTables(p);
  {
    // vida report opens read-only: nothing is migrated, and the reads still hold.
    auto ro = Store::OpenReadOnly(p);
    ASSERT_TRUE(ro) << ro.error();
    ExpectOldFragilityRead(**ro);
  }
  auto rw = Store::Open(p);
  ASSERT_TRUE(rw) << rw.error();
  ExpectOldFragilityRead(**rw);
  // The migrated table itself holds NULL for the old P = 0 of the unfitted threshold.
  std::string error;
  const auto cells = testing::RawRows(
      p, "SELECT threshold, probability IS NULL FROM fragility_surface ORDER BY threshold", &error);
  ASSERT_EQ(error, "");
  EXPECT_EQ(cells, (std::vector<std::vector<std::string>>{{"100.0", "0"}, {"200.0", "1"}}));
  // And the migrated tables take NULL where the old ones could not.
  ASSERT_TRUE(ReplaceDesignChoice(**rw, {Choice(0, 0.05, 0.4, std::nullopt, false, 0.0)}));
  ASSERT_TRUE(ReplaceFragilitySurface(**rw, {Cell(0, 200, 1.0, std::nullopt, std::nullopt)}));
  ASSERT_TRUE((*rw)->Flush());
  EXPECT_EQ((*DesignChoices(**rw))[0].fitted_volume, std::nullopt);
  rw->reset();
  // Opening again migrates nothing more.
  auto again = Store::Open(p);
  ASSERT_TRUE(again) << again.error();
  EXPECT_EQ(
      testing::RawRows(p, "SELECT count(*) FROM pragma_table_info('design_choice')", &error)[0][0],
      "18");
}

TEST(StoreReads, ASampleWithoutItsOrbitRowHasNoPeriod) {
  // Only a second connection can part them (Complete writes both in one transaction).
  const std::string p = File("orbit");
  auto s = Campaign(p);
  JobRow j = Job("h0", "campaign", 0, "", 0.02, 0.6, 0);
  j.kind = "harmonic";
  j.harmonic = HarmonicJob{1.5, 4.25, 128, 30, 1};
  ASSERT_EQ(*s->InsertJobs({j}), 1);
  ResultRow r;
  r.job_seq = *s->JobSeq("h0");
  r.job_id = "h0";
  r.worker = "w";
  r.harmonic = HarmonicOutcome{1, 3, {0.01, 0.1}};
  ASSERT_TRUE(*s->Complete(r));
  ASSERT_TRUE(s->Flush());
  ASSERT_EQ(testing::RawSql(p, "DELETE FROM harmonic_results"), "");
  auto b = BifurcationSamples(*s);
  ASSERT_TRUE(b) << b.error();
  ASSERT_EQ(b->size(), 1u);
  EXPECT_EQ((*b)[0].orbit_period, std::nullopt);
  EXPECT_EQ((*b)[0].n_imp_kept, std::nullopt);
  EXPECT_EQ((*b)[0].disp_m, 0.01);
}

TEST(StoreReadErrors, ADroppedTableIsAnErrorNotAnEmptyResult) {
  const std::string p = File("dropped");
  auto s = Campaign(p);
  ASSERT_TRUE(ReplaceIdaDesigns(*s, {{0, 0.05, 0.4, "config"}}));
  ASSERT_TRUE(s->Flush());
  ASSERT_EQ(
      testing::RawSql(
          p,
          "DROP TABLE poincare; DROP TABLE results; DROP TABLE result_totals; DROP TABLE records;"
          " DROP TABLE workers;"
          " DROP TABLE surrogate_models; DROP TABLE pareto_grid; DROP TABLE pareto_front;"
          " DROP TABLE ida_designs; DROP TABLE fragility; DROP TABLE fragility_surface;"
          " DROP TABLE design_choice; DROP TABLE harmonic_results; DROP TABLE harmonic_jobs;"
          " DROP TABLE jobs; DROP TABLE campaign"),
      "");
  const std::vector<std::pair<const char*, std::function<std::string()>>> reads = {
      {"DesignMeans",
       [&] {
         auto r = DesignMeans(*s, "campaign");
         return r ? "" : r.error();
       }},
      {"StageResults",
       [&] {
         auto r = StageResults(*s, "campaign");
         return r ? "" : r.error();
       }},
      {"Records",
       [&] {
         auto r = Records(*s);
         return r ? "" : r.error();
       }},
      {"IdaCurves",
       [&] {
         auto r = IdaCurves(*s);
         return r ? "" : r.error();
       }},
      {"IdaCurve",
       [&] {
         auto r = IdaCurve(*s, 0.05, 0.4, "ha");
         return r ? "" : r.error();
       }},
      {"OpenIdaJobs",
       [&] {
         auto r = OpenIdaJobs(*s, 0.05, 0.4, "ha");
         return r ? "" : r.error();
       }},
      {"BifurcationSamples",
       [&] {
         auto r = BifurcationSamples(*s);
         return r ? "" : r.error();
       }},
      {"Totals",
       [&] {
         auto r = Totals(*s);
         return r ? "" : r.error();
       }},
      {"StageTotals",
       [&] {
         auto r = StageTotals(*s);
         return r ? "" : r.error();
       }},
      {"Workers",
       [&] {
         auto r = Workers(*s);
         return r ? "" : r.error();
       }},
      {"Failures",
       [&] {
         auto r = Failures(*s, 10);
         return r ? "" : r.error();
       }},
      {"CampaignCreatedAt",
       [&] {
         auto r = CampaignCreatedAt(*s);
         return r ? "" : r.error();
       }},
      {"SurrogateModel",
       [&] {
         auto r = SurrogateModel(*s, "o1");
         return r ? "" : r.error();
       }},
      {"ParetoGrid",
       [&] {
         auto r = ParetoGrid(*s);
         return r ? "" : r.error();
       }},
      {"ParetoFronts",
       [&] {
         auto r = ParetoFronts(*s);
         return r ? "" : r.error();
       }},
      {"IdaDesigns",
       [&] {
         auto r = IdaDesigns(*s);
         return r ? "" : r.error();
       }},
      {"FragilityFits",
       [&] {
         auto r = FragilityFits(*s);
         return r ? "" : r.error();
       }},
      {"FragilitySurface",
       [&] {
         auto r = FragilitySurface(*s);
         return r ? "" : r.error();
       }},
      {"DesignChoices",
       [&] {
         auto r = DesignChoices(*s);
         return r ? "" : r.error();
       }},
  };
  for (const auto& [name, read] : reads) {
    const std::string e = read();
    EXPECT_NE(e.find(p + ": database error while"), std::string::npos) << name << ": " << e;
    EXPECT_NE(e.find("no such table"), std::string::npos) << name << ": " << e;
  }
}

TEST(StoreReadErrors, AValueOfTheWrongTypeIsAnErrorNamingItsColumn) {
  const std::string p = File("damaged");
  auto s = Campaign(p);
  ASSERT_TRUE(s->UpsertWorker("w", "h", 1, 4, "connected"));
  SurrogateModelRow model;
  model.output = "o1";
  ASSERT_TRUE(ReplaceSurrogateModels(*s, {model}));
  ASSERT_TRUE(s->Flush());
  ASSERT_TRUE(SurrogateModel(*s, "o1"));
  ASSERT_EQ(testing::RawSql(p,
                            "UPDATE workers SET threads = 'many'; UPDATE surrogate_models SET "
                            "theta_json = '[1, \"x\"]'"),
            "");
  auto w = Workers(*s);
  ASSERT_FALSE(w);
  EXPECT_EQ(w.error(), p + ": reading the workers: column 'threads' holds 'many', not an integer");
  auto m = SurrogateModel(*s, "o1");
  ASSERT_FALSE(m);
  EXPECT_NE(m.error().find("surrogate_models.theta_json is not a list of numbers"),
            std::string::npos)
      << m.error();
}

TEST(StoreReadErrors, AStageTableWriteToAReadOnlyDatabaseFails) {
  const std::string p = File("readonly");
  {
    auto s = Campaign(p);
    ASSERT_TRUE(ReplaceIdaDesigns(*s, {{0, 0.05, 0.4, "config"}}));
    ASSERT_TRUE(s->Flush());
  }
  auto ro = Store::OpenReadOnly(p);
  ASSERT_TRUE(ro) << ro.error();
  auto w = ReplaceIdaDesigns(**ro, {{1, 0.07, 0.2, "config"}});
  ASSERT_FALSE(w);
  EXPECT_NE(w.error().find("readonly"), std::string::npos) << w.error();
  auto kept = IdaDesigns(**ro);
  ASSERT_TRUE(kept) << kept.error();
  ASSERT_EQ(kept->size(), 1u);
  EXPECT_EQ((*kept)[0].design, 0);
}

}  // namespace
}  // namespace vida::store

namespace vida::store {
namespace {

// Every total that `vida status` reads, as one string, the doubles to 15 digits (a sum kept
// in result_totals adds in another order than a scan).
std::string StatusReads(Store& st) {
  std::string out;
  const auto num = [](double v) {
    char b[40];
    std::snprintf(b, sizeof b, "%.15g", v);
    return std::string(b);
  };
  const auto opt = [&](const auto& v) { return v ? num(static_cast<double>(*v)) : "NULL"; };
  auto t = Totals(st);
  EXPECT_TRUE(t) << t.error();
  out += "totals " + std::to_string(t->results) + " " + num(t->cpu_s) + " " +
         opt(t->first_received_s) + " " + opt(t->last_received_s) + "\n";
  auto stages = StageTotals(st);
  EXPECT_TRUE(stages) << stages.error();
  for (const StageTotal& s : *stages)
    out += "stage " + s.stage + " " + std::to_string(s.results) + " " + num(s.cpu_s) + " " +
           num(s.first_received_s) + " " + num(s.last_received_s) + " " +
           std::to_string(s.impacts) + "\n";
  auto w = Workers(st);
  EXPECT_TRUE(w) << w.error();
  for (const WorkerStatus& x : *w)
    out += "worker " + x.id + " " + std::to_string(x.jobs_done) + " " + opt(x.jobs_per_s) + " " +
           num(x.cpu_s) + "\n";
  auto d = Demands(st);
  EXPECT_TRUE(d) << d.error();
  out += "demands " + std::to_string(d->results) + " " + std::to_string(d->n_imp) + " " +
         opt(d->n_imp_all) + " " + std::to_string(d->measured) + " " + opt(d->n_energy_gain) + " " +
         opt(d->e_gain_j) + " " + opt(d->max_bending_stress_pa) + " " +
         opt(d->max_support_force_n) + "\n";
  return out;
}

// Stores results of two stages from two workers, some without a stress or an energy gain
// (NaN: stored NULL), and one duplicate; `flush` false leaves the last ones uncommitted.
void StoreMixedResults(Store& st, bool flush_last) {
  EXPECT_TRUE(st.UpsertWorker("w1", "rack-01", 1, 2, "connected"));
  EXPECT_TRUE(st.UpsertWorker("w2", "rack-02", 2, 2, "connected"));
  for (int i = 0; i < 12; ++i) {
    const std::string id = "j" + std::to_string(i);
    EXPECT_EQ(*st.InsertJobs({Job(id, i % 3 ? "campaign" : "ida", i, "ha", 0.04, 0.5, 1.3)}), 1);
    ResultRow r;
    r.job_seq = *st.JobSeq(id);
    r.job_id = id;
    r.n_imp = 3 * i + 1;
    r.n_imp_all = 4 * i + 2;
    r.max_bending_stress = i % 4 ? 1e6 * (i + 0.25) : std::nan("");
    r.max_support_force = i == 7 ? std::nan("") : 1e3 * (12 - i);
    r.n_energy_gain = i % 5;
    r.e_gain = i % 2 ? 0.1 * i : std::nan("");
    r.cpu_s = 0.01 * (i + 1);
    r.worker = i % 2 ? "w1" : "w2";
    r.attempts = 1;
    EXPECT_TRUE(*st.Complete(r));
    if (i == 5) {
      EXPECT_FALSE(*st.Complete(r));  // a duplicate changes no total
    }
    if (i < 9 || flush_last) {
      EXPECT_TRUE(st.Flush());
    }
  }
}

// A database as a vida before result_totals left it: no table, the view over the results.
constexpr const char* kWithoutTotals =
    "DROP TABLE result_totals; DROP VIEW worker_throughput;"
    " CREATE VIEW worker_throughput AS SELECT w.id AS worker, w.host, w.threads,"
    " w.status, count(r.job_id) AS jobs_done, sum(r.cpu_s) AS cpu_s,"
    " CASE WHEN max(r.received_at) > min(r.received_at) THEN (count(r.job_id) - 1) /"
    " (max(r.received_at) - min(r.received_at)) END AS jobs_per_s, w.last_seen"
    " FROM workers w LEFT JOIN results r ON r.worker = w.id GROUP BY w.id";

// What the reads give from a scan of the results: the same database without result_totals.
std::string ScannedReads(const std::string& p, const std::string& name) {
  const std::string copy = File(name);
  std::filesystem::copy_file(p, copy);
  EXPECT_EQ(testing::RawSql(copy, kWithoutTotals), "");
  auto scan = Store::OpenReadOnly(copy);
  EXPECT_TRUE(scan) << scan.error();
  EXPECT_FALSE(*(*scan)->HasTable("result_totals"));
  return StatusReads(**scan);
}

TEST(ResultTotals, StatusReadsEqualAScanOfTheResults) {
  const std::string p = File("totals");
  std::string uncommitted;
  {
    auto s = Campaign(p);
    StoreMixedResults(*s, /*flush_last=*/false);
    // The writer's own reads count the results of its open transaction too.
    uncommitted = StatusReads(*s);
    EXPECT_NE(uncommitted.find("totals 12 "), std::string::npos) << uncommitted;
    ASSERT_TRUE(s->Flush());
  }
  auto s = Store::OpenReadOnly(p);
  ASSERT_TRUE(s) << s.error();
  const std::string fast = StatusReads(**s);
  EXPECT_EQ(fast, uncommitted);
  EXPECT_EQ(fast, ScannedReads(p, "totals_scan"));
  // By hand: 12 results, n_imp 3i + 1, n_imp_all 4i + 2, 3 without a stress (i = 0, 4, 8),
  // n_energy_gain i mod 5, e_gain 0.1 i for odd i, the peaks at i = 11 and i = 0.
  EXPECT_NE(fast.find("demands 12 210 288 9 21 3.6 11250000 12000\n"), std::string::npos) << fast;
  EXPECT_NE(fast.find("stage ida 4 "), std::string::npos) << fast;
  EXPECT_NE(fast.find("worker w1 6 "), std::string::npos) << fast;
}

TEST(ResultTotals, AnOlderDatabaseIsReadByScanAndSummedWhenAWriterOpensIt) {
  const std::string p = File("totals_old");
  {
    auto s = Campaign(p);
    StoreMixedResults(*s, /*flush_last=*/true);
  }
  const std::string scanned = ScannedReads(p, "totals_old_scan");
  ASSERT_EQ(testing::RawSql(p, kWithoutTotals), "");
  {
    auto reader = Store::OpenReadOnly(p);
    ASSERT_TRUE(reader) << reader.error();
    EXPECT_EQ(StatusReads(**reader), scanned);
  }
  {
    auto writer = Store::Open(p);
    ASSERT_TRUE(writer) << writer.error();
    EXPECT_TRUE(*(*writer)->HasTable("result_totals"));
  }
  auto reader = Store::OpenReadOnly(p);
  ASSERT_TRUE(reader) << reader.error();
  EXPECT_EQ(StatusReads(**reader), scanned);
  std::string error;
  const auto sum = testing::RawRows(p, "SELECT sum(results) FROM result_totals", &error);
  ASSERT_EQ(error, "");
  EXPECT_EQ(sum, (std::vector<std::vector<std::string>>{{"12"}}));
}

TEST(ResultTotals, AResultEditedByHandIsReadByScanUntilAWriterSumsThemAnew) {
  const std::string p = File("totals_edited");
  {
    auto s = Campaign(p);
    StoreMixedResults(*s, /*flush_last=*/true);
  }
  for (const char* edit : {"UPDATE results SET max_bending_stress_pa = NULL, n_imp = 1000"
                           " WHERE job_id = 'j11'",
                           "DELETE FROM results WHERE job_id IN ('j3', 'j4')"}) {
    SCOPED_TRACE(edit);
    ASSERT_EQ(testing::RawSql(p, edit), "");
    const std::string scanned = ScannedReads(p, "totals_edited_scan");
    {
      auto reader = Store::OpenReadOnly(p);
      ASSERT_TRUE(reader) << reader.error();
      EXPECT_FALSE(*(*reader)->ResultTotalsCurrent());
      EXPECT_EQ(StatusReads(**reader), scanned);
    }
    {
      auto writer = Store::Open(p);
      ASSERT_TRUE(writer) << writer.error();
      EXPECT_TRUE(*(*writer)->ResultTotalsCurrent());
      EXPECT_EQ(StatusReads(**writer), scanned);
    }
  }
  auto reader = Store::OpenReadOnly(p);
  ASSERT_TRUE(reader) << reader.error();
  const std::string after = StatusReads(**reader);
  EXPECT_NE(after.find("totals 10 "), std::string::npos) << after;
  // n_imp: 210 + (1000 - 34) for j11, - 10 - 13 for j3 and j4.
  EXPECT_NE(after.find("demands 10 1153 "), std::string::npos) << after;
}

}  // namespace
}  // namespace vida::store
