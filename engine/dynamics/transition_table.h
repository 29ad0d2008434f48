// One oscillator's transition T(t) and its energy integrals (oscillator.h, Transition) at any
// t in [0, h] without libm: tabulated at nodes k dx, continued to t by a truncated Taylor series
// in the offset d = t - k dx from the nearest node.
//
// T(t) = e^{At}, A = [0 1; -w^2 -2 sigma], is c(t) I + s(t) B with B = A + sigma I, B^2 = kappa I,
// kappa = sigma^2 - w^2 (-wd^2 under-damped, wr^2 over-damped): s = T12, c = T22 + sigma T12.
// The semigroup T(a + d) = T(a) T(d) gives
//   c(a + d) = c(a) c(d) + kappa s(a) s(d),   s(a + d) = s(a) c(d) + c(a) s(d),
// and with J = int_0 T = Jc I + Js B and G = int_0 T^T e2 e2^T T (g11, g12, g22)
//   J(a + d) = J(a) + T(a) J(d),              G(a + d) = G(a) + T(a)^T G(d) T(a).
// The node values come from Oscillator::AtWithIntegrals; s(d), c(d), Jc(d), Js(d) and G(d) are
// Taylor polynomials from the modal recurrence s'' = -2 sigma s' - w^2 s (no transcendentals).
//
// Remainder: with rho the spectral radius of A (w under-damped, sigma + wr over-damped), the
// n-th Taylor coefficient of s is (l1^n - l2^n) / ((l1 - l2) n!), bounded by rho^{n-1} / (n-1)!,
// and that of c = s' + sigma s by (2n + 1) rho^n / n!. The nodes are dx <= 1 / (2 rho) apart, so
// |rho d| <= 1/4, and degree kDegree = 14 leaves remainders below |d| (1/4)^14 / 14! e^{1/4}
// < 6e-20 |d| in s and 31 (1/4)^15 / 15! e^{1/4} < 3e-20 in c (|c| ~ 1 near d = 0): far below
// one rounding (1.1e-16), so T(t), which the motion and event location read, is as accurate as
// the closed forms (a few units in the last place), not bit-identical to them. The integrals
// J and G only enter the energies, and their degrees are lower: Jc's n-th coefficient is
// below (2n - 1) rho^{n-1} / n!, so degree kJDegree = 12 leaves less than
// 25 (1/4)^12 / 13! e^{1/4} |d| < 3.1e-16 |d|; the products in G have exponents up to 2 rho
// (|2 rho d| <= 1/2), and degree kGDegree = 14 leaves less than (n + 1)^2 (1/2)^15 / 15!
// e^{1/2} < 8.7e-15 relative (n = 14).
//
// A mode whose table would need more than kMaxNodes nodes (rho h > kMaxNodes / 2) is not
// tabulated (tabulated() false) and its callers use the closed forms.
//
// Thread-safety: immutable value type once built.
#pragma once

#include <array>
#include <cstddef>
#include <vector>

#include "engine/common/eigen.h"
#include "engine/dynamics/oscillator.h"

namespace vida::dynamics {

class TransitionTable {
 public:
  static constexpr int kDegree = 14;   // c, s
  static constexpr int kJDegree = 12;  // J (integrals of c, s)
  static constexpr int kGDegree = 14;  // G (integrals of products)
  static constexpr int kMaxNodes = 1024;

  TransitionTable() = default;
  // REQUIRES: h > 0.
  TransitionTable(const Oscillator& o, double h);

  bool tabulated() const { return !cs_.empty(); }
  // T(t) (t11, t12, t21, t22 only). REQUIRES: tabulated(), 0 <= t <= h.
  Transition At(double t) const;
  // T(t) and the energy integrals j1, j2, g11, g12, g22. REQUIRES: tabulated(), 0 <= t <= h.
  Transition AtWithIntegrals(double t) const { return WithIntegrals<true>(t); }
  // T(t) and g11, g12, g22 only (j1 = j2 = 0). REQUIRES: tabulated(), 0 <= t <= h.
  Transition AtWithG(double t) const { return WithIntegrals<false>(t); }

