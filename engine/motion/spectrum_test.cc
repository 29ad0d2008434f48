#include "engine/motion/spectrum.h"

#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>

#include "engine/motion/record.h"
#include "engine/motion/target_spectrum.h"
#include "engine/testing/brute_force.h"
#include "engine/testing/test_models.h"

namespace vida::motion {
namespace {

TEST(Spectrum, HarmonicInputMatchesClosedForm) {
  // u'' + 2 z w u' + w^2 u = -A sin(W t) from rest: steady state plus free transient.
  for (double period : {0.2, 0.5, 1.0}) {
    for (double forcing_hz : {0.7, 2.0, 5.0}) {
      const double a = 1.5, big_w = 2 * std::numbers::pi * forcing_hz;
      const double w = 2 * std::numbers::pi / period, z = 0.05;
      const double dt = std::min(period, 1 / forcing_hz) / 2000;
      const Record r = Harmonic(a, forcing_hz, 8.0, dt);
      const std::complex<double> h =
          -a / std::complex<double>(w * w - big_w * big_w, 2 * z * w * big_w);
      // u_p = Im(h e^{iWt}); homogeneous part cancels u_p(0), u_p'(0).
      const double up0 = h.imag(), vp0 = (h * std::complex<double>(0, big_w)).imag();
      const double sigma = z * w, wd = w * std::sqrt(1 - z * z);
      const double c1 = -up0, c2 = (-vp0 + sigma * c1) / wd;
      double peak = 0;
      for (size_t k = 1; k < r.accel.size(); ++k) {
        const double t = dt * static_cast<double>(k);
        const double u = (h * std::polar(1.0, big_w * t)).imag() +
                         std::exp(-sigma * t) * (c1 * std::cos(wd * t) + c2 * std::sin(wd * t));
        peak = std::max(peak, std::abs(u));
      }
      EXPECT_NEAR(PseudoSpectralAcceleration(r, period) / (w * w * peak), 1.0, 1e-5)
          << "T=" << period << " f=" << forcing_hz;
    }
  }
  // Steady state: a slowly ramped harmonic input leaves no free transient, so the peak is
  // the steady-state amplitude A / |w^2 - W^2 + 2 i z w W|.
  for (double period : {0.15, 0.3, 1.2}) {
    Record r = Harmonic(1.0, 1.0, 120.0, 0.001);
    for (size_t k = 0; k < r.accel.size(); ++k) {
      const double x = std::min(1.0, k * r.dt / 60.0);  // smooth (C1) ramp over 60 s
      r.accel[k] *= 0.5 * (1 - std::cos(std::numbers::pi * x));
    }
    const double w = 2 * std::numbers::pi / period, big_w = 2 * std::numbers::pi;
    const double amp =
        1.0 / std::abs(std::complex<double>(w * w - big_w * big_w, 2 * 0.05 * w * big_w));
    EXPECT_NEAR(PseudoSpectralAcceleration(r, period) / (w * w * amp), 1.0, 2e-3) << "T=" << period;
  }
}

TEST(Spectrum, MatchesBruteForceIntegration) {
  const Record r = testing::SyntheticRecord(10.0, 3);
  for (double period : {0.05, 0.23, 0.6, 2.0}) {
    const double nj = PseudoSpectralAcceleration(r, period);
    const double bf = testing::BruteForcePsa(r, period, 0.05, 40);
    EXPECT_NEAR(nj / bf, 1.0, 1e-8) << "T=" << period;
  }
}

TEST(Spectrum, ZeroPeriodIsPgaAndScalingHitsTarget) {
  const Record r = testing::SyntheticRecord(10.0, 4);
  EXPECT_DOUBLE_EQ(PseudoSpectralAcceleration(r, 0.0), PeakAbs(r.accel));
  const double f = ScaleFactorTo(r, 0.23, 1.3 * kStandardGravity);
  EXPECT_NEAR(PseudoSpectralAcceleration(Scaled(r, f), 0.23) / kStandardGravity, 1.3, 1e-12);
}

TEST(TargetSpectrum, NtcCornerValues) {
  NtcParameters p{0.551, 2.339, 0.547, 'A', 1, 0.05};
  auto ts = TargetSpectrum::Ntc(p);
  ASSERT_TRUE(ts);
  const double tc = 0.547, tb = tc / 3, td = 4 * 0.551 + 1.6;
  EXPECT_NEAR(ts->SaG(0.0), 0.551, 1e-12);               // ag S at T = 0
  EXPECT_NEAR(ts->SaG(tb), 0.551 * 2.339, 1e-12);        // plateau starts at TB
  EXPECT_NEAR(ts->SaG(tc - 1e-9), 0.551 * 2.339, 1e-9);  // and ends at TC
  EXPECT_NEAR(ts->SaG(td - 1e-12), 0.551 * 2.339 * tc / td, 1e-9);
  EXPECT_NEAR(ts->SaG(td + 1e-12), 0.551 * 2.339 * tc / td, 1e-9);  // continuous at TD
  EXPECT_NEAR(ts->SaG(2 * td), 0.551 * 2.339 * tc * td / (4 * td * td), 1e-12);
  // Soil C amplifies and lengthens the plateau.
  p.soil = 'C';
  auto c = TargetSpectrum::Ntc(p);
  ASSERT_TRUE(c);
  EXPECT_NEAR(c->SaG(0.0), 0.551 * std::clamp(1.70 - 0.60 * 2.339 * 0.551, 1.0, 1.5), 1e-12);
  p.soil = 'X';
  EXPECT_FALSE(TargetSpectrum::Ntc(p));
}

}  // namespace
}  // namespace vida::motion
