#include "engine/dynamics/newmark_integrator.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <vector>

#include "engine/dynamics/demands.h"
#include "engine/model/structure.h"

namespace vida::dynamics {

NewmarkIntegrator::NewmarkIntegrator(const model::Structure& s)
    : m_(s.mass()),
      c_(s.damping()),
      k_(s.stiffness()),
      stress_(s.bending_stress()),
      support_(s.support_force()),
      mr_(s.mass() * s.influence()),
      bumpers_(s),
      m_ldlt_(s.mass()) {}

namespace {

constexpr double kBeta = 0.25, kGamma = 0.5;

// Ground acceleration of a record at time t: linear between samples, zero after the end.
double GroundAt(const motion::Record& r, double t) {
  if (t < 0) return 0.0;
  const double x = t / r.dt;
  const auto k = static_cast<size_t>(x);
  if (k + 1 >= r.accel.size()) {
    return (k + 1 == r.accel.size() && x - static_cast<double>(k) < 1e-9) ? r.accel.back() : 0.0;
  }
  const double w = x - static_cast<double>(k);
  return (1 - w) * r.accel[k] + w * r.accel[k + 1];
}

// A Newmark stepper for one (M, C, K) system and one step length; keeps the factorised
// effective stiffness.
struct Stepper {
  double dt = 0;
  Eigen::LDLT<Mat> khat;
  void Set(const Mat& m, const Mat& c, const Mat& k, double h) {
    dt = h;
    khat.compute(k + (kGamma / (kBeta * h)) * c + (1.0 / (kBeta * h * h)) * m);
  }
};

}  // namespace

class NewmarkRun {
 public:
  NewmarkRun(const NewmarkIntegrator& in, const SimulationOptions& o, const motion::Record& r)
      : in_(in), o_(o), r_(r), demands_(in.bumpers_, &res_) {
    const Index n = in_.m_.rows();
    const size_t nb = in_.bumpers_.dof.size();
    x_ = Vec::Zero(n);
    v_ = Vec::Zero(n);
    side_.assign(nb, 0);
    hits_.resize(nb);
    gap_ = in_.bumpers_.Gaps(o_);
    cor_ = in_.bumpers_.Cors(o_);
    res_.bumpers = in_.bumpers_.Tallies();
    systems_.resize(size_t{1} << nb);
    dir_.resize((size_t{1} << nb) * nb);
    full_.Set(in_.m_, in_.c_, in_.k_, o_.newmark_dt);
    a_ = Acceleration(0.0);
  }

  SimulationResult Go(const HistorySink& history);

 private:
  double Ground(double t) const { return t <= r_end_ ? GroundAt(r_, t) : 0.0; }
  size_t bumpers() const { return in_.bumpers_.dof.size(); }
  bool held(size_t b) const { return held_ & (1u << b); }
  double xg(size_t b) const { return side_[b] * gap_[b]; }

