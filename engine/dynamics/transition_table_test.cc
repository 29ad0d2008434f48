#include "engine/dynamics/transition_table.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <unsupported/Eigen/MatrixFunctions>

namespace vida::dynamics {
namespace {

// The table equals the closed forms (Oscillator::At, AtWithIntegrals) to a few units in the
// last place of each entry's scale, at the nodes, between them and at the ends, for lightly
// damped, near-critical and strongly over-damped modes like the rack span's (omega up to
// 1.1e4 rad/s, zeta up to 3.5, h = 5 ms). Near critical damping the closed-form integrals lose
// digits (1 / wd^2 amplifies their rounding: 1e-8 relative at t = 1e-5 s), so there the
// reference is Van Loan's block matrix exponential (itself accurate to ~1e-13 of the scale
// there: the tolerance of the integrals is 1e-12).
struct Mode {
  double omega, zeta;
  bool near_critical = false;
};

// The integrals by Van Loan's method: exp([A I; 0 0] t) holds int_0^t T, and
// exp([-A^T Q; 0 A] t) = [F11 F12; 0 T] gives int_0^t T^T Q T = T^T F12 (Q = e2 e2^T).
Transition VanLoan(const Oscillator& o, double t) {
  Eigen::Matrix2d a;
  a << 0, 1, -o.omega() * o.omega(), -2 * o.sigma();
  Eigen::Matrix4d m = Eigen::Matrix4d::Zero();
  m.topLeftCorner<2, 2>() = a;
  m.topRightCorner<2, 2>() = Eigen::Matrix2d::Identity();
  const Eigen::Matrix4d ej = (m * t).exp();
  Eigen::Matrix4d c = Eigen::Matrix4d::Zero();
  c.topLeftCorner<2, 2>() = -a.transpose();
  c(1, 3) = 1.0;  // Q = e2 e2^T
  c.bottomRightCorner<2, 2>() = a;
  const Eigen::Matrix4d ec = (c * t).exp();
  const Eigen::Matrix2d g = ec.bottomRightCorner<2, 2>().transpose() * ec.topRightCorner<2, 2>();
  Transition r = o.At(t);
  r.j1 = ej(0, 2);
  r.j2 = ej(0, 3);
  r.g11 = g(0, 0);
  r.g12 = g(0, 1);
  r.g22 = g(1, 1);
  return r;
}

class TransitionTableTest : public ::testing::TestWithParam<Mode> {};

TEST_P(TransitionTableTest, EqualsTheClosedForms) {
  const Mode m = GetParam();
  const Oscillator o(m.omega, m.zeta);
  const double h = 0.005;
  const TransitionTable tab(o, h);
  ASSERT_TRUE(tab.tabulated());
  double worst_table = 0, worst_closed = 0;
  for (int k = 0; k <= 997; ++k) {
    const double t = h * k / 997.0;
    const Transition a = m.near_critical ? VanLoan(o, t) : o.AtWithIntegrals(t);
    const Transition b = tab.AtWithIntegrals(t);
    const Transition c = tab.At(t);
    // Scales: the transition's entries at their units (t12 s, t21 1/s), the integrals likewise.
    const double ts = std::max({std::abs(a.t11), std::abs(a.t22), std::abs(a.t12) * m.omega,
                                std::abs(a.t21) / m.omega, 1e-300});
    const auto rel = [&](double x, double y, double scale) { return std::abs(x - y) / scale; };
    EXPECT_LT(rel(b.t11, a.t11, ts), 1e-14) << "t = " << t;
    EXPECT_LT(rel(b.t12, a.t12, ts / m.omega), 1e-14) << "t = " << t;
    EXPECT_LT(rel(b.t21, a.t21, ts * m.omega), 1e-14) << "t = " << t;
    EXPECT_LT(rel(b.t22, a.t22, ts), 1e-14) << "t = " << t;
    EXPECT_EQ(c.t11, b.t11);
    EXPECT_EQ(c.t12, b.t12);
    EXPECT_EQ(c.t21, b.t21);
    EXPECT_EQ(c.t22, b.t22);
    if (t == 0) continue;
    // Near critical damping: the table's error against Van Loan, and the closed forms' (whose
    // values at the nodes the table starts from).
    const Transition f = o.AtWithIntegrals(t);
    const double js = std::max(std::abs(a.j1), std::abs(a.j2) * m.omega);
    const double w2 = m.omega * m.omega;
    const double gs = std::max({std::abs(a.g11) / w2, std::abs(a.g12) / m.omega, std::abs(a.g22)});
    const double scales[5] = {js, js / m.omega, gs * w2, gs * m.omega, gs};
    const double tab[5] = {b.j1, b.j2, b.g11, b.g12, b.g22};
    const double ref[5] = {a.j1, a.j2, a.g11, a.g12, a.g22};
    const double closed[5] = {f.j1, f.j2, f.g11, f.g12, f.g22};
    for (int j = 0; j < 5; ++j) {
      const double e = std::abs(tab[j] - ref[j]) / scales[j];
      if (!m.near_critical) {
        EXPECT_LT(e, 1e-14) << "integral " << j << " t = " << t;
      } else {
        worst_table = std::max(worst_table, e);
        worst_closed = std::max(worst_closed, std::abs(closed[j] - ref[j]) / scales[j]);
      }
    }
  }
  // Near critical the table is as accurate as the closed forms it starts from.
  if (m.near_critical) EXPECT_LE(worst_table, 2.0 * worst_closed + 1e-14);
}

INSTANTIATE_TEST_SUITE_P(Regimes, TransitionTableTest,
                         ::testing::Values(Mode{27.37, 0.02}, Mode{297.2, 0.0985},
                                           Mode{2914, 0.956}, Mode{1000, 0.99995, true},
                                           Mode{1000, 1.00005, true}, Mode{3721, 1.22},
                                           Mode{1.073e4, 3.52}));

TEST(TransitionTable, TooManyNodesIsNotTabulated) {
  // rho h = 1e6 * 1 s would need 2e6 nodes: the closed forms are used instead.
  const TransitionTable tab(Oscillator(1e6, 0.05), 1.0);
  EXPECT_FALSE(tab.tabulated());
}

}  // namespace
}  // namespace vida::dynamics
