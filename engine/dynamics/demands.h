// The demand measures of one run (result_schema.h; PHYSICS.md par. 5, docs/demands.md): the
// impact counts, the impact episodes, the largest approach speed, the impulses, the kinetic
// energy an impact law adds, and the peaks of bending stress and support force. Both
// integrators report their velocity jumps and their sampled states to one DemandTracker, so a
// measure means the same whatever the integrator.
//
// Counting. A chatter sequence is an infinite series of ever smaller rebounds; below v_min the
// integrators hold the node instead. How many rebounds lie above v_min depends on v_min, so
// n_imp counts only those that approach at count_speed or faster (v_min does not move it while
// v_min <= count_speed / 10), and n_imp_all every rebound (a diagnostic).
//
// Episodes. A counted rebound starts a new episode when the node has been off its bumper for
// longer than episode_gap (default T1 / 4) since it last left it (a rebound, or the end of a
// held phase); slower touches never start one, and close the open one when they come after
// such a pause.
//
// Contact steps. A fixed-step code that reverses a node's velocity at every step where the node
// is at or beyond its gap and moving out counts one reversal per rebound and, while the node
// rests or chatters on its bumper, about one per step: n_contact_steps is that count, taken
// from the exact contact phases. Step k of length count_dt is (k-1) dt < t <= k dt; a step
// counts once for a bumper when a rebound or contact entry falls in it or a held phase
// overlaps it. It scales as 1 / count_dt wherever the node is held; it is not a count of
// impacts.
#pragma once

#include <cstddef>
#include <limits>
#include <vector>

#include "engine/dynamics/simulation.h"

namespace vida::dynamics {

// A velocity jump adds energy when T+ - T- exceeds this fraction of T- (rounding in the jump
// of a COR-1 rebound is ~1e-16 of T-).
inline constexpr double kEnergyGainTolerance = 1e-9;

class DemandTracker {
 public:
  // Writes into *result (its outputs and per-bumper tallies); the set and the result must
  // outlive the tracker.
  DemandTracker(const BumperSet& bumpers, SimulationResult* result);

  // A velocity jump at bumper b at time t (s). The node approached at v_in >= 0 (m/s); the
  // jump took the impulse `impulse` (N s, (M dxdot) at the node's DOF) and changed the span's
  // kinetic energy by `de` (J) from `ke_before`. `rebound`: a rebound with the bumper's COR
  // (v_in >= v_min); otherwise the plastic stop that begins a held phase.
  void Touch(size_t b, double t, double v_in, double impulse, double de, double ke_before,
             bool rebound);
  // Bumper b's node leaves the bumper at time t (the end of a held phase).
  void Release(size_t b, double t);
  // The run ends at time t: the held phases still open are counted up to t.
  void Finish(double t);
  // The largest |bending stress| (Pa) and |support force| (N) at one sampled state.
  void Sample(double stress, double force) {
    if (stress > result_->max_bending_stress) result_->max_bending_stress = stress;
    if (force > result_->max_support_force) result_->max_support_force = force;
  }
  double peak_stress() const { return result_->max_bending_stress; }
  double peak_force() const { return result_->max_support_force; }

 private:
  const BumperSet& bumpers_;
  SimulationResult* result_;
  struct State {
    double left_at = -std::numeric_limits<double>::infinity();  // s
    bool open = false;  // a counted rebound began an episode that has not ended yet
    bool held = false;  // in a held phase, since held_since (s)
    double held_since = 0;
    long last_step = 0;  // the last step of count_dt counted (0: none; steps start at 1)
  };
  // Counts for bumper b the steps of count_dt that [t0, t1] touches and were not counted yet.
  void CountSteps(size_t b, double t0, double t1);
  std::vector<State> state_;
};

// The peaks of a linear map y = A u of a state that the exact integrator holds in modal
// coordinates, u = Psi q + sum over the held bumpers of e_g x_g: A Psi and the columns of A at
// the held DOFs, with a cheap bound that skips the product while it cannot beat the peak.
struct LinearPeak {
  // Fills the members for the map `a` (rows of y, columns the span's free DOFs), the set's
  // mode shapes `psi` on its moving DOFs `moving`, and per bumper its DOF (`held_dof[b]` >= 0
  // when held in the set, else -1).
  LinearPeak(const Mat& a, const Mat& psi, const std::vector<Index>& moving,
             const std::vector<Index>& held_dof);
  LinearPeak() = default;

  Mat of_q;                      // A Psi (rows of y, one column per mode)
  Vec bound_coef;                // per mode, max over the rows of |(A Psi)_ri|
  std::vector<Vec> of_x;         // per bumper: A's column at its DOF (empty when not held)
  std::vector<double> of_x_max;  // per bumper: max |of_x| (0 when not held)

  // max_r |y_r|, or `floor` when the bound shows that it is not above it. `held` has bit b for
  // each held bumper, at displacement x[b].
  double Max(const Vec& q, unsigned held, const std::vector<double>& x, double floor) const;
  // Max() with the modal part of its bound, sum_i bound_coef_i |q_i|, given (the steady step
  // sums it with the step: modal_step.h).
  double MaxWithBound(const Vec& q, double modal_bound, unsigned held, const std::vector<double>& x,
                      double floor) const;
};

}  // namespace vida::dynamics