  // The span with the nodes of `held_` held: the moving DOFs, their matrices, the
  // factorised mass and the stepper for the record step. Built once per run and set.
  struct HeldSystem {
    std::vector<Index> sel;
    Mat mff, cff, kff;
    Eigen::LDLT<Mat> mff_ldlt;
    Stepper stepper;
  };
  const HeldSystem& System() {
    std::unique_ptr<HeldSystem>& p = systems_[held_];
    if (!p) {
      p = std::make_unique<HeldSystem>();
      for (Index i = 0; i < in_.m_.rows(); ++i) {
        bool moving = true;
        for (size_t b = 0; b < bumpers(); ++b)
          if (held(b) && in_.bumpers_.dof[b] == i) moving = false;
        if (moving) p->sel.push_back(i);
      }
      p->mff = in_.m_(p->sel, p->sel);
      p->cff = in_.c_(p->sel, p->sel);
      p->kff = in_.k_(p->sel, p->sel);
      p->mff_ldlt.compute(p->mff);
      p->stepper.Set(p->mff, p->cff, p->kff, o_.newmark_dt);
    }
    return *p;
  }
  // K_fH x_H: the held nodes' displacements as loads on the moving DOFs.
  Vec HeldLoad(const HeldSystem& sys) const {
    Vec kx;
    for (size_t b = 0; b < bumpers(); ++b) {
      if (!held(b)) continue;
      if (kx.size() == 0) {
        kx = in_.k_(sys.sel, in_.bumpers_.dof[b]) * xg(b);
      } else {
        kx += in_.k_(sys.sel, in_.bumpers_.dof[b]) * xg(b);
      }
    }
    return kx;
  }
  // The impact law's jump direction at bumper b (free) in the current set, zero on the held
  // DOFs. Per run and set, when first needed.
  const Vec& Direction(size_t b) {
    Vec& d = dir_[held_ * bumpers() + b];
    if (d.size() == 0) {
      if (!held_) {
        d = o_.impact_law->Direction(in_.m_, in_.bumpers_.dof[b]);
      } else {
        const HeldSystem& sys = System();
        Index g = 0;
        while (sys.sel[static_cast<size_t>(g)] != in_.bumpers_.dof[b]) ++g;
        const Vec df = o_.impact_law->Direction(sys.mff, g);
        d = Vec::Zero(in_.m_.rows());
        d(sys.sel) = df;
      }
    }
    return d;
  }

  // Consistent acceleration from the equation of motion at time t.
  Vec Acceleration(double t) { return Acceleration(t, x_, v_); }
  Vec Acceleration(double t, const Vec& x, const Vec& v) {
    const double ag = Ground(t);
    if (!held_) return in_.m_ldlt_.solve(-in_.mr_ * ag - in_.c_ * v - in_.k_ * x);
    const HeldSystem& sys = System();
    const Vec xf = x(sys.sel), vf = v(sys.sel);
    const Vec kx = HeldLoad(sys);
    const Vec rhs = -in_.mr_(sys.sel) * ag - sys.cff * vf - sys.kff * xf - kx;
    Vec a = Vec::Zero(x_.size());
    const Vec af = sys.mff_ldlt.solve(rhs);
    a(sys.sel) = af;
    return a;
  }

  // Contact force on bumper b's node (its row of Eq. 12), with the node held.
  double ContactForce(size_t b, double t, const Vec& x, const Vec& v, const Vec& a) const {
    const Index g = in_.bumpers_.dof[b];
    return in_.m_.row(g).dot(a) + in_.c_.row(g).dot(v) + in_.k_.row(g).dot(x) +
           in_.mr_(g) * Ground(t);
  }

  // One Newmark step of length h from (x_, v_, a_) at time t; results in (x1, v1, a1).
  void Trial(double t, double h, Vec& x1, Vec& v1, Vec& a1) {
    const HeldSystem* sys = held_ ? &System() : nullptr;
    const Stepper* st = sys ? &sys->stepper : &full_;
    Stepper tmp;
    const bool sub_step = std::abs(h - st->dt) > 1e-15 * h;
    if (sub_step) {
      if (sys)
        tmp.Set(sys->mff, sys->cff, sys->kff, h);
      else
        tmp.Set(in_.m_, in_.c_, in_.k_, h);
      st = &tmp;
    }
    const double c0 = 1.0 / (kBeta * h * h), c1 = 1.0 / (kBeta * h), c2 = 1.0 / (2 * kBeta) - 1;
    const double c3 = kGamma / (kBeta * h), c4 = kGamma / kBeta - 1,
                 c5 = h * (kGamma / (2 * kBeta) - 1);
    const double ag = Ground(t + h);
    if (!sys) {
      const Vec rhs = -in_.mr_ * ag + in_.m_ * (c0 * x_ + c1 * v_ + c2 * a_) +
                      in_.c_ * (c3 * x_ + c4 * v_ + c5 * a_);
      x1 = st->khat.solve(rhs);
    } else {
      const std::vector<Index>& sel = sys->sel;
      const Vec xf = x_(sel), vf = v_(sel), af = a_(sel);
      const Vec kx = HeldLoad(*sys);
      const Vec rhs = -in_.mr_(sel) * ag - kx + sys->mff * (c0 * xf + c1 * vf + c2 * af) +
                      sys->cff * (c3 * xf + c4 * vf + c5 * af);
      x1 = x_;
      const Vec xf1 = st->khat.solve(rhs);
      x1(sel) = xf1;
      for (size_t b = 0; b < bumpers(); ++b)
        if (held(b)) x1(in_.bumpers_.dof[b]) = xg(b);
    }
    a1 = c0 * (x1 - x_) - c1 * v_ - c2 * a_;
    v1 = v_ + h * ((1 - kGamma) * a_ + kGamma * a1);
    for (size_t b = 0; b < bumpers(); ++b) {
      if (!held(b)) continue;
      a1(in_.bumpers_.dof[b]) = 0;
      v1(in_.bumpers_.dof[b]) = 0;
    }
    // On a short sub-step a1 = c0 (x1 - x) - ... loses digits to cancellation; the
    // equation of motion gives it directly.
    if (sub_step) a1 = Acceleration(t + h, x1, v1);
  }

