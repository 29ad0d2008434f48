#include "engine/motion/synthetic.h"

#include <cmath>
#include <complex>
#include <numbers>
#include <random>

#include "engine/common/check.h"
#include "engine/motion/spectrum.h"

namespace vida::motion {

namespace {

double Envelope(double t, const SyntheticOptions& o) {
  const double t1 = o.rise_fraction * o.duration;
  const double t2 = t1 + o.strong_fraction * o.duration;
  if (t < t1) return (t / t1) * (t / t1);
  if (t <= t2) return 1.0;
  const double c = -std::log(o.end_level) / std::max(o.duration - t2, 1e-9);
  return std::exp(-c * (t - t2));
}

}  // namespace

std::string SyntheticName(std::uint64_t seed) { return "synthetic-" + std::to_string(seed); }

SyntheticResult GenerateSynthetic(const TargetSpectrum& target, const SyntheticOptions& o) {
  VIDA_CHECK(o.duration > 0 && o.dt > 0 && o.components > 0, "bad synthetic options");
  const double pi = std::numbers::pi;
  const auto n = static_cast<size_t>(std::llround(o.duration / o.dt)) + 1;
  const int k = o.components;

  std::mt19937_64 rng(o.seed);
  std::vector<double> freq(k), phase(k), amp(k);
  const double df = (o.f_max_hz - o.f_min_hz) / std::max(k - 1, 1);
  for (int i = 0; i < k; ++i) {
    freq[i] = o.f_min_hz + df * i;
    phase[i] = 2.0 * pi * (static_cast<double>(rng() >> 11) * 0x1.0p-53);
    // Start from the target itself; the iteration fixes the level.
    amp[i] = target.SaG(1.0 / freq[i]) * kStandardGravity * std::sqrt(df) * 0.1;
  }
  std::vector<double> env(n);
  for (size_t j = 0; j < n; ++j) env[j] = Envelope(o.dt * static_cast<double>(j), o);

  // Matching periods, log-spaced.
  const int np = 40;
  std::vector<double> periods(np), target_sa(np);
  for (int i = 0; i < np; ++i) {
    periods[i] = o.t_min * std::pow(o.t_max / o.t_min, static_cast<double>(i) / (np - 1));
    target_sa[i] = target.SaG(periods[i]) * kStandardGravity;
  }

  Record rec;
  rec.dt = o.dt;
  rec.name = SyntheticName(o.seed);
  rec.description =
      "synthetic, spectrum-compatible with " + target.label() + ", seed " + std::to_string(o.seed);
  SyntheticResult out;
  for (int it = 0; it <= o.iterations; ++it) {
    rec.accel.assign(n, 0.0);
    for (int i = 0; i < k; ++i) {
      // sin(w t + phi) by complex rotation, exact to ~1e-13 over the record.
      const std::complex<double> step = std::polar(1.0, 2.0 * pi * freq[i] * o.dt);
      std::complex<double> z = std::polar(1.0, phase[i]);
      for (size_t j = 0; j < n; ++j) {
        rec.accel[j] += amp[i] * z.imag();
        z *= step;
      }
    }
    for (size_t j = 0; j < n; ++j) rec.accel[j] *= env[j];
    const std::vector<double> sa = ResponseSpectrum(rec, periods);
    double worst = 0, sum = 0;
    std::vector<double> ratio(np);
    for (int i = 0; i < np; ++i) {
      ratio[i] = target_sa[i] / sa[i];
      worst = std::max(worst, std::abs(1.0 / ratio[i] - 1.0));
      sum += std::abs(1.0 / ratio[i] - 1.0);
    }
    out.max_misfit = worst;
    out.mean_misfit = sum / np;
    if (it == o.iterations) break;
    // Correct every component by the spectral ratio at its period (log interpolation).
    for (int i = 0; i < k; ++i) {
      const double t = 1.0 / freq[i];
      double r;
      if (t <= periods.front()) {
        r = ratio.front();
      } else if (t >= periods.back()) {
        r = ratio.back();
      } else {
        const double x = std::log(t / o.t_min) / std::log(o.t_max / o.t_min) * (np - 1);
        const int lo = std::min(static_cast<int>(x), np - 2);
        const double w = x - lo;
        r = std::exp((1 - w) * std::log(ratio[lo]) + w * std::log(ratio[lo + 1]));
      }
      amp[i] *= r;
    }
  }
  out.record = std::move(rec);
  return out;
}

}  // namespace vida::motion
