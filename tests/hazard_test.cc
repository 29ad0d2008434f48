#include <gtest/gtest-spi.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <string>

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

}  // namespace
}  // namespace vida::config
