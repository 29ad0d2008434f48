// One damped modal oscillator  q'' + 2 zeta w q' + w^2 q = p(t),  p(t) = p0 + p1 t,
// integrated exactly (Nigam & Jennings 1969, generalised to every damping regime).
//
// The homogeneous part has the transition matrix T(t): [q_h(t), q_h'(t)] = T(t) [u0, v0].
// With piecewise-linear forcing the particular solution is c0 + c1 t, so a step is
// four multiply-adds once T(h) is known. Under-damped (zeta < 1) and over-damped
// (zeta > 1, which Rayleigh's stiffness term gives the highest modes) are exact; a ratio
// within 1e-4 of critical is moved to 1 -/+ 1e-4 so that both closed forms stay
// well-conditioned (the nudged ratio is used consistently, energies included).
//
// Thread-safety: immutable value type.
#pragma once

#include <cmath>

namespace vida::dynamics {

// T(t) and the integrals over [0, t] needed for exact energies:
//   j1 = int T11, j2 = int T12         (integral of q_h = j1 u0 + j2 v0)
//   g11 = int T21^2, g12 = int T21 T22, g22 = int T22^2
//                                      (integral of q_h'^2 = [u0 v0] G [u0 v0]^T)
struct Transition {
  double t11 = 1, t12 = 0, t21 = 0, t22 = 1;
  double j1 = 0, j2 = 0;
  double g11 = 0, g12 = 0, g22 = 0;
  // Under-damped: the factors T(t) was built from, e^{-sigma t}, cos(wd t) and sin(wd t)
  // (Oscillator::WithIntegrals reuses them); unused otherwise.
  double exp = 1, cos = 1, sin = 0;
};

class Oscillator {
 public:
  Oscillator() = default;
  // REQUIRES: omega > 0, zeta >= 0.
  Oscillator(double omega, double zeta);

  double omega() const { return omega_; }
  double inv_omega2() const { return inv_w2_; }
  // A cheap upper bound of |q_h''| for t >= 0 (no square root, no exponential), as the sum of
  // the absolute values of two linear forms of the initial values (u0, v0):
  //   |q_h''| <= |a1 u0 + b1 v0| + |a2 u0 + b2 v0|.
  // Under-damped, q_h = R e^{-sigma t} cos(wd t - theta) with R <= |u0| + |v0 + sigma u0| / wd:
  // (a1, b1) = (w^2, 0), (a2, b2) = (sigma, 1) w^2 / wd. Over-damped, q_h = A e^{l1 t} +
  // B e^{l2 t}, A = (v0 - l2 u0) / d, B = (l1 u0 - v0) / d, d = l1 - l2 > 0:
  // (a1, b1) = (-l2, 1) l1^2 / d, (a2, b2) = (l1, -1) l2^2 / d.
  struct SecondDerivativeForm {
    double a1, b1, a2, b2;
  };
  SecondDerivativeForm SecondDerivativeCoefficients() const {
    if (under_) {
      const double w2 = omega_ * omega_, p = w2 * inv_wd_;
      return {w2, 0.0, sigma_ * p, p};
    }
    const double l1 = -sigma_ + wr_, l2 = -sigma_ - wr_;
    const double p1 = l1 * l1 * inv_d_, p2 = l2 * l2 * inv_d_;
    return {-l2 * p1, p1, l1 * p2, -p2};
  }
  double SecondDerivativeBound(double u0, double v0) const {
    const SecondDerivativeForm f = SecondDerivativeCoefficients();
    return std::abs(f.a1 * u0 + f.b1 * v0) + std::abs(f.a2 * u0 + f.b2 * v0);
  }
  double zeta() const { return zeta_; }    // possibly nudged off critical
  double sigma() const { return sigma_; }  // zeta * omega, 1/s
  // sigma^2 - omega^2: -wd^2 under-damped, wr^2 over-damped (B = A + sigma I of the system
  // matrix A has B^2 = kappa I; transition_table.h).
  double kappa() const { return under_ ? -wd_ * wd_ : wr_ * wr_; }

  // T(t) only (cheap: event location, output).
  Transition At(double t) const;
  // T(t) and the energy integrals.
  Transition AtWithIntegrals(double t) const { return WithIntegrals(t, At(t)); }
  // The same from at = At(t), whose exponential and trigonometric factors it reuses (the
  // result is AtWithIntegrals(t) bit for bit).
  Transition WithIntegrals(double t, const Transition& at) const;

  // The homogeneous solution with initial values (u0, v0) as at most two terms whose k-th
  // derivatives are bounded by amp * base^k * e^{-rate t}: under-damped, one term
  // (amplitude R, base omega, rate sigma); over-damped, e^{l1 t} and e^{l2 t}.
  struct BoundTerms {
    int n = 0;
    double amp[2] = {0, 0}, base[2] = {0, 0}, rate[2] = {0, 0};
  };
  BoundTerms Terms(double u0, double v0) const;

  // An upper bound of |d^k q_h / dt^k| for all t >= a, for the homogeneous solution with
  // initial values (u0, v0) at t = 0. k >= 0.
  double DerivativeBound(double u0, double v0, int k, double a) const;

 private:
  double omega_ = 1, zeta_ = 0, sigma_ = 0;
  bool under_ = true;
  double wd_ = 1;  // damped frequency (under-damped)
  double wr_ = 0;  // sqrt(zeta^2 - 1) omega (over-damped)
  double inv_w2_ = 1, inv_wd_ = 1, inv_d_ = 0;
};

// Inline: event location calls it ~10^5 times a simulation, and only some fields are read.
inline Transition Oscillator::At(double t) const {
  Transition r;
  const double w2 = omega_ * omega_;
  double c;  // e^{-sigma t} cos(wd t)  or  e^{-sigma t} cosh(wr t)
  if (under_) {
    r.exp = std::exp(-sigma_ * t);
    r.cos = std::cos(wd_ * t);
    r.sin = std::sin(wd_ * t);
    c = r.exp * r.cos;
    r.t12 = r.exp * r.sin / wd_;
  } else {
    const double l1 = -sigma_ + wr_, l2 = -sigma_ - wr_;
    const double e1 = std::exp(l1 * t), e2 = std::exp(l2 * t);
    const double x = 2.0 * wr_ * t;
    // e1 - e2 without cancellation for small wr t.
    const double diff = x < 30.0 ? e2 * std::expm1(x) : e1 - e2;
    r.t12 = diff / (2.0 * wr_);
    c = e2 + wr_ * r.t12;  // (e1 + e2) / 2
  }
  r.t11 = c + sigma_ * r.t12;
  r.t22 = c - sigma_ * r.t12;
  r.t21 = -w2 * r.t12;
  return r;
}

// The particular solution and homogeneous initial values of one mode over one segment.
struct ModalSegment {
  double c0 = 0, c1 = 0;  // particular solution c0 + c1 t
  double u0 = 0, v0 = 0;  // homogeneous initial values
};

inline ModalSegment MakeSegment(const Oscillator& o, double q, double qd, double p0, double p1) {
  ModalSegment s;
  s.c1 = p1 * o.inv_omega2();
  s.c0 = (p0 - 2.0 * o.sigma() * s.c1) * o.inv_omega2();
  s.u0 = q - s.c0;
  s.v0 = qd - s.c1;
  return s;
}

}  // namespace vida::dynamics
