#include "engine/dynamics/exact_integrator.h"

#include <chrono>
#include <cmath>
#include <limits>

#include <Eigen/Eigenvalues>

#include "engine/model/structure.h"

namespace vida::dynamics {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Symmetric submatrix without row/column g.
Mat Without(const Mat& a, Index g) {
  const Index n = a.rows();
  Mat r(n - 1, n - 1);
  for (Index i = 0, ii = 0; i < n; ++i) {
    if (i == g) continue;
    for (Index j = 0, jj = 0; j < n; ++j) {
      if (j == g) continue;
      r(ii, jj++) = a(i, j);
    }
    ++ii;
  }
  return r;
}

// Column g of a without row g.
Vec ColumnWithout(const Mat& a, Index g) {
  Vec r(a.rows() - 1);
  for (Index i = 0, ii = 0; i < a.rows(); ++i)
    if (i != g) r(ii++) = a(i, g);
  return r;
}

// Selection S_f (n-1 x n) removing DOF g.
Mat Selector(Index n, Index g) {
  Mat s = Mat::Zero(n - 1, n);
  for (Index i = 0, ii = 0; i < n; ++i)
    if (i != g) s(ii++, i) = 1.0;
  return s;
}

// Weights below 1e-12 of the largest are rounding noise of exact zeros (symmetry): they are
// set to zero, and the modes left with no weight are dropped from the probes.
void SelectProbeModes(ExactIntegrator::ModeSet& s) {
  s.probe_modes.clear();
  for (Index i = 0; i < s.w_q.size(); ++i) {
    // Compare each weight with the largest of its own kind scaled to the mode (the three
    // kinds have different units).
    bool any = false;
    for (Vec* w : {&s.w_q, &s.w_qd, &s.w_qdd}) {
      const double m = w->cwiseAbs().maxCoeff();
      if (std::abs((*w)(i)) <= 1e-12 * m) (*w)(i) = 0.0;
      any = any || (*w)(i) != 0.0;
    }
    if (any) s.probe_modes.push_back(static_cast<int>(i));
  }
}

std::vector<Oscillator> MakeOscillators(const Vec& omega, double alpha, double beta) {
  std::vector<Oscillator> osc;
  for (Index i = 0; i < omega.size(); ++i) {
    const double w = omega(i);
    osc.emplace_back(w, alpha / (2 * w) + beta * w / 2);
  }
  return osc;
}

}  // namespace

ExactIntegrator::ExactIntegrator(const model::Structure& s)
    : v_min_(s.spec().bumper.v_min), g_(s.bumper_dof()) {
  const Mat& m = s.mass();
  const Mat& k = s.stiffness();
  const Index n = m.rows();
  const model::Rayleigh& ray = s.rayleigh();
  const model::Modes& modes = s.modes();
  const Vec mr = m * s.influence();

  free_.osc = MakeOscillators(modes.omega, ray.alpha, ray.beta);
  free_.gamma = modes.participation;
  free_.load = Vec::Zero(n);
  free_.w_q = modes.phi.row(g_).transpose();
  free_.w_qd = Vec::Zero(n);
  free_.w_qdd = Vec::Zero(n);

  // The constrained system: node g held. Same Rayleigh coefficients, its own real modes.
  const Mat mff = Without(m, g_), kff = Without(k, g_);
  Eigen::GeneralizedSelfAdjointEigenSolver<Mat> es(kff, mff);
  VIDA_CHECK(es.info() == Eigen::Success, "constrained modal analysis failed");
  VIDA_CHECK(es.eigenvalues()(0) > 0, "constrained system has a mechanism");
  const Mat& psi = es.eigenvectors();
  const Vec wc = es.eigenvalues().cwiseSqrt();
  const Vec mfg = ColumnWithout(m, g_), kfg = ColumnWithout(k, g_);
  const Vec cfg = ray.alpha * mfg + ray.beta * kfg;
  Vec mr_f(n - 1);
  for (Index i = 0, ii = 0; i < n; ++i)
    if (i != g_) mr_f(ii++) = mr(i);
  held_.osc = MakeOscillators(wc, ray.alpha, ray.beta);
  held_.gamma = psi.transpose() * mr_f;
  held_.load = psi.transpose() * kfg;
  held_.w_q = held_.load;
  held_.w_qd = psi.transpose() * cfg;
  held_.w_qdd = psi.transpose() * mfg;
  mr_g_ = mr(g_);
  k_gg_ = k(g_, g_);
  SelectProbeModes(free_);
  SelectProbeModes(held_);

  const Mat sf = Selector(n, g_);
  to_held_ = psi.transpose() * mff * sf * modes.phi;
  to_free_ = modes.phi.transpose() * m * sf.transpose() * psi;
  Vec eg = Vec::Zero(n);
  eg(g_) = 1.0;
  from_gap_ = modes.phi.transpose() * m * eg;
  for (ImpactLawKind law : {ImpactLawKind::kMassImpulse, ImpactLawKind::kNodalVelocity}) {
    const Vec d = ImpactDirection(m, g_, law);
    // Modal velocity change per unit change of the node's velocity.
    impulse_dir_[static_cast<int>(law)] = modes.phi.transpose() * m * d / d(g_);
  }
}