  void Commit(double t, double h, const Vec& x1, const Vec& v1, const Vec& a1) {
    const Vec dx = x1 - x_;
    const double ag0 = Ground(t), ag1 = Ground(t + h);
    res_.e_in += -dx.dot(in_.mr_) * 0.5 * (ag0 + ag1);
    res_.e_dam += dx.dot(in_.c_ * (0.5 * (v_ + v1)));
    x_ = x1;
    v_ = v1;
    a_ = a1;
    for (size_t b = 0; b < bumpers(); ++b) {
      if (!held(b)) continue;
      res_.contact_time += h;
      res_.bumpers[b].contact_time += h;
    }
  }

  // The impact law's jump at bumper b with restitution cor, approached at v_in: a rebound or
  // the plastic stop (cor 0) of a contact entry. Returns the loss (J, positive).
  double ApplyImpulse(size_t b, double cor, double t, double v_in, bool rebound) {
    const Index g = in_.bumpers_.dof[b];
    const double vg = v_(g);
    const Vec& d = Direction(b);
    const Vec v_before = v_;
    const double ke0 = 0.5 * v_.dot(in_.m_ * v_);
    v_ += d * (-(1.0 + cor) * vg / d(g));
    const double loss = ke0 - 0.5 * v_.dot(in_.m_ * v_);
    res_.e_imp += loss;
    res_.bumpers[b].e_imp += loss;
    demands_.Touch(b, t, v_in, in_.m_.row(g).dot(v_ - v_before), -loss, ke0, rebound);
    a_ = Acceleration(t);
    return loss;
  }
  // Several free bumpers struck at once (ascending): one jump that gives each node its
  // rebound (-cor v) or, below v_min, a plastic stop after which it is held.
  void Strike(const std::vector<size_t>& group, const std::vector<int>& sides, double t);
  // The first event of each bumper in the step [t, t + h] with the trial end state.
  void Locate(double t, double h, const Vec& x1, const Vec& v1, const Vec& a1, int flips);
  // The peak displacements, stress and support force at the current state (every step end
  // and every event).
  void TrackPeaks() {
    for (size_t b = 0; b < bumpers(); ++b) {
      const double x = std::abs(x_(in_.bumpers_.dof[b]));
      res_.max_abs_disp = std::max(res_.max_abs_disp, x);
      res_.bumpers[b].max_abs_disp = std::max(res_.bumpers[b].max_abs_disp, x);
    }
    auto peak = [&](const Mat& a) { return a.rows() ? (a * x_).cwiseAbs().maxCoeff() : 0.0; };
    demands_.Sample(peak(in_.stress_), peak(in_.support_));
  }

