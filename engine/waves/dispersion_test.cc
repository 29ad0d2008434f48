#include "engine/waves/dispersion.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "engine/testing/test_models.h"

namespace vida::waves {
namespace {

PipeCell Paper() { return testing::PaperCell(); }

TEST(Dispersion, RigidBandEdgesArePinnedAndClampedSpanFrequencies) {
  const PipeCell c = Paper();
  const double base = std::sqrt(c.ej / c.rho_a) / (2 * std::numbers::pi * c.span * c.span);
  // Gaps [0, pp1], [cc1, pp2], [cc2, pp3], [cc3, pp4]: pp_n = (n pi)^2 base, cc_n = (b_n L)^2 base.
  const double cc[] = {4.730040744862704, 7.853204624095838, 10.995607838001671};
  std::vector<double> expect{std::pow(std::numbers::pi, 2) * base};
  for (int n = 0; n < 3; ++n) {
    expect.push_back(cc[n] * cc[n] * base);
    expect.push_back(std::pow((n + 2) * std::numbers::pi, 2) * base);
  }
  const auto edges = RigidBandEdges(c, 85.0);
  ASSERT_EQ(edges.size(), expect.size());
  for (size_t i = 0; i < edges.size(); ++i) EXPECT_NEAR(edges[i] / expect[i], 1.0, 1e-6) << i;
  // The paper's reading of its Fig. 7: [0-5.25], [11.94-21.01], [32.79-47.27], [64.30-84.03] Hz.
  const double paper[] = {5.25, 11.94, 21.01, 32.79, 47.27, 64.30, 84.03};
  for (size_t i = 0; i < 7; ++i) EXPECT_NEAR(edges[i] / paper[i], 1.0, 0.005) << i;
}

TEST(Dispersion, RigidPassbandsPropagateAndGapsAttenuate) {
  const PipeCell c = Paper();
  EXPECT_NEAR(RigidMu(c, 8.0).real(), 0.0, 1e-9);  // passband between 5.25 and 11.94 Hz
  EXPECT_GT(RigidMu(c, 15.0).real(), 0.1);         // bandgap
  const Complex m = RigidMu(c, 8.0);
  EXPECT_GE(m.imag(), 0.0);
  EXPECT_LE(m.imag(), std::numbers::pi);
}

TEST(Dispersion, FlexibleSupportsOpenANarrowPassbandNearTheRackFrequency) {
  const PipeCell c = Paper();
  const double f_rack = std::sqrt(c.k_support / c.m_support) / (2 * std::numbers::pi);
  EXPECT_NEAR(f_rack, 4.45, 0.01);
  const auto edges = FlexibleBandEdges(c, 6.0, 0.002);
  // A passband [a, b] opens inside the first rigid gap [0, 5.25], next to 4.45 Hz.
  bool found = false;
  for (size_t i = 0; i + 1 < edges.size(); ++i) {
    const double a = edges[i], b = edges[i + 1];
    const double mid = 0.5 * (a + b);
    if (RigidMu(c, mid).real() > 0 &&
        std::min(FlexibleMu(c, mid).first.real(), FlexibleMu(c, mid).second.real()) < 1e-6 &&
        b - a < 0.6 && std::abs(mid - f_rack) < 0.6)
      found = true;
  }
  EXPECT_TRUE(found) << "edges below 6 Hz: " << ::testing::PrintToString(edges);
}

TEST(Dispersion, DampingAttenuatesEverywhereAndMoreAtHigherFrequency) {
  const PipeCell c = Paper();
  for (Damping d : {Damping::kInternal, Damping::kExternal}) {
    double prev = 0;
    for (double f : {8.0, 25.0, 55.0}) {  // one frequency in each of three passbands
      const double re = RigidMu(c, f, d, 0.05).real();
      EXPECT_GT(re, 1e-4) << "f=" << f;
      if (d == Damping::kInternal) {
        EXPECT_GT(re, prev) << "f=" << f;
      }
      prev = re;
    }
    EXPECT_GT(FlexibleMu(c, 8.0, d, 0.05).first.real(), 1e-4);
  }
}

}  // namespace
}  // namespace vida::waves