Vec ExactIntegrator::FreeOmega() const {
  Vec w(free_.osc.size());
  for (size_t i = 0; i < free_.osc.size(); ++i) w(static_cast<Index>(i)) = free_.osc[i].omega();
  return w;
}

// The state and bookkeeping of one run. Not shared between threads.
class ExactRun {
 public:
  ExactRun(const ExactIntegrator& in, const SimulationOptions& o) : in_(in), o_(o) {}

  SimulationResult Go(const motion::Record& rec, const HistorySink& history);

 private:
  friend class ExactTrajectory;
  using ModeSet = ExactIntegrator::ModeSet;

  // Ends the run as timed out (SimulationOptions::deadline), saying where it was.
  void StopAtDeadline(const std::string& where);
  // Zero state and the cached transitions for steps of length h.
  void Start(double h);
  void CacheStep(double h);
  // Modal accelerations of the current set at (q, qd) under ground acceleration a.
  Vec Acceleration(const Vec& q, const Vec& qd, double a) const;

  // Values of a probe function f and its first two derivatives at one time.
  struct ProbeValue {
    double f, df, d2f, d3f;
  };
  // f(t) = side * (w_q.q + w_qd.qd + w_qdd.qdd + k0 + k1 t) - offset. Free flight: bumper
  // displacement minus the gap; held: the contact force's pulling component.
  struct Probe {
    double side = 1.0;
    double k0 = 0, k1 = 0;
    double offset = 0;
  };

  const ModeSet& set() const { return contact_ ? in_.held_ : in_.free_; }

  void BeginSegment(double a0, double slope);
  ProbeValue Eval(const Probe& pr, double t) const;
  double Bound(const Probe& pr, int k, double a) const;
  double SafeStart(const Probe& pr, double len) const;
  double FindFirst(const Probe& pr, double a, double b) const;
  double Refine(const Probe& pr, double a, double fa, double b, double fb) const;
  void AdvanceTo(double t, const Transition* cached);
  bool Step(double h, double a0, double slope);
  // After a step of length h: the clock, the step count, the peak displacement.
  void EndStep(double h) {
    t_ += h;
    ++res_.steps;
    res_.max_abs_disp = std::max(res_.max_abs_disp, std::abs(Displacement()));
  }
  double EndDisplacement(double len, const Transition* cached) const;
  const Transition* CacheFor(double tau) const {
    if (tau != 0) return nullptr;
    return contact_ ? cache_held_.data() : cache_free_.data();
  }
  double Mechanical() const;
  double Displacement() const;
  double Velocity() const;
  void Impact(int side, double v_in);
  void EnterContact(int side);
  void Separate();
  void Log(ImpactEvent::Kind kind, int side, double v0, double v1) {
    if (o_.keep_events) res_.events.push_back({kind, t_ + tau_, side, v0, v1});
  }
  Probe FreeProbe(int side) const { return {static_cast<double>(side), 0, 0, o_.gap}; }
  Probe HeldProbe() const {
    return {static_cast<double>(side_), in_.mr_g_ * a0_ + in_.k_gg_ * xg(), in_.mr_g_ * slope_, 0};
  }
  double xg() const { return side_ * o_.gap; }
  void Emit(double t_abs, const HistorySink& h);

