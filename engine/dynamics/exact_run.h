// One run of the exact integrator (exact_integrator.h): the state, the stepping loop over the
// record and the events. Internal to engine/dynamics (exact_integrator.cc, exact_run.cc,
// exact_events.cc); the mode sets, the modal step and event location are their own files.
//
// Each record step is cut into segments at its events. A segment starts in the modes of the
// set of nodes held at the moment (StartSegment), looks for the first event of every bumper
// (EventLocator), and advances the modes to it or to the step's end (modal_step.h). At an
// event the velocities jump (Impact, Strike), the set changes (EnterContact, Separate), and
// the next segment starts there.
//
// Thread-safety: not thread-safe; one run per thread. The integrator and the options must
// outlive it.
#pragma once

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "engine/dynamics/event_location.h"
#include "engine/dynamics/exact_integrator.h"
#include "engine/dynamics/modal_step.h"

namespace vida::dynamics {

// A free node this close to its gap (relative to the gap) and closing on it when another node
// strikes its bumper is struck at the same instant; one that close after leaving it still
// starts on it (ExactRun::fresh_).
inline constexpr double kSimultaneous = 1e-9;

class ExactRun {
 public:
  ExactRun(const ExactIntegrator& in, const SimulationOptions& o);

  // The whole record, then the free decay (SimulationOptions), with the modal step's path.
  template <ModalPath kPath>
  SimulationResult Go(const motion::Record& rec, const HistorySink& history);

 private:
  friend class ExactTrajectory;

  // Ends the run as timed out (SimulationOptions::deadline), saying where it was.
  void StopAtDeadline(const std::string& where);
  // Zero state and the cached transitions for steps of length h.
  void Start(double h);
  void CacheStep(double h);
  // Advances one record (or decay) step of length h under a0 + slope t. False on an event
  // cascade (SimulationOptions::max_events_per_step).
  template <ModalPath kPath>
  bool Step(double h, double a0, double slope);
  // A segment starting tau into the step under a0 + slope t: the modal segment, T(h) when it
  // is a whole step, the locator's segment.
  template <ModalPath kPath>
  void StartSegment(double a0, double slope, double tau);
  // T(h) of the current set's modes when tau == 0 (filled on first use), else null.
  const StepArrays* StepFor(double tau);
  // The current set's transition tables over [0, h_] (built on first use).
  const TransitionTable* TablesFor() {
    std::vector<TransitionTable>& t = tables_[held_];
    if (t.empty()) BuildTables(t);
    return t.data();
  }
  void BuildTables(std::vector<TransitionTable>& t) const;
  // Writes the steady segment's arrays (EventLocator's PendingSegment). `run`: the ExactRun.
  template <ModalPath kPath>
  static void FillSegment(void* run);
  // T(t) and its integrals of mode i of the current set, 0 <= t <= h_.
  Transition TransitionAt(size_t i, double t) const {
    const TransitionTable& tab = tables_[held_][i];
    return tab.tabulated() ? tab.AtWithIntegrals(t) : set().osc[i].AtWithIntegrals(t);
  }
  // The first event of every bumper in a segment of length len (first_), and the first of
  // all (the lowest bumper on a tie).
  Event FirstEvent(double len);
  // Advances to the end of a segment of length len without an event.
  template <ModalPath kPath>
  void AdvanceSegment(double len);
  // Advances to time t into the segment, T(t) from the set's transition tables.
  void AdvanceTo(double t);
  // The tangents' flow over t (cached: T(t) of the set's modes, else from the tables).
  void AdvanceTangents(double t, const Transition* cached);
  // The jumps and changes of set of the event `ev` (and the nodes struck with it).
  void HandleEvent(const Event& ev);
  // The free nodes struck with the free node of `ev`, ascending, ev.b included, into `group`.
  void StruckWith(const Event& ev, std::vector<size_t>& group);

  size_t bumpers() const { return in_.bumpers_.dof.size(); }
  bool held(size_t b) const { return held_ & (1u << b); }
  const ModeSet& set() const { return in_.sets_[held_]; }
  double xg(size_t b) const { return side_[b] * gap_[b]; }
  double Displacement(size_t b) const { return held(b) ? xg(b) : set().probe[b].w_q.dot(q_); }
  double Velocity(size_t b) const { return held(b) ? 0.0 : set().probe[b].w_q.dot(qd_); }
  double Mechanical() const;
  // Modal accelerations of the current set at (q, qd) under ground acceleration a.
  Vec Acceleration(const Vec& q, const Vec& qd, double a) const;

