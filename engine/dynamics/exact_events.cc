// The events of an exact run (exact_run.h): the velocity jumps of impacts (Newton's law along
// the impact law's direction, Eq. 10), the plastic stop that begins sustained contact, the
// simultaneous strike of several nodes, and the release, each with its saltation matrix
// (Mueller 1995) when tangents are followed.
#include <Eigen/LU>

#include "engine/dynamics/exact_run.h"

namespace vida::dynamics {

Vec ExactRun::Acceleration(const Vec& q, const Vec& qd, double a) const {
  const ModeSet& s = set();
  Vec acc(q.size());
  for (Index i = 0; i < q.size(); ++i) {
    const Oscillator& o = s.osc[static_cast<size_t>(i)];
    double lx = 0;
    for (size_t b = 0; b < bumpers(); ++b)
      if (held(b)) lx += s.load[b](i) * xg(b);
    acc(i) = -s.gamma(i) * a - lx - 2 * o.sigma() * qd(i) - o.omega() * o.omega() * q(i);
  }
  return acc;
}

const Vec& ExactRun::Direction(size_t b) {
  Vec& d = dir_[held_ * bumpers() + b];
  if (d.size() == 0) {
    // The law's jump on the moving DOFs of this set (the held nodes' reactions keep them
    // still), in modal coordinates.
    const ModeSet& s = set();
    const Index g = s.local[b];
    const Vec jump = o_.impact_law->Direction(s.mass, g);
    d = s.psi.transpose() * s.mass * jump / jump(g);
  }
  return d;
}

void ExactRun::Impact(size_t b, int side, double v_in) {
  // v_in > 0: speed towards bumper `side`. Node velocity goes from side*v_in to -cor*side*v_in.
  const double cor = cor_[b];
  const double ke0 = 0.5 * qd_.squaredNorm();
  const Vec& dir = Direction(b);
  const Vec qd_before = qd_;
  qd_ += dir * (-(1.0 + cor) * side * v_in);
  const double loss = ke0 - 0.5 * qd_.squaredNorm();  // Eq. (15), as a positive loss
  res_.e_imp += loss;
  res_.bumpers[b].e_imp += loss;
  demands_.Touch(b, t_ + tau_, v_in, set().impulse[b].dot(qd_ - qd_before), -loss, ke0,
                 /*rebound=*/true);
  const Vec& w = set().probe[b].w_q;
  if (tangent_) {
    // Saltation (Mueller 1995): d+ = R d + (f+ - R f-) (n.d) / (n.f-), with the reset
    // Jacobian R: dqd -> dqd - (1 + e) dir w.dqd, the surface normal n = side (w, 0) and the
    // vector fields f = (qd, qdd) on either side.
    const Vec acc_before = Acceleration(q_, qd_before, a_now_);
    const Vec top = qd_ - qd_before;
    const Vec bottom =
        Acceleration(q_, qd_, a_now_) - acc_before + (1.0 + cor) * w.dot(acc_before) * dir;
    const double v = w.dot(qd_before);
    const Eigen::RowVectorXd c = (w.transpose() * dq_) / v;
    dqd_ -= (1.0 + cor) * dir * (w.transpose() * dqd_);
    dq_ += top * c;
    dqd_ += bottom * c;
  }
  Log(ImpactEvent::Kind::kImpact, b, side, side * v_in, w.dot(qd_), -loss);
  side_[b] = side;
  fresh_ |= 1u << b;
}

void ExactRun::EnterContact(size_t b, int side) {
  // Plastic impulse (COR = 0, not counted as an impact), then hold the node.
  const ModeSet& from = set();
  const Vec& w = from.probe[b].w_q;
  const Vec& dir = Direction(b);
  const double v = w.dot(qd_);
  const double ke0 = 0.5 * qd_.squaredNorm();
  const Vec qd_before = qd_;
  qd_ += dir * (-v);
  const double loss = ke0 - 0.5 * qd_.squaredNorm();
  res_.e_imp += loss;
  res_.bumpers[b].e_imp += loss;
  demands_.Touch(b, t_ + tau_, std::max(0.0, side * v), from.impulse[b].dot(qd_ - qd_before), -loss,
                 ke0, /*rebound=*/false);
  Log(ImpactEvent::Kind::kContact, b, side, v, w.dot(qd_), -loss);
  const Mat& h = from.to_held[b];
  Vec qc = h * q_, qdc = h * qd_;
  Vec acc_before;
  if (tangent_) acc_before = Acceleration(q_, qd_before, a_now_);
  q_ = std::move(qc);
  qd_ = std::move(qdc);
  held_ |= 1u << b;
  side_[b] = side;
  if (tangent_) {
    // The reset x -> (H q, H (qd - dir w.qd)) into the held coordinates, with the saltation
    // term (f+ - R f-) (w.dq) / v; f+ is the held flow. A zero incoming speed (a release that
    // turns straight back) has no crossing time to perturb: the reset alone.
    Mat dq = h * dq_;
    Mat dqd = h * (dqd_ - dir * (w.transpose() * dqd_));
    if (v != 0) {
      const Vec top = qd_ - h * qd_before;
      const Vec bottom = Acceleration(q_, qd_, a_now_) - h * (acc_before - w.dot(acc_before) * dir);
      const Eigen::RowVectorXd c = (w.transpose() * dq_) / v;
      dq += top * c;
      dqd += bottom * c;
    }
    dq_ = std::move(dq);
    dqd_ = std::move(dqd);
  }
  fresh_ &= ~(1u << b);
}

void ExactRun::Strike(const std::vector<size_t>& group, const std::vector<int>& sides,
                      const std::vector<double>& v_in) {
  // One jump for all: xdot+ = xdot- + sum_j dir_j s_j with the s_j that give every struck
  // node at once its target velocity: -cor side v_in on a rebound, 0 on a contact entry.
  // Each node's velocity changes by sum_j (w_c . dir_j) s_j, so s solves A s = target - v.
  const ModeSet& s = set();
  const Index k = static_cast<Index>(group.size());
  Mat a(k, k);
  Vec rhs(k), v(k);
  std::vector<bool> hold(group.size());
  for (Index c = 0; c < k; ++c) {
    const size_t b = group[static_cast<size_t>(c)];
    hold[static_cast<size_t>(c)] = v_in[static_cast<size_t>(c)] < in_.bumpers_.v_min[b];
    v(c) = s.probe[b].w_q.dot(qd_);
    for (Index j = 0; j < k; ++j)
      a(c, j) = s.probe[b].w_q.dot(Direction(group[static_cast<size_t>(j)]));
    rhs(c) = hold[static_cast<size_t>(c)]
                 ? -v(c)
                 : -(1.0 + cor_[b]) * sides[static_cast<size_t>(c)] * v_in[static_cast<size_t>(c)];
  }
  const Vec sol = a.partialPivLu().solve(rhs);
  const double ke0 = 0.5 * qd_.squaredNorm();
  const Vec qd_before = qd_;
  for (Index j = 0; j < k; ++j) qd_ += Direction(group[static_cast<size_t>(j)]) * sol(j);
  res_.e_imp += ke0 - 0.5 * qd_.squaredNorm();
  // Each node's share of the change: the work of its own impulse, s_j dir_j . (qd- + qd+) / 2
  // (the shares add up to the total).
  const Vec mean = 0.5 * (qd_before + qd_);
  for (Index c = 0; c < k; ++c) {
    const size_t b = group[static_cast<size_t>(c)];
    const double de = sol(c) * Direction(b).dot(mean);
    res_.bumpers[b].e_imp -= de;
    const int side = sides[static_cast<size_t>(c)];
    side_[b] = side;
    const bool rebound = !hold[static_cast<size_t>(c)];
    demands_.Touch(b, t_ + tau_, v_in[static_cast<size_t>(c)], s.impulse[b].dot(qd_ - qd_before),
                   de, ke0, rebound);
    if (!rebound) {
      Log(ImpactEvent::Kind::kContact, b, side, v(c), s.probe[b].w_q.dot(qd_), de);
    } else {
      Log(ImpactEvent::Kind::kImpact, b, side, side * v_in[static_cast<size_t>(c)],
          s.probe[b].w_q.dot(qd_), de);
      fresh_ |= 1u << b;
    }
  }
  for (size_t c = 0; c < group.size(); ++c) {
    if (!hold[c]) continue;
    const size_t b = group[c];
    const Mat& h = set().to_held[b];
    Vec qc = h * q_, qdc = h * qd_;
    q_ = std::move(qc);
    qd_ = std::move(qdc);
    held_ |= 1u << b;
    fresh_ &= ~(1u << b);
  }
}

void ExactRun::Separate(size_t b) {
  const ModeSet& from = set();
  Vec q = from.to_free[b] * q_ + from.from_gap[b] * xg(b);
  Vec qd = from.to_free[b] * qd_;
  q_ = std::move(q);
  qd_ = std::move(qd);
  held_ &= ~(1u << b);
  fresh_ |= 1u << b;
  demands_.Release(b, t_ + tau_);
  if (tangent_) {  // the contact force is zero here: the two flows agree, no saltation term
    Mat dq = from.to_free[b] * dq_, dqd = from.to_free[b] * dqd_;
    dq_ = std::move(dq);
    dqd_ = std::move(dqd);
  }
  Log(ImpactEvent::Kind::kSeparation, b, side_[b], 0.0, set().probe[b].w_q.dot(qd_));
}

}  // namespace vida::dynamics
