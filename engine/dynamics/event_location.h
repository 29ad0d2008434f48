// Event location of the exact integrator (PHYSICS.md par. 6, notes/exact-integrator.md): the
// first time in a segment at which a probe function of the modal state reaches zero.
//
// A probe is affine in one bumper's modal weights (mode_sets.h, ProbeWeights): a free node's
// displacement minus its gap, on either side; a held node's contact force, pulling. Inside a
// segment each mode is a closed form (modal_step.h), so the probe and its derivatives are
// exact at any t. The search bisects where a rigorous bound on |f''| (the sum over the modes
// of |w| times the homogeneous part's derivative bound, Oscillator::Terms) cannot rule a
// crossing out, so two crossings inside one step (grazing) are never missed, splitting where
// the local Taylor model predicts the crossing; the root is refined by safeguarded Newton to
// 1e-14 s, on the side where f >= 0.
//
// Thread-safety: not thread-safe; one locator per run.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <vector>

#include "engine/common/eigen.h"
#include "engine/dynamics/modal_step.h"
#include "engine/dynamics/mode_sets.h"
#include "engine/dynamics/oscillator.h"
#include "engine/dynamics/transition_table.h"

namespace vida::dynamics {

inline constexpr double kNoEvent = std::numeric_limits<double>::infinity();

// f(t) = side * (w_q.q + w_qd.qd + w_qdd.qdd + k0 + k1 t) - offset, with the weights of
// bumper b in the current set. Free node: its displacement minus the gap (k0 = k1 = 0,
// offset the gap); held: the contact force's pulling component (offset 0).
struct Probe {
  size_t b = 0;
  double side = 1.0;
  double k0 = 0, k1 = 0;
  double offset = 0;
};

// A probe's value and its first three derivatives at one time (s^-k units of f).
struct ProbeValue {
  double f, df, d2f, d3f;
};

// A located event: bumper b at time t into the segment (side: the bumper's side; t =
// kNoEvent when there is none).
struct Event {
  double t = kNoEvent;
  size_t b = 0;
  int side = 0;
};

// What the search for an impact reads of a free bumper node: its gap (m), the side it last
// touched or was held on, and whether the segment starts on that side (just after an event).
struct FreeNode {
  size_t b = 0;
  double gap = 0;
  int side = 0;
  bool fresh = false;
};

// Writes the segment arrays that a steady step left unwritten (modal_step.h, SteadyStep), on
// event location's first read of them: fill(context). Null fill: they are written.
struct PendingSegment {
  void (*fill)(void* context) = nullptr;
  void* context = nullptr;
};

class EventLocator {
 public:
  // `sets` (the integrator's) and `seg` (the run's current segment) must outlive the locator.
  EventLocator(const std::vector<ModeSet>& sets, const SegmentArrays& seg, size_t bumpers);

  // A new segment in set `held` (its modes' segment in `seg`). When the segment is a whole
  // record step of length h, `step` is T(h) of the set's modes and `sums` the steady step's
  // (the bumpers' end displacements and bounds of |g''|: SteadyStep); both null otherwise.
  // `start_disp`: per bumper w_q . q at the start when known (the previous steady step's end
  // displacements), else null. `tables`: the set's modes' transition tables over [0, h] (T(t) at
  // the trial times). `pending`: how to write `seg` if it is not written yet.
  void BeginSegment(unsigned held, const StepArrays* step, double h, const TransitionTable* tables,
                    const StepSums* sums, const double* start_disp, PendingSegment pending = {}) {
    pending_ = pending;
    set_ = &sets_[held];
    held_ = held;
    tables_ = tables;
    step_ = step ? step->tr.data() : nullptr;
    sums_ = sums;
    start_disp_ = start_disp;
    h_ = h;
    terms_valid_ = 0;
    last_bound_.k = -1;
  }

  // The first impact of a free node within [0, len] on either side; t = 0 when a fresh node
  // heads into its bumper at once. (q, qd): the modal state at the segment's start.
  Event FirstImpact(const FreeNode& node, double len, const Vec& q, const Vec& qd);
  // Writes the segment arrays if the segment left them to this first read.
  void EnsureSegment() {
    if (!pending_.fill) return;
    pending_.fill(pending_.context);
    pending_.fill = nullptr;
  }
  // FirstImpact's first test, inline for the steady step with known start and end
  // displacements: true when the node (free, not fresh) cannot reach its gap on either side in
  // the step (FirstImpact would return no event).
  bool ClearOfBumper(size_t b, double gap, double len) const {
    if (!sums_ || !start_disp_) return false;
    const double g = std::max(std::abs(start_disp_[b]), std::abs(sums_->end_disp[b]));
    return g + sums_->b2[b] * len * len / 8.0 < gap;
  }
  // The first t in [0, len] at which a held node's probe `pr` reaches 0 (its release): 0 when
  // it pulls already, kNoEvent when it does not within the segment.
  double FirstRelease(const Probe& pr, double len);

 private:
  // Bound terms of one probe's modes: |d^k (w q_h)| <= amp base^k e^{-rate t} per term, with
  // the weights w0, w1, w2 of q, qd and qdd.
  // coef: BoundFromTerms' scratch; coef2 its value for k = 2 (FindFirst's order), kept.
  struct Term {
    double amp, base, rate, w0, w1, w2;
    double coef = 0, coef2 = 0;
  };
  struct Interval {
    double a, fa, dfa, b, fb;
    double d2fa = 0;
  };
  struct LastBound {
    size_t b = 0;
    int k = -1;  // -1: none this segment
    double a = 0, value = 0;
  };

  bool held(size_t b) const { return held_ & (1u << b); }
  // The derivatives the caller reads (kOrder 1: f, f'; 2: and f''; 3: all; the others 0).
  template <int kOrder = 3>
  ProbeValue Eval(const Probe& pr, double t);
  template <int kOrder, typename At>
  ProbeValue EvalWith(const Probe& pr, double t, At at) const;
  // An upper bound of |f^(k)| for t >= a into the segment (k >= 2).
  double Bound(const Probe& pr, int k, double a);
  static double BoundFromTerms(std::vector<Term>& terms, int k, double a);
  double SafeStart(const Probe& pr, double len);
  double FindFirst(const Probe& pr, double a, double b);
  double Refine(const Probe& pr, double a, double fa, double dfa, double d2fa, double b, double fb);
  // The free node's displacement at len (m).
  double EndDisplacement(const FreeNode& node, double len);

  const std::vector<ModeSet>& sets_;
  const SegmentArrays& seg_;
  const ModeSet* set_ = nullptr;
  unsigned held_ = 0;
  const Transition* step_ = nullptr;
  PendingSegment pending_;
  const StepSums* sums_ = nullptr;      // the whole step's sums, when the segment is one
  const double* start_disp_ = nullptr;  // per bumper w_q . q at the start, when known
  const TransitionTable* tables_ = nullptr;
  double h_ = 0;
  // Derivative-bound terms of the current segment, per bumper probe (bit b of terms_valid_).
  std::vector<std::vector<Term>> terms_;
  std::vector<double> total2_;  // per bumper probe: the sum of its terms' coef2
  unsigned terms_valid_ = 0;
  // Bound()'s last result: FindFirst asks again at the same start when it searches the left
  // part of a split interval, and the same terms, order and start give the same bound.
  LastBound last_bound_;
  // FindFirst's intervals still to search (kept between calls: no allocation per call).
  std::vector<Interval> stack_;
};

}  // namespace vida::dynamics
