#include "engine/dynamics/event_location.h"

#include <algorithm>
#include <cmath>

namespace vida::dynamics {

EventLocator::EventLocator(const std::vector<ModeSet>& sets, const SegmentArrays& seg,
                           size_t bumpers)
    : sets_(sets), seg_(seg), set_(&sets[0]) {
  terms_.resize(bumpers);
  total2_.assign(bumpers, 0.0);
}

template <int kOrder>
ProbeValue EventLocator::Eval(const Probe& pr, double t) {
  EnsureSegment();
  const ModeSet& s = *set_;
  if (t == 0) return EvalWith<kOrder>(pr, t, [](int) { return Transition{}; });
  if (step_ && t == h_) return EvalWith<kOrder>(pr, t, [&](int i) { return step_[i]; });
  const TransitionTable* tab = tables_;
  return EvalWith<kOrder>(
      pr, t, [&](int i) { return tab[i].tabulated() ? tab[i].At(t) : s.osc[i].At(t); });
}

template <int kOrder, typename At>
ProbeValue EventLocator::EvalWith(const Probe& pr, double t, At at) const {
  const ModeSet& s = *set_;
  const ProbeWeights& w = s.probe[pr.b];
  const SegmentArrays& g = seg_;
  double f = pr.k0 + pr.k1 * t, df = pr.k1, d2f = 0, d3f = 0;
  if (!held(pr.b)) {
    // A free node's probe is its displacement: w_qd = w_qdd = 0, and leaving out their zero
    // terms changes no value (at most the sign of a zero sum), so the same bits follow. The
    // arrays through local pointers: `at` may call libm (a mode without a table), after which
    // the compiler would reload every member's data pointer.
    const double *u0 = g.u0.data(), *v0 = g.v0.data(), *c0 = g.c0.data(), *c1 = g.c1.data(),
                 *p0 = g.p0.data(), *p1 = g.p1.data(), *w2s = s.w2.data(),
                 *tss = s.two_sigma.data(), *wqs = w.w_q.data();
    for (const int i : w.modes) {
      const Transition tr = at(i);
      const double q = tr.t11 * u0[i] + tr.t12 * v0[i] + c0[i] + c1[i] * t;
      const double qd = tr.t21 * u0[i] + tr.t22 * v0[i] + c1[i];
      const double wq = wqs[i];
      f += wq * q;
      df += wq * qd;
      if constexpr (kOrder >= 2) {
        const double w2 = w2s[i], ts = tss[i];
        const double q2 = p0[i] + p1[i] * t - ts * qd - w2 * q;
        d2f += wq * q2;
        if constexpr (kOrder >= 3) d3f += wq * (p1[i] - ts * q2 - w2 * qd);
      }
    }
    return {pr.side * f - pr.offset, pr.side * df, pr.side * d2f, pr.side * d3f};
  }
  const double *u0 = g.u0.data(), *v0 = g.v0.data(), *c0 = g.c0.data(), *c1 = g.c1.data(),
               *p0 = g.p0.data(), *p1 = g.p1.data(), *w2s = s.w2.data(), *tss = s.two_sigma.data(),
               *wq = w.w_q.data(), *wqd = w.w_qd.data(), *wqdd = w.w_qdd.data();
  for (const int i : w.modes) {
    const Transition tr = at(i);
    const double q = tr.t11 * u0[i] + tr.t12 * v0[i] + c0[i] + c1[i] * t;
    const double qd = tr.t21 * u0[i] + tr.t22 * v0[i] + c1[i];
    const double w2 = w2s[i], ts = tss[i];
    const double q2 = p0[i] + p1[i] * t - ts * qd - w2 * q;
    const double q3 = p1[i] - ts * q2 - w2 * qd;
    f += wq[i] * q + wqd[i] * qd + wqdd[i] * q2;
    df += wq[i] * qd + wqd[i] * q2 + wqdd[i] * q3;
    if constexpr (kOrder >= 2) {
      const double q4 = -ts * q3 - w2 * q2;
      d2f += wq[i] * q2 + wqd[i] * q3 + wqdd[i] * q4;
      if constexpr (kOrder >= 3) {
        const double q5 = -ts * q4 - w2 * q3;
        d3f += wq[i] * q3 + wqd[i] * q4 + wqdd[i] * q5;
      }
    }
  }
  return {pr.side * f - pr.offset, pr.side * df, pr.side * d2f, pr.side * d3f};
}

namespace {

// e^{-x} for x >= 0 (a decay factor of a bound). Below x = 1/8 its Taylor polynomial of degree
// 12, which bounds it from above (the partial sums of an alternating series with decreasing
// terms that end in a positive term lie above its sum) by less than x^13 / 13! < 1e-21, far
// below one rounding: libm's exp within its own rounding, without its call.
double Decay(double x) {
  if (!(x < 0.125)) return std::exp(-x);
  constexpr double kC[13] = {1.0,
                             -1.0,
                             1.0 / 2,
                             -1.0 / 6,
                             1.0 / 24,
                             -1.0 / 120,
                             1.0 / 720,
                             -1.0 / 5040,
                             1.0 / 40320,
                             -1.0 / 362880,
                             1.0 / 3628800,
                             -1.0 / 39916800,
                             1.0 / 479001600};
  double p = kC[12];
  for (int j = 11; j >= 0; --j) p = p * x + kC[j];
  return p;
}

}  // namespace

double EventLocator::Bound(const Probe& pr, int k, double a) {
  // |f^(k)| <= sum |w| |q_h^(k + order)|: the particular part is linear in t, so for k >= 2
  // only the homogeneous part contributes. Terms too small to matter are not decayed (an
  // upper bound still), which saves their exponentials.
  const ModeSet& s = *set_;
  std::vector<Term>& terms = terms_[pr.b];
  if (!(terms_valid_ & (1u << pr.b))) {
    EnsureSegment();
    const ProbeWeights& w = s.probe[pr.b];
    terms.clear();
    double total2 = 0;
    for (const int i : w.modes) {
      const Oscillator::BoundTerms bt = s.osc[i].Terms(seg_.u0[i], seg_.v0[i]);
      for (int j = 0; j < bt.n; ++j) {
        Term t{bt.amp[j],          bt.base[j],          bt.rate[j],
               std::abs(w.w_q(i)), std::abs(w.w_qd(i)), std::abs(w.w_qdd(i))};
        // BoundFromTerms' coefficient for k = 2, in its order of operations.
        const double p = 1.0 * t.base * t.base;
        t.coef2 = t.amp * p * (t.w0 + t.base * (t.w1 + t.base * t.w2));
        total2 += t.coef2;
        terms.push_back(t);
      }
    }
    total2_[pr.b] = total2;
    terms_valid_ |= 1u << pr.b;
  }
  LastBound& last = last_bound_;
  if (last.k == k && last.b == pr.b && last.a == a) return last.value;
  double value;
  if (k == 2) {  // BoundFromTerms(terms, 2, a) from the kept coefficients
    const double total = total2_[pr.b];
    if (a <= 0) {
      value = total * (1.0 + 1e-12) + 1e-300;
    } else {
      double b = 0;
      for (const Term& t : terms)
        b += t.coef2 < 1e-6 * total ? t.coef2 : t.coef2 * Decay(t.rate * a);
      value = b * (1.0 + 1e-12) + 1e-300;
    }
  } else {
    value = BoundFromTerms(terms, k, a);
  }
  last = {pr.b, k, a, value};
  return last.value;
}

double EventLocator::BoundFromTerms(std::vector<Term>& terms, int k, double a) {
  double total = 0;
  for (Term& t : terms) {
    double p = 1.0;
    for (int j = 0; j < k; ++j) p *= t.base;
    t.coef = t.amp * p * (t.w0 + t.base * (t.w1 + t.base * t.w2));
    total += t.coef;
  }
  if (a <= 0) return total * (1.0 + 1e-12) + 1e-300;
  double b = 0;
  for (const Term& t : terms) b += t.coef < 1e-6 * total ? t.coef : t.coef * Decay(t.rate * a);
  return b * (1.0 + 1e-12) + 1e-300;
}

// After an event the probe starts at f ~ 0. Returns a time up to which f < 0 is guaranteed
// by a Taylor bound on the first derivative of f that does not vanish (a rebound moves away
// at first order; a release from sustained contact at second or third order), or 0 when the
// motion heads into the bumper at once. Rounding-level first and second derivatives
// (below 1e-12 m/s and 1e-9 m/s^2 on the displacement scale) are taken as zero.
double EventLocator::SafeStart(const Probe& pr, double len) {
  const ProbeValue v = Eval(pr, 0.0);
  const double tiny1 = 1e-12, tiny2 = 1e-9;
  double t = 0;
  if (v.df < -tiny1) t = std::max(t, 2.0 * -v.df / Bound(pr, 2, 0.0));
  if (v.df < tiny1 && v.d2f < -tiny2) t = std::max(t, 3.0 * -v.d2f / Bound(pr, 3, 0.0));
  if (v.df < tiny1 && v.d2f < tiny2 && v.d3f < 0) t = std::max(t, 4.0 * -v.d3f / Bound(pr, 4, 0.0));
  return std::min(0.5 * t, len);
}

double EventLocator::Refine(const Probe& pr, double a, double fa, double dfa, double d2fa, double b,
                            double fb) {
  // Safeguarded Newton on f(a) < 0 <= f(b), started from the root of the quadratic Taylor
  // model at a (f(a), f'(a), f''(a): the search evaluated them), else from the secant point,
  // with bisection when a step leaves the bracket. Returns a time with f >= 0 within 1e-14 s
  // of the root.
  constexpr double kTol = 1e-14;
  double x = fb > fa ? a + (b - a) * (-fa) / (fb - fa) : 0.5 * (a + b);
  // fa + dfa tau + d2fa tau^2 / 2 = 0: tau = -2 fa / (dfa + sqrt(dfa^2 - 2 d2fa fa)).
  const double disc = dfa * dfa - 2.0 * d2fa * fa;
  if (disc >= 0) {
    const double den = dfa + std::sqrt(disc);
    if (den > 0) {
      const double xq = a + (-2.0 * fa) / den;
      if (xq > a && xq < b) x = xq;
    }
  }
  if (!(x > a && x < b)) x = 0.5 * (a + b);
  for (int it = 0; it < 100 && b - a > kTol; ++it) {
    const ProbeValue v = Eval<1>(pr, x);
    const double dx = v.df > 0 ? v.f / v.df : kNoEvent;  // distance to the root, s
    if (v.f >= 0) {
      b = x;
      if (dx < kTol) return x;
    } else {
      a = x;
    }
    if (b - a <= kTol) break;
    double nx = x - dx;
    if (v.f < 0 && -dx < kTol) nx = x - 2 * dx + 0.1 * kTol;  // just across the root
    if (!(nx > a && nx < b)) nx = 0.5 * (a + b);
    x = nx;
  }
  return b;
}

namespace {

// Where to split [a, b]: a bit after the crossing that the local Taylor model
// c0 + c1 t + c2 t^2 (t from a) predicts, so that the left part is small; the midpoint when
// it predicts none nearby.
double SplitPoint(double a, double b, double c0, double c1, double c2) {
  const double w = b - a;
  double t = kNoEvent;
  if (c2 != 0) {
    const double disc = c1 * c1 - 4 * c2 * c0;
    if (disc >= 0) {
      const double r = std::sqrt(disc);
      for (double x : {(-c1 - r) / (2 * c2), (-c1 + r) / (2 * c2)})
        if (x > 0) t = std::min(t, x);
    }
  } else if (c1 > 0) {
    t = -c0 / c1;
  }
  if (t < 0.4 * w) return a + std::max(1.25 * t, w / 64);
  return 0.5 * (a + b);
}

}  // namespace

// First t in [a, b] where the probe reaches 0, or kNoEvent. REQUIRES f(a) < 0.
double EventLocator::FindFirst(const Probe& pr, double a, double b) {
  const double t_min = std::max(1e-13, 1e-10 * (b - a));
  const ProbeValue va = Eval<2>(pr, a), vb = Eval<1>(pr, b);
  std::vector<Interval>& stack = stack_;
  stack.clear();
  stack.push_back({a, va.f, va.df, b, vb.f, va.d2f});
  while (!stack.empty()) {
    const Interval iv = stack.back();
    stack.pop_back();
    const double w = iv.b - iv.a;
    const double bound = Bound(pr, 2, iv.a);
    if (std::max(iv.fa, iv.fb) + bound * w * w / 8.0 < 0) continue;  // no crossing possible
    const bool monotone = std::abs(iv.dfa) > bound * w;
    if (iv.fb >= 0 && (monotone || w < t_min))
      return Refine(pr, iv.a, iv.fa, iv.dfa, iv.d2fa, iv.b, iv.fb);
    if (monotone || w < t_min) continue;  // monotone with both ends below, or below resolution
    const double m = SplitPoint(iv.a, iv.b, iv.fa, iv.dfa, 0.5 * iv.d2fa);
    const ProbeValue vm = Eval<2>(pr, m);
    stack.push_back({m, vm.f, vm.df, iv.b, iv.fb, vm.d2f});
    stack.push_back({iv.a, iv.fa, iv.dfa, m, vm.f, iv.d2fa});  // left part first
  }
  return kNoEvent;
}

double EventLocator::EndDisplacement(const FreeNode& node, double len) {
  if (sums_) return sums_->end_disp[node.b];
  return Eval<1>({node.b, 1.0, 0, 0, node.gap}, len).f + node.gap;
}

Event EventLocator::FirstImpact(const FreeNode& node, double len, const Vec& q, const Vec& qd) {
  const ModeSet& s = *set_;
  const size_t b = node.b;
  const ProbeWeights& w = s.probe[b];
  Event ev{kNoEvent, b, 0};
  // B bounds |g''| over the segment; g0, v0: the node's displacement and velocity now.
  double b2 = 0;
  if (sums_) {
    b2 = sums_->b2[b];
  } else {
    for (const int i : w.modes)
      b2 += std::abs(w.w_q(i)) * s.osc[i].SecondDerivativeBound(seg_.u0[i], seg_.v0[i]);
  }
  const double g0 = start_disp_ ? start_disp_[b] : w.w_q.dot(q);
  if (!node.fresh) {
    // Both sides at once: |g| <= max(|g(0)|, |g(len)|) + B len^2 / 8.
    const double g1 = EndDisplacement(node, len);
    if (std::max(std::abs(g0), std::abs(g1)) + b2 * len * len / 8.0 < node.gap) return ev;
  }
  // |g(t) - g0 - v0 t| <= B t^2 / 2 rules a side out without evaluating anything.
  const double reach = std::abs(w.w_q.dot(qd)) * len + 0.5 * b2 * len * len;
  for (int side : {1, -1}) {
    const bool here = node.fresh && side == node.side;
    if (!here && side * g0 + reach < node.gap) continue;
    const Probe pr{b, static_cast<double>(side), 0, 0, node.gap};
    double start = 0;
    if (here) {
      start = SafeStart(pr, len);
      if (start <= 0) {  // heading into the bumper already
        ev = {0, b, side};
        continue;
      }
    }
    const double t = FindFirst(pr, start, len);
    if (t < ev.t) ev = {t, b, side};
  }
  return ev;
}

double EventLocator::FirstRelease(const Probe& pr, double len) {
  const double f0 = Eval<1>(pr, 0).f;
  if (f0 >= 0) return 0;
  const double f1 = Eval<1>(pr, len).f;
  const double bound = Bound(pr, 2, 0.0);
  if (std::max(f0, f1) + bound * len * len / 8.0 >= 0) return FindFirst(pr, 0, len);
  return kNoEvent;
}

}  // namespace vida::dynamics
