// The exact integrator's modal step: one segment of every mode of a mode set under the ground
// acceleration a0 + slope t, integrated exactly (Nigam & Jennings 1969; oscillator.h), with
// the segment's input and damping energies (PHYSICS.md par. 6).
//
// A segment is set up (BeginSegment: the particular solution c0 + c1 t, the homogeneous
// initial values (u0, v0) and the forcing p0 + p1 t of each mode, MakeSegment's expressions)
// and advanced to a time t (AdvanceMode: the state at t and the energy terms, from T(t) and
// its integrals). Most segments are a whole record step, for which T(h) is known per set
// (StepArrays) and both happen in one pass (SteadyStep), which also gives what event location
// reads of the step (the end displacements, the bounds of |g''|). BeginSegment and SteadyStep have
// two paths, chosen at compile time:
//   ModalPath::kPackets  every mode pair in one SSE2 packet (Eigen::internal), the production
//                        path (GCC does not vectorise the plain loops: docs/performance.md);
//   ModalPath::kScalar   the plain per-mode loop, the reference the packets are tested
//                        against (modal_step_test.cc, exact_scalar_test.cc).
// Both do the same IEEE operations in the same order on each mode (no FMA contraction in this
// build), so they give the same bits.
//
// Thread-safety: free functions over caller-owned arrays.
#pragma once

#include <cstddef>
#include <vector>

#include "engine/dynamics/mode_sets.h"
#include "engine/dynamics/oscillator.h"

