#include "engine/dynamics/modal_step.h"

#include <cmath>
#include <type_traits>

namespace vida::dynamics {

namespace ei = Eigen::internal;
using Packet = ei::packet_traits<double>::type;
constexpr size_t kLanes = static_cast<size_t>(ei::packet_traits<double>::size);

namespace {

// int_0^h s T21(s) ds and int_0^h s T22(s) ds (= h T11(h) - J1(h) and h T12(h) - J2(h), by
// parts). For rho h <= 1 (rho the spectral radius of the mode's system) from the Taylor series
// of T12 (s'' = -2 sigma s' - w^2 s, as transition_table.h; T21 = -w^2 s, T22 = s'), whose
// n-th coefficient is below rho^(n-1) / (n-1)!: 40 terms leave less than 1e-47 relative. The
// closed forms' difference loses ~1 / (rho h)^2 of its digits there (1e-12 at rho h = 0.01);
// above rho h = 1 it loses at most a few bits and is used.
struct Moments {
  double t21, t22;
};
Moments FirstMoments(const Oscillator& o, double h, const Transition& at_h) {
  const double sigma = o.sigma(), w2 = o.omega() * o.omega(), kappa = o.kappa();
  const double rho = kappa > 0 ? sigma + std::sqrt(kappa) : o.omega();
  if (rho * h > 1.0) return {h * at_h.t11 - at_h.j1, h * at_h.t12 - at_h.j2};
  constexpr int kTerms = 40;
  double a[kTerms + 2] = {0.0, 1.0};
  for (int n = 0; n + 2 <= kTerms + 1; ++n)
    a[n + 2] = -(2.0 * sigma * (n + 1) * a[n + 1] + w2 * a[n]) / ((n + 1.0) * (n + 2.0));
  // Summed from the smallest term up.
  double m21 = 0, m22 = 0;
  for (int n = kTerms - 1; n >= 0; --n) {
    const double hn = std::pow(h, n + 2) / (n + 2);
    m21 += -w2 * a[n] * hn;
    m22 += (n + 1) * a[n + 1] * hn;
  }
  return {m21, m22};
}

}  // namespace

void StepArrays::Fill(const ModeSet& set, double h) {
  const size_t m = set.osc.size();
  tr.clear();
  pairs.assign((m + kLanes - 1) / kLanes, Pair{});
  in_c_sum = dam_c2_sum = 0;
  for (size_t i = 0; i < m; ++i) {
    const Oscillator& o = set.osc[i];
    const Transition x = o.AtWithIntegrals(h);
    tr.push_back(x);
    Pair& p = pairs[i / kLanes];
    const size_t l = i % kLanes;
    const double ng = set.neg_gamma[i], ts = set.two_sigma[i];
    p.ng[l] = ng;
    p.iw2[l] = set.inv_w2[i];
    p.ts[l] = ts;
    p.t11[l] = x.t11;
    p.t12[l] = x.t12;
    p.t21[l] = x.t21;
    p.t22[l] = x.t22;
    const Moments mom = FirstMoments(o, h, x);
    p.in_u[l] = ng * mom.t21;
    p.in_v[l] = ng * mom.t22;
    const double kappa = ng * set.inv_w2[i];
    in_c_sum += ng * kappa * (0.5 * h * h);
    p.dam_uu[l] = ts * x.g11;
    p.dam_uv[l] = 2.0 * ts * x.g12;
    p.dam_vv[l] = ts * x.g22;
    p.dam_c1[l] = 2.0 * ts * kappa;
    dam_c2_sum += ts * kappa * kappa * h;
    const Oscillator::SecondDerivativeForm f = o.SecondDerivativeCoefficients();
    p.bound_a1[l] = f.a1;
    p.bound_b1[l] = f.b1;
    p.bound_a2[l] = f.a2;
    p.bound_b2[l] = f.b2;
    const Index r = static_cast<Index>(i);
    p.peak_stress[l] = r < set.stress.bound_coef.size() ? set.stress.bound_coef(r) : 0.0;
    p.peak_support[l] = r < set.support.bound_coef.size() ? set.support.bound_coef(r) : 0.0;
    for (size_t b = 0; b < set.probe.size() && b < kMaxProbes; ++b) {
      p.wq[b][l] = set.probe[b].w_q(r);
      p.awq[b][l] = std::abs(p.wq[b][l]);
    }
  }
}

SegmentArrays::SegmentArrays(size_t modes) {
  for (ModeDoubles* v : {&c0, &c1, &u0, &v0, &p0, &p1}) v->assign(modes, 0.0);
}

template <ModalPath kPath>
void BeginSegment(const ModeSet& s, bool p0_given, double a0, double slope, const double* qp,
                  const double* qdp, SegmentArrays& seg) {
  const size_t m = s.osc.size();
  const double* __restrict ng = s.neg_gamma.data();
  const double* __restrict iw2 = s.inv_w2.data();
  const double* __restrict ts = s.two_sigma.data();
  const double* __restrict q = qp;
  const double* __restrict qd = qdp;
  double* __restrict p0 = seg.p0.data();
  double* __restrict p1 = seg.p1.data();
  double* __restrict c0 = seg.c0.data();
  double* __restrict c1 = seg.c1.data();
  double* __restrict u0 = seg.u0.data();
  double* __restrict v0 = seg.v0.data();
  size_t i = 0;
  if constexpr (kPath == ModalPath::kPackets) {
    // The loop below on two modes at a time: the same operations per mode, so the same bits.
    const Packet pa0 = ei::pset1<Packet>(a0), psl = ei::pset1<Packet>(slope);
    for (; i + kLanes <= m; i += kLanes) {
      const Packet NG = ei::ploadu<Packet>(ng + i), IW2 = ei::ploadu<Packet>(iw2 + i);
      Packet P0;
      if (p0_given) {
        P0 = ei::ploadu<Packet>(p0 + i);
      } else {
        P0 = ei::pmul(NG, pa0);
        ei::pstoreu(p0 + i, P0);
      }
      const Packet P1 = ei::pmul(NG, psl);
      const Packet C1 = ei::pmul(P1, IW2);
      const Packet C0 = ei::pmul(ei::psub(P0, ei::pmul(ei::ploadu<Packet>(ts + i), C1)), IW2);
      ei::pstoreu(p1 + i, P1);
      ei::pstoreu(c1 + i, C1);
      ei::pstoreu(c0 + i, C0);
      ei::pstoreu(u0 + i, ei::psub(ei::ploadu<Packet>(q + i), C0));
      ei::pstoreu(v0 + i, ei::psub(ei::ploadu<Packet>(qd + i), C1));
    }
  }
  for (; i < m; ++i) {  // the scalar path, and the odd mode left by the packets
    if (!p0_given) p0[i] = ng[i] * a0;
    p1[i] = ng[i] * slope;
    c1[i] = p1[i] * iw2[i];
    c0[i] = (p0[i] - ts[i] * c1[i]) * iw2[i];
    u0[i] = q[i] - c0[i];
    v0[i] = qd[i] - c1[i];
  }
}

namespace {

// SteadyStep for kProbes bumpers.
template <ModalPath kPath, size_t kProbes, bool kWrite>
void SteadyStepFor(const ModeSet& s, const StepArrays& a, bool p0_given, double h, double a0,
                   double slope, const double* qp, const double* qdp, SegmentArrays& seg,
                   double* q1p, double* qd1p, StepSums& r) {
  const size_t m = s.osc.size();
  const StepArrays::Pair* __restrict k = a.pairs.data();
  const double* __restrict q = qp;
  const double* __restrict qd = qdp;
  double* __restrict p0 = seg.p0.data();
  double* __restrict p1 = seg.p1.data();
  double* __restrict c0 = seg.c0.data();
  double* __restrict c1 = seg.c1.data();
  double* __restrict u0 = seg.u0.data();
  double* __restrict v0 = seg.v0.data();
  double* __restrict q1 = q1p;
  double* __restrict qd1 = qd1p;
  // Per lane: the sums of ng (q1 - q), of the slope's term, of de_dam, of the peak bounds and
  // per bumper of w_q q1 and |w_q| sdb.
  alignas(16) double sum_dq[kLanes] = {}, sum_sl[kLanes] = {}, sum_dam[kLanes] = {},
                     sum_daml[kLanes] = {}, sum_stress[kLanes] = {}, sum_support[kLanes] = {};
  alignas(16) double sum_g[kProbes][kLanes] = {}, sum_b2[kProbes][kLanes] = {};
  size_t i = 0;
  if constexpr (kPath == ModalPath::kPackets) {
    // The scalar loop below on kLanes modes at a time: the same operations per mode.
    const Packet pa0 = ei::pset1<Packet>(a0), psl = ei::pset1<Packet>(slope),
                 ph = ei::pset1<Packet>(h);
    Packet DQ = ei::pzero(pa0), SL = DQ, DAM = DQ, DAML = DQ, STRESS = DQ, SUPPORT = DQ;
    Packet G[kProbes], B2[kProbes];
    for (size_t b = 0; b < kProbes; ++b) G[b] = B2[b] = DQ;
    for (; i + kLanes <= m; i += kLanes) {
      const StepArrays::Pair& c = k[i / kLanes];
      const auto ld = [](const double* x) { return ei::pload<Packet>(x); };
      const Packet NG = ld(c.ng), IW2 = ld(c.iw2);
      Packet P0;
      if (p0_given) {
        P0 = ld(p0 + i);
      } else {
        P0 = ei::pmul(NG, pa0);
        if constexpr (kWrite) ei::pstore(p0 + i, P0);
      }
      const Packet P1 = ei::pmul(NG, psl);
      const Packet C1 = ei::pmul(P1, IW2);
      const Packet C0 = ei::pmul(ei::psub(P0, ei::pmul(ld(c.ts), C1)), IW2);
      const Packet Q = ld(q + i);
      const Packet U = ei::psub(Q, C0), V = ei::psub(ld(qd + i), C1);
      if constexpr (kWrite) {
        ei::pstore(p1 + i, P1);
        ei::pstore(c1 + i, C1);
        ei::pstore(c0 + i, C0);
        ei::pstore(u0 + i, U);
        ei::pstore(v0 + i, V);
      }
      const Packet QH = ei::padd(ei::pmul(ld(c.t11), U), ei::pmul(ld(c.t12), V));
      const Packet Q1 = ei::padd(ei::padd(QH, C0), ei::pmul(C1, ph));
      ei::pstore(q1 + i, Q1);
      const Packet ABS_Q1 = ei::pabs(Q1);
      STRESS = ei::padd(STRESS, ei::pmul(ld(c.peak_stress), ABS_Q1));
      SUPPORT = ei::padd(SUPPORT, ei::pmul(ld(c.peak_support), ABS_Q1));
      ei::pstore(qd1 + i, ei::padd(ei::padd(ei::pmul(ld(c.t21), U), ei::pmul(ld(c.t22), V)), C1));
      DQ = ei::padd(DQ, ei::pmul(NG, ei::psub(Q1, Q)));
      SL = ei::padd(SL, ei::padd(ei::pmul(ld(c.in_u), U), ei::pmul(ld(c.in_v), V)));
      DAM = ei::padd(
          DAM, ei::padd(ei::pmul(U, ei::padd(ei::pmul(ld(c.dam_uu), U), ei::pmul(ld(c.dam_uv), V))),
                        ei::pmul(ei::pmul(ld(c.dam_vv), V), V)));
      DAML = ei::padd(DAML, ei::pmul(ld(c.dam_c1), ei::psub(QH, U)));
      const Packet SDB =
          ei::padd(ei::pabs(ei::padd(ei::pmul(ld(c.bound_a1), U), ei::pmul(ld(c.bound_b1), V))),
                   ei::pabs(ei::padd(ei::pmul(ld(c.bound_a2), U), ei::pmul(ld(c.bound_b2), V))));
      for (size_t b = 0; b < kProbes; ++b) {
        G[b] = ei::padd(G[b], ei::pmul(ld(c.wq[b]), Q1));
        B2[b] = ei::padd(B2[b], ei::pmul(ld(c.awq[b]), SDB));
      }
    }
    ei::pstore(sum_dq, DQ);
    ei::pstore(sum_sl, SL);
    ei::pstore(sum_dam, DAM);
    ei::pstore(sum_daml, DAML);
    ei::pstore(sum_stress, STRESS);
    ei::pstore(sum_support, SUPPORT);
    for (size_t b = 0; b < kProbes; ++b) {
      ei::pstore(sum_g[b], G[b]);
      ei::pstore(sum_b2[b], B2[b]);
    }
  }
  for (; i < m; ++i) {  // the scalar path, and the odd mode left by the packets
    const StepArrays::Pair& c = k[i / kLanes];
    const size_t l = i % kLanes;
    const double pp0 = p0_given ? p0[i] : c.ng[l] * a0;
    const double pp1 = c.ng[l] * slope;
    const double cc = pp1 * c.iw2[l];
    const double cc0 = (pp0 - c.ts[l] * cc) * c.iw2[l];
    const double u = q[i] - cc0, v = qd[i] - cc;
    if constexpr (kWrite) {
      if (!p0_given) p0[i] = pp0;
      p1[i] = pp1;
      c1[i] = cc;
      c0[i] = cc0;
      u0[i] = u;
      v0[i] = v;
    }
    const double qh = c.t11[l] * u + c.t12[l] * v;
    q1[i] = (qh + cc0) + cc * h;
    sum_stress[l] += c.peak_stress[l] * std::abs(q1[i]);
    sum_support[l] += c.peak_support[l] * std::abs(q1[i]);
    qd1[i] = (c.t21[l] * u + c.t22[l] * v) + cc;
    sum_dq[l] += c.ng[l] * (q1[i] - q[i]);
    sum_sl[l] += c.in_u[l] * u + c.in_v[l] * v;
    sum_dam[l] += u * (c.dam_uu[l] * u + c.dam_uv[l] * v) + (c.dam_vv[l] * v) * v;
    sum_daml[l] += c.dam_c1[l] * (qh - u);
    const double sdb = std::abs(c.bound_a1[l] * u + c.bound_b1[l] * v) +
                       std::abs(c.bound_a2[l] * u + c.bound_b2[l] * v);
    for (size_t b = 0; b < kProbes; ++b) {
      sum_g[b][l] += c.wq[b][l] * q1[i];
      sum_b2[b][l] += c.awq[b][l] * sdb;
    }
  }
  static_assert(kLanes == 2);
  r.de_in = a0 * (sum_dq[0] + sum_dq[1]) + slope * ((sum_sl[0] + sum_sl[1]) + slope * a.in_c_sum);
  r.de_dam =
      (sum_dam[0] + sum_dam[1]) + slope * ((sum_daml[0] + sum_daml[1]) + slope * a.dam_c2_sum);
  r.stress_bound = sum_stress[0] + sum_stress[1];
  r.support_bound = sum_support[0] + sum_support[1];
  for (size_t b = 0; b < kProbes; ++b) {
    r.end_disp[b] = sum_g[b][0] + sum_g[b][1];
    r.b2[b] = sum_b2[b][0] + sum_b2[b][1];
  }
}

}  // namespace

template <ModalPath kPath>
void SteadyStep(const ModeSet& s, const StepArrays& a, bool p0_given, double h, double a0,
                double slope, const double* q, const double* qd, SegmentArrays& seg, size_t probes,
                double* q1, double* qd1, StepSums* sums, bool write_segment) {
  // The bumpers' sums in registers: one, two, three bumpers, or room for all.
  const auto run = [&](auto probes_c, auto write_c) {
    SteadyStepFor<kPath, decltype(probes_c)::value, decltype(write_c)::value>(
        s, a, p0_given, h, a0, slope, q, qd, seg, q1, qd1, *sums);
  };
  const auto with = [&](auto write_c) {
    switch (probes) {
      case 1:
        return run(std::integral_constant<size_t, 1>{}, write_c);
      case 2:
        return run(std::integral_constant<size_t, 2>{}, write_c);
      case 3:
        return run(std::integral_constant<size_t, 3>{}, write_c);
      default:
        return run(std::integral_constant<size_t, kMaxProbes>{}, write_c);
    }
  };
  if (write_segment) {
    with(std::true_type{});
  } else {
    with(std::false_type{});
  }
}

template void BeginSegment<ModalPath::kPackets>(const ModeSet&, bool, double, double, const double*,
                                                const double*, SegmentArrays&);
template void BeginSegment<ModalPath::kScalar>(const ModeSet&, bool, double, double, const double*,
                                               const double*, SegmentArrays&);
template void SteadyStep<ModalPath::kPackets>(const ModeSet&, const StepArrays&, bool, double,
                                              double, double, const double*, const double*,
                                              SegmentArrays&, size_t, double*, double*, StepSums*,
                                              bool);
template void SteadyStep<ModalPath::kScalar>(const ModeSet&, const StepArrays&, bool, double,
                                             double, double, const double*, const double*,
                                             SegmentArrays&, size_t, double*, double*, StepSums*,
                                             bool);

}  // namespace vida::dynamics
