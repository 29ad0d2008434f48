// Harmonic base excitation of the span with its bumper (PHYSICS.md par. 10): stroboscopic
// (Poincare) samples of the bumper node for bifurcation diagrams, and the largest Lyapunov
// exponent of a trajectory, from the variational equations with the saltation matrix at each
// event (Mueller 1995) and, independently, from two nearby trajectories renormalised every
// forcing period (Benettin et al. 1980).
//
// With several bumpers (model::ModelSpec::bumpers) the samples are those of the first
// bumper's node; every bumper acts on the trajectory (while tangents are carried, its events
// one at a time).
//
// The forcing a(t) = A sin(2 pi f t) is sampled N times per period and linear in between,
// which the exact integrator integrates without error. The sampled forcing is exactly
// periodic, so the stroboscopic map is well defined; its deviation from the sine is at most
// A (pi / N)^2 / 2 (7.5e-5 A for the default N = 256).
//
// Distances between states are measured in the energy norm of the free span's modes,
// ||(omega q, qdot)||: sqrt(2 x mechanical energy) of the difference.
//
// Thread-safety: free functions on immutable inputs; Sweep() runs points on several threads.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "engine/common/expected.h"
#include "engine/dynamics/exact_integrator.h"
#include "engine/dynamics/simulation.h"

namespace vida::chaos {

struct Harmonic {
  double amplitude = 1.0;        // m/s^2, amplitude of the ground acceleration
  double frequency = 4.45;       // Hz
  int samples_per_period = 256;  // N
};
Status Validate(const Harmonic& h);

// Advances a trajectory under the sampled sine, one sample step or one period at a time.
class HarmonicDriver {
 public:
  explicit HarmonicDriver(const Harmonic& h);
  double period() const { return period_; }
  int steps_per_period() const { return static_cast<int>(a_.size()); }
  double step() const { return h_; }
  // Step k (mod N) of a period: [k h, (k + 1) h]. False on an event cascade.
  bool Step(dynamics::ExactTrajectory& t, long k) const;
  // One whole period, starting at a period boundary.
  bool Period(dynamics::ExactTrajectory& t) const;

 private:
  std::vector<double> a_;  // a(k h), k = 0..N-1
  double h_ = 0, period_ = 0;
};

struct PoincareOptions {
  int transient_periods = 100;  // discarded
  int kept_periods = 100;       // sampled
};

struct PoincareResult {
  bool ok = true;
  std::string message;
  std::vector<double> disp, vel;  // bumper node at t = k T after the transient, m and m/s
  long n_imp = 0;                 // impacts during the kept periods
  int period = 0;                 // the orbit's period in forcing periods, 0 if not periodic
  double amplitude_disp = 0, amplitude_vel = 0;  // largest |disp|, |vel| over the kept periods
  dynamics::SimulationResult totals;             // energies and counts of the whole run
};

// From rest: the transient, then one sample per forcing period.
PoincareResult Stroboscopic(const dynamics::ExactIntegrator& integrator,
                            const dynamics::SimulationOptions& options, const Harmonic& h,
                            const PoincareOptions& po);

// The smallest p <= max_p with |d_{k+p} - d_k| <= tol_disp and |v_{k+p} - v_k| <= tol_vel for
// every k, or 0.
int OrbitPeriod(const std::vector<double>& disp, const std::vector<double>& vel, double tol_disp,
                double tol_vel, int max_p);

// Samples closer than this fraction of the motion's amplitude (the largest |displacement| and
// |velocity| of the node over the kept periods) are the same point of an orbit.
inline constexpr double kOrbitTolerance = 1e-5;

// Runs Stroboscopic for each excitation on `threads` threads (results in order).
std::vector<PoincareResult> Sweep(const dynamics::ExactIntegrator& integrator,
                                  const dynamics::SimulationOptions& options,
                                  const std::vector<Harmonic>& points, const PoincareOptions& po,
                                  int threads);

struct LyapunovOptions {
  int transient_periods = 200;  // before the measurement (the tangent aligns meanwhile)
  int periods = 1000;           // measured
  double twin_distance = 1e-8;  // the twin's distance, relative to the state's energy norm
  std::uint64_t seed = 1;       // direction of the initial tangent and twin offset
};

struct LyapunovResult {
  bool ok = true;
  std::string message;
  double lle_variational = 0;  // 1/s
  double lle_twin = 0;         // 1/s
  long n_imp = 0;              // impacts of the reference trajectory while measured
  // Convergence: running estimates after each measured period.
  std::vector<double> time, variational, twin;  // s (since the measurement began), 1/s, 1/s
  long postponed = 0;  // twin renormalisations delayed (a trajectory on a bumper)
};

LyapunovResult LargestLyapunov(const dynamics::ExactIntegrator& integrator,
                               const dynamics::SimulationOptions& options, const Harmonic& h,
                               const LyapunovOptions& lo);

}  // namespace vida::chaos
