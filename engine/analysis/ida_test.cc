#include "engine/analysis/ida.h"

#include <gtest/gtest.h>

#include <cmath>
#include <set>

namespace vida::analysis {
namespace {

// A monotone IDA curve: EDP = 100 Sa^2.
std::vector<std::pair<double, double>> Trace(const HuntFill& p, double (*edp)(double)) {
  std::vector<std::pair<double, double>> runs;
  while (auto next = NextIntensity(runs, p)) runs.emplace_back(*next, edp(*next));
  return runs;
}

TEST(HuntFill, HuntsWithGrowingStepsThenBisectsAndFills) {
  HuntFill p;
  p.budget = 10;
  p.start = 0.5;
  p.step = 0.5;
  p.growth = 0.5;
  p.target = 900;  // reached at Sa = 3
  const auto runs = Trace(p, [](double s) { return 100 * s * s; });
  ASSERT_EQ(runs.size(), 10u);
  // Hunt: 0.5, 1.0, 2.0, 3.5 (steps 0.5, 1.0, 1.5): 3.5 exceeds.
  EXPECT_DOUBLE_EQ(runs[0].first, 0.5);
  EXPECT_DOUBLE_EQ(runs[1].first, 1.0);
  EXPECT_DOUBLE_EQ(runs[2].first, 2.0);
  EXPECT_DOUBLE_EQ(runs[3].first, 3.5);
  // Then the exceedance bracket [2, 3.5] is bisected first.
  EXPECT_DOUBLE_EQ(runs[4].first, 2.75);
  std::set<double> levels;
  for (const auto& r : runs) {
    EXPECT_TRUE(levels.insert(r.first).second) << "level run twice: " << r.first;
  }
  // The capacity (first Sa with EDP >= 900) ends up bracketed within the widest remaining gap.
  double below = 0, above = 1e9;
  for (const auto& r : runs) {
    if (r.second >= 900)
      above = std::min(above, r.first);
    else
      below = std::max(below, r.first);
  }
  EXPECT_LT(above - below, 0.4);
  EXPECT_GE(above, 3.0);
  EXPECT_LE(below, 3.0);
}

TEST(HuntFill, NeverExceedsTheBudgetAndStopsAtResolution) {
  HuntFill p;
  p.budget = 5;
  EXPECT_EQ(Trace(p, [](double) { return 0.0; }).size(), 5u);  // pure hunting
  p.budget = 100;
  p.target = 1;
  p.resolution = 0.1;
  const auto runs = Trace(p, [](double) { return 5.0; });  // exceeded at the first run
  EXPECT_LT(runs.size(), 100u);                            // stops refining at the resolution
  EXPECT_DOUBLE_EQ(runs[1].first, 0.125);
}

}  // namespace
}  // namespace vida::analysis