namespace vida::dynamics {

enum class ModalPath { kPackets, kScalar };

// The most bumpers of a span (model::kMaxBumpers), each with its probe.
inline constexpr size_t kMaxProbes = 6;

// The transitions T(h) of every mode of one set over the record step h, with their
// integrals, and the coefficients of the steady step (SteadyStep).
struct StepArrays {
  std::vector<Transition> tr;
  // SteadyStep's coefficients of modes 2k and 2k + 1 (one SSE2 packet per field; the second
  // lane 0 after an odd last mode), all in one block so that the pass reads them from one
  // pointer. The energy terms of AdvanceMode at t = h are linear and quadratic forms of the
  // segment's (u0, v0) and of c1 = kappa slope (kappa = ng / w^2), per mode (ng = -gamma,
  // ts = 2 sigma, qh = t11 u0 + t12 v0):
  //   de_in  = a0 ng (q1 - q) + slope (in_u u0 + in_v v0) + slope^2 in_c,
  //            in_u = ng int_0^h s T21, in_v = ng int_0^h s T22, in_c = ng kappa h^2 / 2
  //            (h q1 - int_0^h q = int_0^h s qd(s) ds, by parts);
  //   de_dam = u0 (dam_uu u0 + dam_uv v0) + dam_vv v0^2 + slope dam_c1 (qh - u0) +
  //            slope^2 dam_c2, dam_uu = ts g11, dam_uv = 2 ts g12, dam_vv = ts g22,
  //            dam_c1 = 2 ts kappa, dam_c2 = ts kappa^2 h.
  // in_c and dam_c2 are summed over the set's modes (in_c_sum, dam_c2_sum).
  // bound_*: Oscillator::SecondDerivativeCoefficients. peak_*: the set's LinearPeak::bound_coef
  // of the stress and the support force. wq, awq: per bumper its probe's w_q and |w_q| (zero off
  // ProbeWeights::modes).
  struct alignas(16) Pair {
    double ng[2], iw2[2], ts[2], t11[2], t12[2], t21[2], t22[2];
    double in_u[2], in_v[2];
    double dam_uu[2], dam_uv[2], dam_vv[2], dam_c1[2];
    double bound_a1[2], bound_b1[2], bound_a2[2], bound_b2[2];
    double peak_stress[2], peak_support[2];
    double wq[kMaxProbes][2], awq[kMaxProbes][2];
  };
  std::vector<Pair, Eigen::aligned_allocator<Pair>> pairs;
  double in_c_sum = 0, dam_c2_sum = 0;
  bool empty() const { return tr.empty(); }
  void Clear() { tr.clear(); }
  // T(h) and its integrals for each mode of `set` (Oscillator::AtWithIntegrals).
  void Fill(const ModeSet& set, double h);
};

// The current segment, per mode (ModalSegment as arrays): particular solution c0 + c1 t,
// homogeneous initial values (u0, v0), modal forcing p0 + p1 t. Sized to the free span's mode
// count (the most of any set).
struct SegmentArrays {
  explicit SegmentArrays(size_t modes = 0);
  ModeDoubles c0, c1, u0, v0, p0, p1;
};

// Sets up the segment of every mode of `set` from the state (q, qd) under a0 + slope t:
// p0 = -gamma a0, unless `p0_given` (the caller wrote p0 = -gamma a0 - the held nodes' load);
// p1 = -gamma slope; then MakeSegment's c0, c1, u0, v0.
template <ModalPath kPath = ModalPath::kPackets>
void BeginSegment(const ModeSet& set, bool p0_given, double a0, double slope, const double* q,
                  const double* qd, SegmentArrays& seg);

// One mode over [0, t] of its segment (u0, v0, c0, c1) under a0 + slope tau, from T(t) and
// its integrals: the new state (q, qd) in place and the energy terms (J)
//   de_in = -gamma int_0^t qd (a0 + slope tau) dtau  (int tau qd = t q(t) - int q),
//   de_dam = 2 sigma int_0^t qd^2.
// neg_gamma = -gamma, two_sigma = 2 sigma of the mode.
inline void AdvanceMode(const Transition& tr, double u0, double v0, double c0, double c1, double t,
                        double a0, double slope, double neg_gamma, double two_sigma, double& q,
                        double& qd, double& de_in, double& de_dam) {
  const double qh = tr.t11 * u0 + tr.t12 * v0;
  const double vh = tr.t21 * u0 + tr.t22 * v0;
  const double q1 = qh + c0 + c1 * t;
  const double int_q = tr.j1 * u0 + tr.j2 * v0 + c0 * t + 0.5 * c1 * t * t;
  const double int_qd2 =
      tr.g11 * u0 * u0 + 2 * tr.g12 * u0 * v0 + tr.g22 * v0 * v0 + 2 * c1 * (qh - u0) + c1 * c1 * t;
  de_in = neg_gamma * (a0 * (q1 - q) + slope * (t * q1 - int_q));
  de_dam = two_sigma * int_qd2;
  q = q1;
  qd = vh + c1;
}

// AdvanceMode without J: int_0^t q from the mode's equation integrated over [0, t],
//   int_0^t q = (p0 t + p1 t^2 / 2 - (qd(t) - qd(0)) - ts (q(t) - q(0))) inv_w2,
// exact like J's closed form and without its polynomials (ts = 2 sigma, inv_w2 = 1 / w^2; p0 +
// p1 tau the mode's forcing over the segment). `tr` needs T(t) and g11, g12, g22 only.
inline void AdvanceModeNoJ(const Transition& tr, double u0, double v0, double c0, double c1,
                           double p0, double p1, double t, double a0, double slope,
                           double neg_gamma, double two_sigma, double inv_w2, double& q, double& qd,
                           double& de_in, double& de_dam) {
  const double qh = tr.t11 * u0 + tr.t12 * v0;
  const double vh = tr.t21 * u0 + tr.t22 * v0;
  const double q1 = qh + c0 + c1 * t;
  const double qd1 = vh + c1;
  const double int_q = (p0 * t + 0.5 * p1 * t * t - (qd1 - qd) - two_sigma * (q1 - q)) * inv_w2;
  const double int_qd2 =
      tr.g11 * u0 * u0 + 2 * tr.g12 * u0 * v0 + tr.g22 * v0 * v0 + 2 * c1 * (qh - u0) + c1 * c1 * t;
  de_in = neg_gamma * (a0 * (q1 - q) + slope * (t * q1 - int_q));
  de_dam = two_sigma * int_qd2;
  q = q1;
  qd = qd1;
}

// What a steady step sums over the modes: its energy terms (J); at its end state q1, the modal
// parts of the peak bounds (LinearPeak::MaxWithBound) of the stress and the support force; per
// bumper b, its probe's w_q . q1 (the free node's end displacement, m) and the bound
// sum_i |w_q,i| sdb_i of its |g''| over the step (m/s^2; sdb_i Oscillator::SecondDerivativeBound).
struct StepSums {
  double de_in = 0, de_dam = 0;
  double stress_bound = 0, support_bound = 0;
  double end_disp[kMaxProbes] = {}, b2[kMaxProbes] = {};
};

// A whole record step of every mode of `set` in one pass (the steady step): BeginSegment's
// segment into `seg` (p0 as BeginSegment), the state at t = h into (q1, qd1), and the sums of
// StepSums into *sums (lane by lane: mode i into sum i mod 2, then the two sums) for the first
// `probes` bumpers. The same quantities as BeginSegment, AdvanceMode (at t = h) and the per-mode
// bounds, the state by the same expressions (the same bits), the energy terms by other but
// equally accurate ones (StepArrays). `step`: the set's StepArrays for h. REQUIRES: probes <=
// kMaxProbes; q, qd, q1, qd1 16-byte aligned (Eigen's vectors, ModeDoubles) and q1, qd1 as
// long as the set's mode count.
// With write_segment false the segment arrays are left as they are (BeginSegment writes the
// same values when they are needed: ExactRun leaves them to event location's first read).
template <ModalPath kPath = ModalPath::kPackets>
void SteadyStep(const ModeSet& set, const StepArrays& step, bool p0_given, double h, double a0,
                double slope, const double* q, const double* qd, SegmentArrays& seg, size_t probes,
                double* q1, double* qd1, StepSums* sums, bool write_segment = true);

}  // namespace vida::dynamics
