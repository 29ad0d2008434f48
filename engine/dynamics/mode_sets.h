// The mode sets of the exact integrator (PHYSICS.md par. 6, notes/exact-integrator.md): the
// span's real modes with each subset of its bumper nodes held, and the changes of coordinates
// between sets that differ by one node.
//
// The span moves in the modes of the set of nodes held at the moment. Set `held` (bit b:
// bumper b's node held) has the modes of the constrained system (Eq. 13): the generalised
// eigenproblem K_ff psi = w^2 M_ff psi on the moving DOFs f, with the span's Rayleigh
// coefficients; set 0, the free span, has the structure's own modes. There are 2^n sets for
// n <= model::kMaxBumpers = 6 bumpers.
//
// Thread-safety: plain values, immutable once built.
#pragma once

#include <vector>

#include "engine/common/eigen.h"
#include "engine/dynamics/demands.h"
#include "engine/dynamics/oscillator.h"
#include "engine/dynamics/simulation.h"

namespace vida::model {
class Structure;
}

namespace vida::dynamics {

// Per-mode arrays, aligned for Eigen's packets (the per-step passes read them with unaligned
// packet loads all the same: the same instructions).
using ModeDoubles = std::vector<double, Eigen::aligned_allocator<double>>;

// What event location reads of one bumper in one mode set. Free node: its displacement
// x_b = w_q . q. Held node: its contact force (node row of Eq. 12)
// R_b = w_qdd . qdd + w_qd . qd + w_q . q + mr_b a + sum_{k held} K_bk x_k.
struct ProbeWeights {
  Vec w_q, w_qd, w_qdd;
  // Modes with a non-zero weight (the others, e.g. the modes antisymmetric about a midspan
  // bumper, do not move the node and are left out of event location). Weights below 1e-12
  // of the largest of their kind are rounding noise of exact zeros (symmetry) and are zero.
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
  ModeDoubles neg_gamma, inv_w2, two_sigma, w2;
};

// Every mode set of the structure with the bumpers `bumpers`, indexed by the held set's bits
// (element 0 is the free span). REQUIRES: 1 <= bumpers.size() <= model::kMaxBumpers; aborts
// (VIDA_CHECK) when a constrained system has a mechanism or its eigensolver fails.
std::vector<ModeSet> MakeModeSets(const model::Structure& structure, const BumperSet& bumpers);

}  // namespace vida::dynamics
