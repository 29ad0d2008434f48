// The event-driven `exact` integrator (PHYSICS.md par. 6, notes/exact-integrator.md).
//
// Between events the span moves in its real modes, each integrated exactly for the
// piecewise-linear ground acceleration (Nigam & Jennings 1969). Each bumper node's
// displacement is a closed form inside a step; impacts are located by bisection guided by a
// rigorous bound on the second derivative (so two crossings inside one step - grazing - are
// never missed) and refined by safeguarded Newton to ~1e-14 s. An impact is an impulse
// along the impact law's direction (Newton's law, Eq. 10); when the incoming speed is below
// v_min the node is held on the bumper and the span moves in the modes of the constrained
// system (Eq. 13) until the contact force (node row of Eq. 12) would have to pull.
//
// Several bumpers: the span moves in the modes of the set of nodes held at the moment. The
// integrator precomputes one mode set per subset of held bumper nodes (2^n sets, n <=
// model::kMaxBumpers = 6; the free span is the empty set) and the changes of coordinates
// between sets that differ by one node. Every step looks for the first event over every free
// bumper node's two gap functions and every held node's contact force (the lowest bumper in
// list order wins a tie). Simultaneous impacts are handled deterministically: the free nodes
// that are within 1e-9 of their gap and closing on it when the first one strikes are struck
// with it as one velocity jump, the combination of the law's directions that gives every
// struck node its rebound (-COR v) at once - or, below v_min, its plastic stop, after which
// those nodes are held; a symmetric span with symmetric bumpers stays symmetric. Releases are
// one node at a time, each when its own contact force vanishes. With tangents on
// (ExactTrajectory) events are handled one at a time.
//
// The parts: mode_sets.h (the sets and their changes of coordinates), modal_step.h (a segment
// of every mode, with its packet and scalar paths), event_location.h (the probes and the root
// search), exact_run.h (one run: the stepping loop and the events).
//
// Thread-safety: immutable after construction; Run() may be called from several threads.
#pragma once

#include <memory>
#include <optional>
#include <vector>

#include "engine/common/eigen.h"
#include "engine/dynamics/mode_sets.h"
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
  // Run() with the modal step's plain scalar loops (modal_step.h, ModalPath::kScalar): the
  // reference its packet path is tested against. The same results; slower.
  SimulationResult RunScalarReference(const motion::Record& record,
                                      const SimulationOptions& options,
                                      const HistorySink& history = {}) const;

  // Circular frequencies of the free span's modes (rad/s): the weights of the energy norm
  // ||(omega q, qdot)|| in modal coordinates.
  Vec FreeOmega() const;
  // The first bumper's displacement for modal coordinates q of the free span.
  double BumperDisplacement(const Vec& q) const { return sets_[0].probe[0].w_q.dot(q); }

 private:
  BumperSet bumpers_;
  std::vector<ModeSet> sets_;  // MakeModeSets: indexed by the held set's bits, [0] free
  Vec mr_;                     // M r
  Mat k_;                      // stiffness of the span (the K_bk of held nodes)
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

  // engine/chaos follows the first bumper: in_contact(), displacement() and velocity() are
  // its; the state and tangents are the whole span's.
  double time() const;
  bool in_contact() const;      // the first bumper's node is held
  double displacement() const;  // first bumper's node, m
  double velocity() const;      // first bumper's node, m/s
  // The state in the free span's modal coordinates (held states are mapped).
  void GetState(Vec* q, Vec* qd) const;
  // Puts the span in free flight at (q, qd). REQUIRES |displacement| < gap at every bumper.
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
