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
};

}  // namespace vida::dynamics