  const ExactIntegrator& in_;
  const SimulationOptions& o_;
  SimulationResult res_;
  bool contact_ = false;
  int side_ = 0;          // bumper held (contact) or last touched (free flight)
  bool fresh_ = false;    // the segment starts on the bumper `side_` (just after an event)
  Vec q_, qd_;            // modal state of the current set
  double a0_ = 0, slope_ = 0;
  std::vector<ModalSegment> seg_;
  std::vector<double> p0_, p1_;
  std::vector<Transition> cache_free_, cache_held_;  // for the record step
  struct Term {
    double amp, base, rate, w0, w1, w2;
    double coef = 0;
  };
  mutable std::vector<Term> terms_;  // derivative-bound terms of the current segment
  mutable bool terms_valid_ = false;
  // Tangent vectors (columns) in the current set's modal coordinates, when tangent_.
  bool tangent_ = false;
  Mat dq_, dqd_;
  double a_now_ = 0;                        // ground acceleration at the current instant
  double h_ = 0;                            // record step
  const Transition* seg_cache_ = nullptr;  // T(h) of the current set, when the segment is h long
  double t_ = 0, tau_ = 0;  // start of the current step, time into it (for the event log)
};

void ExactRun::BeginSegment(double a0, double slope) {
  a0_ = a0;
  slope_ = slope;
  terms_valid_ = false;
  const ModeSet& s = set();
  const size_t m = s.osc.size();
  seg_.resize(m);
  p0_.resize(m);
  p1_.resize(m);
  const double x = contact_ ? xg() : 0.0;
  for (size_t i = 0; i < m; ++i) {
    p0_[i] = -s.gamma(i) * a0 - s.load(i) * x;
    p1_[i] = -s.gamma(i) * slope;
    seg_[i] = MakeSegment(s.osc[i], q_(i), qd_(i), p0_[i], p1_[i]);
  }
}

ExactRun::ProbeValue ExactRun::Eval(const Probe& pr, double t) const {
  const ModeSet& s = set();
  double f = pr.k0 + pr.k1 * t, df = pr.k1, d2f = 0, d3f = 0;
  for (const int i : s.probe_modes) {
    const Oscillator& o = s.osc[i];
    const Transition tr = t == 0 ? Transition{} : (seg_cache_ && t == h_ ? seg_cache_[i] : o.At(t));
    const ModalSegment& sg = seg_[i];
    const double q = tr.t11 * sg.u0 + tr.t12 * sg.v0 + sg.c0 + sg.c1 * t;
    const double qd = tr.t21 * sg.u0 + tr.t22 * sg.v0 + sg.c1;
    const double w2 = o.omega() * o.omega(), ts = 2 * o.sigma();
    const double q2 = p0_[i] + p1_[i] * t - ts * qd - w2 * q;
    const double q3 = p1_[i] - ts * q2 - w2 * qd;
    const double q4 = -ts * q3 - w2 * q2;
    const double q5 = -ts * q4 - w2 * q3;
    f += s.w_q(i) * q + s.w_qd(i) * qd + s.w_qdd(i) * q2;
    df += s.w_q(i) * qd + s.w_qd(i) * q2 + s.w_qdd(i) * q3;
    d2f += s.w_q(i) * q2 + s.w_qd(i) * q3 + s.w_qdd(i) * q4;
    d3f += s.w_q(i) * q3 + s.w_qd(i) * q4 + s.w_qdd(i) * q5;
  }
  return {pr.side * f - pr.offset, pr.side * df, pr.side * d2f, pr.side * d3f};
}

double ExactRun::Bound(const Probe&, int k, double a) const {
  // |f^(k)| <= sum |w| |q_h^(k + order)|: the particular part is linear in t, so for k >= 2
  // only the homogeneous part contributes. Terms too small to matter are not decayed (an
  // upper bound still), which saves their exponentials.
  const ModeSet& s = set();
  if (!terms_valid_) {
    terms_.clear();
    for (const int i : s.probe_modes) {
      const Oscillator::BoundTerms bt = s.osc[i].Terms(seg_[i].u0, seg_[i].v0);
      for (int j = 0; j < bt.n; ++j)
        terms_.push_back({bt.amp[j], bt.base[j], bt.rate[j], std::abs(s.w_q(i)),
                          std::abs(s.w_qd(i)), std::abs(s.w_qdd(i))});
    }
    terms_valid_ = true;
  }
  double total = 0;
  for (Term& t : terms_) {
    double p = 1.0;
    for (int j = 0; j < k; ++j) p *= t.base;
    t.coef = t.amp * p * (t.w0 + t.base * (t.w1 + t.base * t.w2));
    total += t.coef;
  }
  if (a <= 0) return total * (1.0 + 1e-12) + 1e-300;
  double b = 0;
  for (const Term& t : terms_) b += t.coef < 1e-6 * total ? t.coef : t.coef * std::exp(-t.rate * a);
  return b * (1.0 + 1e-12) + 1e-300;
}

