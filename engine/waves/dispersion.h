// Dispersion of flexural waves in a pipe periodically supported by racks (paper Eqs. 1-8,
// PHYSICS.md par. 2). mu = i kappa L is the propagation constant of one cell (one span):
// Re mu is the attenuation per span, Im mu the phase.
//
//   PPR_r (rigid supports): Eq. (8), cosh mu = -(cot(OL) - coth(OL)) / (csch(OL) - csc(OL)).
//   PPR_f (rack supports):  the 4x4 transfer matrix of a span and a support whose reaction is
//   (k_v - m_pr w^2) w; its characteristic polynomial is palindromic and reduces to Eq. (5),
//   psi cosh^2 mu + chi cosh mu + eta = 0, with two roots mu_1, mu_2.
//
// Damping: internal, EJ -> EJ + i w C_i with C_i = 2 zeta EJ / w_n (Eqs. 3, 6); external,
// rho A w^2 -> rho A w^2 - i w C_e with C_e = 2 zeta rho A w_n (Eqs. 4, 7). w_n is the first
// pinned-pinned circular frequency of the span.
#pragma once

#include <complex>
#include <vector>

namespace vida::model {
struct ModelSpec;
class Structure;
}  // namespace vida::model

namespace vida::waves {

using Complex = std::complex<double>;

struct PipeCell {
  double ej = 0;         // N m^2, bending stiffness
  double rho_a = 0;      // kg/m, mass per length
  double span = 0;       // m
  double k_support = 0;  // N/m, rack column stiffness (PPR_f)
  double m_support = 0;  // kg, rack mass of the repetitive unit (PPR_f)
};

enum class Damping { kNone, kInternal, kExternal };

// The periodic cell of a span model: its pipe, and all its supports' springs and masses as
// the rack of the repetitive unit.
PipeCell CellOf(const model::ModelSpec& spec, const model::Structure& structure);

// First pinned-pinned circular frequency of the span, rad/s.
double PinnedOmega(const PipeCell& c);

// The propagation constant on the branch Re mu >= 0, Im mu in [0, pi].
Complex PropagationConstant(Complex cosh_mu);

// PPR_r at frequency f (Hz): mu.
Complex RigidMu(const PipeCell& c, double f_hz, Damping d = Damping::kNone, double zeta = 0);
// PPR_f at frequency f (Hz): the two roots mu_1, mu_2 (|cosh mu_1| <= |cosh mu_2|).
std::pair<Complex, Complex> FlexibleMu(const PipeCell& c, double f_hz, Damping d = Damping::kNone,
                                       double zeta = 0);

// Band edges (Hz) of the undamped PPR_r in (0, f_max]: the frequencies where |cosh mu| = 1,
// located by bisection on a scan of step df. Gaps are [0, e0], [e1, e2], [e3, e4], ...
std::vector<double> RigidBandEdges(const PipeCell& c, double f_max, double df = 0.01);
// The same for PPR_f, where a frequency is in a passband when either root propagates.
std::vector<double> FlexibleBandEdges(const PipeCell& c, double f_max, double df = 0.01);

}  // namespace vida::waves
