#include "engine/motion/spectrum.h"

#include <cmath>
#include <numbers>

#include "engine/common/check.h"
#include "engine/dynamics/oscillator.h"
#include "engine/motion/record.h"

namespace vida::motion {

double PseudoSpectralAcceleration(const Record& rec, double period, double zeta) {
  VIDA_CHECK(period >= 0 && rec.dt > 0, "spectrum needs period >= 0 and dt > 0");
  if (period == 0.0) return PeakAbs(rec.accel);
  const double w = 2.0 * std::numbers::pi / period;
  const dynamics::Oscillator osc(w, zeta);
  const dynamics::Transition tr = osc.At(rec.dt);
  const std::vector<double>& a = rec.accel;
  double u = 0.0, v = 0.0, peak = 0.0;
  for (size_t k = 0; k + 1 < a.size(); ++k) {
    // u'' + 2 zeta w u' + w^2 u = -a(t), a linear over the step.
    const auto s = dynamics::MakeSegment(osc, u, v, -a[k], -(a[k + 1] - a[k]) / rec.dt);
    u = tr.t11 * s.u0 + tr.t12 * s.v0 + s.c0 + s.c1 * rec.dt;
    v = tr.t21 * s.u0 + tr.t22 * s.v0 + s.c1;
    peak = std::max(peak, std::abs(u));
  }
  return w * w * peak;
}

std::vector<double> ResponseSpectrum(const Record& rec, const std::vector<double>& periods,
                                     double zeta) {
  std::vector<double> sa;
  sa.reserve(periods.size());
  for (double t : periods) sa.push_back(PseudoSpectralAcceleration(rec, t, zeta));
  return sa;
}

double ScaleFactorTo(const Record& rec, double period, double target, double zeta) {
  const double sa = PseudoSpectralAcceleration(rec, period, zeta);
  VIDA_CHECK(sa > 0, "record has zero spectral acceleration");
  return target / sa;
}

}  // namespace vida::motion
