#include "config/campaign_config.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "config/job_estimate.h"
#include "config/model_config.h"
#include "config/unit_sanity.h"
#include "config/yaml_reader.h"
#include "scheduler/campaign.h"
#include "tests/shared_data.h"

namespace vida::config {
namespace {

namespace fs = std::filesystem;

std::string Source(const std::string& rel) { return std::string(VIDA_SOURCE_DIR) + "/" + rel; }

std::string Read(const std::string& p) {
  std::ifstream in(p);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

std::string Write(const std::string& name, const std::string& text) {
  const fs::path p =
      fs::temp_directory_path() / ("vida-camp-" + std::to_string(::getpid()) + "-" + name);
  std::ofstream(p) << text;
  return p.string();
}

TEST(CampaignConfig, DemoLoadsAndExpandsToStableIds) {
  auto c = LoadCampaign(Source("configs/demo.yaml"));
  ASSERT_TRUE(c) << c.error();
  EXPECT_EQ(c->name, "demo");
  ASSERT_TRUE(c->records.synthetic);
  EXPECT_EQ(c->records.synthetic->count, 4);
  auto p = scheduler::Prepare(*c);
  ASSERT_TRUE(p) << p.error();
  EXPECT_EQ(p->points.size(), 15u);
  EXPECT_EQ(p->job_count, 60);
  std::vector<std::string> a, b;
  scheduler::ForEachJobChunk(*p, 7, [&](std::vector<store::JobRow>& js) {
    for (auto& j : js) a.push_back(j.id);
  });
  auto p2 = scheduler::Prepare(*LoadCampaign(Source("configs/demo.yaml")));
  scheduler::ForEachJobChunk(*p2, 100, [&](std::vector<store::JobRow>& js) {
    for (auto& j : js) b.push_back(j.id);
  });
  EXPECT_EQ(a, b);  // same content -> same ids
  EXPECT_EQ(std::set<std::string>(a.begin(), a.end()).size(), 60u);
}

// Each default is written once, in the options structs: an empty section gives exactly their
// values.
TEST(CampaignConfig, EmptySectionsTakeTheOptionsStructsDefaults) {
  std::string text = Read(Source("configs/demo.yaml"));
  const auto swap = [&](const std::string& from, const std::string& to) {
    const size_t at = text.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    text.replace(at, from.size(), to);
  };
  swap("integrator: {type: exact}", "integrator: {}");
  swap("execution: {heartbeat_s: 1.0, liveness: 3, lease_s: 600, max_attempts: 3, batch_size: 256}",
       "execution: {}");
  auto c = ParseCampaign(text, Source("configs/demo.yaml"));
  ASSERT_TRUE(c) << c.error();
  // Every option the integrator section sets (gap and COR come from the design point).
  const dynamics::SimulationOptions want;
  EXPECT_EQ(c->integrator.kind, want.integrator);
  EXPECT_EQ(c->integrator.impact_law, want.impact_law);
  EXPECT_EQ(c->integrator.newmark_dt, want.newmark_dt);
  EXPECT_EQ(c->integrator.free_decay, want.free_decay);
  EXPECT_EQ(c->integrator.rest_fraction, want.rest_fraction);
  EXPECT_EQ(c->integrator.max_free_decay, want.max_free_decay);
  const ExecutionSpec x;
  EXPECT_EQ(c->execution.heartbeat_s, x.heartbeat_s);
  EXPECT_EQ(c->execution.liveness, x.liveness);
  EXPECT_EQ(c->execution.lease_s, x.lease_s);
  EXPECT_EQ(c->execution.max_attempts, x.max_attempts);
  EXPECT_EQ(c->execution.batch_size, x.batch_size);
  EXPECT_EQ(c->execution.job_timeout_s, x.job_timeout_s);
  // And a section that sets a value still wins over the default.
  swap("integrator: {}", "integrator: {type: newmark, dt: 2.0e-5}");
  c = ParseCampaign(text, Source("configs/demo.yaml"));
  ASSERT_TRUE(c) << c.error();
  EXPECT_EQ(c->integrator.kind, dynamics::IntegratorKind::kNewmark);
  EXPECT_EQ(c->integrator.newmark_dt, 2.0e-5);
  EXPECT_EQ(c->integrator.rest_fraction, want.rest_fraction);
}

TEST(CampaignConfig, FragilityDefaultsAndAutomaticThresholds) {
  std::string text = Read(Source("configs/demo.yaml"));
  const std::string given =
      "    thresholds: {from: 50, to: 1000, count: 20}\n"
      "    method: moments                   # or mle (records that never reach a threshold "
      "censored)\n";
  const size_t at = text.find(given);
  ASSERT_NE(at, std::string::npos);
  auto c = ParseCampaign(text, Source("configs/demo.yaml"));
  ASSERT_TRUE(c) << c.error();
  EXPECT_EQ(c->stages.thresholds.size(), 20u);
  EXPECT_EQ(c->stages.method, "moments");
  // Without thresholds: chosen from the IDA, 10 levels; mle, 200 resamples, seed 1.
  text.replace(at, given.size(), "");
  c = ParseCampaign(text, Source("configs/demo.yaml"));
  ASSERT_TRUE(c) << c.error();
  EXPECT_TRUE(c->stages.thresholds.empty());
  EXPECT_EQ(c->stages.threshold_levels, 10);
  EXPECT_EQ(c->stages.method, "mle");
  EXPECT_EQ(c->stages.bootstrap, 200);
  EXPECT_EQ(c->stages.bootstrap_seed, 1);
  const std::string edp = "    edp: n_imp\n";
  text.replace(text.find(edp), edp.size(), edp + "    levels: 6\n    bootstrap: 0\n    seed: 9\n");
  c = ParseCampaign(text, Source("configs/demo.yaml"));
  ASSERT_TRUE(c) << c.error();
  EXPECT_EQ(c->stages.threshold_levels, 6);
  EXPECT_EQ(c->stages.bootstrap, 0);
  EXPECT_EQ(c->stages.bootstrap_seed, 9);
}

// The paper's count (docs/demands.md § 2a): the bumper's count step, O2 and the EDP, and the
// volume's Sa range; each refused with its key when out of range.
TEST(CampaignConfig, TheCountStepO2AndTheVolumesSaRange) {
  std::string text = Read(Source("configs/demo.yaml"));
  auto c = ParseCampaign(text, Source("configs/demo.yaml"));
  ASSERT_TRUE(c) << c.error();
  EXPECT_EQ(c->model.bumpers[0].count_dt, model::kDefaultCountDt);
  EXPECT_EQ(c->stages.o2, "n_imp");
  EXPECT_FALSE(c->stages.sa_range);
  const auto with = [&](const std::string& old, const std::string& now) {
    std::string t = text;
    const size_t at = t.find(old);
    EXPECT_NE(at, std::string::npos) << old;
    if (at != std::string::npos) t.replace(at, old.size(), now);
    return ParseCampaign(t, Source("configs/demo.yaml"));
  };
  const std::string edp = "    edp: n_imp\n";
  c = with(edp, "    edp: n_contact_steps\n    sa_range: [0.25, 7.5]\n");
  ASSERT_TRUE(c) << c.error();
  EXPECT_EQ(c->stages.edp, "n_contact_steps");
  ASSERT_TRUE(c->stages.sa_range);
  EXPECT_EQ(c->stages.sa_range->first, 0.25);
  EXPECT_EQ(c->stages.sa_range->second, 7.5);
  for (const char* bad : {"[7.5, 0.25]", "[0, 1]", "[1]"}) {
    c = with(edp, edp + "    sa_range: " + bad + "\n");
    ASSERT_FALSE(c) << bad;
    EXPECT_NE(c.error().find("stages.fragility.sa_range"), std::string::npos) << c.error();
  }
  const std::string surrogate = "  surrogate: {";
  c = with(surrogate, surrogate + "o2: n_contact_steps, ");
  ASSERT_TRUE(c) << c.error();
  EXPECT_EQ(c->stages.o2, "n_contact_steps");
  c = with(surrogate, surrogate + "o2: contact_time, ");
  ASSERT_FALSE(c);
  EXPECT_NE(c.error().find("stages.surrogate.o2: must be n_imp, n_imp_all, n_episodes or "
                           "n_contact_steps"),
            std::string::npos)
      << c.error();
  const std::string bumper = "v_min: 1.0e-4";
  c = with(bumper, bumper + ", count_dt: 1.0e-4");
  ASSERT_TRUE(c) << c.error();
  EXPECT_EQ(c->model.bumpers[0].count_dt, 1e-4);
  c = with(bumper, bumper + ", count_dt: 1.0e-9");
  ASSERT_FALSE(c);
  EXPECT_NE(c.error().find("count_dt: must be in [1e-7, 1] s"), std::string::npos) << c.error();
}

// The line of `text` (from 1) that holds `what`.
int LineOf(const std::string& text, const std::string& what) {
  const size_t at = text.find(what);
  return at == std::string::npos
             ? -1
             : 1 + static_cast<int>(std::count(text.begin(), text.begin() + at, '\n'));
}

TEST(Variants, EachIsTheBaseWithItsOverridesDeepMerged) {
  const std::string text = Read(Source("configs/demo.yaml")) + R"(
variants:
  - {name: base}
  - name: modes-1-2
    model: {damping: {rayleigh: {modes: [1, 2]}}}
  - name: mass-only
    model: {damping: {rayleigh: {modes: null, alpha: 1.1, beta: 0}}}
    integrator: {impact_law: nodal_velocity}
  - name: steps
    stages: {surrogate: {o2: n_contact_steps}, fragility: {edp: n_contact_steps}}
)";
  auto c = ParseCampaign(text, Source("configs/demo.yaml"));
  ASSERT_TRUE(c) << c.error();
  ASSERT_EQ(c->variants.size(), 4u);
  const CampaignSpec& base = c->variants[0].spec;
  EXPECT_EQ(base.name, "demo.base");
  EXPECT_EQ(base.model.damping.kind, c->model.damping.kind);
  EXPECT_EQ(base.model.damping.mode_b, 3);
  // A map merged key by key: the ratio stays, the modes change.
  const CampaignSpec& m12 = c->variants[1].spec;
  EXPECT_EQ(m12.model.damping.mode_a, 1);
  EXPECT_EQ(m12.model.damping.mode_b, 2);
  EXPECT_EQ(m12.model.damping.ratio, 0.02);
  EXPECT_EQ(m12.model.pipe.span, c->model.pipe.span);  // the rest of the model is the base's
  // null removes a key: without it the coefficients would clash with the base's modes.
  const CampaignSpec& mass = c->variants[2].spec;
  EXPECT_EQ(mass.model.damping.kind, model::DampingSpec::Kind::kCoefficients);
  EXPECT_EQ(mass.model.damping.alpha, 1.1);
  EXPECT_EQ(mass.model.damping.beta, 0);
  EXPECT_EQ(mass.integrator.impact_law->name(), "nodal_velocity");
  EXPECT_EQ(c->variants[1].spec.integrator.impact_law->name(), c->integrator.impact_law->name());
  const CampaignSpec& steps = c->variants[3].spec;
  EXPECT_EQ(steps.stages.o2, "n_contact_steps");
  EXPECT_EQ(steps.stages.edp, "n_contact_steps");
  EXPECT_EQ(steps.stages.thresholds, c->stages.thresholds);  // the base's fragility otherwise
  EXPECT_EQ(c->variants[3].overrides,
            "{stages: {surrogate: {o2: n_contact_steps}, fragility: {edp: n_contact_steps}}}");
  // The stored text is the merged config, which parses to the same campaign.
  auto again = ParseCampaign(mass.config_text, Source("configs/demo.yaml"));
  ASSERT_TRUE(again) << again.error();
  EXPECT_EQ(again->model.damping.alpha, 1.1);
  EXPECT_TRUE(again->variants.empty());
  // The same model and integrator: the same job ids; another damping: other ids.
  auto a = scheduler::Prepare(base), b = scheduler::Prepare(steps), d = scheduler::Prepare(m12);
  ASSERT_TRUE(a && b && d);
  EXPECT_EQ(scheduler::Identity(*a), scheduler::Identity(*b));
  EXPECT_NE(scheduler::Identity(*a), scheduler::Identity(*d));
  // A campaign without variants is the campaign the base alone is.
  auto plain = ParseCampaign(Read(Source("configs/demo.yaml")), Source("configs/demo.yaml"));
  ASSERT_TRUE(plain);
  EXPECT_TRUE(plain->variants.empty());
  auto p = scheduler::Prepare(*plain), q = scheduler::Prepare(*c);
  ASSERT_TRUE(p && q);
  EXPECT_EQ(scheduler::Identity(*p), scheduler::Identity(*q));
}

TEST(Variants, FaultsNameTheVariantTheKeyAndTheLine) {
  const std::string demo = Read(Source("configs/demo.yaml"));
  const auto error = [&](const std::string& list) {
    auto c = ParseCampaign(demo + "\nvariants:\n" + list, Source("configs/demo.yaml"));
    return c ? std::string("(parsed)") : c.error();
  };
  // An unknown key inside an override: refused with its path, the variant and its own line.
  const std::string typo =
      "  - {name: a}\n  - name: b\n    model: {damping: {rayleigh: {mods: [1, 2]}}}\n";
  std::string e = error(typo);
  const int line = LineOf(demo + "\nvariants:\n" + typo, "mods:");
  EXPECT_NE(e.find("demo.yaml:" + std::to_string(line) +
                   ": variants[1] (b): model.damping.rayleigh.mods: unknown key"),
            std::string::npos)
      << e;
  EXPECT_NE(error("  - {name: a, design: {type: grid}}\n")
                .find("variants[0].design: a variant may override model, integrator and stages"),
            std::string::npos);
  EXPECT_NE(
      error("  - {name: a}\n  - {name: a}\n").find("variants[1].name: 'a' names two variants"),
      std::string::npos);
  EXPECT_NE(error("  - {name: ../x}\n").find("is not a variant name"), std::string::npos);
  EXPECT_NE(error("  - {model: {}}\n").find("variants[0].name: is required"), std::string::npos)
      << error("  - {model: {}}\n");
  EXPECT_NE(error("  []\n").find("variants: must be a list"), std::string::npos) << error("  []\n");
  e = error("  - {name: a}\nvariants:\n  - {name: b}\n");
  EXPECT_NE(e.find(": variants: duplicate key (given at lines "), std::string::npos) << e;
  // A value out of range in a variant: the engine's check, in the variant.
  e = error("  - {name: a, model: {bumper: {count_dt: 5}}}\n");
  EXPECT_NE(e.find("variants[0] (a): model.bumper.count_dt: must be in [1e-7, 1] s"),
            std::string::npos)
      << e;
}

TEST(Variants, TheOtherVariantsChoicesRunBesideItsDesigns) {
  const std::string text = Read(Source("configs/demo.yaml")) + "\nvariants:\n  - {name: a}\n";
  auto c = ParseCampaign(text, Source("configs/demo.yaml"));
  ASSERT_TRUE(c) << c.error();
  auto with = WithAlsoDesigns(c->variants[0], {{0.064, 0.49}, {0.1 + 0.2 - 0.3 + 0.05, 0.3}});
  ASSERT_TRUE(with) << with.error();
  ASSERT_EQ(with->stages.also_designs.size(), 2u);
  EXPECT_EQ(with->stages.also_designs[0].first, 0.064);
  EXPECT_EQ(with->stages.also_designs[1].first, 0.1 + 0.2 - 0.3 + 0.05);  // every bit kept
  EXPECT_EQ(with->name, "demo.a");
  EXPECT_NE(with->config_text.find("also:"), std::string::npos);
  EXPECT_NE(with->config_text.find("[0.064, 0.49]"), std::string::npos) << with->config_text;
  // A variant's own stages.ida.also stays, the new ones after it.
  auto own = ParseCampaign(Read(Source("configs/demo.yaml")) +
                               "\nvariants:\n  - {name: a, stages: {ida: {also: [[0.05, 0.5]]}}}\n",
                           Source("configs/demo.yaml"));
  ASSERT_TRUE(own) << own.error();
  auto both = WithAlsoDesigns(own->variants[0], {{0.064, 0.49}, {0.05, 0.5}});
  ASSERT_TRUE(both) << both.error();
  EXPECT_EQ(both->stages.also_designs,
            (std::vector<std::pair<double, double>>{{0.05, 0.5}, {0.064, 0.49}}));
  auto none = WithAlsoDesigns(c->variants[0], {});
  ASSERT_TRUE(none);
  EXPECT_TRUE(none->stages.also_designs.empty());
  // stages.ida.also counts in the job bound's IDA designs.
  const JobEstimate e0 = EstimateJobs(c->variants[0].spec), e2 = EstimateJobs(*with);
  EXPECT_EQ(e2.ida_designs, e0.ida_designs + 2);
}

TEST(CampaignConfig, PaperConfigNamesTwelveRecords) {
  // The records where the build says the shared folder is (VIDA_SHARED_DIR), as --records gives
  // them, whether or not it is ../shared beside this checkout.
  const std::string records = std::string(VIDA_SHARED_DIR) + "/records";
  VIDA_REQUIRE_SHARED(records + "/index.json");
  CampaignOverrides ov;
  ov.records_root = records;
  auto c = LoadCampaign(Source("configs/paper.yaml"), ov);
  ASSERT_TRUE(c) << c.error();
  EXPECT_EQ(c->records.files.size(), 12u);
  EXPECT_EQ(c->design.kind, DesignSpec::Kind::kCcd);
}

TEST(CampaignConfig, BifurcationExpandsToHarmonicJobs) {
  auto c = LoadCampaign(Source("configs/bifurcation.yaml"));
  ASSERT_TRUE(c) << c.error();
  ASSERT_EQ(c->design.kind, DesignSpec::Kind::kBifurcation);
  const BifurcationSpec& b = c->design.bifurcation;
  EXPECT_TRUE(b.sweep_frequency);
  EXPECT_EQ(b.points, 200);
  EXPECT_DOUBLE_EQ(b.Point(0).frequency, 3.5);
  EXPECT_DOUBLE_EQ(b.Point(199).frequency, 5.5);
  EXPECT_DOUBLE_EQ(b.Point(7).amplitude, 1.0);
  auto p = scheduler::Prepare(*c);
  ASSERT_TRUE(p) << p.error();
  EXPECT_TRUE(p->records.empty());
  EXPECT_EQ(p->job_count, 200);
  std::vector<store::JobRow> jobs;
  scheduler::ForEachJobChunk(*p, 64, [&](std::vector<store::JobRow>& js) {
    jobs.insert(jobs.end(), js.begin(), js.end());
  });
  ASSERT_EQ(jobs.size(), 200u);
  std::set<std::string> ids;
  for (const store::JobRow& j : jobs) {
    EXPECT_EQ(j.kind, "harmonic");
    ASSERT_TRUE(j.harmonic.has_value());
    EXPECT_EQ(j.harmonic->kept_periods, 100);
    EXPECT_EQ(j.gap_m, 0.02);
    ids.insert(j.id);
    const proto::Job m = scheduler::JobMessage(j);
    ASSERT_TRUE(m.harmonic.has_value());
    EXPECT_EQ(m.harmonic->frequency, j.harmonic->frequency_hz);
  }
  EXPECT_EQ(ids.size(), 200u);

  // Sweeping the amplitude instead.
  std::string text = Read(Source("configs/bifurcation.yaml"));
  auto swap = [&](const std::string& from, const std::string& to) {
    const auto pos = text.find(from);
    ASSERT_NE(pos, std::string::npos) << from;
    text.replace(pos, from.size(), to);
  };
  swap("sweep: frequency ", "sweep: amplitude ");
  swap("frequency: [3.5, 5.5]", "frequency: 4.0");
  swap("amplitude: 1.0 ", "amplitude: [0.5, 2.5] ");
  auto a = LoadCampaign(Write("bif-amplitude.yaml", text));
  ASSERT_TRUE(a) << a.error();
  EXPECT_FALSE(a->design.bifurcation.sweep_frequency);
  EXPECT_DOUBLE_EQ(a->design.bifurcation.Point(199).amplitude, 2.5);
  EXPECT_DOUBLE_EQ(a->design.bifurcation.Point(3).frequency, 4.0);
}

TEST(CampaignConfig, BifurcationFaultsNameTheirKeys) {
  const std::string base = Read(Source("configs/bifurcation.yaml"));
  struct Case {
    std::string from, to, expect;
  };
  for (const Case& c :
       {Case{"points: 200", "points: 0", "design.points: must be in 1..1000000"},
        Case{"gap: 0.02 ", "gap: 0 ", "design.gap: must be > 0"},
        Case{"sweep: frequency ", "sweep: phase ", "design.sweep: must be frequency or amplitude"},
        Case{"frequency: [3.5, 5.5]", "frequency: 4", "design.frequency: must be a list"},
        Case{"samples_per_period: 256", "samples_per_period: 4",
             "design.samples_per_period: must be in 8..65536"},
        Case{"kept_periods: 100", "kept_periods: 0", "design.kept_periods: must be in 1..100000"},
        Case{"integrator: {type: exact}", "integrator: {type: newmark}",
             "integrator.type: a bifurcation design needs the exact"},
        Case{"execution:", "stages: {surrogate: {}}\nexecution:",
             "stages: the analysis stages need a seismic design"}}) {
    std::string text = base;
    const auto pos = text.find(c.from);
    ASSERT_NE(pos, std::string::npos) << c.from;
    text.replace(pos, c.from.size(), c.to);
    const std::string path = Write("bif-bad.yaml", text);
    auto r = LoadCampaign(path);
    ASSERT_FALSE(r) << c.to;
    EXPECT_NE(r.error().find(path + ":"), std::string::npos) << r.error();
    EXPECT_NE(r.error().find(c.expect), std::string::npos) << r.error();
  }
}

TEST(CampaignConfig, IdaRecordsAndJobTimeout) {
  std::string text = Read(Source("configs/demo.yaml"));
  const std::string pick = "    pick: 3 ";
  text.replace(text.find(pick), pick.size(),
               "    records: [synthetic-2, synthetic-4]\n    pick: 3 ");
  const std::string exec = "batch_size: 256}";
  text.replace(text.find(exec), exec.size(), "batch_size: 256, job_timeout_s: 0.5}");
  auto c = LoadCampaign(Write("ida-records.yaml", text));
  ASSERT_TRUE(c) << c.error();
  EXPECT_EQ(c->stages.ida_records, (std::vector<std::string>{"synthetic-2", "synthetic-4"}));
  EXPECT_EQ(c->execution.job_timeout_s, 0.5);
  EXPECT_EQ(LoadCampaign(Source("configs/demo.yaml"))->execution.job_timeout_s, 600);
  // The names the config checked against are the names the campaign stores.
  auto p = scheduler::Prepare(*c);
  ASSERT_TRUE(p) << p.error();
  ASSERT_EQ(p->records.size(), c->records.names.size());
  for (size_t i = 0; i < p->records.size(); ++i)
    EXPECT_EQ(p->records[i].row.name, c->records.names[i]);
}

// The demo with `from` replaced by `to` (each must be in it once).
std::string Demo(const std::vector<std::pair<std::string, std::string>>& edits) {
  std::string text = Read(Source("configs/demo.yaml"));
  for (const auto& [from, to] : edits) {
    const size_t at = text.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    if (at != std::string::npos) text.replace(at, from.size(), to);
  }
  return text;
}

// What `vida check` prints per stage is what the planners make: validation points, the simulated
// front's grid and the refinement budget each under every record, the IDA's designs x records x
// levels.
TEST(JobEstimate, CountsEveryStagesJobs) {
  auto c = ParseCampaign(
      Demo({{"count: 4", "count: 20"},
            {"surrogate: {trend: quadratic, kernel: gaussian, starts: 8}",
             "surrogate: {trend: quadratic, starts: 8, refine: {budget: 30, batch: 6}}\n"
             "  validation: {points: 25}"},
            {"pareto: {grid: 41,", "pareto: {grid: 41, source: both, direct_grid: [11, 11, 6],"},
            {"pick: 3 ", "designs: [[0.05, 0.3], [0.06, 0.5]]\n    records: [synthetic-2] "}}),
      Write("estimate.yaml", ""));
  ASSERT_TRUE(c) << c.error();
  const JobEstimate e = EstimateJobs(*c);
  EXPECT_EQ(e.records, 20);
  EXPECT_EQ(e.campaign, 15 * 20);
  EXPECT_EQ(e.validation, 25 * 20);
  EXPECT_EQ(e.direct, 11 * 11 * 6 * 20);
  EXPECT_EQ(e.refinement, 30 * 20);
  EXPECT_EQ(e.ida, 2 * 1 * 12);
  EXPECT_FALSE(e.ida_bound);
  EXPECT_TRUE(e.bound());  // refinement may stop before its budget
  EXPECT_EQ(e.total(), 300 + 500 + 14520 + 600 + 24);
}

TEST(JobEstimate, TheSimulatedFrontIsItsGridUnderEveryRecord) {
  auto c = ParseCampaign(
      Demo({{"count: 4", "count: 20"},
            {"pareto: {grid: 41,", "pareto: {grid: 41, source: both, direct_grid: [41, 41, 5],"}}),
      Write("estimate-direct.yaml", ""));
  ASSERT_TRUE(c) << c.error();
  const JobEstimate e = EstimateJobs(*c);
  EXPECT_EQ(e.direct, 41 * 41 * 5 * 20);
  EXPECT_EQ(e.ida, 3 * 20 * 12);
  EXPECT_TRUE(e.ida_bound);  // designs picked from the front
  EXPECT_EQ(DescribeJobs(e), "campaign 300, simulated front 168100, IDA at most 720");
}

// A campaign beyond kMaxJobs is refused at load (so by `vida check` and before `vida run` opens
// a database), naming the file, line and key of the stage that makes the most jobs.
TEST(JobEstimate, BeyondTheBoundIsRefusedNamingTheKey) {
  struct Case {
    std::vector<std::pair<std::string, std::string>> edits;
    std::string key;   // file:line: key
    std::string what;  // the stage's count
  };
  const std::vector<Case> cases = {
      {{{"count: 4", "count: 20"},
        {"pareto: {grid: 41,", "pareto: {grid: 41, source: both, direct_grid: [101, 101, 101],"}},
       ":40: stages.pareto.direct_grid: 101 x 101 x 101 designs x 20 record(s)",
       "make 20606020 simulated-front jobs; at most 20607040 jobs in all (campaign 300, "
       "simulated front 20606020, IDA at most 720), above the 10000000 one campaign may make"},
      {{{"count: 4", "count: 1001"},
        {"surrogate: {trend: quadratic, kernel: gaussian, starts: 8}",
         "surrogate: {trend: quadratic, starts: 8}\n  validation: {points: 10000}"}},
       ":40: stages.validation.points: 10000 designs x 1001 record(s)",
       "make 10010000 validation jobs"},
      {{{"count: 4", "count: 101"},
        {"surrogate: {trend: quadratic, kernel: gaussian, starts: 8}",
         "surrogate: {trend: quadratic, starts: 8, refine: {budget: 100000, batch: 8}}"}},
       ":39: stages.surrogate.refine.budget: 100000 designs x 101 record(s)",
       "make up to 10100000 refinement jobs"},
      {{{"count: 4", "count: 101"}, {"pick: 3 ", "pick: 1000 "}, {"count: 12}", "count: 100}"}},
       ":43: stages.ida.sa: 1000 design(s) x 101 record(s) x 100 level(s)",
       "make up to 10100000 IDA jobs"},
      {{{"count: 4", "count: 11"},
        {"type: ccd", "type: grid"},
        {"\n  variant: face_centered\n  center_points: 1", ""},
        {"gap: [0.040, 0.080]", "gap: {from: 0.04, to: 0.08, count: 1000}"},
        {"cor: [0.01, 0.99]", "cor: {from: 0.01, to: 0.99, count: 100}"},
        {"sa: [0.6, 3.4]", "sa: {from: 0.6, to: 3.4, count: 10}"}},
       ":28: design.factors: 1000000 design points x 11 record(s)",
       "make 11000000 jobs"},
  };
  for (const Case& k : cases) {
    const std::string path = Write("beyond.yaml", Demo(k.edits));
    auto c = LoadCampaign(path);
    ASSERT_FALSE(c) << k.key;
    EXPECT_NE(c.error().find(path + k.key), std::string::npos) << c.error();
    EXPECT_NE(c.error().find(k.what), std::string::npos) << c.error();
  }
  // Benchmark jobs: bounded by the same number.
  const std::string bench =
      Write("bench.yaml", Demo({{"type: ccd", "type: benchmark\n  jobs: 10000001"}}));
  auto b = LoadCampaign(bench);
  ASSERT_FALSE(b);
  EXPECT_NE(b.error().find(bench + ":27: design.jobs: must be in 1..10000000"), std::string::npos)
      << b.error();
}

// A record whose RECORD message would not fit in one message (proto::kMaxMessageBytes) is
// refused before anything runs (no TCP worker could receive it), and so are records beyond the
// samples a campaign may hold; synthetic ones before any is generated.
TEST(RecordBounds, ARecordTooLargeForOneMessageIsRefusedNamingTheLimit) {
  auto c =
      ParseCampaign(Demo({{"duration: 30 ", "duration: 3600 "}, {"dt: 0.005 ", "dt: 0.0004 "}}),
                    Write("long.yaml", ""));
  ASSERT_TRUE(c) << c.error();
  auto p = scheduler::Prepare(*c);
  ASSERT_FALSE(p);
  EXPECT_NE(p.error().find("records.synthetic.duration: 9000001 samples make a RECORD message of "),
            std::string::npos)
      << p.error();
  EXPECT_NE(p.error().find("67108864 bytes (64 MiB)"), std::string::npos) << p.error();
  // The limit is exact: the largest record that fits makes a message of at most the limit.
  const size_t bytes = scheduler::RecordMessageBytes(std::string(64, 'a'), 0.01, "x.AT2", 0);
  const size_t most = (proto::kMaxMessageBytes - bytes) / 8;
  EXPECT_LE(scheduler::RecordMessageBytes(std::string(64, 'a'), 0.01, "x.AT2", most),
            proto::kMaxMessageBytes);
  EXPECT_GT(scheduler::RecordMessageBytes(std::string(64, 'a'), 0.01, "x.AT2", most + 1),
            proto::kMaxMessageBytes);
  // 20 records of 7.2 million samples: each fits in a message, not all in memory.
  auto many = ParseCampaign(Demo({{"count: 4", "count: 20"},
                                  {"duration: 30 ", "duration: 3600 "},
                                  {"dt: 0.005 ", "dt: 0.0005 "}}),
                            Write("many.yaml", ""));
  ASSERT_TRUE(many) << many.error();
  auto q = scheduler::Prepare(*many);
  ASSERT_FALSE(q);
  EXPECT_NE(q.error().find("records.synthetic.count: the records would hold 144000020 samples in "
                           "all, above the 134217728 (1024 MiB)"),
            std::string::npos)
      << q.error();
}

TEST(CampaignConfig, ModelFileDuplicateKeyNamesBothLines) {
  const std::string path =
      Write("model-twice.yaml",
            "model:\n  pipe: {outer_diameter: 0.2731, inner_diameter: 0.2639, inertia: 3.4977e-5,\n"
            "         youngs_modulus: 200.0e9, density: 7800, span: 12.0, elements: 8}\n"
            "  supports:\n    - {node: 1, stiffness: 8.95e6, mass: 11440}\n"
            "    - {node: 9, stiffness: 8.95e6, mass: 11440, node: 5}\n");
  auto m = LoadModelConfig(path);
  ASSERT_FALSE(m);
  EXPECT_NE(
      m.error().find(path + ":6: model.supports[1].node: duplicate key (given at lines 6 and 6)"),
      std::string::npos)
      << m.error();
}

TEST(CampaignConfig, EditDistance) {
  EXPECT_EQ(EditDistance("recods", "records"), 1u);
  EXPECT_EQ(EditDistance("spn", "span"), 1u);
  EXPECT_EQ(EditDistance("", "abc"), 3u);
  EXPECT_EQ(EditDistance("kitten", "sitting"), 3u);
}

struct Bad {
  std::string name, from, to, expect;
  friend void PrintTo(const Bad& b, std::ostream* os) { *os << b.name; }
};
class BadCampaign : public ::testing::TestWithParam<Bad> {};

TEST_P(BadCampaign, NamesKeyPath) {
  std::string text = Read(Source("configs/demo.yaml"));
  const Bad& b = GetParam();
  const auto pos = text.find(b.from);
  ASSERT_NE(pos, std::string::npos) << b.from;
  text.replace(pos, b.from.size(), b.to);
  const std::string path = Write(b.name + ".yaml", text);
  auto c = LoadCampaign(path);
  ASSERT_FALSE(c);
  EXPECT_NE(c.error().find(path), std::string::npos) << c.error();
  EXPECT_NE(c.error().find(b.expect), std::string::npos) << c.error();
}

INSTANTIATE_TEST_SUITE_P(
    Faults, BadCampaign,
    ::testing::Values(
        Bad{"unknown_key", "integrator: {type: exact}", "integrator: {type: exact, speed: 11}",
            "integrator.speed: unknown key"},
        Bad{"unknown_top", "integrator: {type: exact}", "integrater: {type: exact}",
            "integrater: unknown key"},
        Bad{"cor_range", "cor: [0.01, 0.99]", "cor: [0.01, 1.5]",
            "design.factors.cor: COR must be in [0, 1]"},
        Bad{"gap_range", "gap: [0.040, 0.080]", "gap: [-0.04, 0.080]",
            "design.factors.gap: gap values must be > 0"},
        Bad{"sa_range", "sa: [0.6, 3.4]", "sa: [-1, 3.4]", "design.factors.sa: Sa must be > 0"},
        Bad{"bounds", "sa: [0.6, 3.4]", "sa: [3.4, 0.6]",
            "design.factors.sa: must be [lower, upper]"},
        Bad{"type", "max_attempts: 3", "max_attempts: three",
            "execution.max_attempts: must be a number"},
        Bad{"attempts", "max_attempts: 3", "max_attempts: 0",
            "execution.max_attempts: must be >= 1"},
        Bad{"bumper", "bumper: {node: 5,", "bumper: {node: 10,",
            "model.bumper.node: 10 does not exist"},
        Bad{"design", "type: ccd", "type: lhs",
            "design.type: must be ccd, grid, bifurcation or benchmark"},
        // A job that kills or fails its worker is no campaign's to ask for (vida_test_worker).
        Bad{"benchmark_poison", "  type: ccd\n  variant: face_centered\n",
            "  type: benchmark\n  jobs: 4\n  poison: [1]\n  variant: face_centered\n",
            "design.poison: unknown key"},
        Bad{"variant", "variant: face_centered", "variant: diagonal", "design.variant"},
        Bad{"records", "  synthetic:\n", "  nothing: 1\n  synthetic:\n",
            "records.nothing: unknown key"},
        Bad{"missing_record", "  synthetic:\n", "  files: [/nonexistent/x.AT2]\n  synthetic:\n",
            "no such file"},
        Bad{"integrator", "{type: exact}", "{type: rk4}",
            "integrator.type: must be exact or newmark"},
        Bad{"circumscribed", "variant: face_centered", "variant: circumscribed",
            "design.factors.cor: COR must be in [0, 1]"},
        // Values of the wrong shape are keyed errors, not aborts.
        Bad{"designs_word",
            "    pick: 3                           # designs spread along the global front",
            "    designs: [[abc, 0.5]]", "stages.ida.designs[0][0]: must be a number, not 'abc'"},
        Bad{"designs_nested",
            "    pick: 3                           # designs spread along the global front",
            "    designs: [[[1], 0.5]]", "stages.ida.designs[0][0]: must be a number"},
        Bad{"designs_flat",
            "    pick: 3                           # designs spread along the global front",
            "    designs: [0.05, 0.5]", "stages.ida.designs[0]: must be [gap, COR]"},
        Bad{"records_map",
            "    pick: 3                           # designs spread along the global front",
            "    records: [{a: 1}]\n    pick: 3", "stages.ida.records[0]: must be a name"},
        Bad{"time_column_zero", "  synthetic:\n", "  format: {time_column: 0}\n  synthetic:\n",
            "records.format.time_column: must be in 1..1000 (1-based)"},
        Bad{"time_column_huge", "  synthetic:\n",
            "  files: [{path: x.txt, time_column: -100000000}]\n  synthetic:\n",
            "records.files[0].time_column: must be in 1..1000"},
        Bad{"column_negative", "  synthetic:\n", "  format: {column: -1}\n  synthetic:\n",
            "records.format.column: must be in 1..1000"},
        Bad{"header_lines", "  synthetic:\n", "  format: {header_lines: -2}\n  synthetic:\n",
            "records.format.header_lines: must be in [0, 1000000]"},
        Bad{"bool_list", "{type: exact}", "{type: exact, free_decay: [1]}",
            "integrator.free_decay: must be true or false"},
        // Item 10: every number finite and in range, so that no job can run for ever.
        Bad{"gap_inf", "gap: [0.040, 0.080]", "gap: [0.04, .inf]",
            "design.factors.gap[1]: must be finite, not '.inf'"},
        Bad{"cor_nan", "cor: [0.01, 0.99]", "cor: [0.01, .nan]",
            "design.factors.cor[1]: must be finite"},
        Bad{"gap_huge", "gap: [0.040, 0.080]", "gap: [0.04, 50]",
            "design.factors.gap: gap values must be at most 10 m"},
        Bad{"designs_inf",
            "    pick: 3                           # designs spread along the global front",
            "    designs: [[.inf, 0.5]]", "stages.ida.designs[0][0]: must be finite"},
        Bad{"designs_cor",
            "    pick: 3                           # designs spread along the global front",
            "    designs: [[0.05, 1.5]]", "stages.ida.designs[0][1]: COR must be in [0, 1]"},
        Bad{"sa_levels_inf", "sa_levels: [0.6, 1.3, 2.0, 2.7, 3.4]", "sa_levels: [.inf]",
            "stages.pareto.sa_levels[0]: must be finite"},
        Bad{"front_source", "sa_levels: [0.6, 1.3, 2.0, 2.7, 3.4]",
            "sa_levels: [0.6, 1.3], source: simulation",
            "stages.pareto.source: must be surrogate, simulations or both"},
        Bad{"direct_grid", "sa_levels: [0.6, 1.3, 2.0, 2.7, 3.4]",
            "sa_levels: [0.6], source: both, direct_grid: [11, 11]",
            "stages.pareto.direct_grid: give three point counts"},
        Bad{"validation_points", "  pareto: {", "  validation: {points: 2}\n  pareto: {",
            "stages.validation.points: must be in 3..10000"},
        Bad{"validation_key", "  pareto: {", "  validation: {point: 30}\n  pareto: {",
            "stages.validation.point: unknown key, did you mean `points`?"},
        Bad{"direct_grid_count", "sa_levels: [0.6, 1.3, 2.0, 2.7, 3.4]",
            "sa_levels: [0.6], direct_grid: [11, 0, 6]",
            "stages.pareto.direct_grid: point counts are integers in 1..101"},
        Bad{"ida_sa_huge", "sa: {from: 0.25, to: 4.0, count: 12}", "sa: [1.0e300]",
            "stages.ida.sa: Sa must be at most 20 g"},
        Bad{"heartbeat_inf", "heartbeat_s: 1.0", "heartbeat_s: .inf",
            "execution.heartbeat_s: must be finite"},
        Bad{"lease_huge", "lease_s: 600", "lease_s: 1e9",
            "execution.lease_s: must be in [1, 86400] s, got 1000000000"},
        Bad{"job_timeout", "batch_size: 256", "batch_size: 256, job_timeout_s: 0",
            "execution.job_timeout_s: must be in [0.01, 86400] s, got 0"},
        // ... and none so small that the loops they drive spin without progress.
        Bad{"heartbeat_tiny", "heartbeat_s: 1.0", "heartbeat_s: 1.0e-300",
            "execution.heartbeat_s: must be in [0.01, 60] s, got 1e-300"},
        Bad{"heartbeat_zero", "heartbeat_s: 1.0", "heartbeat_s: 0",
            "execution.heartbeat_s: must be in [0.01, 60] s, got 0"},
        Bad{"lease_tiny", "lease_s: 600", "lease_s: 1.0e-300",
            "execution.lease_s: must be in [1, 86400] s, got 1e-300"},
        Bad{"lease_short", "lease_s: 600", "lease_s: 2",
            "execution.lease_s: must be at least heartbeat_s x liveness (3.0"},
        Bad{"job_timeout_tiny", "batch_size: 256", "batch_size: 256, job_timeout_s: 1.0e-300",
            "execution.job_timeout_s: must be in [0.01, 86400] s"},
        Bad{"duration", "duration: 30 ", "duration: 1e7 ",
            "records.synthetic.duration: must be in (0, 3600] s"},
        // Item 12: misspellings are named with what was meant; record names are checked at load.
        Bad{"recods",
            "    pick: 3                           # designs spread along the global front",
            "    recods: [synthetic-1]\n    pick: 3",
            "stages.ida.recods: unknown key, did you mean `records`?"},
        Bad{"spn", "span: 12.0", "spn: 12.0", "model.pipe.spn: unknown key, did you mean `span`?"},
        Bad{"no_such_record",
            "    pick: 3                           # designs spread along the global front",
            "    records: [no-such-record]\n    pick: 3",
            "stages.ida.records[0]: no record named 'no-such-record' in the campaign (it has "
            "synthetic-1, synthetic-2, synthetic-3, synthetic-4)"},
        Bad{"near_record",
            "    pick: 3                           # designs spread along the global front",
            "    records: [synthetic-9]\n    pick: 3", "did you mean 'synthetic-1'?"},
        // A key given twice at any level is an error naming both lines, not the first one silently.
        Bad{"integrator_twice", "integrator: {type: exact}",
            "integrator: {type: exact}\nintegrator: {type: newmark}",
            "integrator: duplicate key (given at lines 34 and 35)"},
        Bad{"campaign_twice", "campaign: {name: demo}",
            "campaign: {name: demo}\ncampaign: {name: other}",
            "campaign: duplicate key (given at lines 4 and 5)"},
        Bad{"type_twice", "{type: exact}", "{type: exact, type: newmark}",
            "integrator.type: duplicate key (given at lines 34 and 34)"},
        Bad{"span_twice", "span: 12.0, elements: 8}",
            "span: 12.0, elements: 8,\n         span: 9.0}",
            "model.pipe.span: duplicate key (given at lines 8 and 9)"},
        Bad{"thresholds_order", "thresholds: {from: 50, to: 1000, count: 20}",
            "thresholds: [100, 50]", "stages.fragility.thresholds: must be increasing"},
        Bad{"levels_and_thresholds", "thresholds: {from: 50, to: 1000, count: 20}",
            "thresholds: [50, 100]\n    levels: 4",
            "stages.fragility.levels: counts the thresholds chosen from the IDA"},
        Bad{"levels_one", "thresholds: {from: 50, to: 1000, count: 20}", "levels: 1",
            "stages.fragility.levels: must be >= 2"},
        Bad{"bootstrap_negative", "thresholds: {from: 50, to: 1000, count: 20}", "bootstrap: -1",
            "stages.fragility.bootstrap: must be >= 0"},
        Bad{"seed_negative", "thresholds: {from: 50, to: 1000, count: 20}", "seed: -3",
            "stages.fragility.seed: must be >= 0"},
        Bad{"method_name", "method: moments ", "method: mom ",
            "stages.fragility.method: must be mle or moments"},
        Bad{"record_twice",
            "    pick: 3                           # designs spread along the global front",
            "    records: [synthetic-1, synthetic-1]\n    pick: 3",
            "stages.ida.records[1]: 'synthetic-1' is listed twice"}),
    [](const auto& i) { return i.param.name; });

// A text record of `n` samples, peak `peak` (in whatever units the config declares).
std::string TextRecord(const std::string& name, double peak) {
  std::string body;
  for (int i = 0; i < 400; ++i) body += std::to_string(peak * std::sin(0.3 * i)) + "\n";
  body += std::to_string(peak) + "\n";
  return Write(name, body);
}

// demo.yaml with its records replaced by `records` (a YAML block under `records:`).
std::string DemoWithRecords(const std::string& records) {
  std::string text = Read(Source("configs/demo.yaml"));
  const size_t a = text.find("records:\n"), b = text.find("intensity:");
  text.replace(a, b - a, "records:\n" + records + "\n");
  return text;
}

// records: {units:, format:} directly, and the older records.format map, read
// the same record; both at once is refused naming the key.
TEST(CampaignConfig, RecordOptionsDirectlyUnderRecordsOrInTheFormatMap) {
  const std::string f = TextRecord("direct.txt", 150.0);  // cm/s2: 0.153 g
  auto direct = ParseCampaign(
      DemoWithRecords("  files: [" + f + "]\n  format: text\n  units: cm/s2\n  dt: 0.01\n"),
      Source("configs/demo.yaml"));
  ASSERT_TRUE(direct) << direct.error();
  auto nested = ParseCampaign(
      DemoWithRecords("  files: [" + f + "]\n  format: {format: text, units: cm/s2, dt: 0.01}\n"),
      Source("configs/demo.yaml"));
  ASSERT_TRUE(nested) << nested.error();
  for (const CampaignSpec* c : {&*direct, &*nested}) {
    ASSERT_EQ(c->records.files.size(), 1u);
    EXPECT_EQ(c->records.files[0].format.kind, RecordFormat::Kind::kText);
    EXPECT_EQ(c->records.files[0].format.units.value_or(""), "cm/s2");
    EXPECT_EQ(c->records.files[0].format.dt.value_or(0), 0.01);
    EXPECT_TRUE(c->warnings.empty()) << c->warnings[0];
  }
  auto both = ParseCampaign(
      DemoWithRecords("  files: [" + f + "]\n  units: g\n  format: {format: text, dt: 0.01}\n"),
      Source("configs/demo.yaml"));
  ASSERT_FALSE(both);
  EXPECT_NE(both.error().find("records.units"), std::string::npos) << both.error();
  EXPECT_NE(both.error().find("not both"), std::string::npos) << both.error();
  auto typo = ParseCampaign(
      DemoWithRecords("  files: [" + f + "]\n  format: text\n  unit: cm/s2\n  dt: 0.01\n"),
      Source("configs/demo.yaml"));
  ASSERT_FALSE(typo);
  EXPECT_NE(typo.error().find("units"), std::string::npos) << typo.error();  // did you mean
}

// `pattern: "*.AT2"` takes ARL360.at2 as well; a record file or folder not found says what the
// paths are relative to and names --records.
TEST(CampaignConfig, PatternIgnoresCaseAndAMissingRecordNamesTheRootAndRecordsOption) {
  const fs::path dir =
      fs::temp_directory_path() / ("vida-camp-" + std::to_string(::getpid()) + "-folder");
  fs::create_directories(dir);
  const std::string at2 =
      "PEER\nx\nACCELERATION IN UNITS OF G\nNPTS=   4, DT= .01 SEC\n"
      "0.1 0.2 -0.1 0.05\n";
  std::ofstream(dir / "ARL360.at2") << at2;
  std::ofstream(dir / "ARL090.AT2") << at2;
  std::ofstream(dir / "notes.txt") << "not a record\n";
  auto c = ParseCampaign(DemoWithRecords("  folder: " + dir.string() + "\n  pattern: \"*.AT2\"\n"),
                         Source("configs/demo.yaml"));
  ASSERT_TRUE(c) << c.error();
  ASSERT_EQ(c->records.files.size(), 2u);
  EXPECT_EQ(fs::path(c->records.files[0].path).filename(), "ARL090.AT2");
  EXPECT_EQ(fs::path(c->records.files[1].path).filename(), "ARL360.at2");
  auto missing = ParseCampaign(DemoWithRecords("  root: records\n  files: [ARL360.at2]\n"),
                               Source("configs/demo.yaml"));
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.error().find("records/ARL360.at2: no such file (record paths are relative to "),
            std::string::npos)
      << missing.error();
  EXPECT_NE(missing.error().find("records.root; give --records DIR"), std::string::npos)
      << missing.error();
  CampaignOverrides ov;
  ov.records_root = dir.string();
  auto found = ParseCampaign(DemoWithRecords("  root: records\n  files: [ARL360.at2]\n"),
                             Source("configs/demo.yaml"), ov);
  EXPECT_TRUE(found) << found.error();
  auto folder = ParseCampaign(DemoWithRecords("  folder: nowhere\n"), Source("configs/demo.yaml"));
  ASSERT_FALSE(folder);
  EXPECT_NE(folder.error().find("(record paths are relative to "), std::string::npos)
      << folder.error();
  fs::remove_all(dir);
}

// A gap above 0.5 m, an Sa above 5 g and a record whose PGA in its declared
// units is above 3 g are warnings naming the key (or file) and the likely mistake; the demo has
// none.
TEST(CampaignConfig, UnitSanityWarnings) {
  auto demo = LoadCampaign(Source("configs/demo.yaml"));
  ASSERT_TRUE(demo) << demo.error();
  EXPECT_TRUE(demo->warnings.empty());
  std::string text = Read(Source("configs/demo.yaml"));
  text.replace(text.find("gap: [0.040, 0.080]"), 19, "gap: [0.040, 0.800]");
  text.replace(text.find("sa: [0.6, 3.4]"), 14, "sa: [0.6, 9.81]");
  auto c = ParseCampaign(text, Source("configs/demo.yaml"));
  ASSERT_TRUE(c) << c.error();
  ASSERT_EQ(c->warnings.size(), 2u);
  EXPECT_NE(c->warnings[0].find("design.factors.gap: a gap of 0.8 m"), std::string::npos)
      << c->warnings[0];
  EXPECT_NE(c->warnings[0].find("mm vs m"), std::string::npos) << c->warnings[0];
  EXPECT_NE(c->warnings[1].find("design.factors.sa: Sa 9.81 g"), std::string::npos)
      << c->warnings[1];
  EXPECT_NE(c->warnings[1].find("write 1 (g vs m/s2)"), std::string::npos) << c->warnings[1];
  // A gap of exactly 0.5 m and Sa of 5 g are not warned about (the thresholds are "above").
  EXPECT_FALSE(GapWarning(0.5));
  EXPECT_FALSE(SaWarning(5.0, motion::Measure::kSaT1));
  // The level is in the measure's unit: PGA is in g, PGV in m/s (no g vs m/s2 slip to suspect).
  ASSERT_TRUE(SaWarning(9.81, motion::Measure::kPga));
  EXPECT_NE(SaWarning(9.81, motion::Measure::kPga)->find("PGA 9.81 g"), std::string::npos);
  EXPECT_FALSE(SaWarning(9.81, motion::Measure::kPgv));
  // 300 cm/s2 declared as m/s2: 30.6 g; in cm/s2 it is 0.306 g.
  const std::string f = TextRecord("slip.txt", 300.0);
  auto slip = ParseCampaign(
      DemoWithRecords("  files: [" + f + "]\n  format: text\n  units: m/s2\n  dt: 0.01\n"),
      Source("configs/demo.yaml"));
  ASSERT_TRUE(slip) << slip.error();
  ASSERT_EQ(slip->warnings.size(), 1u);
  const std::string& w = slip->warnings[0];
  EXPECT_NE(w.find(f), std::string::npos) << w;
  EXPECT_NE(w.find("PGA 30.59 g in units: m/s2"), std::string::npos) << w;
  EXPECT_NE(w.find("set units: cm/s2"), std::string::npos) << w;
  EXPECT_NE(w.find("its PGA is 0.3059 g"), std::string::npos) << w;
  // 4 g declared (m/s2 read as g): the first smaller unit that fits is m/s2.
  const auto g = PgaWarning(4.0, std::string("g"));
  ASSERT_TRUE(g);
  EXPECT_NE(g->find("set units: m/s2"), std::string::npos) << *g;
  EXPECT_FALSE(PgaWarning(2.9, std::string("g")));
}

// The sections `vida status` says changed between two runs: content, not layout or comments.
TEST(CampaignConfig, ChangedSectionsComparesContent) {
  const std::string a = "model: {span: 12.0}\nstages:\n  ida: {pick: 3}\n# note\n";
  EXPECT_TRUE(
      ChangedSections(a, "stages: {ida: {pick: 3}}  # other\nmodel:\n  span: 12.0\n").empty());
  EXPECT_EQ(ChangedSections(a, "model: {span: 12.0}\nstages: {ida: {pick: 4}}\n"),
            std::vector<std::string>{"stages"});
  EXPECT_EQ(ChangedSections(a, "model: {span: 12.5}\nstages: {ida: {pick: 3}}\nexecution: {}\n"),
            (std::vector<std::string>{"model", "execution"}));
  EXPECT_EQ(ChangedSections(a, "model: {span: 12.0}\n"), std::vector<std::string>{"stages"});
  EXPECT_EQ(ChangedSections(a, "model: [unclosed\n"), std::vector<std::string>{"(not YAML)"});
}

}  // namespace
}  // namespace vida::config
