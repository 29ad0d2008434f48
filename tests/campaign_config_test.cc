#include "config/campaign_config.h"

#include <unistd.h>

#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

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
  const fs::path p = fs::temp_directory_path() / ("vida-camp-" + std::to_string(::getpid()) + "-" + name);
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
  scheduler::ForEachJobChunk(*p, 7, [&](std::vector<store::JobRow>& js) { for (auto& j : js) a.push_back(j.id); });
  auto p2 = scheduler::Prepare(*LoadCampaign(Source("configs/demo.yaml")));
  scheduler::ForEachJobChunk(*p2, 100, [&](std::vector<store::JobRow>& js) { for (auto& j : js) b.push_back(j.id); });
  EXPECT_EQ(a, b);  // same content -> same ids
  EXPECT_EQ(std::set<std::string>(a.begin(), a.end()).size(), 60u);
}

TEST(CampaignConfig, PaperConfigNamesTwelveRecords) {
  auto c = LoadCampaign(Source("configs/paper.yaml"));
  VIDA_REQUIRE_SHARED(std::string(VIDA_SHARED_DIR) + "/records/index.json");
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
  scheduler::ForEachJobChunk(*p, 64, [&](std::vector<store::JobRow>& js) { jobs.insert(jobs.end(), js.begin(), js.end()); });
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
  for (const Case& c : {Case{"points: 200", "points: 0", "design.points: must be in 1..1000000"},
                        Case{"gap: 0.02 ", "gap: 0 ", "design.gap: must be > 0"},
                        Case{"sweep: frequency ", "sweep: phase ", "design.sweep: must be frequency or amplitude"},
                        Case{"frequency: [3.5, 5.5]", "frequency: 4", "design.frequency: must be a list"},
                        Case{"samples_per_period: 256", "samples_per_period: 4", "design.samples_per_period: must be in 8..65536"},
                        Case{"kept_periods: 100", "kept_periods: 0", "design.kept_periods: must be in 1..100000"},
                        Case{"integrator: {type: exact}", "integrator: {type: newmark}", "integrator.type: a bifurcation design needs the exact"},
                        Case{"execution:", "stages: {surrogate: {}}\nexecution:", "stages: the analysis stages need a seismic design"}}) {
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
        Bad{"unknown_key", "integrator: {type: exact}", "integrator: {type: exact, speed: 11}", "integrator.speed: unknown key"},
        Bad{"unknown_top", "integrator: {type: exact}", "integrater: {type: exact}", "integrater: unknown key"},
        Bad{"cor_range", "cor: [0.01, 0.99]", "cor: [0.01, 1.5]", "design.factors.cor: COR must be in [0, 1]"},
        Bad{"gap_range", "gap: [0.040, 0.080]", "gap: [-0.04, 0.080]", "design.factors.gap: gap values must be > 0"},
        Bad{"sa_range", "sa: [0.6, 3.4]", "sa: [-1, 3.4]", "design.factors.sa: Sa must be > 0"},
        Bad{"bounds", "sa: [0.6, 3.4]", "sa: [3.4, 0.6]", "design.factors.sa: must be [lower, upper]"},
        Bad{"type", "max_attempts: 3", "max_attempts: three", "execution.max_attempts: must be a number"},
        Bad{"attempts", "max_attempts: 3", "max_attempts: 0", "execution.max_attempts: must be >= 1"},
        Bad{"bumper", "bumper: {node: 5,", "bumper: {node: 10,", "model.bumper.node: 10 does not exist"},
        Bad{"design", "type: ccd", "type: lhs", "design.type: must be ccd, grid, bifurcation or benchmark"},
        Bad{"variant", "variant: face_centered", "variant: diagonal", "design.variant"},
        Bad{"records", "  synthetic:\n", "  nothing: 1\n  synthetic:\n", "records.nothing: unknown key"},
        Bad{"missing_record", "  synthetic:\n", "  files: [/nonexistent/x.AT2]\n  synthetic:\n", "no such file"},
        Bad{"integrator", "{type: exact}", "{type: rk4}", "integrator.type: must be exact or newmark"},
        Bad{"circumscribed", "variant: face_centered", "variant: circumscribed", "design.factors.cor: COR must be in [0, 1]"}),
    [](const auto& i) { return i.param.name; });

}  // namespace
}  // namespace vida::config
