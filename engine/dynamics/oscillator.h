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

namespace vida::dynamics {

// T(t) and the integrals over [0, t] needed for exact energies:
//   j1 = int T11, j2 = int T12         (integral of q_h = j1 u0 + j2 v0)
//   g11 = int T21^2, g12 = int T21 T22, g22 = int T22^2
//                                      (integral of q_h'^2 = [u0 v0] G [u0 v0]^T)
struct Transition {
  double t11 = 1, t12 = 0, t21 = 0, t22 = 1;
  double j1 = 0, j2 = 0;
  double g11 = 0, g12 = 0, g22 = 0;
};

class Oscillator {
 public:
  Oscillator() = default;
  // REQUIRES: omega > 0, zeta >= 0.
  Oscillator(double omega, double zeta);

  double omega() const { return omega_; }
  double zeta() const { return zeta_; }   // possibly nudged off critical
  double sigma() const { return sigma_; } // zeta * omega, 1/s

  // T(t) only (cheap: event location, output).
  Transition At(double t) const;
  // T(t) and the energy integrals.
  Transition AtWithIntegrals(double t) const;

  // An upper bound of |d^k q_h / dt^k| for all t >= a, for the homogeneous solution with
  // initial values (u0, v0) at t = 0. k >= 0.
  double DerivativeBound(double u0, double v0, int k, double a) const;

 private:
  double omega_ = 1, zeta_ = 0, sigma_ = 0;
  bool under_ = true;
  double wd_ = 1;  // damped frequency (under-damped)
  double wr_ = 0;  // sqrt(zeta^2 - 1) omega (over-damped)
};

// The particular solution and homogeneous initial values of one mode over one segment.
struct ModalSegment {
  double c0 = 0, c1 = 0;  // particular solution c0 + c1 t
  double u0 = 0, v0 = 0;  // homogeneous initial values
};

inline ModalSegment MakeSegment(const Oscillator& o, double q, double qd, double p0, double p1) {
  const double w2 = o.omega() * o.omega();
  ModalSegment s;
  s.c1 = p1 / w2;
  s.c0 = (p0 - 2.0 * o.sigma() * s.c1) / w2;
  s.u0 = q - s.c0;
  s.v0 = qd - s.c1;
  return s;
}

}  // namespace vida::dynamics