  // First s in (0, 1] where the cubic Hermite interpolant of f on the step reaches 0.
  // f0 >= 0 with d0 < 0 (starting on the bumper, moving away) counts as just below zero.
  static double HermiteRoot(double f0, double d0, double f1, double d1) {
    const double c0 = f0, c1 = d0, c2 = -3 * f0 - 2 * d0 + 3 * f1 - d1,
                 c3 = 2 * f0 + d0 - 2 * f1 + d1;
    auto p = [&](double s) { return ((c3 * s + c2) * s + c1) * s + c0; };
    // Split [0, 1] at the critical points so that p is monotone on each piece.
    std::vector<double> cuts{0.0};
    const double qa = 3 * c3, qb = 2 * c2, qc = c1;
    if (qa != 0) {
      const double disc = qb * qb - 4 * qa * qc;
      if (disc > 0) {
        const double r = std::sqrt(disc);
        for (double x : {(-qb - r) / (2 * qa), (-qb + r) / (2 * qa)})
          if (x > 0 && x < 1) cuts.push_back(x);
      }
    } else if (qb != 0 && -qc / qb > 0 && -qc / qb < 1) {
      cuts.push_back(-qc / qb);
    }
    std::sort(cuts.begin(), cuts.end());
    cuts.push_back(1.0);
    for (size_t i = 0; i + 1 < cuts.size(); ++i) {
      double a = cuts[i], b = cuts[i + 1];
      const double fa = (i == 0 && f0 >= 0 && d0 < 0) ? -1.0 : p(a);
      if (fa >= 0 && i == 0) return 0.0;
      if (fa < 0 && p(b) >= 0) {
        for (int it = 0; it < 60; ++it) {
          const double m = 0.5 * (a + b);
          (p(m) >= 0 ? b : a) = m;
        }
        return b;
      }
    }
    return 1.0;
  }

  bool Advance(double t, double h);
  // Moves (t, h) forward by h1 <= h to an event inside the step, redoing the trial step unless
  // it already spans h1. An h1 below 1e-6 of the step counts as "now" and bumps `flips`.
  void StepToEvent(double& t, double& h, double h1, bool trial_is_full_step, Vec& x1, Vec& v1,
                   Vec& a1, int& flips) {
    if (h1 < 1e-6 * o_.newmark_dt) {
      ++flips;
      return;
    }
    if (!trial_is_full_step) Trial(t, h1, x1, v1, a1);
    Commit(t, h1, x1, v1, a1);
    flips = 0;
    t += h1;
    h -= h1;
  }
  void Log(ImpactEvent::Kind kind, size_t b, double t, int side, double v0, double v1,
           double de = 0) {
    if (o_.keep_events) res_.events.push_back({kind, t, side, v0, v1, in_.bumpers_.node[b], de});
  }
  double Mechanical() const { return 0.5 * v_.dot(in_.m_ * v_) + 0.5 * x_.dot(in_.k_ * x_); }

