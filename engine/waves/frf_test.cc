#include "engine/waves/frf.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "engine/testing/test_models.h"

namespace vida::waves {
namespace {

PipeCell Paper() { return testing::PaperCell(); }

TEST(Frf, FortySpansAreFortyDecibelsDownInTheGapsNotInThePassbands) {
  const PipeCell c = Paper();
  const auto e = RigidBandEdges(c, 85.0);  // gaps [0, e0], [e1, e2], [e3, e4], [e5, e6]
  ASSERT_EQ(e.size(), 7u);
  std::vector<double> gaps{0.5 * e[0], 0.5 * (e[1] + e[2]), 0.5 * (e[3] + e[4]),
                           0.5 * (e[5] + e[6])};
  // Light damping, so that what separates gaps from passbands is the periodicity (internal
  // damping grows with frequency and, over 40 spans, attenuates passbands too: next test).
  FrfOptions light;
  light.zeta = 1e-4;
  const auto g = Frf(c, gaps, light);
  for (size_t i = 0; i < g.size(); ++i) EXPECT_LT(g[i], -40.0) << "gap middle " << gaps[i] << " Hz";
  // In a passband the wave goes through: scan each passband, the transmission stays well above.
  for (auto [lo, hi] : {std::pair{e[0], e[1]}, std::pair{e[2], e[3]}, std::pair{e[4], e[5]}}) {
    std::vector<double> f;
    for (int k = 1; k < 20; ++k) f.push_back(lo + (hi - lo) * k / 20.0);
    const auto p = Frf(c, f, light);
    double best = -1e9;
    for (double v : p) best = std::max(best, v);
    EXPECT_GT(best, -20.0) << "passband [" << lo << ", " << hi << "]";
  }
}

TEST(Frf, DampingAttenuatesThePassbandsMoreAtHigherFrequency) {
  const PipeCell c = Paper();
  FrfOptions light, damped;
  light.zeta = 1e-4;
  damped.zeta = 0.02;
  const std::vector<double> f{8.0, 26.0, 55.0};  // one frequency per passband
  const auto a = Frf(c, f, light), b = Frf(c, f, damped);
  double prev = 0;
  for (size_t i = 0; i < f.size(); ++i) {
    const double loss = a[i] - b[i];
    EXPECT_GT(loss, 0.0) << f[i];
    EXPECT_GT(loss, prev) << f[i];
    prev = loss;
  }
}

TEST(Frf, RackSupportsTransmitInTheirNarrowPassband) {
  const PipeCell c = Paper();
  FrfOptions o;
  o.rigid = false;
  const auto inside = Frf(c, {4.435}, o), gap = Frf(c, {2.5}, o);
  EXPECT_GT(inside[0], gap[0] + 40.0);
}

}  // namespace
}  // namespace vida::waves