  // After a step of length h: the clock, the step count, the peak displacements.
  void EndStep(double h) {
    t_ += h;
    ++res_.steps;
    TrackPeaks();
  }
  // The peak displacements, stress and support force at the current state (every step end
  // and every event); the peak bounds from the steady step when it gave the state.
  void TrackPeaks() {
    for (size_t b = 0; b < bumpers(); ++b) {
      const double x =
          std::abs(steady_end_ && !held(b) ? steady_end_->end_disp[b] : Displacement(b));
      res_.max_abs_disp = std::max(res_.max_abs_disp, x);
      res_.bumpers[b].max_abs_disp = std::max(res_.bumpers[b].max_abs_disp, x);
      if (held(b)) x_held_[b] = xg(b);
    }
    const ModeSet& s = set();
    if (steady_end_) {
      // In the free span the bounds are the modal sums alone: MaxWithBound returns the peak
      // it is given while they do not exceed it, which is seen here without the call.
      const double ps = demands_.peak_stress(), pf = demands_.peak_force();
      const double stress =
          !held_ && steady_end_->stress_bound <= ps
              ? ps
              : s.stress.MaxWithBound(q_, steady_end_->stress_bound, held_, x_held_, ps);
      const double force =
          !held_ && steady_end_->support_bound <= pf
              ? pf
              : s.support.MaxWithBound(q_, steady_end_->support_bound, held_, x_held_, pf);
      demands_.Sample(stress, force);
      return;
    }
    demands_.Sample(s.stress.Max(q_, held_, x_held_, demands_.peak_stress()),
                    s.support.Max(q_, held_, x_held_, demands_.peak_force()));
  }
  // Keeps fresh_ only for the free nodes still within kSimultaneous of their gap.
  void ClearFreshOffBumpers() {
    for (size_t b = 0; b < bumpers(); ++b) {
      const bool on =
          !held(b) && std::abs(side_[b] * Displacement(b) - gap_[b]) <= kSimultaneous * gap_[b];
      if (!on) fresh_ &= ~(1u << b);
    }
  }
  void AddContactTime(double t) {
    for (size_t b = 0; b < bumpers(); ++b) {
      if (!held(b)) continue;
      res_.contact_time += t;
      res_.bumpers[b].contact_time += t;
    }
  }
  // Held bumper b's probe: the pulling component of its contact force.
  Probe HeldProbe(size_t b) const {
    double kx = 0;  // sum over the held nodes of K_bk x_k
    for (size_t k = 0; k < bumpers(); ++k)
      if (held(k)) kx += in_.k_(in_.bumpers_.dof[b], in_.bumpers_.dof[k]) * xg(k);
    const double mr = in_.mr_(in_.bumpers_.dof[b]);
    return {b, static_cast<double>(side_[b]), mr * a0_ + kx, mr * slope_, 0};
  }

  // Modal velocity change per unit change of bumper b's node velocity (b free), per run.
  const Vec& Direction(size_t b);
  // Free bumper b struck on `side` at speed v_in >= v_min: a rebound with its COR.
  void Impact(size_t b, int side, double v_in);
  // Free bumper b met at v_in < v_min: a plastic impulse, then the node is held.
  void EnterContact(size_t b, int side);
  // Several free bumpers struck at once (ascending): one jump that gives each its rebound,
  // or the plastic stop of those below v_min, which are then held. No tangents.
  void Strike(const std::vector<size_t>& group, const std::vector<int>& sides,
              const std::vector<double>& v_in);
  // Held bumper b released (its contact force is zero): back to the set without it.
  void Separate(size_t b);
  void Log(ImpactEvent::Kind kind, size_t b, int side, double v0, double v1, double de = 0) {
    if (o_.keep_events)
      res_.events.push_back({kind, t_ + tau_, side, v0, v1, in_.bumpers_.node[b], de});
  }
  void Emit(double t_abs, const HistorySink& h);

  const ExactIntegrator& in_;
  const SimulationOptions& o_;
  SimulationResult res_;
  DemandTracker demands_;
  std::vector<double> x_held_;  // per bumper: its held displacement (LinearPeak::Max)
  unsigned held_ = 0;           // bit b: bumper b's node is held (the current mode set)
  std::vector<int> side_;       // per bumper: side held (contact) or last touched (free flight)
  unsigned fresh_ = 0;  // bit b: the segment starts on bumper b's side_ (just after an event)
  std::vector<double> gap_, cor_;  // per bumper: its own or the design's
  Vec q_, qd_;                     // modal state of the current set
  double a0_ = 0, slope_ = 0;      // the segment's ground acceleration a0 + slope t
  SegmentArrays seg_;              // the current segment, per mode
  EventLocator locator_;           // reads seg_
  std::vector<StepArrays> step_;   // per set, T(h) for the record step h_ (lazily)
  std::vector<std::vector<TransitionTable>> tables_;  // per set and mode, over [0, h_] (lazily)
  std::vector<Vec> dir_;      // per set and bumper (lazily): see Direction()
  std::vector<Event> first_;  // per bumper, the first event of the current segment
  // HandleEvent's struck nodes, their sides and incoming speeds (kept: no allocation per event).
  std::vector<size_t> group_;
  std::vector<int> group_sides_;
  std::vector<double> group_v_in_;
  // Tangent vectors (columns) in the current set's modal coordinates, when tangent_.
  bool tangent_ = false;
  Mat dq_, dqd_;
  double a_now_ = 0;                      // ground acceleration at the current instant
  double h_ = 0;                          // record step
  const StepArrays* seg_step_ = nullptr;  // T(h) of the current set, when the segment is h long
  // When it is: the state at its end and the step's sums (SteadyStep).
  Vec q1_, qd1_;
  StepSums sums_[2];                      // the current step's and the previous one's
  const StepSums* seg_sums_ = nullptr;    // the current segment's, when it is a whole step
  const StepSums* steady_end_ = nullptr;  // the sums of the step whose end state q_ is
  double t_ = 0, tau_ = 0;  // start of the current step, time into it (for the event log)
};

}  // namespace vida::dynamics
