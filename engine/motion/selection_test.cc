#include "engine/motion/selection.h"

#include <random>

#include <gtest/gtest.h>

namespace vida::motion {
namespace {

void Pool(int n, int periods, unsigned seed, std::vector<std::vector<double>>& s, std::vector<double>& t) {
  std::mt19937_64 rng(seed);
  std::lognormal_distribution<double> g(0.0, 0.5);
  s.assign(n, std::vector<double>(periods));
  t.assign(periods, 0.0);
  for (int k = 0; k < periods; ++k) t[k] = 1.0 / (1 + 0.3 * k);
  for (auto& row : s)
    for (int k = 0; k < periods; ++k) row[k] = t[k] * g(rng);
}

TEST(Selection, ExhaustiveEqualsBruteForceOverBitmasks) {
  std::vector<std::vector<double>> s;
  std::vector<double> t;
  Pool(12, 20, 3, s, t);
  SelectionOptions o;
  o.count = 5;
  auto sel = SelectRecords(s, t, o);
  ASSERT_TRUE(sel) << sel.error();
  EXPECT_TRUE(sel->exhaustive);
  EXPECT_EQ(sel->evaluated, 792);  // C(12, 5)
  double best = 1e300;
  std::vector<int> arg;
  for (unsigned mask = 0; mask < (1u << 12); ++mask) {
    if (__builtin_popcount(mask) != 5) continue;
    std::vector<int> sub;
    for (int i = 0; i < 12; ++i)
      if (mask & (1u << i)) sub.push_back(i);
    const double f = SubsetMisfit(s, t, sub);
    if (f < best) {
      best = f;
      arg = sub;
    }
  }
  EXPECT_EQ(sel->chosen, arg);
  EXPECT_DOUBLE_EQ(sel->misfit, best);
}

TEST(Selection, SearchFindsTheExhaustiveOptimum) {
  for (unsigned seed : {1u, 2u, 3u, 4u, 5u}) {
    std::vector<std::vector<double>> s;
    std::vector<double> t;
    Pool(18, 15, seed, s, t);
    SelectionOptions o;
    o.count = 6;
    const auto ex = SelectRecords(s, t, o);
    o.exhaustive_limit = 0;  // force the search
    const auto se = SelectRecords(s, t, o);
    ASSERT_TRUE(ex && se);
    EXPECT_TRUE(ex->exhaustive);
    EXPECT_FALSE(se->exhaustive);
    EXPECT_EQ(se->chosen, ex->chosen) << "seed " << seed;
    EXPECT_LT(se->evaluated, ex->evaluated);
  }
}

TEST(Selection, RejectsBadCounts) {
  std::vector<std::vector<double>> s{{1, 2}, {2, 3}};
  EXPECT_FALSE(SelectRecords(s, {1, 2}, {3}));
  EXPECT_FALSE(SelectRecords(s, {1}, {1}));
}

}  // namespace
}  // namespace vida::motion
