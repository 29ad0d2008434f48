// The event-driven `exact` integrator (PHYSICS.md par. 6, notes/exact-integrator.md).
//
// Between events the span moves in its real modes, each integrated exactly for the
// piecewise-linear ground acceleration (Nigam & Jennings 1969). Each bumper node's
// displacement is a closed form inside a step; impacts are located by bisection guided by a
// rigorous bound on the second derivative (so two crossings inside one step - grazing - are
// never missed) and refined by the Illinois method to ~1e-14 s. An impact is an impulse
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
// Thread-safety: immutable after construction; Run() may be called from several threads.
#pragma once

#include <memory>
#include <optional>
#include <vector>

#include "engine/common/eigen.h"
#include "engine/dynamics/demands.h"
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
  // The first bumper's displacement for modal coordinates q of the free span.
  double BumperDisplacement(const Vec& q) const { return sets_[0].probe[0].w_q.dot(q); }

  // What event location reads of one bumper in one mode set. Free node: its displacement
  // x_b = w_q . q. Held node: its contact force (node row of Eq. 12)
  // R_b = w_qdd . qdd + w_qd . qd + w_q . q + mr_b a + sum_{k held} K_bk x_k.
  struct ProbeWeights {
    Vec w_q, w_qd, w_qdd;
    // Modes with a non-zero weight (the others, e.g. the modes antisymmetric about a midspan
    // bumper, do not move the node and are left out of event location).
    std::vector<int> modes;
  };

  // A set of decoupled modes: the span with the bumper nodes of `held` held (bit b: bumper b).
  struct ModeSet {
    unsigned held = 0;
    std::vector<Oscillator> osc;
    Vec gamma;              // modal forcing p_i = -gamma_i a(t) - sum_{b held} load[b]_i x_b
    std::vector<Vec> load;  // per bumper, per unit held displacement; empty Vec when free
    std::vector<ProbeWeights> probe;  // per bumper
    Mat psi;                          // mode shapes on the set's moving DOFs (Psi^T M_S Psi = I)
    Mat mass;                         // M_S, the mass matrix of the moving DOFs
    std::vector<Index> local;         // per bumper: its DOF among the moving ones, -1 when held
    // Per bumper b free here: q_{S+b} = to_held[b] q. Per bumper b held here:
    // q_{S-b} = to_free[b] q + from_gap[b] x_b. Empty for the other case.
    std::vector<Mat> to_held, to_free;
    std::vector<Vec> from_gap;
    // Per bumper free here: the impulse of a velocity jump dq', J = impulse[b] . dq'
    // ((M_S Psi dq') at its DOF; empty when held). The demand maps of the set's state.
    std::vector<Vec> impulse;
    LinearPeak stress, support;
    // The oscillators' constants as arrays, for the per-step loops: -gamma_i, 1 / omega_i^2,
    // 2 sigma_i, omega_i^2 (each the same expression the oscillator evaluates, so the same bits).
    // Aligned for Eigen's packets.
    std::vector<double, Eigen::aligned_allocator<double>> neg_gamma, inv_w2, two_sigma, w2;
  };

 private:
  BumperSet bumpers_;
  std::vector<ModeSet> sets_;  // indexed by the held set's bits; sets_[0] is the free span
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
