#include <gtest/gtest-spi.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include "config/campaign_config.h"
#include "config/hazard_config.h"
#include "config/hazard_io.h"
#include "tests/shared_data.h"

namespace vida::config {
namespace {

void RequireAbsentShared() { VIDA_REQUIRE_SHARED("/nonexistent/vida-shared/records/index.json"); }

TEST(SharedData, AbsentInCiIsAFailureNotASkip) {
  const char* old = std::getenv("CI");
  const std::string saved = old ? old : "";
  ::setenv("CI", "true", 1);
  EXPECT_FATAL_FAILURE(RequireAbsentShared(), "is absent and CI is set");
  ::setenv("CI", "false", 1);
  EXPECT_FALSE(vida::testing::InCi());
  if (old)
    ::setenv("CI", saved.c_str(), 1);
  else
    ::unsetenv("CI");
}

TEST(Hazard, PrioloGargalloAt2475Years) {
  const std::string p = std::string(VIDA_SHARED_DIR) + "/hazard/AllegatoB.txt";
  VIDA_REQUIRE_SHARED(p);
  auto g = ReadHazardGrid(p);
  ASSERT_TRUE(g) << g.error();
  EXPECT_EQ(g->return_periods.size(), 9u);
  EXPECT_EQ(g->nodes.size(), 10751u);
  // shared/hazard/PROVENANCE.md: ag = 0.551 g, F0 = 2.339, Tc* = 0.547 s (IDW of 4 nodes).
  auto v = motion::HazardAt(*g, 37.1567, 15.1878, 2475);
  ASSERT_TRUE(v) << v.error();
  EXPECT_NEAR(v->ag_g, 0.551, 0.002);
  EXPECT_NEAR(v->f0, 2.339, 0.003);
  EXPECT_NEAR(v->tc_star, 0.547, 0.002);
  auto w = motion::HazardAt(*g, 37.1567, 15.1878, 475);
  ASSERT_TRUE(w);
  EXPECT_NEAR(w->ag_g, 0.244, 0.002);
  // Between tabulated return periods the values lie between their neighbours.
  auto m = motion::HazardAt(*g, 37.1567, 15.1878, 1500);
  ASSERT_TRUE(m);
  EXPECT_GT(m->ag_g, 0.348);
  EXPECT_LT(m->ag_g, 0.551);
  EXPECT_FALSE(motion::HazardAt(*g, 37.1567, 15.1878, 5000));  // outside the table
  EXPECT_FALSE(motion::HazardAt(*g, 48.9, 2.35, 475));         // Paris: outside the grid
}

std::string Write(const std::string& name, const std::string& text) {
  const std::string p = ::testing::TempDir() + "/hazard_" + name;
  std::ofstream(p) << text;
  return p;
}

// A PSHA curve file: "sa_g,annual_rate" lines under a header; every fault names file and line.
TEST(HazardCurveFile, ReadsAndRefusesNamingTheLine) {
  const std::string good =
      Write("good.csv", "sa_g,annual_rate\n# a comment\n0.1,2e-2\n0.5,1e-3\n1.2,5e-5\n");
  auto h = ReadHazardCurve(good);
  ASSERT_TRUE(h) << h.error();
  EXPECT_EQ(h->sa(), (std::vector<double>{0.1, 0.5, 1.2}));
  auto bad = [](const std::string& name, const std::string& text) {
    const std::string p = Write(name, text);
    auto c = ReadHazardCurve(p);
    return c ? std::string("accepted") : c.error().substr(p.size());
  };
  EXPECT_EQ(bad("rising.csv", "sa_g,annual_rate\n0.1,1e-3\n0.2,2e-3\n"),
            ":3: the annual rate must fall as Sa rises (a rate of exceedance)");
  EXPECT_EQ(bad("unsorted.csv", "0.2,1e-2\n0.1,1e-3\n"),
            ":2: Sa must rise from line to line (unsorted)");
  EXPECT_EQ(bad("repeated.csv", "0.2,1e-2\n0.2,1e-3\n"),
            ":2: Sa must rise from line to line (repeated)");
  EXPECT_EQ(bad("zero.csv", "0.1,1e-2\n0.2,0\n"),
            ":2: the annual rate must be a finite number > 0");
  EXPECT_EQ(bad("nan.csv", "0.1,1e-2\nnan,1e-3\n"), ":2: Sa must be a finite number > 0");
  EXPECT_EQ(bad("negative.csv", "-0.1,1e-2\n0.2,1e-3\n"), ":1: Sa must be a finite number > 0");
  EXPECT_EQ(bad("text.csv", "sa,rate\n0.1,1e-2\nabc,1e-3\n"),
            ":3: expected two numbers, sa_g,annual_rate");
  EXPECT_EQ(bad("three.csv", "0.1,1e-2,7\n0.2,1e-3\n"),
            ":1: expected two values, sa_g,annual_rate");
  EXPECT_EQ(bad("one.csv", "0.1,1e-2\n"), ": hazard curve: needs at least 2 points");
}

Expected<CampaignSpec> Campaign(const std::string& hazard) {
  std::ifstream demo(std::string(VIDA_SOURCE_DIR) + "/configs/demo.yaml");
  std::string text((std::istreambuf_iterator<char>(demo)), std::istreambuf_iterator<char>());
  const std::string yaml = text + "\nhazard: " + hazard + "\n";
  return ParseCampaign(yaml, ::testing::TempDir() + "/hazard_campaign.yaml");
}

TEST(HazardConfig, KeysAreCheckedAndNamed) {
  auto one = [](const std::string& h) {
    auto c = Campaign(h);
    return c ? std::string("valid") : c.error();
  };
  EXPECT_NE(one("{curve: site.csv}").find("hazard.period"), std::string::npos)
      << one("{curve: site.csv}");
  EXPECT_NE(one("{curve: a.csv, period: 0.2, ntc: {}}").find("give one of"), std::string::npos);
  EXPECT_NE(one("{ntc: {lat: 37, lon: 15}}").find("give one of `grid:`"), std::string::npos);
  EXPECT_NE(one("{ntc: {grid: g.txt, lat: 95, lon: 15}}").find("hazard.ntc.lat"),
            std::string::npos);
  EXPECT_NE(one("{ntc: {grid: g.txt, lat: 37, lon: 15, soil: F}}").find("hazard.ntc.soil"),
            std::string::npos);
  EXPECT_NE(one("{ntc: {points: [{return_period: 475, ag: 0.2, f0: 2.4, tc_star: 0.3}]}}")
                .find("at least 2 return periods"),
            std::string::npos);
  EXPECT_NE(one("{curve: a.csv, period: 0.2, perod: 1}").find("perod"), std::string::npos);
  auto c = Campaign("{curve: site.csv, period: 0.23}");
  ASSERT_TRUE(c) << c.error();
  ASSERT_TRUE(c->hazard);
  EXPECT_EQ(c->hazard->curve,  // relative to the config
            (std::filesystem::path(::testing::TempDir()) / "site.csv").lexically_normal().string());
}

// A curve computed for another period than the campaign's intensity is refused, naming the key.
TEST(HazardConfig, ACurveOfAnotherPeriodIsRefused) {
  const std::string p = Write("site.csv", "0.1,2e-2\n0.5,1e-3\n");
  HazardSpec h;
  h.curve = p;
  h.period_s = 0.5;
  auto c = SiteHazard(h, 0.2296, 0.05);
  ASSERT_FALSE(c);
  EXPECT_EQ(c.error().rfind("hazard.period: the curve is for Sa(0.5", 0), 0u) << c.error();
  h.period_s = 0.23;
  EXPECT_TRUE(SiteHazard(h, 0.2296, 0.05));
  h.damping = 0.02;
  EXPECT_FALSE(SiteHazard(h, 0.2296, 0.05));
}

// The NTC hazard given per return period: Sa(T) of the NTC spectrum of each, at rate 1 / TR.
TEST(HazardConfig, NtcPointsGiveTheSpectrumAtEachReturnPeriod) {
  HazardSpec h;
  h.kind = HazardSpec::Kind::kNtcPoints;
  h.return_periods = {475, 2475};
  h.values = {{0.244, 2.266, 0.42}, {0.551, 2.339, 0.547}};
  auto c = SiteHazard(h, 0.2296, 0.05);
  ASSERT_TRUE(c) << c.error();
  for (size_t i = 0; i < 2; ++i) {
    const auto ts = motion::TargetSpectrum::Ntc(
        {h.values[i].ag_g, h.values[i].f0, h.values[i].tc_star, 'A', 1, 0.05});
    EXPECT_DOUBLE_EQ(c->sa()[i], ts->SaG(0.2296));
    EXPECT_DOUBLE_EQ(c->rate()[i], 1.0 / h.return_periods[i]);
  }
  EXPECT_NEAR(c->sa()[1], 0.551 * 2.339, 1e-12);  // T1 on the plateau
}

TEST(HazardConfig, NtcGridAtPrioloGargallo) {
  const std::string grid = std::string(VIDA_SHARED_DIR) + "/hazard/AllegatoB.txt";
  VIDA_REQUIRE_SHARED(grid);
  HazardSpec h;
  h.kind = HazardSpec::Kind::kNtcGrid;
  h.grid = grid;
  h.lat = 37.1567;
  h.lon = 15.1878;
  auto c = SiteHazard(h, 0.2296, 0.05);
  ASSERT_TRUE(c) << c.error();
  ASSERT_EQ(c->sa().size(), 9u);
  EXPECT_NEAR(c->sa().back(), 0.551 * 2.339, 0.01);  // 2475 years, on the plateau
  EXPECT_NEAR(1 / c->rate().back(), 2475, 1e-9);
  h.lat = 48.9;
  h.lon = 2.35;
  auto paris = SiteHazard(h, 0.2296, 0.05);
  ASSERT_FALSE(paris);
  EXPECT_NE(paris.error().find("outside the grid"), std::string::npos) << paris.error();
}

}  // namespace
}  // namespace vida::config
