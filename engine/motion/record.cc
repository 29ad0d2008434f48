#include "engine/motion/record.h"

#include <cmath>
#include <numbers>

#include "engine/common/check.h"

namespace vida::motion {

double PeakAbs(const std::vector<double>& v) {
  double m = 0.0;
  for (double x : v) m = std::max(m, std::abs(x));
  return m;
}

Record Scaled(const Record& r, double factor) {
  Record s = r;
  for (double& a : s.accel) a *= factor;
  return s;
}

Record Harmonic(double amplitude, double frequency_hz, double duration_s, double dt) {
  VIDA_CHECK(dt > 0 && duration_s > 0, "harmonic needs dt > 0 and duration > 0");
  Record r;
  r.name = "harmonic";
  r.description = "A sin(2 pi f t), A = " + std::to_string(amplitude) +
                  " m/s^2, f = " + std::to_string(frequency_hz) + " Hz";
  r.dt = dt;
  const auto n = static_cast<size_t>(std::llround(duration_s / dt)) + 1;
  r.accel.resize(n);
  const double w = 2.0 * std::numbers::pi * frequency_hz;
  for (size_t i = 0; i < n; ++i) r.accel[i] = amplitude * std::sin(w * dt * static_cast<double>(i));
  return r;
}

}  // namespace vida::motion
