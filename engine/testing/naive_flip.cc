#include "engine/testing/naive_flip.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Dense>

namespace vida::testing {

NaiveFlips NaiveFlipCount(const model::Structure& s, const motion::Record& record, double gap,
                          double cor, double dt, double tail) {
  const Mat& m = s.mass();
  const Mat& k = s.stiffness();
  const Mat& c = s.damping();
  const Vec mr = m * s.influence();
  const Index n = m.rows();
  // Average acceleration: (4/dt^2 M + 2/dt C + K) x1 = f1 + M (4/dt^2 x0 + 4/dt v0 + a0)
  //                                                     + C (2/dt x0 + v0).
  const Eigen::LDLT<Mat> eff((4.0 / (dt * dt)) * m + (2.0 / dt) * c + k);
  const double end = motion::Duration(record) + tail;
  const auto ground = [&](double t) {
    const double u = t / record.dt;
    const auto i = static_cast<size_t>(u);
    if (i + 1 >= record.accel.size()) return 0.0;  // the tail
    const double w = u - static_cast<double>(i);
    return (1 - w) * record.accel[i] + w * record.accel[i + 1];
  };
  Vec x = Vec::Zero(n), v = Vec::Zero(n), a = Vec::Zero(n);
  NaiveFlips out;
  const auto steps = static_cast<long>(std::floor(end / dt + 1e-9));
  for (long i = 1; i <= steps; ++i) {
    const double t = static_cast<double>(i) * dt;
    const Vec f = -mr * ground(t);
    const Vec rhs = f + m * ((4.0 / (dt * dt)) * x + (4.0 / dt) * v + a) + c * ((2.0 / dt) * x + v);
    const Vec x1 = eff.solve(rhs);
    const Vec v1 = (2.0 / dt) * (x1 - x) - v;
    a = (4.0 / (dt * dt)) * (x1 - x) - (4.0 / dt) * v - a;
    x = x1;
    v = v1;
    for (Index g : s.bumper_dofs()) {
      if (std::abs(x(g)) < gap) continue;
      out.beyond_time += dt;
      if (x(g) * v(g) > 0) {
        v(g) = -cor * v(g);
        ++out.flips;
      }
    }
  }
  return out;
}

}  // namespace vida::testing