  const NewmarkIntegrator& in_;
  const SimulationOptions& o_;
  const motion::Record& r_;
  double r_end_ = motion::Duration(r_);
  SimulationResult res_;
  DemandTracker demands_;
  Vec x_, v_, a_;
  unsigned held_ = 0;              // bit b: bumper b's node is held
  std::vector<int> side_;          // per bumper: the side held or last touched
  std::vector<double> gap_, cor_;  // per bumper: its own or the design's
  // A bumper's first event in the current step: at the fraction s of it (> 1: none), on
  // `side`; `now`: a held node whose contact force pulls already.
  struct Hit {
    double s = 2;
    double h1 = 0;  // a release's time into the step, s (rounded as it always was)
    int side = 0;
    bool now = false;
  };
  std::vector<Hit> hits_;
  std::vector<std::unique_ptr<HeldSystem>> systems_;  // per held set (lazily; [0] unused)
  std::vector<Vec> dir_;                              // per held set and bumper (lazily)
  Stepper full_;
};

void NewmarkRun::Locate(double t, double h, const Vec& x1, const Vec& v1, const Vec& a1,
                        int flips) {
  for (size_t b = 0; b < bumpers(); ++b) {
    Hit& hit = hits_[b];
    hit = Hit{};
    const Index g = in_.bumpers_.dof[b];
    const double gap = gap_[b];
    if (!held(b)) {
      // A crossing: outside at the end of the step, unless the step started outside and
      // moved back in throughout.
      int side_hit = 0;
      for (int side : {1, -1}) {
        const double f0 = side * x_(g) - gap, f1 = side * x1(g) - gap;
        if (f1 > 0 && !(f0 >= 0 && side * v_(g) < 0 && side * v1(g) < 0)) side_hit = side;
      }
      if (side_hit == 0) continue;
      const double f0 = side_hit * x_(g) - gap, f1 = side_hit * x1(g) - gap;
      hit.s = HermiteRoot(f0, side_hit * v_(g) * h, f1, side_hit * v1(g) * h);
      hit.side = side_hit;
    } else {
      const double r0 = side_[b] * ContactForce(b, t, x_, v_, a_);
      const double r1 = side_[b] * ContactForce(b, t + h, x1, v1, a1);
      // Pulls already: release. A node that the free step at once sends back into the
      // bumper (the two disagree only by the step's truncation error) stays held.
      const bool may_release = flips < 4;
      hit.side = side_[b];
      if (r0 >= 0 && may_release) {
        hit.s = 0;
        hit.now = true;
      } else if (!(r1 < 0 || !may_release)) {
        hit.s = (-r0) / (r1 - r0);
        hit.h1 = h * (-r0) / (r1 - r0);
      }
    }
  }
}

void NewmarkRun::Strike(const std::vector<size_t>& group, const std::vector<int>& sides, double t) {
  // xdot+ = xdot- + sum_j (d_j / d_j(g_j)) s_j; node c's velocity changes by
  // sum_j d_j(g_c) / d_j(g_j) s_j, so s solves A s = target - v with target -cor v (a
  // rebound) or 0 (a contact entry, v_in < v_min).
  const Index k = static_cast<Index>(group.size());
  Mat a(k, k);
  Vec rhs(k), v(k);
  std::vector<bool> hold(group.size());
  for (Index c = 0; c < k; ++c) {
    const size_t b = group[static_cast<size_t>(c)];
    const Index g = in_.bumpers_.dof[b];
    v(c) = v_(g);
    hold[static_cast<size_t>(c)] = sides[static_cast<size_t>(c)] * v(c) < in_.bumpers_.v_min[b];
    for (Index j = 0; j < k; ++j) {
      const size_t bj = group[static_cast<size_t>(j)];
      const Vec& d = Direction(bj);
      a(c, j) = d(g) / d(in_.bumpers_.dof[bj]);
    }
    rhs(c) = hold[static_cast<size_t>(c)] ? -v(c) : -(1.0 + cor_[b]) * v(c);
  }
  const Vec sol = a.partialPivLu().solve(rhs);
  const Vec v_before = v_;
  const double ke0 = 0.5 * v_.dot(in_.m_ * v_);
  for (Index j = 0; j < k; ++j) {
    const size_t b = group[static_cast<size_t>(j)];
    const Vec& d = Direction(b);
    v_ += d * (sol(j) / d(in_.bumpers_.dof[b]));
  }
  res_.e_imp += ke0 - 0.5 * v_.dot(in_.m_ * v_);
  // Each node's share: the work of its own impulse, s_j d_j^T M (v- + v+) / 2 / d_j(g_j).
  const Vec m_mean = in_.m_ * (0.5 * (v_before + v_));
  for (Index c = 0; c < k; ++c) {
    const size_t b = group[static_cast<size_t>(c)];
    const Index g = in_.bumpers_.dof[b];
    const Vec& d = Direction(b);
    const double de = sol(c) / d(g) * d.dot(m_mean);
    res_.bumpers[b].e_imp -= de;
    const int side = sides[static_cast<size_t>(c)];
    const bool rebound = !hold[static_cast<size_t>(c)];
    demands_.Touch(b, t, std::max(0.0, side * v(c)), in_.m_.row(g).dot(v_ - v_before), de, ke0,
                   rebound);
    if (!rebound) {
      Log(ImpactEvent::Kind::kContact, b, t, side, v(c), v_(g), de);
    } else {
      Log(ImpactEvent::Kind::kImpact, b, t, side, v(c), v_(g), de);
    }
  }
  for (size_t c = 0; c < group.size(); ++c) {
    if (!hold[c]) continue;
    const size_t b = group[c];
    held_ |= 1u << b;
    side_[b] = sides[c];
    x_(in_.bumpers_.dof[b]) = xg(b);
    v_(in_.bumpers_.dof[b]) = 0;
  }
  a_ = Acceleration(t);
}

// Advances from t by h, handling any impact, contact or separation inside.
bool NewmarkRun::Advance(double t, double h) {
  long events = 0;
  int flips = 0;  // contact <-> free switches in a row without time advancing
  Vec x1, v1, a1;
  const size_t nb = bumpers();
  while (h > 1e-15) {
    if (++events > o_.max_events_per_step) return false;
    Trial(t, h, x1, v1, a1);
    Locate(t, h, x1, v1, a1, flips);
    size_t first = nb;  // the bumper of the step's first event (the lowest on a tie)
    for (size_t b = 0; b < nb; ++b)
      if (hits_[b].s <= 1 && (first == nb || hits_[b].s < hits_[first].s)) first = b;
    if (first == nb) {
      Commit(t, h, x1, v1, a1);
      return true;
    }
    const Hit ev = hits_[first];
    if (held(first)) {
      // Nodes whose contact force vanishes within 1e-4 of a step of this one's leave with it:
      // the linear interpolation of two symmetric forces differs by more than rounding (a
      // small difference of large forces), and one release after the other would break the
      // symmetry. A node released that early has barely begun to be pulled: it leaves too.
      std::vector<size_t> group{first};
      if (!ev.now)
        for (size_t b = 0; b < nb; ++b)
          if (b != first && held(b) && hits_[b].s <= 1 && !hits_[b].now &&
              (hits_[b].s - ev.s) * h <= 1e-4 * o_.newmark_dt)
            group.push_back(b);
      std::sort(group.begin(), group.end());
      if (ev.now) {
        ++flips;
      } else {
        StepToEvent(t, h, ev.h1, /*trial_is_full_step=*/false, x1, v1, a1, flips);
      }
      for (const size_t b : group) {
        held_ &= ~(1u << b);
        demands_.Release(b, t);
        Log(ImpactEvent::Kind::kSeparation, b, t, side_[b], 0, 0);
      }
      a_ = Acceleration(t);
      continue;
    }
    StepToEvent(t, h, ev.s * h, /*trial_is_full_step=*/ev.s >= 1.0, x1, v1, a1, flips);
    // Free nodes as far past (or short of) their gap as this one, to 1e-9 of the gap, and
    // closing on it are struck with it as one event: symmetric spans reach symmetric bumpers
    // at once to rounding. Releases stay one by one (each when its own force vanishes).
    // When the first is a contact entry, a node there that leaves slower than v_min is
    // stopped and held with it too (if it pulls, it is released at once).
    std::vector<size_t> group{first};
    const double f_first = ev.side * x_(in_.bumpers_.dof[first]) - gap_[first];
    const bool entry = ev.side * v_(in_.bumpers_.dof[first]) < in_.bumpers_.v_min[first];
    for (size_t b = 0; b < nb; ++b) {
      if (b == first || held(b)) continue;
      const Index g = in_.bumpers_.dof[b];
      const int side = x_(g) > 0 ? 1 : -1;
      const bool closing = side * v_(g) > 0 || (entry && std::abs(v_(g)) < in_.bumpers_.v_min[b]);
      if (std::abs(side * x_(g) - gap_[b] - f_first) <= 1e-9 * gap_[b] && closing) {
        group.push_back(b);
        hits_[b].side = side;
      }
    }
    std::sort(group.begin(), group.end());
    if (group.size() == 1) {
      const Index g = in_.bumpers_.dof[first];
      const int hit = ev.side;
      const double v_in = hit * v_(g);
      const double v_before = v_(g);
      if (v_in >= in_.bumpers_.v_min[first]) {
        const double loss = ApplyImpulse(first, cor_[first], t, v_in, /*rebound=*/true);
        Log(ImpactEvent::Kind::kImpact, first, t, hit, v_before, v_(g), -loss);
      } else {
        // Plastic, then held.
        const double loss = ApplyImpulse(first, 0.0, t, std::max(0.0, v_in), /*rebound=*/false);
        Log(ImpactEvent::Kind::kContact, first, t, hit, v_before, v_(g), -loss);
        held_ |= 1u << first;
        side_[first] = hit;
        x_(g) = xg(first);
        v_(g) = 0;
        a_ = Acceleration(t);
      }
    } else {
      std::vector<int> sides;
      for (const size_t b : group) sides.push_back(hits_[b].side);
      Strike(group, sides, t);
    }
    TrackPeaks();
  }
  return true;
}

SimulationResult NewmarkRun::Go(const HistorySink& history) {
  const double start = o_.clock->Monotonic();
  res_.duration = r_end_;
  const double h = o_.newmark_dt;
  const auto steps = static_cast<long>(std::ceil(r_end_ / h - 1e-9));
  const double sample_every = r_.dt;
  double next_sample = 0;
  const Index g0 = in_.bumpers_.dof[0];  // the history follows the first bumper
  auto emit = [&](double t) {
    TrackPeaks();
    if (!history || t + 1e-12 < next_sample) return;
    next_sample += sample_every;
    HistorySample s;
    s.t = t;
    s.disp = x_(g0);
    s.vel = v_(g0);
    s.e_in = res_.e_in;
    s.e_dam = res_.e_dam;
    s.e_imp = res_.e_imp;
    s.e_kin = 0.5 * v_.dot(in_.m_ * v_);
    s.e_strain = 0.5 * x_.dot(in_.k_ * x_);
    s.in_contact = held(0);
    history(s);
  };
  emit(0);
  double t = 0;
  auto stop_at_deadline = [&](const char* where) {
    res_.ok = false;
    res_.timed_out = true;
    res_.message = "stopped at its deadline at t = " + std::to_string(t) + " s " + where;
  };
  for (long i = 0; i < steps; ++i) {
    if (i % kDeadlineStride == 0 && PastDeadline(o_)) {
      stop_at_deadline("of the record");
      break;
    }
    const double hi = std::min(h, r_end_ - t);
    if (!Advance(t, hi)) {
      res_.ok = false;
      res_.message = "event cascade at t = " + std::to_string(t) + " s";
      break;
    }
    t += hi;
    ++res_.steps;
    emit(t);
  }
  if (res_.ok && o_.free_decay) {
    double decay = 0;
    long k = 0;
    while (decay < o_.max_free_decay) {
      if (k % kDeadlineStride == 0 && PastDeadline(o_)) {
        stop_at_deadline("in the free decay");
        break;
      }
      if (k++ % 100 == 0 && Mechanical() <= o_.rest_fraction * std::abs(res_.e_in)) break;
      if (!Advance(t, h)) {
        res_.ok = false;
        res_.message = "event cascade in the free decay";
        break;
      }
      t += h;
      decay += h;
      ++res_.steps;
      emit(t);
    }
    res_.decay_time = decay;
  }
  demands_.Finish(t);
  res_.e_kin = 0.5 * v_.dot(in_.m_ * v_);
  res_.e_strain = 0.5 * x_.dot(in_.k_ * x_);
  res_.e_tot = res_.e_dam + res_.e_imp;
  res_.o1 = res_.e_tot > 0 ? res_.e_imp / res_.e_tot : 0.0;
  const double bal = res_.e_in - res_.e_dam - res_.e_imp - res_.e_kin - res_.e_strain;
  res_.energy_balance_residual = res_.e_in != 0 ? bal / res_.e_in : bal;
  res_.cpu_seconds = o_.clock->Monotonic() - start;
  return res_;
}

SimulationResult NewmarkIntegrator::Run(const motion::Record& record,
                                        const SimulationOptions& options,
                                        const HistorySink& history) const {
  NewmarkRun run(*this, options, record);
  return run.Go(history);
}

}  // namespace vida::dynamics
