#include "engine/chaos/chaos.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <memory>
#include <random>
#include <thread>

namespace vida::chaos {

namespace {

constexpr double kPi = 3.14159265358979323846;

double EnergyNorm(const Vec& omega, const Vec& dq, const Vec& dqd) {
  return std::sqrt(omega.cwiseProduct(dq).squaredNorm() + dqd.squaredNorm());
}

// A unit vector in the energy norm, uniform components from a standard engine (the same on
// every platform, unlike std::normal_distribution).
Vec RandomDirection(const Vec& omega, std::uint64_t seed) {
  const Index n = omega.size();
  std::mt19937_64 rng(seed);
  Vec d(2 * n);
  for (Index i = 0; i < 2 * n; ++i) d(i) = static_cast<double>(rng() >> 11) * 0x1.0p-53 * 2.0 - 1.0;
  d.head(n) = d.head(n).cwiseQuotient(omega);
  return d / EnergyNorm(omega, d.head(n), d.tail(n));
}

}  // namespace

Status Validate(const Harmonic& h) {
  if (!std::isfinite(h.amplitude) || h.amplitude < 0)
    return Error{"amplitude: must be >= 0 (m/s^2)"};
  if (!std::isfinite(h.frequency) || !(h.frequency > 0))
    return Error{"frequency: must be > 0 (Hz)"};
  if (h.samples_per_period < 8) return Error{"samples_per_period: must be >= 8"};
  return Status::Ok();
}

HarmonicDriver::HarmonicDriver(const Harmonic& h) {
  VIDA_CHECK(Validate(h).ok(), "invalid harmonic excitation");
  const int n = h.samples_per_period;
  period_ = 1.0 / h.frequency;
  h_ = period_ / n;
  a_.resize(static_cast<size_t>(n));
  for (int k = 0; k < n; ++k) a_[static_cast<size_t>(k)] = h.amplitude * std::sin(2 * kPi * k / n);
}

bool HarmonicDriver::Step(dynamics::ExactTrajectory& t, long k) const {
  const long n = static_cast<long>(a_.size());
  const size_t i = static_cast<size_t>(k % n), j = static_cast<size_t>((k + 1) % n);
  return t.Step(h_, a_[i], (a_[j] - a_[i]) / h_);
}

bool HarmonicDriver::Period(dynamics::ExactTrajectory& t) const {
  for (long k = 0; k < steps_per_period(); ++k)
    if (!Step(t, k)) return false;
  return true;
}

int OrbitPeriod(const std::vector<double>& disp, const std::vector<double>& vel, double tol_disp,
                double tol_vel, int max_p) {
  VIDA_CHECK(disp.size() == vel.size(), "sample vectors of different lengths");
  const size_t n = disp.size();
  if (n == 0) return 0;
  for (int p = 1; p <= max_p && static_cast<size_t>(p) < n; ++p) {
    bool same = true;
    for (size_t k = 0; k + static_cast<size_t>(p) < n && same; ++k)
      same =
          std::abs(disp[k + p] - disp[k]) <= tol_disp && std::abs(vel[k + p] - vel[k]) <= tol_vel;
    if (same) return p;
  }
  return n == 1 ? 1 : 0;
}

PoincareResult Stroboscopic(const dynamics::ExactIntegrator& integrator,
                            const dynamics::SimulationOptions& options, const Harmonic& h,
                            const PoincareOptions& po) {
  PoincareResult r;
  dynamics::ExactTrajectory traj(integrator, options);
  const HarmonicDriver drive(h);
  long n_before = 0;
  bool timed_out = false;
  for (int p = 0; p < po.transient_periods + po.kept_periods; ++p) {
    if (p == po.transient_periods) n_before = traj.totals().n_imp;
    if (dynamics::PastDeadline(options)) {  // once per forcing period: off the step path
      r.ok = false;
      timed_out = true;
      r.message = "stopped at its deadline in forcing period " + std::to_string(p);
      break;
    }
    bool ok = true;
    for (long k = 0; k < drive.steps_per_period() && ok; ++k) {
      ok = drive.Step(traj, k);
      if (p >= po.transient_periods) {
        r.amplitude_disp = std::max(r.amplitude_disp, std::abs(traj.displacement()));
        r.amplitude_vel = std::max(r.amplitude_vel, std::abs(traj.velocity()));
      }
    }
    if (!ok) {
      r.ok = false;
      r.message = "event cascade in forcing period " + std::to_string(p) + " (chatter without end)";
      break;
    }
    if (p >= po.transient_periods) {
      r.disp.push_back(traj.displacement());
      r.vel.push_back(traj.velocity());
    }
  }
  r.n_imp = traj.totals().n_imp - n_before;
  r.totals = traj.totals();
  r.totals.timed_out = timed_out;
  r.totals.duration = traj.time();
  r.totals.e_tot = r.totals.e_dam + r.totals.e_imp;
  r.totals.o1 = r.totals.e_tot > 0 ? r.totals.e_imp / r.totals.e_tot : 0.0;
  if (r.ok) {
    r.period = OrbitPeriod(r.disp, r.vel, kOrbitTolerance * std::max(r.amplitude_disp, 1e-300),
                           kOrbitTolerance * std::max(r.amplitude_vel, 1e-300),
                           static_cast<int>(r.disp.size() / 2));
  }
  return r;
}

std::vector<PoincareResult> Sweep(const dynamics::ExactIntegrator& integrator,
                                  const dynamics::SimulationOptions& options,
                                  const std::vector<Harmonic>& points, const PoincareOptions& po,
                                  int threads) {
  std::vector<PoincareResult> out(points.size());
  std::atomic<size_t> next{0};
  auto work = [&] {
    for (size_t i; (i = next.fetch_add(1)) < points.size();)
      out[i] = Stroboscopic(integrator, options, points[i], po);
  };
  const int n = std::max(1, std::min<int>(threads, static_cast<int>(points.size())));
  std::vector<std::thread> pool;
  for (int i = 1; i < n; ++i) pool.emplace_back(work);
  work();
  for (std::thread& t : pool) t.join();
  return out;
}

LyapunovResult LargestLyapunov(const dynamics::ExactIntegrator& integrator,
                               const dynamics::SimulationOptions& options, const Harmonic& h,
                               const LyapunovOptions& lo) {
  LyapunovResult r;
  const HarmonicDriver drive(h);
  const Vec omega = integrator.FreeOmega();
  const Index n = omega.size();
  const long steps = drive.steps_per_period();
  const double dt = drive.step();
  auto norm = [&](const Vec& a, const Vec& b) { return EnergyNorm(omega, a, b); };

  dynamics::ExactTrajectory ref(integrator, options), twin(integrator, options);
  ref.SetTangent(RandomDirection(omega, lo.seed));
  Vec twin_dir = RandomDirection(omega, lo.seed + 0x9e3779b97f4a7c15ULL);
  bool twin_on = false;
  double d0 = 0;       // the twin's distance when last placed
  long placed_at = 0;  // the step after which it was placed

  // Puts the twin at d0 = twin_distance * |ref| from the reference along twin_dir, when the
  // reference is in free flight and the new state lies inside the gap.
  Vec q, qd, tq, tqd;
  auto place_twin = [&]() {
    if (ref.in_contact()) return false;
    ref.GetState(&q, &qd);
    const double d = std::max(lo.twin_distance * norm(q, qd), 1e-300);
    const Vec nq = q + d * twin_dir.head(n), nqd = qd + d * twin_dir.tail(n);
    if (!(std::abs(integrator.BumperDisplacement(nq)) < options.gap)) return false;
    twin.SetState(nq, nqd);
    d0 = d;
    return true;
  };

  const long measure_from = static_cast<long>(lo.transient_periods) * steps;
  const long total = measure_from + static_cast<long>(lo.periods) * steps;
  double sum_var = 0, sum_twin = 0, twin_time = 0;
  long n_imp0 = 0;
  for (long k = 0; k < total; ++k) {
    if (k == measure_from) n_imp0 = ref.totals().n_imp;
    if (!drive.Step(ref, k) || (twin_on && !drive.Step(twin, k))) {
      r.ok = false;
      r.message =
          "event cascade in forcing period " + std::to_string(k / steps) + " (chatter without end)";
      return r;
    }
    const long done = k + 1;
    const bool boundary = done % steps == 0;
    if (boundary) {  // the tangent: renormalised every period, its growth summed once measured
      Mat t = ref.Tangent();
      const double g = norm(t.col(0).head(n), t.col(0).tail(n));
      if (done > measure_from) sum_var += std::log(g);
      ref.SetTangent(t / g);
    }
    // The twin: placed once the reference has left rest; renormalised every period, or at the
    // first step after that when a trajectory is on a bumper.
    if (!twin_on) {
      if (boundary && ref.totals().e_in != 0 && place_twin()) {
        twin_on = true;
        placed_at = done;
      }
    } else if (done - placed_at >= steps) {
      bool moved = false;
      if (!twin.in_contact() && !ref.in_contact()) {
        twin.GetState(&tq, &tqd);
        ref.GetState(&q, &qd);
        const double d = norm(tq - q, tqd - qd);
        if (d > 0) {
          const Vec keep = twin_dir;
          twin_dir.head(n) = (tq - q) / d;
          twin_dir.tail(n) = (tqd - qd) / d;
          const long since = placed_at;
          const double d_prev = d0;
          if (place_twin()) {
            moved = true;
            if (since >= measure_from) {
              sum_twin += std::log(d / d_prev);
              twin_time += static_cast<double>(done - since) * dt;
            }
            placed_at = done;
          } else {
            twin_dir = keep;
          }
        }
      }
      if (!moved && done - placed_at == steps) ++r.postponed;
    }
    if (boundary && done > measure_from) {
      const double time = static_cast<double>(done - measure_from) * dt;
      r.time.push_back(time);
      r.variational.push_back(sum_var / time);
      r.twin.push_back(twin_time > 0 ? sum_twin / twin_time
                                     : std::numeric_limits<double>::quiet_NaN());
    }
  }
  r.n_imp = ref.totals().n_imp - n_imp0;
  const double measured = static_cast<double>(total - measure_from) * dt;
  r.lle_variational = measured > 0 ? sum_var / measured : 0.0;
  r.lle_twin = twin_time > 0 ? sum_twin / twin_time : std::numeric_limits<double>::quiet_NaN();
  if (!(twin_time > 0)) {
    r.ok = false;
    r.message = "the twin trajectory was never renormalised while measured (too few periods?)";
  }
  return r;
}

}  // namespace vida::chaos
