#include "engine/dynamics/exact_integrator.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "engine/model/structure.h"

namespace vida::dynamics {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// A free node this close to its gap (relative to the gap) and closing on it when another node
// strikes its bumper is struck at the same instant; one that close after leaving it still
// starts on it (ExactRun::fresh_).
constexpr double kSimultaneous = 1e-9;

// The DOFs of an n-DOF span that move when the DOFs `held` are held, ascending.
std::vector<Index> Moving(Index n, const std::vector<Index>& held) {
  std::vector<Index> r;
  for (Index i = 0; i < n; ++i)
    if (std::find(held.begin(), held.end(), i) == held.end()) r.push_back(i);
  return r;
}

// The submatrix of rows `rows` and columns `cols`.
Mat Sub(const Mat& a, const std::vector<Index>& rows, const std::vector<Index>& cols) {
  Mat r(static_cast<Index>(rows.size()), static_cast<Index>(cols.size()));
  for (size_t i = 0; i < rows.size(); ++i)
    for (size_t j = 0; j < cols.size(); ++j)
      r(static_cast<Index>(i), static_cast<Index>(j)) = a(rows[i], cols[j]);
  return r;
}

// Column g of a on the rows `rows`.
Vec Column(const Mat& a, const std::vector<Index>& rows, Index g) {
  Vec r(static_cast<Index>(rows.size()));
  for (size_t i = 0; i < rows.size(); ++i) r(static_cast<Index>(i)) = a(rows[i], g);
  return r;
}

// Selection (|to| x |from|): picks the DOFs `to` out of a vector on the DOFs `from`.
Mat Selector(const std::vector<Index>& to, const std::vector<Index>& from) {
  Mat s = Mat::Zero(static_cast<Index>(to.size()), static_cast<Index>(from.size()));
  for (size_t i = 0; i < to.size(); ++i)
    for (size_t j = 0; j < from.size(); ++j)
      if (to[i] == from[j]) s(static_cast<Index>(i), static_cast<Index>(j)) = 1.0;
  return s;
}

Index Position(const std::vector<Index>& v, Index x) {
  const auto it = std::find(v.begin(), v.end(), x);
  return it == v.end() ? -1 : static_cast<Index>(it - v.begin());
}

// Weights below 1e-12 of the largest are rounding noise of exact zeros (symmetry): they are
// set to zero, and the modes left with no weight are dropped from the probes.
void SelectProbeModes(ExactIntegrator::ProbeWeights& s) {
  s.modes.clear();
  for (Index i = 0; i < s.w_q.size(); ++i) {
    // Compare each weight with the largest of its own kind scaled to the mode (the three
    // kinds have different units).
    bool any = false;
    for (Vec* w : {&s.w_q, &s.w_qd, &s.w_qdd}) {
      const double m = w->cwiseAbs().maxCoeff();
      if (std::abs((*w)(i)) <= 1e-12 * m) (*w)(i) = 0.0;
      any = any || (*w)(i) != 0.0;
    }
    if (any) s.modes.push_back(static_cast<int>(i));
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

ExactIntegrator::ExactIntegrator(const model::Structure& s) : bumpers_(s) {
  const Mat& m = s.mass();
  const Mat& k = s.stiffness();
  const Index n = m.rows();
  const model::Rayleigh& ray = s.rayleigh();
  const model::Modes& modes = s.modes();
  const size_t nb = bumpers_.size();
  VIDA_CHECK(nb >= 1 && nb <= static_cast<size_t>(model::kMaxBumpers), "number of bumpers");
  mr_ = m * s.influence();
  k_ = k;
  const Vec& mr = mr_;

  // One mode set per subset of held bumper nodes; the empty set is the free span, whose modes
  // the structure has. Same Rayleigh coefficients throughout, each set its own real modes.
  const unsigned n_sets = 1u << nb;
  sets_.resize(n_sets);
  std::vector<std::vector<Index>> moving(n_sets);
  for (unsigned mask = 0; mask < n_sets; ++mask) {
    ModeSet& st = sets_[mask];
    st.held = mask;
    std::vector<Index> held;
    for (size_t b = 0; b < nb; ++b)
      if (mask & (1u << b)) held.push_back(bumpers_.dof[b]);
    moving[mask] = Moving(n, held);
    const std::vector<Index>& f = moving[mask];
    const Index nf = static_cast<Index>(f.size());
    st.load.assign(nb, Vec());
    st.probe.assign(nb, ProbeWeights());
    st.local.assign(nb, -1);
    if (mask == 0) {
      st.osc = MakeOscillators(modes.omega, ray.alpha, ray.beta);
      st.gamma = modes.participation;
      st.psi = modes.phi;
      st.mass = m;
    } else {
      const Mat mff = Sub(m, f, f), kff = Sub(k, f, f);
      Eigen::GeneralizedSelfAdjointEigenSolver<Mat> es(kff, mff);
      VIDA_CHECK(es.info() == Eigen::Success, "constrained modal analysis failed");
      VIDA_CHECK(es.eigenvalues()(0) > 0, "constrained system has a mechanism");
      st.psi = es.eigenvectors();
      st.mass = mff;
      const Vec wc = es.eigenvalues().cwiseSqrt();
      Vec mr_f(nf);
      for (Index i = 0; i < nf; ++i) mr_f(i) = mr(f[static_cast<size_t>(i)]);
      st.osc = MakeOscillators(wc, ray.alpha, ray.beta);
      st.gamma = st.psi.transpose() * mr_f;
    }
    std::vector<Index> held_dof(nb, -1);
    st.impulse.assign(nb, Vec());
    for (size_t b = 0; b < nb; ++b) {
      if (mask & (1u << b)) {
        held_dof[b] = bumpers_.dof[b];
      } else {
        st.impulse[b] = (st.mass * st.psi).row(Position(f, bumpers_.dof[b])).transpose();
      }
    }
    st.stress = LinearPeak(s.bending_stress(), st.psi, f, held_dof);
    st.support = LinearPeak(s.support_force(), st.psi, f, held_dof);
    for (size_t b = 0; b < nb; ++b) {
      ProbeWeights& pw = st.probe[b];
      if (mask & (1u << b)) {
        const Vec mfg = Column(m, f, bumpers_.dof[b]), kfg = Column(k, f, bumpers_.dof[b]);
        const Vec cfg = ray.alpha * mfg + ray.beta * kfg;
        st.load[b] = st.psi.transpose() * kfg;
        pw.w_q = st.load[b];
        pw.w_qd = st.psi.transpose() * cfg;
        pw.w_qdd = st.psi.transpose() * mfg;
      } else {
        st.local[b] = Position(f, bumpers_.dof[b]);
        pw.w_q = st.psi.row(st.local[b]).transpose();
        pw.w_qd = Vec::Zero(nf);
        pw.w_qdd = Vec::Zero(nf);
      }
      SelectProbeModes(pw);
    }
  }
  for (ModeSet& st : sets_) {
    const size_t nm = st.osc.size();
    st.neg_gamma.resize(nm);
    st.inv_w2.resize(nm);
    st.two_sigma.resize(nm);
    st.w2.resize(nm);
    for (size_t i = 0; i < nm; ++i) {
      const Oscillator& o = st.osc[i];
      st.neg_gamma[i] = -st.gamma(static_cast<Index>(i));
      st.inv_w2[i] = o.inv_omega2();
      st.two_sigma[i] = 2.0 * o.sigma();
      st.w2[i] = o.omega() * o.omega();
    }
  }
  // The changes of coordinates between sets that differ by one node: holding a node drops it
  // from the moving DOFs; releasing it adds it back at its held displacement.
  for (unsigned mask = 0; mask < n_sets; ++mask) {
    ModeSet& st = sets_[mask];
    st.to_held.assign(nb, Mat());
    st.to_free.assign(nb, Mat());
    st.from_gap.assign(nb, Vec());
    for (size_t b = 0; b < nb; ++b) {
      const unsigned bit = 1u << b;
      if (!(mask & bit)) {
        const ModeSet& to = sets_[mask | bit];
        const Mat sf = Selector(moving[mask | bit], moving[mask]);
        st.to_held[b] = to.psi.transpose() * to.mass * sf * st.psi;
      } else {
        const ModeSet& to = sets_[mask & ~bit];
        const Mat sf = Selector(moving[mask], moving[mask & ~bit]);
        st.to_free[b] = to.psi.transpose() * to.mass * sf.transpose() * st.psi;
        Vec eg = Vec::Zero(to.mass.rows());
        eg(to.local[b]) = 1.0;
        st.from_gap[b] = to.psi.transpose() * to.mass * eg;
      }
    }
  }
}

Vec ExactIntegrator::FreeOmega() const {
  const ModeSet& free = sets_[0];
  Vec w(free.osc.size());
  for (size_t i = 0; i < free.osc.size(); ++i) w(static_cast<Index>(i)) = free.osc[i].omega();
  return w;
}

// The state and bookkeeping of one run. Not shared between threads.
class ExactRun {
 public:
  ExactRun(const ExactIntegrator& in, const SimulationOptions& o)
      : in_(in), o_(o), demands_(in.bumpers_, &res_) {
    const size_t nb = in_.bumpers_.dof.size();
    side_.assign(nb, 0);
    first_.resize(nb);
    gap_ = in_.bumpers_.Gaps(o_);
    cor_ = in_.bumpers_.Cors(o_);
    res_.bumpers = in_.bumpers_.Tallies();
    x_held_.assign(nb, 0.0);
    terms_.resize(nb);
    cache_.resize(in_.sets_.size());
    dir_.resize(in_.sets_.size() * nb);
    step_.resize(in_.sets_.size());
    const size_t nm = in_.sets_[0].osc.size();
    for (Doubles* v : {&c0_, &c1_, &u0_, &v0_, &p0_, &p1_, &de_in_, &de_dam_}) v->assign(nm, 0.0);
    kept_at_.resize(nm);
    kept_gen_.assign(nm, 0);
  }

  SimulationResult Go(const motion::Record& rec, const HistorySink& history);

 private:
  friend class ExactTrajectory;
  using ModeSet = ExactIntegrator::ModeSet;
  using ProbeWeights = ExactIntegrator::ProbeWeights;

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
  // f(t) = side * (w_q.q + w_qd.qd + w_qdd.qdd + k0 + k1 t) - offset, with the weights of
  // bumper b in the current set. Free node: its displacement minus the gap; held: the
  // contact force's pulling component.
  struct Probe {
    size_t b = 0;
    double side = 1.0;
    double k0 = 0, k1 = 0;
    double offset = 0;
  };
  // A located event: bumper b at time t into the segment (side: the bumper's side).
  struct Event {
    double t = kInf;
    size_t b = 0;
    int side = 0;
  };

  size_t bumpers() const { return in_.bumpers_.dof.size(); }
  bool held(size_t b) const { return held_ & (1u << b); }
  const ModeSet& set() const { return in_.sets_[held_]; }

  void BeginSegment(double a0, double slope);
  // keep: Refine's evaluations, whose T(t) AdvanceTo reuses when the event is at t. Order:
  // the derivatives the caller reads (1: f, f'; 2: and f''; 3: all); the others are 0.
  template <int kOrder = 3>
  ProbeValue Eval(const Probe& pr, double t, bool keep = false) const;
  // Eval with T(t) of mode i from at(i).
  template <int kOrder, typename At>
  ProbeValue EvalWith(const Probe& pr, double t, At at) const;
  double Bound(const Probe& pr, int k, double a) const;
  struct Term;
  static double BoundFromTerms(std::vector<Term>& terms, int k, double a);
  double SafeStart(const Probe& pr, double len) const;
  double FindFirst(const Probe& pr, double a, double b) const;
  double Refine(const Probe& pr, double a, double fa, double b, double fb) const;
  void AdvanceTo(double t, const Transition* cached);
  bool Step(double h, double a0, double slope);
  // After a step of length h: the clock, the step count, the peak displacements.
  void EndStep(double h) {
    t_ += h;
    ++res_.steps;
    TrackPeaks();
  }
  // The peak displacements, stress and support force at the current state (every step end
  // and every event).
  void TrackPeaks() {
    for (size_t b = 0; b < bumpers(); ++b) {
      const double x = std::abs(Displacement(b));
      res_.max_abs_disp = std::max(res_.max_abs_disp, x);
      res_.bumpers[b].max_abs_disp = std::max(res_.bumpers[b].max_abs_disp, x);
      if (held(b)) x_held_[b] = xg(b);
    }
    const ModeSet& s = set();
    demands_.Sample(s.stress.Max(q_, held_, x_held_, demands_.peak_stress()),
                    s.support.Max(q_, held_, x_held_, demands_.peak_force()));
  }
  // The first event of bumper b in this segment (free: an impact on either side; held: the
  // release), into `ev`; ev.t stays +inf when there is none.
  void LocateFree(size_t b, double len, const Transition* cached, Event& ev);
  void LocateHeld(size_t b, double len, Event& ev);
  // Keeps fresh_ only for the free nodes still within kSimultaneous of their gap.
  void ClearFreshOffBumpers() {
    for (size_t b = 0; b < bumpers(); ++b) {
      const bool on =
          !held(b) && std::abs(side_[b] * Displacement(b) - gap_[b]) <= kSimultaneous * gap_[b];
      if (!on) fresh_ &= ~(1u << b);
    }
  }
  void AddContactTime(double t) {
    for (size_t b = 0; b < bumpers(); ++b) {
      if (!held(b)) continue;
      res_.contact_time += t;
      res_.bumpers[b].contact_time += t;
    }
  }
  double EndDisplacement(size_t b, double len, const Transition* cached) const;
  const Transition* CacheFor(double tau) {
    if (tau != 0) return nullptr;
    std::vector<Transition>& c = cache_[held_];
    if (c.empty()) {
      StepArrays& a = step_[held_];
      for (Doubles* v : {&a.t11, &a.t12, &a.t21, &a.t22, &a.j1, &a.j2, &a.g11, &a.g12, &a.g22})
        v->clear();
      for (const Oscillator& o : set().osc) {
        const Transition tr = o.AtWithIntegrals(h_);
        c.push_back(tr);
        a.t11.push_back(tr.t11);
        a.t12.push_back(tr.t12);
        a.t21.push_back(tr.t21);
        a.t22.push_back(tr.t22);
        a.j1.push_back(tr.j1);
        a.j2.push_back(tr.j2);
        a.g11.push_back(tr.g11);
        a.g12.push_back(tr.g12);
        a.g22.push_back(tr.g22);
      }
    }
    return c.data();
  }
  double Mechanical() const;
  double Displacement(size_t b) const;
  double Velocity(size_t b) const;
  // Modal velocity change per unit change of bumper b's node velocity (b free), per run.
  const Vec& Direction(size_t b);
  // Free bumper b struck on `side` at speed v_in >= v_min: a rebound with its COR.
  void Impact(size_t b, int side, double v_in);
  // Free bumper b met at v_in < v_min: a plastic impulse, then the node is held.
  void EnterContact(size_t b, int side);
  // Several free bumpers struck at once (ascending): one jump that gives each its rebound,
  // or the plastic stop of those below v_min, which are then held. No tangents.
  void Strike(const std::vector<size_t>& group, const std::vector<int>& sides,
              const std::vector<double>& v_in);
  void Separate(size_t b);
  void Log(ImpactEvent::Kind kind, size_t b, int side, double v0, double v1, double de = 0) {
    if (o_.keep_events)
      res_.events.push_back({kind, t_ + tau_, side, v0, v1, in_.bumpers_.node[b], de});
  }
  Probe FreeProbe(size_t b, int side) const {
    return {b, static_cast<double>(side), 0, 0, gap_[b]};
  }
  Probe HeldProbe(size_t b) const {
    double kx = 0;  // sum over the held nodes of K_bk x_k
    for (size_t k = 0; k < bumpers(); ++k)
      if (held(k)) kx += in_.k_(in_.bumpers_.dof[b], in_.bumpers_.dof[k]) * xg(k);
    const double mr = in_.mr_(in_.bumpers_.dof[b]);
    return {b, static_cast<double>(side_[b]), mr * a0_ + kx, mr * slope_, 0};
  }
  double xg(size_t b) const { return side_[b] * gap_[b]; }
  void Emit(double t_abs, const HistorySink& h);

  const ExactIntegrator& in_;
  const SimulationOptions& o_;
  SimulationResult res_;
  DemandTracker demands_;
  std::vector<double> x_held_;  // per bumper: its held displacement (LinearPeak::Max)
  unsigned held_ = 0;           // bit b: bumper b's node is held (the current mode set)
  std::vector<int> side_;       // per bumper: side held (contact) or last touched (free flight)
  unsigned fresh_ = 0;  // bit b: the segment starts on bumper b's side_ (just after an event)
  std::vector<double> gap_, cor_;  // per bumper: its own or the design's
  Vec q_, qd_;                     // modal state of the current set
  double a0_ = 0, slope_ = 0;
  // The current segment, per mode (ModalSegment as arrays): particular solution c0 + c1 t,
  // homogeneous initial values (u0, v0), modal forcing p0 + p1 t.
  using Doubles = std::vector<double, Eigen::aligned_allocator<double>>;  // for Eigen's packets
  Doubles c0_, c1_, u0_, v0_, p0_, p1_;
  std::vector<std::vector<Transition>> cache_;  // per set, for the record step (lazily)
  // The same transitions as arrays (AdvanceTo's loop over the modes at the record step).
  struct StepArrays {
    Doubles t11, t12, t21, t22, j1, j2, g11, g12, g22;
  };
  std::vector<StepArrays> step_;  // per set, filled with cache_
  Doubles de_in_, de_dam_;        // per mode, this step's energy terms
  // Doubles and Vec storage is aligned as Eigen's packets need (aligned_allocator); the
  // per-mode passes read it with unaligned packet loads all the same (the same instructions).
  std::vector<Vec> dir_;      // per set and bumper (lazily): see Direction()
  std::vector<Event> first_;  // per bumper, the first event of the current segment
  struct Term {
    double amp, base, rate, w0, w1, w2;
    double coef = 0;
  };
  // Derivative-bound terms of the current segment, per bumper probe.
  mutable std::vector<std::vector<Term>> terms_;
  mutable unsigned terms_valid_ = 0;
  // Bound()'s last result: FindFirst asks again at the same start when it searches the left
  // part of a split interval, and the same terms, order and start give the same bound.
  struct LastBound {
    size_t b = 0;
    int k = -1;  // -1: none this segment
    double a = 0, value = 0;
  };
  mutable LastBound last_bound_;
  // T(t) of the modes of Refine's last evaluation (kept_gen_[i] == kept_gen_now_ for those),
  // at time kept_t_ into the segment in the set kept_held_: the event's advance reuses them
  // (Oscillator::WithIntegrals gives AtWithIntegrals(t) bit for bit).
  mutable std::vector<Transition> kept_at_;
  mutable std::vector<unsigned long> kept_gen_;
  mutable unsigned long kept_gen_now_ = 0;
  mutable unsigned kept_held_ = 0;
  mutable double kept_t_ = -1;
  // Tangent vectors (columns) in the current set's modal coordinates, when tangent_.
  bool tangent_ = false;
  Mat dq_, dqd_;
  double a_now_ = 0;                       // ground acceleration at the current instant
  double h_ = 0;                           // record step
  const Transition* seg_cache_ = nullptr;  // T(h) of the current set, when the segment is h long
  // FindFirst's intervals still to search (kept between calls: no allocation per call).
  struct Interval {
    double a, fa, dfa, b, fb;
    double d2fa = 0;
  };
  mutable std::vector<Interval> stack_;
  double t_ = 0, tau_ = 0;  // start of the current step, time into it (for the event log)
};

void ExactRun::BeginSegment(double a0, double slope) {
  a0_ = a0;
  slope_ = slope;
  terms_valid_ = 0;
  last_bound_.k = -1;
  const ModeSet& s = set();
  const size_t m = s.osc.size();
  const double* __restrict ng = s.neg_gamma.data();
  const double* __restrict iw2 = s.inv_w2.data();
  const double* __restrict ts = s.two_sigma.data();
  const double* __restrict q = q_.data();
  const double* __restrict qd = qd_.data();
  double* __restrict p0 = p0_.data();
  double* __restrict p1 = p1_.data();
  double* __restrict c0 = c0_.data();
  double* __restrict c1 = c1_.data();
  double* __restrict u0 = u0_.data();
  double* __restrict v0 = v0_.data();
  // p = -gamma a - lx, lx: the held nodes' displacements loading the moving modes (none in the
  // free span: x - 0 is x). Then MakeSegment's expressions, per mode, in one pass with Eigen's
  // packets (the same operations per mode, so the same bits); the odd mode left, if any, alone.
  const bool load = held_ != 0;
  if (load) {  // (rarely: a loop)
    for (size_t i = 0; i < m; ++i) {
      double lx = 0;
      for (size_t b = 0; b < bumpers(); ++b)
        if (held(b)) lx += s.load[b](static_cast<Index>(i)) * xg(b);
      p0[i] = ng[i] * a0 - lx;
    }
  }
  namespace ei = Eigen::internal;
  using P = ei::packet_traits<double>::type;
  constexpr size_t kLanes = static_cast<size_t>(ei::packet_traits<double>::size);
  const P pa0 = ei::pset1<P>(a0), psl = ei::pset1<P>(slope);
  size_t i = 0;
  for (; i + kLanes <= m; i += kLanes) {
    const P NG = ei::ploadu<P>(ng + i), IW2 = ei::ploadu<P>(iw2 + i);
    P P0;
    if (load) {
      P0 = ei::ploadu<P>(p0 + i);
    } else {
      P0 = ei::pmul(NG, pa0);
      ei::pstoreu(p0 + i, P0);
    }
    const P P1 = ei::pmul(NG, psl);
    const P C1 = ei::pmul(P1, IW2);
    const P C0 = ei::pmul(ei::psub(P0, ei::pmul(ei::ploadu<P>(ts + i), C1)), IW2);
    ei::pstoreu(p1 + i, P1);
    ei::pstoreu(c1 + i, C1);
    ei::pstoreu(c0 + i, C0);
    ei::pstoreu(u0 + i, ei::psub(ei::ploadu<P>(q + i), C0));
    ei::pstoreu(v0 + i, ei::psub(ei::ploadu<P>(qd + i), C1));
  }
  for (; i < m; ++i) {
    if (!load) p0[i] = ng[i] * a0;
    p1[i] = ng[i] * slope;
    c1[i] = p1[i] * iw2[i];
    c0[i] = (p0[i] - ts[i] * c1[i]) * iw2[i];
    u0[i] = q[i] - c0[i];
    v0[i] = qd[i] - c1[i];
  }
}

template <int kOrder>
ExactRun::ProbeValue ExactRun::Eval(const Probe& pr, double t, bool keep) const {
  const ModeSet& s = set();
  if (t == 0) return EvalWith<kOrder>(pr, t, [](int) { return Transition{}; });
  if (seg_cache_ && t == h_) return EvalWith<kOrder>(pr, t, [&](int i) { return seg_cache_[i]; });
  if (!keep) return EvalWith<kOrder>(pr, t, [&](int i) { return s.osc[i].At(t); });
  ++kept_gen_now_;
  kept_t_ = t;
  kept_held_ = held_;
  return EvalWith<kOrder>(pr, t, [&](int i) {
    kept_gen_[i] = kept_gen_now_;
    return kept_at_[i] = s.osc[i].At(t);
  });
}

template <int kOrder, typename At>
ExactRun::ProbeValue ExactRun::EvalWith(const Probe& pr, double t, At at) const {
  const ModeSet& s = set();
  const ProbeWeights& w = s.probe[pr.b];
  double f = pr.k0 + pr.k1 * t, df = pr.k1, d2f = 0, d3f = 0;
  if (!held(pr.b)) {
    // A free node's probe is its displacement: w_qd = w_qdd = 0, and leaving out their zero
    // terms changes no value (at most the sign of a zero sum), so the same bits follow.
    for (const int i : w.modes) {
      const Transition tr = at(i);
      const double q = tr.t11 * u0_[i] + tr.t12 * v0_[i] + c0_[i] + c1_[i] * t;
      const double qd = tr.t21 * u0_[i] + tr.t22 * v0_[i] + c1_[i];
      const double wq = w.w_q(i);
      f += wq * q;
      df += wq * qd;
      if constexpr (kOrder >= 2) {
        const double w2 = s.w2[i], ts = s.two_sigma[i];
        const double q2 = p0_[i] + p1_[i] * t - ts * qd - w2 * q;
        d2f += wq * q2;
        if constexpr (kOrder >= 3) d3f += wq * (p1_[i] - ts * q2 - w2 * qd);
      }
    }
    return {pr.side * f - pr.offset, pr.side * df, pr.side * d2f, pr.side * d3f};
  }
  for (const int i : w.modes) {
    const Transition tr = at(i);
    const double q = tr.t11 * u0_[i] + tr.t12 * v0_[i] + c0_[i] + c1_[i] * t;
    const double qd = tr.t21 * u0_[i] + tr.t22 * v0_[i] + c1_[i];
    const double w2 = s.w2[i], ts = s.two_sigma[i];
    const double q2 = p0_[i] + p1_[i] * t - ts * qd - w2 * q;
    const double q3 = p1_[i] - ts * q2 - w2 * qd;
    f += w.w_q(i) * q + w.w_qd(i) * qd + w.w_qdd(i) * q2;
    df += w.w_q(i) * qd + w.w_qd(i) * q2 + w.w_qdd(i) * q3;
    if constexpr (kOrder >= 2) {
      const double q4 = -ts * q3 - w2 * q2;
      d2f += w.w_q(i) * q2 + w.w_qd(i) * q3 + w.w_qdd(i) * q4;
      if constexpr (kOrder >= 3) {
        const double q5 = -ts * q4 - w2 * q3;
        d3f += w.w_q(i) * q3 + w.w_qd(i) * q4 + w.w_qdd(i) * q5;
      }
    }
  }
  return {pr.side * f - pr.offset, pr.side * df, pr.side * d2f, pr.side * d3f};
}

double ExactRun::Bound(const Probe& pr, int k, double a) const {
  // |f^(k)| <= sum |w| |q_h^(k + order)|: the particular part is linear in t, so for k >= 2
  // only the homogeneous part contributes. Terms too small to matter are not decayed (an
  // upper bound still), which saves their exponentials.
  const ModeSet& s = set();
  std::vector<Term>& terms = terms_[pr.b];
  if (!(terms_valid_ & (1u << pr.b))) {
    const ProbeWeights& w = s.probe[pr.b];
    terms.clear();
    for (const int i : w.modes) {
      const Oscillator::BoundTerms bt = s.osc[i].Terms(u0_[i], v0_[i]);
      for (int j = 0; j < bt.n; ++j)
        terms.push_back({bt.amp[j], bt.base[j], bt.rate[j], std::abs(w.w_q(i)), std::abs(w.w_qd(i)),
                         std::abs(w.w_qdd(i))});
    }
    terms_valid_ |= 1u << pr.b;
  }
  LastBound& last = last_bound_;
  if (last.k == k && last.b == pr.b && last.a == a) return last.value;
  last = {pr.b, k, a, BoundFromTerms(terms, k, a)};
  return last.value;
}

double ExactRun::BoundFromTerms(std::vector<Term>& terms, int k, double a) {
  double total = 0;
  for (Term& t : terms) {
    double p = 1.0;
    for (int j = 0; j < k; ++j) p *= t.base;
    t.coef = t.amp * p * (t.w0 + t.base * (t.w1 + t.base * t.w2));
    total += t.coef;
  }
  if (a <= 0) return total * (1.0 + 1e-12) + 1e-300;
  double b = 0;
  for (const Term& t : terms) b += t.coef < 1e-6 * total ? t.coef : t.coef * std::exp(-t.rate * a);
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
  if (v.df < tiny1 && v.d2f < tiny2 && v.d3f < 0) t = std::max(t, 4.0 * -v.d3f / Bound(pr, 4, 0.0));
  return std::min(0.5 * t, len);
}

double ExactRun::Refine(const Probe& pr, double a, double fa, double b, double fb) const {
  // Safeguarded Newton on f(a) < 0 <= f(b), started from the secant point, with bisection
  // when a step leaves the bracket. Returns a time with f >= 0 within 1e-14 s of the root.
  constexpr double kTol = 1e-14;
  double x = fb > fa ? a + (b - a) * (-fa) / (fb - fa) : 0.5 * (a + b);
  if (!(x > a && x < b)) x = 0.5 * (a + b);
  for (int it = 0; it < 100 && b - a > kTol; ++it) {
    const ProbeValue v = Eval<1>(pr, x, /*keep=*/true);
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
    const ProbeValue vm = Eval<2>(pr, m);
    stack.push_back({m, vm.f, vm.df, iv.b, iv.fb, vm.d2f});
    stack.push_back({iv.a, iv.fa, iv.dfa, m, vm.f, iv.d2fa});  // left part first
  }
  return kInf;
}

void ExactRun::AdvanceTo(double t, const Transition* cached) {
  const ModeSet& s = set();
  const size_t m = s.osc.size();
  const double* __restrict ng = s.neg_gamma.data();
  const double* __restrict ts = s.two_sigma.data();
  const double* __restrict u0 = u0_.data();
  const double* __restrict v0 = v0_.data();
  const double* __restrict c0 = c0_.data();
  const double* __restrict c1 = c1_.data();
  double* __restrict q = q_.data();
  double* __restrict qd = qd_.data();
  double* __restrict de_in = de_in_.data();
  double* __restrict de_dam = de_dam_.data();
  const double a0 = a0_, slope = slope_;
  // One mode: the new state and this segment's energy terms, from T(t) and its integrals.
  // E_in = -gamma int qd (a0 + slope tau) dtau; int tau qd = t q(t) - int q.
  const auto mode = [&](size_t i, double t11, double t12, double t21, double t22, double j1,
                        double j2, double g11, double g12, double g22) {
    const double qh = t11 * u0[i] + t12 * v0[i];
    const double vh = t21 * u0[i] + t22 * v0[i];
    const double q1 = qh + c0[i] + c1[i] * t;
    const double int_q = j1 * u0[i] + j2 * v0[i] + c0[i] * t + 0.5 * c1[i] * t * t;
    const double int_qd2 = g11 * u0[i] * u0[i] + 2 * g12 * u0[i] * v0[i] + g22 * v0[i] * v0[i] +
                           2 * c1[i] * (qh - u0[i]) + c1[i] * c1[i] * t;
    de_in[i] = ng[i] * (a0 * (q1 - q[i]) + slope * (t * q1 - int_q));
    de_dam[i] = ts[i] * int_qd2;
    q[i] = q1;
    qd[i] = vh + c1[i];
  };
  if (cached) {  // the record step: arrays, a loop the compiler vectorises
    const StepArrays& a = step_[held_];
    const double *t11 = a.t11.data(), *t12 = a.t12.data(), *t21 = a.t21.data(), *t22 = a.t22.data(),
                 *j1 = a.j1.data(), *j2 = a.j2.data(), *g11 = a.g11.data(), *g12 = a.g12.data(),
                 *g22 = a.g22.data();
    // mode()'s expressions in one pass over the modes with Eigen's packets (SSE2 here): the
    // same operations in the same order on each mode, so the same bits (no FMA contraction in
    // this build), every array read once; the odd mode left, if any, is mode() itself.
    namespace ei = Eigen::internal;
    using P = ei::packet_traits<double>::type;
    constexpr size_t kLanes = static_cast<size_t>(ei::packet_traits<double>::size);
    const P pt = ei::pset1<P>(t), pa0 = ei::pset1<P>(a0), psl = ei::pset1<P>(slope),
            half = ei::pset1<P>(0.5), two = ei::pset1<P>(2.0);
    size_t i = 0;
    for (; i + kLanes <= m; i += kLanes) {
      const P U = ei::ploadu<P>(u0 + i), V = ei::ploadu<P>(v0 + i), C0 = ei::ploadu<P>(c0 + i),
              C1 = ei::ploadu<P>(c1 + i);
      const P qh =
          ei::padd(ei::pmul(ei::ploadu<P>(t11 + i), U), ei::pmul(ei::ploadu<P>(t12 + i), V));
      const P q1 = ei::padd(ei::padd(qh, C0), ei::pmul(C1, pt));
      const P int_q = ei::padd(
          ei::padd(ei::padd(ei::pmul(ei::ploadu<P>(j1 + i), U), ei::pmul(ei::ploadu<P>(j2 + i), V)),
                   ei::pmul(C0, pt)),
          ei::pmul(ei::pmul(ei::pmul(half, C1), pt), pt));
      const P dq = ei::psub(q1, ei::ploadu<P>(q + i));
      ei::pstoreu(de_in + i, ei::pmul(ei::ploadu<P>(ng + i),
                                      ei::padd(ei::pmul(pa0, dq),
                                               ei::pmul(psl, ei::psub(ei::pmul(pt, q1), int_q)))));
      const P g = ei::padd(
          ei::padd(
              ei::padd(ei::padd(ei::pmul(ei::pmul(ei::ploadu<P>(g11 + i), U), U),
                                ei::pmul(ei::pmul(ei::pmul(two, ei::ploadu<P>(g12 + i)), U), V)),
                       ei::pmul(ei::pmul(ei::ploadu<P>(g22 + i), V), V)),
              ei::pmul(ei::pmul(two, C1), ei::psub(qh, U))),
          ei::pmul(ei::pmul(C1, C1), pt));
      ei::pstoreu(de_dam + i, ei::pmul(ei::ploadu<P>(ts + i), g));
      ei::pstoreu(qd + i, ei::padd(ei::padd(ei::pmul(ei::ploadu<P>(t21 + i), U),
                                            ei::pmul(ei::ploadu<P>(t22 + i), V)),
                                   C1));
      ei::pstoreu(q + i, q1);
    }
    for (; i < m; ++i)
      mode(i, t11[i], t12[i], t21[i], t22[i], j1[i], j2[i], g11[i], g12[i], g22[i]);
  } else {
    // At an event Refine located, its last evaluation was at t: the T(t) it kept for the
    // probe's modes are reused (the same bits as At(t)).
    const bool kept = t == kept_t_ && held_ == kept_held_;
    for (size_t i = 0; i < m; ++i) {
      const Transition tr = kept && kept_gen_[i] == kept_gen_now_
                                ? s.osc[i].WithIntegrals(t, kept_at_[i])
                                : s.osc[i].AtWithIntegrals(t);
      mode(i, tr.t11, tr.t12, tr.t21, tr.t22, tr.j1, tr.j2, tr.g11, tr.g12, tr.g22);
    }
  }
  // The energies summed mode by mode in order, as ever (the same bits).
  double e_in = res_.e_in, e_dam = res_.e_dam;
  for (size_t i = 0; i < m; ++i) {
    e_in += de_in[i];
    e_dam += de_dam[i];
  }
  res_.e_in = e_in;
  res_.e_dam = e_dam;
  if (tangent_) {  // the variational flow: the homogeneous transition of each mode
    for (size_t i = 0; i < m; ++i) {
      const Transition tr = cached ? cached[i] : s.osc[i].At(t);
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

double ExactRun::Displacement(size_t b) const {
  return held(b) ? xg(b) : set().probe[b].w_q.dot(q_);
}

double ExactRun::Velocity(size_t b) const { return held(b) ? 0.0 : set().probe[b].w_q.dot(qd_); }

double ExactRun::Mechanical() const {
  const ModeSet& s = set();
  double e = 0;
  for (size_t i = 0; i < s.osc.size(); ++i) {
    const double w = s.osc[i].omega();
    e += 0.5 * (qd_(i) * qd_(i) + w * w * q_(i) * q_(i));
  }
  if (held_) {
    // The strain energy the held displacements add: x_H^T K_Hf x_f + 1/2 x_H^T K_HH x_H.
    double lin = 0, quad = 0;
    for (size_t b = 0; b < bumpers(); ++b) {
      if (!held(b)) continue;
      lin += xg(b) * s.load[b].dot(q_);
      for (size_t k = 0; k < bumpers(); ++k)
        if (held(k)) quad += 0.5 * in_.k_(in_.bumpers_.dof[b], in_.bumpers_.dof[k]) * xg(b) * xg(k);
    }
    e += lin + quad;
  }
  return e;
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

double ExactRun::EndDisplacement(size_t b, double len, const Transition* cached) const {
  if (!cached) return Eval<1>(FreeProbe(b, 1), len).f + gap_[b];
  const ProbeWeights& w = set().probe[b];
  const StepArrays& a = step_[held_];
  double g = 0;
  for (const int i : w.modes)
    g += w.w_q(i) * (a.t11[i] * u0_[i] + a.t12[i] * v0_[i] + c0_[i] + c1_[i] * len);
  return g;
}

void ExactRun::LocateFree(size_t b, double len, const Transition* cached, Event& ev) {
  const ModeSet& s = set();
  const ProbeWeights& w = s.probe[b];
  const bool fresh = fresh_ & (1u << b);
  // B bounds |g''| over the segment; g0, v0: the node's displacement and velocity now.
  double b2 = 0;
  for (const int i : w.modes)
    b2 += std::abs(w.w_q(i)) * s.osc[i].SecondDerivativeBound(u0_[i], v0_[i]);
  const double g0 = w.w_q.dot(q_);
  if (!fresh) {
    // Both sides at once: |g| <= max(|g(0)|, |g(len)|) + B len^2 / 8.
    const double g1 = EndDisplacement(b, len, cached);
    if (std::max(std::abs(g0), std::abs(g1)) + b2 * len * len / 8.0 < gap_[b]) return;
  }
  // |g(t) - g0 - v0 t| <= B t^2 / 2 rules a side out without evaluating anything.
  const double reach = std::abs(w.w_q.dot(qd_)) * len + 0.5 * b2 * len * len;
  for (int side : {1, -1}) {
    const bool here = fresh && side == side_[b];
    if (!here && side * g0 + reach < gap_[b]) continue;
    const Probe pr = FreeProbe(b, side);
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
}

void ExactRun::LocateHeld(size_t b, double len, Event& ev) {
  const Probe pr = HeldProbe(b);
  const double f0 = Eval<1>(pr, 0).f;
  double t = kInf;
  if (f0 >= 0) {
    t = 0;
  } else {
    const double f1 = Eval<1>(pr, len).f;
    const double bound = Bound(pr, 2, 0.0);
    if (std::max(f0, f1) + bound * len * len / 8.0 >= 0) t = FindFirst(pr, 0, len);
  }
  ev = {t, b, side_[b]};
}

// Advances one record (or decay) step of length h. Returns false on an event cascade.
bool ExactRun::Step(double h, double a0, double slope) {
  const size_t nb = bumpers();
  double tau = 0;
  tau_ = 0;
  long events = 0;
  while (true) {
    const double len = h - tau;
    BeginSegment(a0 + slope * tau, slope);
    seg_cache_ = CacheFor(tau);
    // The first event of each bumper, and the first of all (the lowest bumper on a tie).
    Event ev;
    for (size_t b = 0; b < nb; ++b) {
      Event& mine = first_[b];
      mine = Event{kInf, b, 0};
      if (held(b)) {
        LocateHeld(b, len, mine);
      } else {
        LocateFree(b, len, seg_cache_, mine);
      }
      if (mine.t < ev.t) ev = mine;
    }
    if (!(ev.t <= len)) {  // no event in this segment
      AdvanceTo(len, seg_cache_);
      AddContactTime(len);
      // With one bumper the next step starts afresh, as it always did (its results stay bit
      // for bit). With several, a node still on its bumper stays fresh: a rounding-level
      // f >= 0 there would otherwise be taken for a new contact at one of two symmetric
      // nodes and not at the other.
      if (nb == 1) {
        fresh_ = 0;
      } else {
        ClearFreshOffBumpers();
      }
      return true;
    }
    if (++events > o_.max_events_per_step) return false;
    if (ev.t > 0) {
      AdvanceTo(ev.t, nullptr);
      AddContactTime(ev.t);
      tau += ev.t;
      // A node that left its bumper just before (another node's event came within a few
      // 1e-15 s, e.g. the second of two symmetric releases) still starts on it.
      ClearFreshOffBumpers();
    }
    tau_ = tau;
    a_now_ = a0 + slope * tau;
    // Free nodes that are within kSimultaneous of their gap and closing when the first one
    // strikes are struck with it, as one event: symmetric spans reach symmetric bumpers at
    // the same instant to rounding, and one impulse after the other would break the symmetry
    // through their coupling. Tangents follow one event at a time. Releases stay one by one:
    // each node leaves when its own contact force vanishes.
    // When the first is a contact entry, a node on its gap that leaves slower than v_min
    // is stopped and held with it too (if it pulls, it is released at once).
    std::vector<size_t> group{ev.b};
    if (!tangent_ && !held(ev.b)) {
      const bool entry = std::max(0.0, ev.side * Velocity(ev.b)) < in_.bumpers_.v_min[ev.b];
      for (size_t b = 0; b < nb; ++b) {
        if (b == ev.b || held(b)) continue;
        const double x = Displacement(b), v = Velocity(b);
        const int side = x > 0 ? 1 : -1;
        const bool closing = side * v > 0 || (entry && std::abs(v) < in_.bumpers_.v_min[b]);
        if (side * x >= gap_[b] * (1.0 - kSimultaneous) && closing) {
          group.push_back(b);
          first_[b].side = side;
        }
      }
      std::sort(group.begin(), group.end());
    }
    if (held(ev.b)) {
      Separate(ev.b);
    } else if (group.size() == 1) {
      const double v_in = std::max(0.0, ev.side * Velocity(ev.b));
      if (v_in >= in_.bumpers_.v_min[ev.b]) {
        Impact(ev.b, ev.side, v_in);
      } else {
        EnterContact(ev.b, ev.side);
      }
    } else {
      std::vector<int> sides;
      std::vector<double> v_in;
      for (const size_t b : group) {
        const int side = first_[b].side;
        sides.push_back(side);
        v_in.push_back(std::max(0.0, side * Velocity(b)));
      }
      Strike(group, sides, v_in);
    }
    TrackPeaks();
    if (tau >= h) return true;
  }
}

void ExactRun::Emit(double t, const HistorySink& history) {
  if (!history) return;
  HistorySample s;
  s.t = t;
  s.disp = Displacement(0);
  s.vel = Velocity(0);
  s.e_in = res_.e_in;
  s.e_dam = res_.e_dam;
  s.e_imp = res_.e_imp;
  const double mech = Mechanical();
  s.e_kin = 0.5 * qd_.squaredNorm();
  s.e_strain = mech - s.e_kin;
  s.in_contact = held(0);
  history(s);
}

void ExactRun::CacheStep(double h) {
  h_ = h;
  for (std::vector<Transition>& c : cache_) c.clear();
}

void ExactRun::Start(double h) {
  const Index n = static_cast<Index>(in_.sets_[0].osc.size());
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
    for (long k = 0;
         decay < o_.max_free_decay && Mechanical() > o_.rest_fraction * std::abs(res_.e_in); ++k) {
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

ExactTrajectory::ExactTrajectory(const ExactIntegrator& integrator,
                                 const SimulationOptions& options)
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
bool ExactTrajectory::in_contact() const { return run_->held(0); }
double ExactTrajectory::displacement() const { return run_->Displacement(0); }
double ExactTrajectory::velocity() const { return run_->Velocity(0); }

namespace {

// Maps modal coordinates x of the set `held` (columns: states or tangents) to the free span's,
// releasing the held nodes one by one; `gap_term` adds their held displacements (states only).
template <typename X>
Mat ToFreeSet(const ExactIntegrator::ModeSet* sets, unsigned held, X x,
              const std::vector<double>& xg, bool gap_term) {
  Mat r = x;
  for (size_t b = 0; held; ++b) {
    if (!(held & (1u << b))) continue;
    const ExactIntegrator::ModeSet& s = sets[held];
    Mat next = s.to_free[b] * r;
    if (gap_term) next.col(0) += s.from_gap[b] * xg[b];
    r = std::move(next);
    held &= ~(1u << b);
  }
  return r;
}

}  // namespace

void ExactTrajectory::GetState(Vec* q, Vec* qd) const {
  const ExactRun& r = *run_;
  if (r.held_) {
    std::vector<double> xg(r.bumpers());
    for (size_t b = 0; b < xg.size(); ++b) xg[b] = r.xg(b);
    if (r.held_ == 1u) {  // the one-bumper case, as it always was
      *q = r.set().to_free[0] * r.q_ + r.set().from_gap[0] * r.xg(0);
      *qd = r.set().to_free[0] * r.qd_;
      return;
    }
    *q = ToFreeSet(r.in_.sets_.data(), r.held_, r.q_, xg, true).col(0);
    *qd = ToFreeSet(r.in_.sets_.data(), r.held_, r.qd_, xg, false).col(0);
  } else {
    *q = r.q_;
    *qd = r.qd_;
  }
}

void ExactTrajectory::SetState(const Vec& q, const Vec& qd) {
  ExactRun& r = *run_;
  const ExactIntegrator::ModeSet& free = r.in_.sets_[0];
  const Index n = static_cast<Index>(free.osc.size());
  VIDA_CHECK(q.size() == n && qd.size() == n, "state of the wrong size");
  for (size_t b = 0; b < r.bumpers(); ++b)
    VIDA_CHECK(std::abs(free.probe[b].w_q.dot(q)) < r.gap_[b], "state beyond a bumper");
  if (r.held_ && r.tangent_) {  // the tangent goes back to free coordinates too
    const std::vector<double> none(r.bumpers(), 0.0);
    Mat dq = ToFreeSet(r.in_.sets_.data(), r.held_, r.dq_, none, false);
    Mat dqd = ToFreeSet(r.in_.sets_.data(), r.held_, r.dqd_, none, false);
    r.dq_ = std::move(dq);
    r.dqd_ = std::move(dqd);
  }
  r.q_ = q;
  r.qd_ = qd;
  r.held_ = 0;
  r.fresh_ = 0;
}

void ExactTrajectory::SetTangent(const Mat& d) {
  ExactRun& r = *run_;
  const Index n = static_cast<Index>(r.in_.sets_[0].osc.size());
  VIDA_CHECK(d.rows() == 2 * n, "tangent of the wrong size");
  r.tangent_ = true;
  Mat dq = d.topRows(n), dqd = d.bottomRows(n);
  // Into the held set: hold its nodes one by one from the free span.
  unsigned at = 0;
  for (size_t b = 0; b < r.bumpers(); ++b) {
    if (!r.held(b)) continue;
    const Mat& h = r.in_.sets_[at].to_held[b];
    Mat a = h * dq, c = h * dqd;
    dq = std::move(a);
    dqd = std::move(c);
    at |= 1u << b;
  }
  r.dq_ = std::move(dq);
  r.dqd_ = std::move(dqd);
}

Mat ExactTrajectory::Tangent() const {
  const ExactRun& r = *run_;
  if (!r.tangent_) return {};
  const Index n = static_cast<Index>(r.in_.sets_[0].osc.size());
  Mat d(2 * n, r.dq_.cols());
  if (r.held_) {
    const std::vector<double> none(r.bumpers(), 0.0);
    d.topRows(n) = ToFreeSet(r.in_.sets_.data(), r.held_, r.dq_, none, false);
    d.bottomRows(n) = ToFreeSet(r.in_.sets_.data(), r.held_, r.dqd_, none, false);
  } else {
    d.topRows(n) = r.dq_;
    d.bottomRows(n) = r.dqd_;
  }
  return d;
}

const SimulationResult& ExactTrajectory::totals() const { return run_->res_; }

}  // namespace vida::dynamics
