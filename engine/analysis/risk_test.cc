#include "engine/analysis/risk.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace vida::analysis {
namespace {

// A power-law hazard lambda = k0 x^-k sampled at a few points: log-log interpolation and the
// end segments' extension reproduce it everywhere, so the risk has the closed form
// k0 X_m^-k exp(k^2 beta^2 / 2) (Cornell et al. 2002).
HazardCurve PowerLaw(double k0, double k, const std::vector<double>& sa) {
  std::vector<double> rate;
  for (double x : sa) rate.push_back(k0 * std::pow(x, -k));
  return HazardCurve::Make(sa, rate).value();
}

TEST(Risk, PowerLawHazardGivesTheClosedForm) {
  const double k0 = 1e-4, k = 2.7;
  const HazardCurve h = PowerLaw(k0, k, {0.05, 0.2, 0.6, 1.5, 4.0});
  for (double median : {0.3, 1.0, 2.5, 6.0})
    for (double beta : {0.1, 0.3, 0.6}) {
      const double expected = k0 * std::pow(median, -k) * std::exp(0.5 * k * k * beta * beta);
      EXPECT_NEAR(ExceedanceRate(h, median, beta) / expected, 1.0, 1e-12)
          << "X_m " << median << " beta " << beta;
    }
  // beta = 0: every capacity is X_m, the rate is the hazard's there.
  EXPECT_NEAR(ExceedanceRate(h, 1.0, 0.0) / k0, 1.0, 1e-12);
}

// A curve whose slope changes: the closed form per segment against a fine quadrature of
// E[lambda(X)] over ln X (Simpson, 200,001 points over +-12 beta).
TEST(Risk, PiecewiseHazardMatchesAQuadrature) {
  const HazardCurve h =
      HazardCurve::Make({0.1, 0.3, 0.8, 2.0, 5.0}, {2e-2, 2e-3, 1e-4, 4e-6, 1e-7}).value();
  for (double median : {0.2, 0.9, 3.0})
    for (double beta : {0.15, 0.4}) {
      const int n = 200000;
      const double mu = std::log(median), lo = mu - 12 * beta, du = 24 * beta / n;
      double sum = 0;
      for (int i = 0; i <= n; ++i) {
        const double u = lo + i * du;
        const double z = (u - mu) / beta;
        const double f =
            h.RateAt(std::exp(u)) * std::exp(-0.5 * z * z) / (beta * std::sqrt(2 * M_PI));
        sum += f * (i == 0 || i == n ? 1 : i % 2 ? 4 : 2);
      }
      const double quadrature = sum * du / 3;
      EXPECT_NEAR(ExceedanceRate(h, median, beta) / quadrature, 1.0, 1e-7)
          << "X_m " << median << " beta " << beta;
    }
}

TEST(Risk, RateAtInterpolatesLogLogAndExtendsTheEnds) {
  const HazardCurve h = HazardCurve::Make({0.1, 1.0}, {1e-2, 1e-4}).value();
  EXPECT_NEAR(h.RateAt(0.1), 1e-2, 1e-16);
  EXPECT_NEAR(h.RateAt(std::sqrt(0.1)), 1e-3, 1e-15);  // half-way in logs
  EXPECT_NEAR(h.RateAt(10.0), 1e-6, 1e-19);            // the slope -2 continued
  EXPECT_NEAR(h.RateAt(0.01), 1.0, 1e-13);
}

TEST(Risk, BadCurvesAreRefusedNamingThePoint) {
  auto bad = [](std::vector<double> sa, std::vector<double> rate) {
    auto h = HazardCurve::Make(std::move(sa), std::move(rate));
    return h ? std::string("accepted") : h.error();
  };
  EXPECT_EQ(bad({0.1, 0.2, 0.3}, {1e-2, 2e-2, 1e-3}),
            "hazard curve: point 2: the annual rate must fall as Sa rises (a rate of exceedance)");
  EXPECT_EQ(bad({0.1, 0.1}, {1e-2, 1e-3}),
            "hazard curve: point 2: Sa must rise from point to point (repeated)");
  EXPECT_EQ(bad({0.2, 0.1}, {1e-2, 1e-3}),
            "hazard curve: point 2: Sa must rise from point to point (unsorted)");
  EXPECT_EQ(bad({0.1, 0.2}, {1e-2, 0}),
            "hazard curve: point 2: the annual rate must be a finite number > 0");
  EXPECT_EQ(bad({0.1, NAN}, {1e-2, 1e-3}), "hazard curve: point 2: Sa must be a finite number > 0");
  EXPECT_EQ(bad({-0.1, 0.2}, {1e-2, 1e-3}),
            "hazard curve: point 1: Sa must be a finite number > 0");
  EXPECT_EQ(bad({0.1}, {1e-2}), "hazard curve: needs at least 2 points");
}

TEST(Risk, ProbabilityInFiftyYears) {
  EXPECT_NEAR(ProbabilityInYears(1.0 / 475, 50), 0.1, 0.0005);  // the 10 % in 50 years event
  EXPECT_NEAR(ProbabilityInYears(1e-12, 50), 5e-11 - 1.25e-21, 1e-26);  // no cancellation
  EXPECT_DOUBLE_EQ(ReturnPeriod(0.002), 500);
}

}  // namespace
}  // namespace vida::analysis
