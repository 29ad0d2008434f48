#include "engine/analysis/pareto.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>

namespace vida::analysis {
namespace {

std::vector<size_t> BruteForce(const std::vector<double>& a, const std::vector<double>& b) {
  std::vector<size_t> out;
  for (size_t i = 0; i < a.size(); ++i) {
    bool dominated = false;
    for (size_t j = 0; j < a.size() && !dominated; ++j)
      dominated = j != i && Dominates(a[j], b[j], a[i], b[i]);
    if (!dominated) out.push_back(i);
  }
  return out;
}

TEST(Pareto, EqualsBruteForceIncludingTies) {
  std::mt19937_64 rng(7);
  for (int trial = 0; trial < 200; ++trial) {
    const int n = 1 + static_cast<int>(rng() % 300);
    std::uniform_int_distribution<int> coarse(0, trial % 2 ? 5 : 1000);  // many ties on odd trials
    std::vector<double> o1(n), o2(n);
    for (int i = 0; i < n; ++i) {
      o1[i] = coarse(rng) / 10.0;
      o2[i] = coarse(rng);
    }
    std::vector<size_t> fast = ParetoFront(o1, o2), brute = BruteForce(o1, o2);
    std::sort(fast.begin(), fast.end());
    EXPECT_EQ(fast, brute) << "trial " << trial;
  }
}

TEST(Pareto, ExamplesAndOrder) {
  // (O1, O2): (0.5, 10) and (0.5, 10) tie; (0.4, 12) is dominated; (0.9, 30) is on the front.
  const std::vector<double> o1{0.5, 0.4, 0.5, 0.9, 0.2}, o2{10, 12, 10, 30, 5};
  EXPECT_EQ(ParetoFront(o1, o2), (std::vector<size_t>{4, 0, 2, 3}));
  EXPECT_TRUE(ParetoFront({}, {}).empty());
}

}  // namespace
}  // namespace vida::analysis
