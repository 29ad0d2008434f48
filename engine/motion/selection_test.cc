#include "engine/motion/selection.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <random>

namespace vida::motion {
namespace {

void Pool(int n, int periods, unsigned seed, std::vector<std::vector<double>>& s,
          std::vector<double>& t) {
  std::mt19937_64 rng(seed);
  std::lognormal_distribution<double> g(0.0, 0.5);
  s.assign(n, std::vector<double>(periods));
  t.assign(periods, 0.0);
  for (int k = 0; k < periods; ++k) t[k] = 1.0 / (1 + 0.3 * k);
  for (auto& row : s)
    for (int k = 0; k < periods; ++k) row[k] = t[k] * g(rng);
}

// The best k-subset of n by enumerating bitmasks, under any misfit.
std::pair<double, std::vector<int>> BruteForce(
    int n, int k, const std::function<double(const std::vector<int>&)>& misfit) {
  double best = 1e300;
  std::vector<int> arg;
  for (unsigned mask = 0; mask < (1u << n); ++mask) {
    if (__builtin_popcount(mask) != k) continue;
    std::vector<int> sub;
    for (int i = 0; i < n; ++i)
      if (mask & (1u << i)) sub.push_back(i);
    const double f = misfit(sub);
    if (f < best) {
      best = f;
      arg = sub;
    }
  }
  return {best, arg};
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
  const auto [best, arg] =
      BruteForce(12, 5, [&](const std::vector<int>& sub) { return SubsetMisfit(s, t, sub); });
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

SelectionOptions Count(int n) {
  SelectionOptions o;
  o.count = n;
  return o;
}

// Mean and mean + sd misfit written out independently of the library.
double BruteMisfit(const std::vector<std::vector<double>>& s, const std::vector<double>& t,
                   const std::vector<double>& t1, double w, const std::vector<int>& sub) {
  double f = 0;
  for (size_t k = 0; k < t.size(); ++k) {
    double mean = 0;
    for (int i : sub) mean += s[i][k];
    mean /= sub.size();
    double var = 0;
    for (int i : sub) var += (s[i][k] - mean) * (s[i][k] - mean);
    var /= (sub.size() - 1);
    f += (mean - t[k]) * (mean - t[k]) + w * std::pow(mean + std::sqrt(var) - t1[k], 2);
  }
  return f;
}

TEST(Selection, MeanPlusSigmaExhaustiveEqualsBruteForce) {
  std::vector<std::vector<double>> s;
  std::vector<double> t;
  Pool(11, 12, 9, s, t);
  SelectionOptions o;
  o.count = 4;
  for (double v : t) o.plus_sigma_target.push_back(1.05 * v);  // asks for a tight set
  o.sigma_weight = 3.0;
  auto sel = SelectRecords(s, t, o);
  ASSERT_TRUE(sel) << sel.error();
  const auto [best, arg] = BruteForce(11, 4, [&](const std::vector<int>& sub) {
    return BruteMisfit(s, t, o.plus_sigma_target, o.sigma_weight, sub);
  });
  EXPECT_EQ(sel->chosen, arg);
  EXPECT_NEAR(sel->misfit, best, 1e-12 * best);
  EXPECT_NEAR(sel->mean_misfit + o.sigma_weight * sel->sigma_misfit, sel->misfit, 1e-12 * best);
  EXPECT_GT(sel->sigma_misfit, 0);
  // The mean-only answer differs here: the sigma term matters.
  EXPECT_NE(SelectRecords(s, t, Count(4))->chosen, arg);
  // And the search finds the same optimum.
  o.exhaustive_limit = 0;
  auto se = SelectRecords(s, t, o);
  ASSERT_TRUE(se);
  EXPECT_EQ(se->chosen, arg);
  EXPECT_GE(se->starts_at_best, 1);
}

TEST(Selection, ScaleFactorsFitEachRecordWithinBounds) {
  const std::vector<double> t{1.0, 0.8, 0.5, 0.2};
  std::vector<std::vector<double>> s;
  for (double c :
       {0.3, 1.6, 2.5, 0.8, 1.3}) {  // no pair averages to 1  // each record is c x target
    std::vector<double> row;
    for (double v : t) row.push_back(c * v);
    s.push_back(row);
  }
  EXPECT_DOUBLE_EQ(FitScale(s[1], t, 0.1, 10), 1 / 1.6);
  EXPECT_DOUBLE_EQ(FitScale(s[0], t, 0.5, 2.0), 2.0);  // wants 3.33: clipped
  SelectionOptions o;
  o.count = 2;
  o.scale = true;
  o.scale_min = 0.5;
  o.scale_max = 2.0;
  auto sel = SelectRecords(s, t, o);
  ASSERT_TRUE(sel) << sel.error();
  // Records 1, 3, 4 scale exactly onto the target; 0 and 2 cannot within the bounds.
  ASSERT_EQ(sel->chosen.size(), 2u);
  for (int i : sel->chosen) EXPECT_TRUE(i == 1 || i == 3 || i == 4) << i;
  EXPECT_LT(sel->misfit, 1e-24);
  for (size_t j = 0; j < sel->chosen.size(); ++j) {
    EXPECT_GE(sel->scale[j], 0.5);
    EXPECT_LE(sel->scale[j], 2.0);
  }
  o.scale = false;
  EXPECT_GT(SelectRecords(s, t, o)->misfit, 1e-4);  // unscaled, no pair matches
  o.scale = true;
  o.scale_min = 3;
  EXPECT_FALSE(SelectRecords(s, t, o));  // min above max
}

TEST(Selection, LowerBoundNeverExceedsTheOptimumAndReportsTheGap) {
  for (unsigned seed : {1u, 2u, 3u, 4u}) {
    std::vector<std::vector<double>> s;
    std::vector<double> t;
    Pool(20, 15, seed, s, t);
    SelectionOptions o;
    o.count = 5;
    const auto ex = SelectRecords(s, t, o);
    o.exhaustive_limit = 0;
    const auto se = SelectRecords(s, t, o);
    ASSERT_TRUE(ex && se);
    EXPECT_EQ(ex->lower_bound, ex->misfit);
    EXPECT_EQ(ex->optimality_gap, 0);
    EXPECT_GT(se->lower_bound, 0) << "a bound of zero says nothing";
    EXPECT_LE(se->lower_bound, ex->misfit * (1 + 1e-12)) << "seed " << seed;
    EXPECT_NEAR(se->optimality_gap, (se->misfit - se->lower_bound) / se->misfit, 1e-15);
    EXPECT_LT(se->optimality_gap, 1.0);
  }
}

TEST(Selection, RejectsBadCounts) {
  std::vector<std::vector<double>> s{{1, 2}, {2, 3}};
  EXPECT_FALSE(SelectRecords(s, {1, 2}, Count(3)));
  EXPECT_FALSE(SelectRecords(s, {1}, Count(1)));
  SelectionOptions o;
  o.count = 1;
  o.plus_sigma_target = {1.0};  // one value for two periods
  EXPECT_FALSE(SelectRecords(s, {1, 2}, o));
}

}  // namespace
}  // namespace vida::motion
