#include "engine/dynamics/oscillator.h"

#include <gtest/gtest.h>

#include <cmath>
#include <unsupported/Eigen/MatrixFunctions>

namespace vida::dynamics {
namespace {

// Reference: matrix exponential of the 2x2 first-order system, and Simpson quadrature.
Eigen::Matrix2d Expm(double w, double zeta, double t) {
  Eigen::Matrix2d a;
  a << 0, 1, -w * w, -2 * zeta * w;
  return (a * t).exp();
}

class OscillatorTest : public ::testing::TestWithParam<double> {};

TEST_P(OscillatorTest, TransitionEqualsMatrixExponential) {
  const double w = 30.0, zeta = GetParam();
  const Oscillator o(w, zeta);
  for (double t : {1e-9, 1e-5, 0.003, 0.05, 0.7}) {
    const Transition tr = o.At(t);
    const Eigen::Matrix2d e = Expm(w, o.zeta(), t);
    const double scale = e.cwiseAbs().maxCoeff();
    EXPECT_NEAR(tr.t11, e(0, 0), 1e-12 * scale) << "t=" << t;
    EXPECT_NEAR(tr.t12, e(0, 1), 1e-12 * scale / w) << "t=" << t;
    EXPECT_NEAR(tr.t21, e(1, 0), 1e-12 * scale * w) << "t=" << t;
    EXPECT_NEAR(tr.t22, e(1, 1), 1e-12 * scale) << "t=" << t;
  }
}

TEST_P(OscillatorTest, IntegralsEqualQuadrature) {
  const double w = 30.0, zeta = GetParam();
  const Oscillator o(w, zeta);
  for (double t : {1e-4, 0.005, 0.3}) {
    const Transition tr = o.AtWithIntegrals(t);
    const int n = 20000;
    double j1 = 0, j2 = 0, g11 = 0, g12 = 0, g22 = 0;
    for (int i = 0; i <= n; ++i) {
      const double wt = (i == 0 || i == n) ? 1 : (i % 2 ? 4 : 2);
      const Transition x = o.At(t * i / n);
      j1 += wt * x.t11;
      j2 += wt * x.t12;
      g11 += wt * x.t21 * x.t21;
      g12 += wt * x.t21 * x.t22;
      g22 += wt * x.t22 * x.t22;
    }
    const double h = t / n / 3;
    EXPECT_NEAR(tr.j1, j1 * h, 1e-9 * t);
    EXPECT_NEAR(tr.j2, j2 * h, 1e-9 * t / w);
    EXPECT_NEAR(tr.g11, g11 * h, 1e-9 * t * w * w * w * w);
    EXPECT_NEAR(tr.g12, g12 * h, 1e-9 * t * w * w);
    EXPECT_NEAR(tr.g22, g22 * h, 1e-9 * t);
  }
}

TEST_P(OscillatorTest, DerivativeBoundHolds) {
  const double w = 30.0, zeta = GetParam();
  const Oscillator o(w, zeta);
  const double u0 = 0.3, v0 = -7.0;
  for (int k = 0; k <= 4; ++k) {
    const double b = o.DerivativeBound(u0, v0, k, 0.01);
    for (double t = 0.011; t < 0.5; t += 0.001) {
      const Transition tr = o.At(t);
      // Higher derivatives from the ODE, in extended precision (the recursion cancels).
      long double d[5] = {tr.t11 * u0 + tr.t12 * v0, tr.t21 * u0 + tr.t22 * v0, 0, 0, 0};
      for (int j = 2; j <= 4; ++j) d[j] = -2.0L * o.sigma() * d[j - 1] - 1.0L * w * w * d[j - 2];
      EXPECT_LE(std::abs(static_cast<double>(d[k])), b * (1 + 1e-6)) << "k=" << k << " t=" << t;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Regimes, OscillatorTest,
                         ::testing::Values(0.0, 0.02, 0.5, 0.99999, 1.0, 1.00001, 1.5, 40.0));

}  // namespace
}  // namespace vida::dynamics
