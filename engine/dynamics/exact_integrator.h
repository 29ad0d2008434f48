// The event-driven `exact` integrator (PHYSICS.md par. 6, notes/exact-integrator.md).
//
// Between events the span moves in its real modes, each integrated exactly for the
// piecewise-linear ground acceleration (Nigam & Jennings 1969). The bumper node's
// displacement is a closed form inside a step; impacts are located by bisection guided by a
// rigorous bound on the second derivative (so two crossings inside one step - grazing - are
// never missed) and refined by the Illinois method to ~1e-14 s. An impact is an impulse
// along the impact law's direction (Newton's law, Eq. 10); when the incoming speed is below
// v_min the node is held on the bumper and the span moves in the modes of the constrained
// system (Eq. 13) until the contact force (node row of Eq. 12) would have to pull.
//
// Thread-safety: immutable after construction; Run() may be called from several threads.
#pragma once

#include <memory>
#include <vector>

#include "engine/common/eigen.h"
#include "engine/dynamics/oscillator.h"
#include "engine/dynamics/simulation.h"

namespace vida::model {
class Structure;
}

namespace vida::dynamics {

class ExactIntegrator final : public Integrator {
 public:
  explicit ExactIntegrator(const model::Structure& structure);

  IntegratorKind kind() const override { return IntegratorKind::kExact; }
  SimulationResult Run(const motion::Record& record, const SimulationOptions& options,
                       const HistorySink& history) const override;

  // Circular frequencies of the free span's modes (rad/s): the weights of the energy norm
  // ||(omega q, qdot)|| in modal coordinates.
  Vec FreeOmega() const;
  // The bumper node's displacement for modal coordinates q of the free span.
  double BumperDisplacement(const Vec& q) const { return free_.w_q.dot(q); }

  // A set of decoupled modes: the free span, or the span with the bumper node held.
  struct ModeSet {
    std::vector<Oscillator> osc;
    Vec gamma;   // modal forcing p_i = -gamma_i a(t) - load_i x_g
    Vec load;    // per unit held displacement (contact set); zero for the free set
    // Weights of the probe: free set, bumper displacement = w_q . q;
    // contact set, contact force R = w_qdd . qdd + w_qd . qd + w_q . q + mr_g a + k_gg x_g.
    Vec w_q, w_qd, w_qdd;
    // Modes with a non-zero probe weight (the others, e.g. the modes antisymmetric about a
    // midspan bumper, do not move the node and are left out of event location).
    std::vector<int> probe_modes;
  };

 private:
  double v_min_;
  Index g_;            // bumper DOF
  ModeSet free_, held_;
  Mat to_held_;        // q_c = to_held_ q          (free -> held modal coordinates)
  Mat to_free_;        // q = to_free_ q_c + from_gap_ x_g
  Vec from_gap_;
  Vec impulse_dir_[2]; // modal velocity change per unit node-velocity change, per impact law
  double mr_g_ = 0, k_gg_ = 0;
  friend class ExactRun;
  friend class ExactTrajectory;
};

class ExactRun;

// A trajectory the caller advances step by step (engine/chaos): its state open in the free
// span's modal coordinates, optionally with tangent vectors carried through the linearised
// flow (exact between events: the modal transition matrices) and through the saltation
// matrix of every event (Mueller 1995): an impact, the entry into sustained contact, and a
// separation (where the contact force is zero, so the saltation is the change of coordinates).
//
// Not thread-safe; the integrator it was made from must outlive it.
class ExactTrajectory {
 public:
  ExactTrajectory(const ExactIntegrator& integrator, const SimulationOptions& options);
  ~ExactTrajectory();
  ExactTrajectory(const ExactTrajectory&) = delete;
  ExactTrajectory& operator=(const ExactTrajectory&) = delete;

  // One step of length h under the ground acceleration a0 + slope * t. False on an event
  // cascade (SimulationOptions::max_events_per_step).
  bool Step(double h, double a0, double slope);

  double time() const;
  bool in_contact() const;
  double displacement() const;  // bumper node, m
  double velocity() const;      // bumper node, m/s
  // The state in the free span's modal coordinates (held states are mapped).
  void GetState(Vec* q, Vec* qd) const;
  // Puts the span in free flight at (q, qd). REQUIRES |bumper displacement| < gap.
  void SetState(const Vec& q, const Vec& qd);
  // Tangent vectors: the columns of [dq; dqd] (2n x k), free modal coordinates. While the node
  // is held, the component that would move it is dropped (the held flow cannot carry it).
  void SetTangent(const Mat& d);
  Mat Tangent() const;
  // Energies and counts since the start.
  const SimulationResult& totals() const;

 private:
  SimulationOptions options_;
  std::unique_ptr<ExactRun> run_;
};

}  // namespace vida::dynamics
