#include "engine/dynamics/transition_table.h"

#include <algorithm>
#include <cmath>

namespace vida::dynamics {

TransitionTable::TransitionTable(const Oscillator& o, double h) {
  sigma_ = o.sigma();
  w2_ = o.omega() * o.omega();
  kappa_ = o.kappa();
  const double rho = kappa_ > 0 ? sigma_ + std::sqrt(kappa_) : o.omega();
  const double nodes = std::max(1.0, std::ceil(2.0 * rho * h));
  if (!(nodes <= kMaxNodes)) return;  // not tabulated
  n_ = static_cast<int>(nodes);
  dx_ = h / n_;
  inv_dx_ = n_ / h;

  // Taylor coefficients of s = T12 (s(0) = 0, s'(0) = 1, s'' = -2 sigma s' - w^2 s) and of
  // c = s' + sigma s; T21 = -w^2 s, T22 = s'.
  constexpr int kN = std::max(kGDegree, kDegree) + 1;
  std::array<double, kN + 1> a{}, b{}, r{}, p{};
  a[1] = 1.0;
  for (int n = 0; n + 2 <= kN; ++n)
    a[n + 2] = -(2.0 * sigma_ * (n + 1) * a[n + 1] + w2_ * a[n]) / ((n + 1.0) * (n + 2.0));
  for (int n = 0; n < kN; ++n) {
    b[n] = (n + 1) * a[n + 1] + sigma_ * a[n];
    r[n] = -w2_ * a[n];
    p[n] = (n + 1) * a[n + 1];
  }
  for (int n = 0; n <= kDegree; ++n) cs_coef_[n] = {{b[n], a[n]}};
  for (int n = 1; n <= kJDegree; ++n) j_coef_[n] = {{b[n - 1] / n, a[n - 1] / n}};
  // G(d) = int_0^d [T21^2, T21 T22, T22^2]: the Cauchy products to degree kGDegree - 1,
  // integrated.
  for (int m = 0; m < kGDegree; ++m) {
    double rr = 0, rp = 0, pp = 0;
    for (int i = 0; i <= m; ++i) {
      rr += r[i] * r[m - i];
      rp += r[i] * p[m - i];
      pp += p[i] * p[m - i];
    }
    g_coef_[m + 1] = {{rr / (m + 1), rp / (m + 1)}};
    g22_coef_[m + 1] = {{pp / (m + 1), 0.0}};
  }

  cs_.resize(static_cast<size_t>(n_) + 1);
  ints_.resize(static_cast<size_t>(n_) + 1);
  for (int k = 0; k <= n_; ++k) {
    const Transition x = o.AtWithIntegrals(static_cast<double>(k) * dx_);
    cs_[k] = {0.5 * (x.t11 + x.t22), x.t12};
    ints_[k] = {x.j1 - sigma_ * x.j2, x.j2, x.g11, x.g12, x.g22};
  }
}

template <bool kJ>
Transition TransitionTable::WithIntegrals(double t) const {
  size_t k;
  double d;
  Transition r = Compose(t, &k, &d);
  const NodeCs& a = cs_[k];
  const NodeIntegrals& in = ints_[k];
  if constexpr (kJ) {
    double jc, js;
    Poly2<kJDegree>(j_coef_.data(), d, &jc, &js);
    const double jct = in.jc + (a.c * jc + kappa_ * (a.s * js));
    const double jst = in.js + (a.c * js + a.s * jc);
    r.j2 = jst;
    r.j1 = jct + sigma_ * jst;
  }
  double ga, gb, gd, unused;
  Poly2<kGDegree>(g_coef_.data(), d, &ga, &gb);
  Poly2<kGDegree>(g22_coef_.data(), d, &gd, &unused);
  // T(a)^T G(d) T(a) with T(a) the node's transition.
  const double k11 = a.c + sigma_ * a.s, k12 = a.s, k21 = -w2_ * a.s, k22 = a.c - sigma_ * a.s;
  const double m11 = ga * k11 + gb * k21, m12 = ga * k12 + gb * k22;
  const double m21 = gb * k11 + gd * k21, m22 = gb * k12 + gd * k22;
  r.g11 = in.g11 + (k11 * m11 + k21 * m21);
  r.g12 = in.g12 + (k11 * m12 + k21 * m22);
  r.g22 = in.g22 + (k12 * m12 + k22 * m22);
  return r;
}

template Transition TransitionTable::WithIntegrals<true>(double) const;
template Transition TransitionTable::WithIntegrals<false>(double) const;

}  // namespace vida::dynamics