// After an event the probe starts at f ~ 0. Returns a time up to which f < 0 is guaranteed
// by a Taylor bound on the first derivative of f that does not vanish (a rebound moves away
// at first order; a release from sustained contact at second or third order), or 0 when the
// motion heads into the bumper at once. Rounding-level first and second derivatives
// (below 1e-12 m/s and 1e-9 m/s^2 on the displacement scale) are taken as zero.
double ExactRun::SafeStart(const Probe& pr, double len) const {
  const ProbeValue v = Eval(pr, 0.0);
  const double tiny1 = 1e-12, tiny2 = 1e-9;
  double t = 0;
  if (v.df < -tiny1) t = std::max(t, 2.0 * -v.df / Bound(pr, 2, 0.0));
  if (v.df < tiny1 && v.d2f < -tiny2) t = std::max(t, 3.0 * -v.d2f / Bound(pr, 3, 0.0));
  if (v.df < tiny1 && v.d2f < tiny2 && v.d3f < 0)
    t = std::max(t, 4.0 * -v.d3f / Bound(pr, 4, 0.0));
  return std::min(0.5 * t, len);
}

double ExactRun::Refine(const Probe& pr, double a, double fa, double b, double fb) const {
  // Safeguarded Newton on f(a) < 0 <= f(b), started from the secant point, with bisection
  // when a step leaves the bracket. Returns a time with f >= 0 within 1e-14 s of the root.
  constexpr double kTol = 1e-14;
  double x = fb > fa ? a + (b - a) * (-fa) / (fb - fa) : 0.5 * (a + b);
  if (!(x > a && x < b)) x = 0.5 * (a + b);
  for (int it = 0; it < 100 && b - a > kTol; ++it) {
    const ProbeValue v = Eval(pr, x);
    const double dx = v.df > 0 ? v.f / v.df : kInf;  // distance to the root, s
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

// First t in [a, b] where the probe reaches 0, or +inf. REQUIRES f(a) < 0.
double ExactRun::FindFirst(const Probe& pr, double a, double b) const {
  struct Interval {
    double a, fa, dfa, b, fb;
    double d2fa = 0;
  };
  const double t_min = std::max(1e-13, 1e-10 * (b - a));
  const ProbeValue va = Eval(pr, a), vb = Eval(pr, b);
  std::vector<Interval> stack{{a, va.f, va.df, b, vb.f, va.d2f}};
  while (!stack.empty()) {
    const Interval iv = stack.back();
    stack.pop_back();
    const double w = iv.b - iv.a;
    const double bound = Bound(pr, 2, iv.a);
    if (std::max(iv.fa, iv.fb) + bound * w * w / 8.0 < 0) continue;  // no crossing possible
    const bool monotone = std::abs(iv.dfa) > bound * w;
    if (iv.fb >= 0 && (monotone || w < t_min)) return Refine(pr, iv.a, iv.fa, iv.b, iv.fb);
    if (monotone || w < t_min) continue;  // monotone with both ends below, or below resolution
    // Split where the local Taylor model f + f' t + f'' t^2 / 2 predicts the crossing (a bit
    // after it), so that the left part is small; the midpoint when it predicts none nearby.
    double m = 0.5 * (iv.a + iv.b);
    {
      const double c2 = 0.5 * iv.d2fa, c1 = iv.dfa, c0 = iv.fa;
      double t = kInf;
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
      if (t < 0.4 * w) m = iv.a + std::max(1.25 * t, w / 64);
    }
    const ProbeValue vm = Eval(pr, m);
    stack.push_back({m, vm.f, vm.df, iv.b, iv.fb, vm.d2f});
    stack.push_back({iv.a, iv.fa, iv.dfa, m, vm.f, iv.d2fa});  // left part first
  }
  return kInf;
}

void ExactRun::AdvanceTo(double t, const Transition* cached) {
  const ModeSet& s = set();
  for (size_t i = 0; i < s.osc.size(); ++i) {
    const Transition tr = cached ? cached[i] : s.osc[i].AtWithIntegrals(t);
    const ModalSegment& sg = seg_[i];
    const double qh = tr.t11 * sg.u0 + tr.t12 * sg.v0;
    const double vh = tr.t21 * sg.u0 + tr.t22 * sg.v0;
    const double q1 = qh + sg.c0 + sg.c1 * t;
    const double int_q = tr.j1 * sg.u0 + tr.j2 * sg.v0 + sg.c0 * t + 0.5 * sg.c1 * t * t;
    const double int_qd2 = tr.g11 * sg.u0 * sg.u0 + 2 * tr.g12 * sg.u0 * sg.v0 +
                           tr.g22 * sg.v0 * sg.v0 + 2 * sg.c1 * (qh - sg.u0) + sg.c1 * sg.c1 * t;
    // E_in = -gamma int qd (a0 + slope tau) dtau; int tau qd = t q(t) - int q.
    res_.e_in += -s.gamma(i) * (a0_ * (q1 - q_(i)) + slope_ * (t * q1 - int_q));
    res_.e_dam += 2 * s.osc[i].sigma() * int_qd2;
    q_(i) = q1;
    qd_(i) = vh + sg.c1;
    if (tangent_) {  // the variational flow: the homogeneous transition of each mode
      const Index r = static_cast<Index>(i);
      for (Index c = 0; c < dq_.cols(); ++c) {
        const double u = dq_(r, c), v = dqd_(r, c);
        dq_(r, c) = tr.t11 * u + tr.t12 * v;
        dqd_(r, c) = tr.t21 * u + tr.t22 * v;
      }
    }
  }
}

Vec ExactRun::Acceleration(const Vec& q, const Vec& qd, double a) const {
  const ModeSet& s = set();
  const double x = contact_ ? xg() : 0.0;
  Vec acc(q.size());
  for (Index i = 0; i < q.size(); ++i) {
    const Oscillator& o = s.osc[static_cast<size_t>(i)];
    acc(i) = -s.gamma(i) * a - s.load(i) * x - 2 * o.sigma() * qd(i) - o.omega() * o.omega() * q(i);
  }
  return acc;
}

double ExactRun::Displacement() const {
  return contact_ ? xg() : in_.free_.w_q.dot(q_);
}

double ExactRun::Velocity() const { return contact_ ? 0.0 : in_.free_.w_q.dot(qd_); }

double ExactRun::Mechanical() const {
  const ModeSet& s = set();
  double e = 0;
  for (size_t i = 0; i < s.osc.size(); ++i) {
    const double w = s.osc[i].omega();
    e += 0.5 * (qd_(i) * qd_(i) + w * w * q_(i) * q_(i));
  }
  if (contact_) e += xg() * in_.held_.load.dot(q_) + 0.5 * in_.k_gg_ * xg() * xg();
  return e;
}

void ExactRun::Impact(int side, double v_in) {
  // v_in > 0: speed towards bumper `side`. Node velocity goes from side*v_in to -cor*side*v_in.
  const double ke0 = 0.5 * qd_.squaredNorm();
  const Vec& dir = in_.impulse_dir_[static_cast<int>(o_.impact_law)];
  const Vec qd_before = qd_;
  qd_ += dir * (-(1.0 + o_.cor) * side * v_in);
  res_.e_imp += ke0 - 0.5 * qd_.squaredNorm();  // Eq. (15), as a positive loss
  if (tangent_) {
    // Saltation (Mueller 1995): d+ = R d + (f+ - R f-) (n.d) / (n.f-), with the reset
    // Jacobian R: dqd -> dqd - (1 + e) dir w.dqd, the surface normal n = side (w, 0) and the
    // vector fields f = (qd, qdd) on either side.
    const Vec& w = in_.free_.w_q;
    const Vec acc_before = Acceleration(q_, qd_before, a_now_);
    const Vec top = qd_ - qd_before;
    const Vec bottom = Acceleration(q_, qd_, a_now_) - acc_before + (1.0 + o_.cor) * w.dot(acc_before) * dir;
    const double v = w.dot(qd_before);
    const Eigen::RowVectorXd c = (w.transpose() * dq_) / v;
    dqd_ -= (1.0 + o_.cor) * dir * (w.transpose() * dqd_);
    dq_ += top * c;
    dqd_ += bottom * c;
  }
  ++res_.n_imp;
  Log(ImpactEvent::Kind::kImpact, side, side * v_in, in_.free_.w_q.dot(qd_));
  side_ = side;
  fresh_ = true;
}

void ExactRun::EnterContact(int side) {
  // Plastic impulse (COR = 0, not counted as an impact), then hold the node.
  const Vec& w = in_.free_.w_q;
  const Vec& dir = in_.impulse_dir_[static_cast<int>(o_.impact_law)];
  const double v = w.dot(qd_);
  const double ke0 = 0.5 * qd_.squaredNorm();
  const Vec qd_before = qd_;
  qd_ += dir * (-v);
  res_.e_imp += ke0 - 0.5 * qd_.squaredNorm();
  Log(ImpactEvent::Kind::kContact, side, v, w.dot(qd_));
  Vec qc = in_.to_held_ * q_, qdc = in_.to_held_ * qd_;
  Vec acc_before;
  if (tangent_) acc_before = Acceleration(q_, qd_before, a_now_);
  q_ = std::move(qc);
  qd_ = std::move(qdc);
  contact_ = true;
  side_ = side;
  if (tangent_) {
    // The reset x -> (H q, H (qd - dir w.qd)) into the held coordinates, with the saltation
    // term (f+ - R f-) (w.dq) / v; f+ is the held flow. A zero incoming speed (a release that
    // turns straight back) has no crossing time to perturb: the reset alone.
    const Mat& h = in_.to_held_;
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
  fresh_ = false;
  ++res_.n_contacts;
}

void ExactRun::Separate() {
  Vec q = in_.to_free_ * q_ + in_.from_gap_ * xg();
  Vec qd = in_.to_free_ * qd_;
  q_ = std::move(q);
  qd_ = std::move(qd);
  contact_ = false;
  fresh_ = true;
  if (tangent_) {  // the contact force is zero here: the two flows agree, no saltation term
    Mat dq = in_.to_free_ * dq_, dqd = in_.to_free_ * dqd_;
    dq_ = std::move(dq);
    dqd_ = std::move(dqd);
  }
  Log(ImpactEvent::Kind::kSeparation, side_, 0.0, in_.free_.w_q.dot(qd_));
}

// Advances one record (or decay) step of length h. Returns false on an event cascade.
double ExactRun::EndDisplacement(double len, const Transition* cached) const {
  if (!cached) return Eval(FreeProbe(1), len).f + o_.gap;
  double g = 0;
  for (const int i : in_.free_.probe_modes) {
    const ModalSegment& sg = seg_[i];
    g += in_.free_.w_q(i) * (cached[i].t11 * sg.u0 + cached[i].t12 * sg.v0 + sg.c0 + sg.c1 * len);
  }
  return g;
}

bool ExactRun::Step(double h, double a0, double slope) {
  double tau = 0;
  tau_ = 0;
  long events = 0;
  while (true) {
    const double len = h - tau;
    BeginSegment(a0 + slope * tau, slope);
    seg_cache_ = CacheFor(tau);
    double t_event = kInf;
    int event_side = 0;
    if (!contact_) {
      // B bounds |g''| over the segment; g0, v0: the node's displacement and velocity now.
      double b2 = 0;
      for (const int i : in_.free_.probe_modes)
        b2 += std::abs(in_.free_.w_q(i)) * in_.free_.osc[i].SecondDerivativeBound(seg_[i].u0, seg_[i].v0);
      const double g0 = in_.free_.w_q.dot(q_);
      bool may_hit = true;
      if (!fresh_) {
        // Both bumpers at once: |g| <= max(|g(0)|, |g(len)|) + B len^2 / 8.
        const double g1 = EndDisplacement(len, CacheFor(tau));
        may_hit = std::max(std::abs(g0), std::abs(g1)) + b2 * len * len / 8.0 >= o_.gap;
      }
      if (may_hit) {
        // |g(t) - g0 - v0 t| <= B t^2 / 2 rules a bumper out without evaluating anything.
        const double reach = std::abs(in_.free_.w_q.dot(qd_)) * len + 0.5 * b2 * len * len;
        for (int side : {1, -1}) {
          if (!(fresh_ && side == side_) && side * g0 + reach < o_.gap) continue;
          const Probe pr = FreeProbe(side);
          double start = 0;
          if (fresh_ && side == side_) {
            start = SafeStart(pr, len);
            if (start <= 0) {  // heading into the bumper already
              t_event = 0;
              event_side = side;
              continue;
            }
          }
          const double t = FindFirst(pr, start, len);
          if (t < t_event) {
            t_event = t;
            event_side = side;
          }
        }
      }
    } else {
      const Probe pr = HeldProbe();
      const double f0 = Eval(pr, 0).f;
      if (f0 >= 0) {
        t_event = 0;
      } else {
        const double f1 = Eval(pr, len).f;
        const double b = Bound(pr, 2, 0.0);
        if (std::max(f0, f1) + b * len * len / 8.0 >= 0) t_event = FindFirst(pr, 0, len);
      }
    }
    if (!(t_event <= len)) {  // no event in this segment
      AdvanceTo(len, CacheFor(tau));
      if (contact_) res_.contact_time += len;
      fresh_ = false;
      return true;
    }
    if (++events > o_.max_events_per_step) return false;
    if (t_event > 0) {
      AdvanceTo(t_event, nullptr);
      if (contact_) res_.contact_time += t_event;
      tau += t_event;
    }
    tau_ = tau;
    a_now_ = a0 + slope * tau;
    if (contact_) {
      Separate();
    } else {
      const double v_in = std::max(0.0, event_side * in_.free_.w_q.dot(qd_));
      if (v_in >= in_.v_min_) {
        Impact(event_side, v_in);
      } else {
        EnterContact(event_side);
      }
    }
    res_.max_abs_disp = std::max(res_.max_abs_disp, std::abs(Displacement()));
    if (tau >= h) return true;
  }
}

void ExactRun::Emit(double t, const HistorySink& history) {
  if (!history) return;
  HistorySample s;
  s.t = t;
  s.disp = Displacement();
  s.vel = Velocity();
  s.e_in = res_.e_in;
  s.e_dam = res_.e_dam;
  s.e_imp = res_.e_imp;
  const double mech = Mechanical();
  s.e_kin = 0.5 * qd_.squaredNorm();
  s.e_strain = mech - s.e_kin;
  s.in_contact = contact_;
  history(s);
}

void ExactRun::CacheStep(double h) {
  h_ = h;
  cache_free_.clear();
  cache_held_.clear();
  for (const Oscillator& o : in_.free_.osc) cache_free_.push_back(o.AtWithIntegrals(h));
  for (const Oscillator& o : in_.held_.osc) cache_held_.push_back(o.AtWithIntegrals(h));
}

void ExactRun::Start(double h) {
  const Index n = static_cast<Index>(in_.free_.osc.size());
  q_ = Vec::Zero(n);
  qd_ = Vec::Zero(n);
  CacheStep(h);
}

void ExactRun::StopAtDeadline(const std::string& where) {
  res_.ok = false;
  res_.timed_out = true;
  res_.message = "stopped at its deadline at t = " + std::to_string(t_) + " s " + where;
}

SimulationResult ExactRun::Go(const motion::Record& rec, const HistorySink& history) {
  const auto start = std::chrono::steady_clock::now();
  const double h = rec.dt;
  Start(h);

  res_.duration = motion::Duration(rec);
  Emit(0.0, history);
  const std::vector<double>& a = rec.accel;
  for (size_t k = 0; k + 1 < a.size(); ++k) {
    if (k % kDeadlineStride == 0 && PastDeadline(o_)) {
      StopAtDeadline("of the record");
      break;
    }
    if (!Step(h, a[k], (a[k + 1] - a[k]) / h)) {
      res_.ok = false;
      res_.message = "event cascade at t = " + std::to_string(t_) + " s (chatter without end)";
      break;
    }
    EndStep(h);
    Emit(t_, history);
  }
  if (res_.ok && o_.free_decay) {
    // Free vibration until rest: Eq. (16) holds when the mechanical energy is gone.
    double decay = 0;
    for (long k = 0; decay < o_.max_free_decay && Mechanical() > o_.rest_fraction * std::abs(res_.e_in); ++k) {
      if (k % kDeadlineStride == 0 && PastDeadline(o_)) {
        StopAtDeadline("in the free decay");
        break;
      }
      if (!Step(h, 0.0, 0.0)) {
        res_.ok = false;
        res_.message = "event cascade in the free decay";
        break;
      }
      decay += h;
      EndStep(h);
      Emit(t_, history);
    }
    res_.decay_time = decay;
  }
  const double mech = Mechanical();
  res_.e_kin = 0.5 * qd_.squaredNorm();
  res_.e_strain = mech - res_.e_kin;
  res_.e_tot = res_.e_dam + res_.e_imp;
  res_.o1 = res_.e_tot > 0 ? res_.e_imp / res_.e_tot : 0.0;
  const double bal = res_.e_in - res_.e_dam - res_.e_imp - mech;
  res_.energy_balance_residual = res_.e_in != 0 ? bal / res_.e_in : bal;
  res_.cpu_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return res_;
}

SimulationResult ExactIntegrator::Run(const motion::Record& record,
                                      const SimulationOptions& options,
                                      const HistorySink& history) const {
  ExactRun run(*this, options);
  return run.Go(record, history);
}

}  // namespace vida::dynamics

namespace vida::dynamics {

ExactTrajectory::ExactTrajectory(const ExactIntegrator& integrator, const SimulationOptions& options)
    : options_(options), run_(std::make_unique<ExactRun>(integrator, options_)) {
  run_->Start(1.0);
}

ExactTrajectory::~ExactTrajectory() = default;

bool ExactTrajectory::Step(double h, double a0, double slope) {
  ExactRun& r = *run_;
  if (h != r.h_) r.CacheStep(h);
  if (!r.Step(h, a0, slope)) return false;
  r.EndStep(h);
  return true;
}

double ExactTrajectory::time() const { return run_->t_; }
bool ExactTrajectory::in_contact() const { return run_->contact_; }
double ExactTrajectory::displacement() const { return run_->Displacement(); }
double ExactTrajectory::velocity() const { return run_->Velocity(); }

void ExactTrajectory::GetState(Vec* q, Vec* qd) const {
  const ExactRun& r = *run_;
  if (r.contact_) {
    *q = r.in_.to_free_ * r.q_ + r.in_.from_gap_ * r.xg();
    *qd = r.in_.to_free_ * r.qd_;
  } else {
    *q = r.q_;
    *qd = r.qd_;
  }
}

void ExactTrajectory::SetState(const Vec& q, const Vec& qd) {
  ExactRun& r = *run_;
  const Index n = static_cast<Index>(r.in_.free_.osc.size());
  VIDA_CHECK(q.size() == n && qd.size() == n, "state of the wrong size");
  VIDA_CHECK(std::abs(r.in_.free_.w_q.dot(q)) < options_.gap, "state beyond a bumper");
  if (r.contact_ && r.tangent_) {  // the tangent goes back to free coordinates too
    Mat dq = r.in_.to_free_ * r.dq_, dqd = r.in_.to_free_ * r.dqd_;
    r.dq_ = std::move(dq);
    r.dqd_ = std::move(dqd);
  }
  r.q_ = q;
  r.qd_ = qd;
  r.contact_ = false;
  r.fresh_ = false;
}

void ExactTrajectory::SetTangent(const Mat& d) {
  ExactRun& r = *run_;
  const Index n = static_cast<Index>(r.in_.free_.osc.size());
  VIDA_CHECK(d.rows() == 2 * n, "tangent of the wrong size");
  r.tangent_ = true;
  if (r.contact_) {
    r.dq_ = r.in_.to_held_ * d.topRows(n);
    r.dqd_ = r.in_.to_held_ * d.bottomRows(n);
  } else {
    r.dq_ = d.topRows(n);
    r.dqd_ = d.bottomRows(n);
  }
}

Mat ExactTrajectory::Tangent() const {
  const ExactRun& r = *run_;
  if (!r.tangent_) return {};
  const Index n = static_cast<Index>(r.in_.free_.osc.size());
  Mat d(2 * n, r.dq_.cols());
  if (r.contact_) {
    d.topRows(n) = r.in_.to_free_ * r.dq_;
    d.bottomRows(n) = r.in_.to_free_ * r.dqd_;
  } else {
    d.topRows(n) = r.dq_;
    d.bottomRows(n) = r.dqd_;
  }
  return d;
}

const SimulationResult& ExactTrajectory::totals() const { return run_->res_; }

}  // namespace vida::dynamics