 private:
  struct alignas(16) Pair {
    double v[2];
  };
  struct NodeCs {
    double c, s;
  };
  struct NodeIntegrals {
    double jc, js, g11, g12, g22;
  };
  // The nearest node and the offset from it.
  int Node(double t, double* d) const {
    int k = static_cast<int>(t * inv_dx_ + 0.5);
    k = k < 0 ? 0 : (k > n_ ? n_ : k);
    *d = t - static_cast<double>(k) * dx_;
    return k;
  }
  // Two polynomials of degree kDeg at d in one SSE2 packet (coef[j] = {first's, second's}
  // coefficient of d^j), by Estrin's scheme (P = low half + d^h high half, recursively): about
  // Horner's instruction count with a dependency chain of log2(kDeg) multiply-adds instead of
  // kDeg (event location waits on it).
  using Packet = Eigen::internal::packet_traits<double>::type;
  static_assert(Eigen::internal::packet_traits<double>::size == 2);
  // The kTerms coefficients from coef at d, pw[k] = d^(2^k): low half + d^h high half.
  template <int kTerms>
  static Packet Estrin(const Pair* coef, const Packet* pw) {
    namespace ei = Eigen::internal;
    if constexpr (kTerms == 1) {
      return ei::pload<Packet>(coef[0].v);
    } else {
      constexpr int kLog = kTerms <= 2    ? 0
                           : kTerms <= 4  ? 1
                           : kTerms <= 8  ? 2
                           : kTerms <= 16 ? 3
                                          : 4;
      constexpr int kHalf = 1 << kLog;
      return ei::padd(Estrin<kHalf>(coef, pw),
                      ei::pmul(Estrin<kTerms - kHalf>(coef + kHalf, pw), pw[kLog]));
    }
  }
  template <int kDeg>
  static void Poly2(const Pair* coef, double d, double* first, double* second) {
    namespace ei = Eigen::internal;
    static_assert(kDeg < 32);
    Packet pw[5];
    pw[0] = ei::pset1<Packet>(d);
    for (int k = 1; k < 5; ++k) pw[k] = ei::pmul(pw[k - 1], pw[k - 1]);
    alignas(16) double out[2];
    ei::pstore(out, Estrin<kDeg + 1>(coef, pw));
    *first = out[0];
    *second = out[1];
  }
  template <bool kJ>
  Transition WithIntegrals(double t) const;
  // T(t) (t11..t22), the nearest node's index in *k and the offset from it in *d.
  Transition Compose(double t, size_t* k, double* d) const;
  // c(d), s(d).
  void Series(double d, double* c, double* s) const { Poly2<kDegree>(cs_coef_.data(), d, c, s); }

  double sigma_ = 0, w2_ = 1, kappa_ = 0;
  double dx_ = 0, inv_dx_ = 0;
  int n_ = 0;  // nodes 0..n_
  // Taylor coefficients in pairs: {c, s}, {Jc, Js}, {g11, g12}, {g22, 0}.
  std::array<Pair, kDegree + 1> cs_coef_{};
  std::array<Pair, kJDegree + 1> j_coef_{};
  std::array<Pair, kGDegree + 1> g_coef_{}, g22_coef_{};
  std::vector<NodeCs> cs_;
  std::vector<NodeIntegrals> ints_;
};

// T(t) from the c, s of the node and of the offset.
inline Transition TransitionTable::Compose(double t, size_t* k, double* d) const {
  *k = static_cast<size_t>(Node(t, d));
  const NodeCs& a = cs_[*k];
  double cd, sd;
  Series(*d, &cd, &sd);
  const double c = a.c * cd + kappa_ * (a.s * sd);
  const double s = a.s * cd + a.c * sd;
  Transition r;
  r.t12 = s;
  r.t11 = c + sigma_ * s;
  r.t22 = c - sigma_ * s;
  r.t21 = -w2_ * s;
  return r;
}

inline Transition TransitionTable::At(double t) const {
  size_t k;
  double d;
  return Compose(t, &k, &d);
}

}  // namespace vida::dynamics
