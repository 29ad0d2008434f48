// The `newmark` baseline (PHYSICS.md par. 6): average-acceleration Newmark (Newmark 1959,
// beta = 1/4, gamma = 1/2) with a fixed step, as in the paper (1e-5 s). A crossing of the
// bumper is located inside the step by cubic Hermite interpolation of the node's motion,
// the step is redone up to it, and the same impact law as the exact integrator is applied.
// Below v_min the node is held and the constrained system (Eq. 13) is stepped until the
// contact force (Eq. 12) would pull, located by linear interpolation within the step.
//
// Several bumpers: each node is watched on its own (crossing or release) and the first event
// of the step is handled. Free nodes as far past their gap as the struck one (to 1e-9 of the
// gap) and closing on it are struck with it: one velocity jump for all, as in the exact
// integrator; releases stay one by one. The systems with nodes held are factorised per run
// when first needed.
//
// Energies use the trapezoidal work increments, for which average-acceleration Newmark
// satisfies the discrete energy balance of a linear system exactly.
//
// Thread-safety: immutable after construction; Run() may be called from several threads.
#pragma once

#include <optional>
#include <vector>

#include "engine/common/eigen.h"
#include "engine/dynamics/simulation.h"

namespace vida::model {
class Structure;
}

namespace vida::dynamics {

class NewmarkIntegrator final : public Integrator {
 public:
  explicit NewmarkIntegrator(const model::Structure& structure);

  IntegratorKind kind() const override { return IntegratorKind::kNewmark; }
  SimulationResult Run(const motion::Record& record, const SimulationOptions& options,
                       const HistorySink& history) const override;

 private:
  friend class NewmarkRun;
  Mat m_, c_, k_;
  Mat stress_, support_;  // model::Structure::bending_stress() and support_force()
  Vec mr_;
  BumperSet bumpers_;
  Eigen::LDLT<Mat> m_ldlt_;
};

}  // namespace vida::dynamics
