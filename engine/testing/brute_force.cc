#include "engine/testing/brute_force.h"

#include <cmath>
#include <numbers>

namespace vida::testing {

double BruteForcePsa(const motion::Record& r, double period, double zeta, int sub) {
  const double w = 2 * std::numbers::pi / period, h = r.dt / sub;
  double u = 0, v = 0, peak = 0;
  for (size_t k = 0; k + 1 < r.accel.size(); ++k) {
    const double a0 = r.accel[k], da = r.accel[k + 1] - r.accel[k];
    auto f = [&](double s, double uu, double vv, double& du, double& dv) {
      du = vv;
      dv = -(a0 + s * da) - 2 * zeta * w * vv - w * w * uu;
    };
    for (int j = 0; j < sub; ++j) {
      const double s0 = static_cast<double>(j) / sub, s1 = (j + 0.5) / sub, s2 = (j + 1.0) / sub;
      double k1u, k1v, k2u, k2v, k3u, k3v, k4u, k4v;
      f(s0, u, v, k1u, k1v);
      f(s1, u + 0.5 * h * k1u, v + 0.5 * h * k1v, k2u, k2v);
      f(s1, u + 0.5 * h * k2u, v + 0.5 * h * k2v, k3u, k3v);
      f(s2, u + h * k3u, v + h * k3v, k4u, k4v);
      u += h / 6 * (k1u + 2 * k2u + 2 * k3u + k4u);
      v += h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
    }
    peak = std::max(peak, std::abs(u));
  }
  return w * w * peak;
}

}  // namespace vida::testing
