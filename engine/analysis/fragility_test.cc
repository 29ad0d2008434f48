#include "engine/analysis/fragility.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace vida::analysis {
namespace {

double Phi(double z) { return 0.5 * std::erfc(-z / std::sqrt(2.0)); }

std::vector<Capacity> Draw(double median, double beta, int n, unsigned seed, double im_max) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0, 1);
  std::vector<Capacity> caps;
  for (int i = 0; i < n; ++i) {
    const double c = median * std::exp(beta * g(rng));
    caps.push_back(c > im_max ? Capacity{true, im_max} : Capacity{false, c});
  }
  return caps;
}

TEST(Fragility, MomentsAndLikelihoodRecoverTheLognormal) {
  const auto caps = Draw(1.8, 0.45, 4000, 3, 1e9);
  auto m = FitMoments(caps);
  ASSERT_TRUE(m) << m.error();
  EXPECT_NEAR(m->median / 1.8, 1.0, 0.03);
  EXPECT_NEAR(m->beta / 0.45, 1.0, 0.04);
  auto l = FitMaximumLikelihood(caps);
  ASSERT_TRUE(l) << l.error();
  EXPECT_NEAR(l->median / 1.8, 1.0, 0.03);
  EXPECT_NEAR(l->beta / 0.45, 1.0, 0.04);
}

TEST(Fragility, CensoredRecordsAreHandledByTheLikelihood) {
  // A third of the records never reach the threshold within IM <= 2.2.
  const auto caps = Draw(1.8, 0.5, 4000, 9, 2.2);
  int censored = 0;
  for (const auto& c : caps) censored += c.censored;
  ASSERT_GT(censored, 800);
  auto mom = FitMoments(caps);
  ASSERT_TRUE(mom);
  EXPECT_EQ(mom->censored, censored);  // counted, not silently dropped
  EXPECT_LT(mom->median, 1.8 * 0.9);   // moments of the survivors alone are biased low
  auto mle = FitMaximumLikelihood(caps);
  ASSERT_TRUE(mle);
  EXPECT_NEAR(mle->median / 1.8, 1.0, 0.04);
  EXPECT_NEAR(mle->beta / 0.5, 1.0, 0.06);
  EXPECT_EQ(mle->used, 4000);
}

TEST(Fragility, SurfaceVolumeMatchesClosedForm) {
  // F(im) = Phi(ln(im / X) / b), the same for every EDP in [0, E]:
  // int_0^A F dim = A Phi(zA) - X e^{b^2/2} Phi(zA - b), zA = ln(A / X) / b.
  const double x = 1.3, b = 0.4, a = 6.0, e = 3000.0;
  const int n = 4001;
  std::vector<double> im(n), edp{0.0, e};
  std::vector<double> row(n);
  for (int i = 0; i < n; ++i) {
    im[i] = a * i / (n - 1);
    row[i] = FragilityAt({x, b, 1, 0}, im[i]);
  }
  const double za = std::log(a / x) / b;
  const double exact = e * (a * Phi(za) - x * std::exp(b * b / 2) * Phi(za - b));
  const double v = SurfaceVolume(im, edp, {row, row});
  EXPECT_NEAR(v / exact, 1.0, 1e-6);
}

TEST(Fragility, SmoothingAndCapacities) {
  EXPECT_EQ(MovingAverage({1, 2, 3, 4, 5}, 3), (std::vector<double>{1.5, 2, 3, 4, 4.5}));
  EXPECT_EQ(MovingAverage({1, 2, 3}, 1), (std::vector<double>{1, 2, 3}));
  const std::vector<double> im{0.5, 1.0, 1.5, 2.0}, edp{0, 10, 5, 40};
  EXPECT_EQ(CapacityAt(im, edp, 8).im, 1.0);
  EXPECT_FALSE(CapacityAt(im, edp, 8).censored);
  EXPECT_TRUE(CapacityAt(im, edp, 100).censored);
  EXPECT_FALSE(FitMoments({{false, 1.0}, {true, 2.0}}));
}

}  // namespace
}  // namespace vida::analysis
