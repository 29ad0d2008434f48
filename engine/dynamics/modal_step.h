// The exact integrator's modal step: one segment of every mode of a mode set under the ground
// acceleration a0 + slope t, integrated exactly (Nigam & Jennings 1969; oscillator.h), with
// the segment's input and damping energies (PHYSICS.md par. 6).
//
// A segment is set up (BeginSegment: the particular solution c0 + c1 t, the homogeneous
// initial values (u0, v0) and the forcing p0 + p1 t of each mode, MakeSegment's expressions)
// and advanced to a time t (AdvanceMode: the state at t and the energy terms, from T(t) and
// its integrals). Most segments are a whole record step, for which T(h) is known per set
// (StepArrays); those two per-step passes have two paths, chosen at compile time:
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

// The transitions T(h) of every mode of one set over the record step h, with their
// integrals: as Transitions and as one array per field.
struct StepArrays {
  std::vector<Transition> tr;
  ModeDoubles t11, t12, t21, t22, j1, j2, g11, g12, g22;
  bool empty() const { return tr.empty(); }
  void Clear() { tr.clear(); }
  // T(h) and its integrals for each oscillator (Oscillator::AtWithIntegrals).
  void Fill(const std::vector<Oscillator>& osc, double h);
  Transition At(size_t i) const {
    Transition r;
    r.t11 = t11[i], r.t12 = t12[i], r.t21 = t21[i], r.t22 = t22[i];
    r.j1 = j1[i], r.j2 = j2[i], r.g11 = g11[i], r.g12 = g12[i], r.g22 = g22[i];
    return r;
  }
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

// AdvanceMode for every mode of `set` over the whole record step, t = h, with T(h) from
// `step` (the set's StepArrays); the energy terms are added to e_in and e_dam (J) mode by
// mode in ascending order.
template <ModalPath kPath = ModalPath::kPackets>
void AdvanceRecordStep(const ModeSet& set, const StepArrays& step, double t, double a0,
                       double slope, const SegmentArrays& seg, double* q, double* qd, double& e_in,
                       double& e_dam);

}  // namespace vida::dynamics
