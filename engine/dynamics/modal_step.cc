#include "engine/dynamics/modal_step.h"

namespace vida::dynamics {

namespace ei = Eigen::internal;
using Packet = ei::packet_traits<double>::type;
constexpr size_t kLanes = static_cast<size_t>(ei::packet_traits<double>::size);

void StepArrays::Fill(const std::vector<Oscillator>& osc, double h) {
  tr.clear();
  for (ModeDoubles* v : {&t11, &t12, &t21, &t22, &j1, &j2, &g11, &g12, &g22}) v->clear();
  for (const Oscillator& o : osc) {
    const Transition x = o.AtWithIntegrals(h);
    tr.push_back(x);
    t11.push_back(x.t11);
    t12.push_back(x.t12);
    t21.push_back(x.t21);
    t22.push_back(x.t22);
    j1.push_back(x.j1);
    j2.push_back(x.j2);
    g11.push_back(x.g11);
    g12.push_back(x.g12);
    g22.push_back(x.g22);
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

// AdvanceRecordStep's packet pass over the first modes (a multiple of kLanes); returns how many.
size_t AdvancePackets(const ModeSet& s, const StepArrays& a, double t, double a0, double slope,
                      const SegmentArrays& seg, double* qp, double* qdp, double& e_in_sum,
                      double& e_dam_sum) {
  const size_t m = s.osc.size();
  const double* __restrict ng = s.neg_gamma.data();
  const double* __restrict ts = s.two_sigma.data();
  const double* __restrict u0 = seg.u0.data();
  const double* __restrict v0 = seg.v0.data();
  const double* __restrict c0 = seg.c0.data();
  const double* __restrict c1 = seg.c1.data();
  double* __restrict q = qp;
  double* __restrict qd = qdp;
  const double *t11 = a.t11.data(), *t12 = a.t12.data(), *t21 = a.t21.data(), *t22 = a.t22.data(),
               *j1 = a.j1.data(), *j2 = a.j2.data(), *g11 = a.g11.data(), *g12 = a.g12.data(),
               *g22 = a.g22.data();
  // AdvanceMode's expressions on kLanes modes at a time, every array read once; the energy
  // terms added lane by lane, in mode order.
  const Packet pt = ei::pset1<Packet>(t), pa0 = ei::pset1<Packet>(a0),
               psl = ei::pset1<Packet>(slope), half = ei::pset1<Packet>(0.5),
               two = ei::pset1<Packet>(2.0);
  double e_in = e_in_sum, e_dam = e_dam_sum;
  double de_in[kLanes], de_dam[kLanes];
  size_t i = 0;
  for (; i + kLanes <= m; i += kLanes) {
    const Packet U = ei::ploadu<Packet>(u0 + i), V = ei::ploadu<Packet>(v0 + i),
                 C0 = ei::ploadu<Packet>(c0 + i), C1 = ei::ploadu<Packet>(c1 + i);
    const Packet qh = ei::padd(ei::pmul(ei::ploadu<Packet>(t11 + i), U),
                               ei::pmul(ei::ploadu<Packet>(t12 + i), V));
    const Packet q1 = ei::padd(ei::padd(qh, C0), ei::pmul(C1, pt));
    const Packet int_q = ei::padd(ei::padd(ei::padd(ei::pmul(ei::ploadu<Packet>(j1 + i), U),
                                                    ei::pmul(ei::ploadu<Packet>(j2 + i), V)),
                                           ei::pmul(C0, pt)),
                                  ei::pmul(ei::pmul(ei::pmul(half, C1), pt), pt));
    const Packet dq = ei::psub(q1, ei::ploadu<Packet>(q + i));
    ei::pstoreu(de_in, ei::pmul(ei::ploadu<Packet>(ng + i),
                                ei::padd(ei::pmul(pa0, dq),
                                         ei::pmul(psl, ei::psub(ei::pmul(pt, q1), int_q)))));
    const Packet g = ei::padd(
        ei::padd(
            ei::padd(ei::padd(ei::pmul(ei::pmul(ei::ploadu<Packet>(g11 + i), U), U),
                              ei::pmul(ei::pmul(ei::pmul(two, ei::ploadu<Packet>(g12 + i)), U), V)),
                     ei::pmul(ei::pmul(ei::ploadu<Packet>(g22 + i), V), V)),
            ei::pmul(ei::pmul(two, C1), ei::psub(qh, U))),
        ei::pmul(ei::pmul(C1, C1), pt));
    ei::pstoreu(de_dam, ei::pmul(ei::ploadu<Packet>(ts + i), g));
    ei::pstoreu(qd + i, ei::padd(ei::padd(ei::pmul(ei::ploadu<Packet>(t21 + i), U),
                                          ei::pmul(ei::ploadu<Packet>(t22 + i), V)),
                                 C1));
    ei::pstoreu(q + i, q1);
    for (size_t l = 0; l < kLanes; ++l) {
      e_in += de_in[l];
      e_dam += de_dam[l];
    }
  }
  e_in_sum = e_in;
  e_dam_sum = e_dam;
  return i;
}

}  // namespace

template <ModalPath kPath>
void AdvanceRecordStep(const ModeSet& s, const StepArrays& a, double t, double a0, double slope,
                       const SegmentArrays& seg, double* q, double* qd, double& e_in,
                       double& e_dam) {
  const size_t m = s.osc.size();
  size_t i = 0;
  if constexpr (kPath == ModalPath::kPackets)
    i = AdvancePackets(s, a, t, a0, slope, seg, q, qd, e_in, e_dam);
  double in = e_in, dam = e_dam;
  for (; i < m; ++i) {  // the scalar path, and the modes left by the packets
    double de_in, de_dam;
    AdvanceMode(a.At(i), seg.u0[i], seg.v0[i], seg.c0[i], seg.c1[i], t, a0, slope, s.neg_gamma[i],
                s.two_sigma[i], q[i], qd[i], de_in, de_dam);
    in += de_in;
    dam += de_dam;
  }
  e_in = in;
  e_dam = dam;
}

template void BeginSegment<ModalPath::kPackets>(const ModeSet&, bool, double, double, const double*,
                                                const double*, SegmentArrays&);
template void BeginSegment<ModalPath::kScalar>(const ModeSet&, bool, double, double, const double*,
                                               const double*, SegmentArrays&);
template void AdvanceRecordStep<ModalPath::kPackets>(const ModeSet&, const StepArrays&, double,
                                                     double, double, const SegmentArrays&, double*,
                                                     double*, double&, double&);
template void AdvanceRecordStep<ModalPath::kScalar>(const ModeSet&, const StepArrays&, double,
                                                    double, double, const SegmentArrays&, double*,
                                                    double*, double&, double&);

}  // namespace vida::dynamics
