#include "engine/dynamics/newmark_integrator.h"

#include <chrono>
#include <algorithm>
#include <cmath>
#include <vector>

#include "engine/model/structure.h"

namespace vida::dynamics {

NewmarkIntegrator::NewmarkIntegrator(const model::Structure& s)
    : s_(s), m_(s.mass()), c_(s.damping()), k_(s.stiffness()), mr_(s.mass() * s.influence()),
      g_(s.bumper_dof()), v_min_(s.spec().bumper.v_min), m_ldlt_(s.mass()) {
  for (ImpactLawKind law : {ImpactLawKind::kMassImpulse, ImpactLawKind::kNodalVelocity})
    impact_dir_[static_cast<int>(law)] = ImpactDirection(m_, g_, law);
}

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
      : in_(in), o_(o), r_(r) {
    const Index n = in_.m_.rows();
    x_ = Vec::Zero(n);
    v_ = Vec::Zero(n);
    // Held system: all DOFs but g.
    sel_.reserve(n - 1);
    for (Index i = 0; i < n; ++i)
      if (i != in_.g_) sel_.push_back(i);
    mff_ = in_.m_(sel_, sel_);
    cff_ = in_.c_(sel_, sel_);
    kff_ = in_.k_(sel_, sel_);
    mff_ldlt_.compute(mff_);
    full_.Set(in_.m_, in_.c_, in_.k_, o_.newmark_dt);
    held_.Set(mff_, cff_, kff_, o_.newmark_dt);
    a_ = Acceleration(0.0);
  }

  SimulationResult Go(const HistorySink& history);

 private:
  double Ground(double t) const { return t <= r_end_ ? GroundAt(r_, t) : 0.0; }
  double xg() const { return side_ * o_.gap; }

  // Consistent acceleration from the equation of motion at time t.
  Vec Acceleration(double t) const { return Acceleration(t, x_, v_); }
  Vec Acceleration(double t, const Vec& x, const Vec& v) const {
    const double ag = Ground(t);
    if (!contact_) return in_.m_ldlt_.solve(-in_.mr_ * ag - in_.c_ * v - in_.k_ * x);
    const Vec xf = x(sel_), vf = v(sel_);
    const Vec rhs = -in_.mr_(sel_) * ag - cff_ * vf - kff_ * xf - in_.k_(sel_, in_.g_) * xg();
    Vec a = Vec::Zero(x_.size());
    const Vec af = mff_ldlt_.solve(rhs);
    a(sel_) = af;
    return a;
  }

  // Contact force on node g (row g of Eq. 12), with the node held.
  double ContactForce(double t, const Vec& x, const Vec& v, const Vec& a) const {
    return in_.m_.row(in_.g_).dot(a) + in_.c_.row(in_.g_).dot(v) + in_.k_.row(in_.g_).dot(x) +
           in_.mr_(in_.g_) * Ground(t);
  }

  // One Newmark step of length h from (x_, v_, a_) at time t; results in (x1, v1, a1).
  void Trial(double t, double h, Vec& x1, Vec& v1, Vec& a1) {
    Stepper* st = contact_ ? &held_ : &full_;
    Stepper tmp;
    const bool sub_step = std::abs(h - st->dt) > 1e-15 * h;
    if (sub_step) {
      if (contact_) tmp.Set(mff_, cff_, kff_, h); else tmp.Set(in_.m_, in_.c_, in_.k_, h);
      st = &tmp;
    }
    const double c0 = 1.0 / (kBeta * h * h), c1 = 1.0 / (kBeta * h), c2 = 1.0 / (2 * kBeta) - 1;
    const double c3 = kGamma / (kBeta * h), c4 = kGamma / kBeta - 1, c5 = h * (kGamma / (2 * kBeta) - 1);
    const double ag = Ground(t + h);
    if (!contact_) {
      const Vec rhs = -in_.mr_ * ag + in_.m_ * (c0 * x_ + c1 * v_ + c2 * a_) +
                      in_.c_ * (c3 * x_ + c4 * v_ + c5 * a_);
      x1 = st->khat.solve(rhs);
    } else {
      const Vec xf = x_(sel_), vf = v_(sel_), af = a_(sel_);
      const Vec rhs = -in_.mr_(sel_) * ag - in_.k_(sel_, in_.g_) * xg() +
                      mff_ * (c0 * xf + c1 * vf + c2 * af) + cff_ * (c3 * xf + c4 * vf + c5 * af);
      x1 = x_;
      const Vec xf1 = st->khat.solve(rhs);
      x1(sel_) = xf1;
      x1(in_.g_) = xg();
    }
    a1 = c0 * (x1 - x_) - c1 * v_ - c2 * a_;
    v1 = v_ + h * ((1 - kGamma) * a_ + kGamma * a1);
    if (contact_) {
      a1(in_.g_) = 0;
      v1(in_.g_) = 0;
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
    if (contact_) res_.contact_time += h;
  }

  void ApplyImpulse(double cor, double t) {
    const double vg = v_(in_.g_);
    const Vec& d = in_.impact_dir_[static_cast<int>(o_.impact_law)];
    const double ke0 = 0.5 * v_.dot(in_.m_ * v_);
    v_ += d * (-(1.0 + cor) * vg / d(in_.g_));
    res_.e_imp += ke0 - 0.5 * v_.dot(in_.m_ * v_);
    a_ = Acceleration(t);
  }

  // First s in (0, 1] where the cubic Hermite interpolant of f on the step reaches 0.
  // f0 >= 0 with d0 < 0 (starting on the bumper, moving away) counts as just below zero.
  static double HermiteRoot(double f0, double d0, double f1, double d1) {
    const double c0 = f0, c1 = d0, c2 = -3 * f0 - 2 * d0 + 3 * f1 - d1, c3 = 2 * f0 + d0 - 2 * f1 + d1;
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
  void Log(ImpactEvent::Kind kind, double t, int side, double v0, double v1) {
    if (o_.keep_events) res_.events.push_back({kind, t, side, v0, v1});
  }
  double Mechanical() const { return 0.5 * v_.dot(in_.m_ * v_) + 0.5 * x_.dot(in_.k_ * x_); }

  const NewmarkIntegrator& in_;
  const SimulationOptions& o_;
  const motion::Record& r_;
  double r_end_ = motion::Duration(r_);
  SimulationResult res_;
  Vec x_, v_, a_;
  bool contact_ = false;
  int side_ = 0;
  std::vector<Index> sel_;
  Mat mff_, cff_, kff_;
  Eigen::LDLT<Mat> mff_ldlt_;
  Stepper full_, held_;
};

// Advances from t by h, handling any impact, contact or separation inside.
bool NewmarkRun::Advance(double t, double h) {
  long events = 0;
  int flips = 0;  // contact <-> free switches in a row without time advancing
  Vec x1, v1, a1;
  while (h > 1e-15) {
    if (++events > o_.max_events_per_step) return false;
    Trial(t, h, x1, v1, a1);
    const Index g = in_.g_;
    if (!contact_) {
      // A crossing: outside at the end of the step, unless the step started outside and
      // moved back in throughout.
      int hit = 0;
      for (int side : {1, -1}) {
        const double f0 = side * x_(g) - o_.gap, f1 = side * x1(g) - o_.gap;
        if (f1 > 0 && !(f0 >= 0 && side * v_(g) < 0 && side * v1(g) < 0)) hit = side;
      }
      if (hit == 0) {
        Commit(t, h, x1, v1, a1);
        return true;
      }
      const double f0 = hit * x_(g) - o_.gap, f1 = hit * x1(g) - o_.gap;
      const double s = HermiteRoot(f0, hit * v_(g) * h, f1, hit * v1(g) * h);
      StepToEvent(t, h, s * h, /*trial_is_full_step=*/s >= 1.0, x1, v1, a1, flips);
      const double v_in = hit * v_(g);
      const double v_before = v_(g);
      if (v_in >= in_.v_min_) {
        ApplyImpulse(o_.cor, t);
        ++res_.n_imp;
        Log(ImpactEvent::Kind::kImpact, t, hit, v_before, v_(g));
      } else {
        ApplyImpulse(0.0, t);  // plastic, then held
        Log(ImpactEvent::Kind::kContact, t, hit, v_before, v_(g));
        contact_ = true;
        side_ = hit;
        x_(g) = xg();
        v_(g) = 0;
        a_ = Acceleration(t);
        ++res_.n_contacts;
      }
      res_.max_abs_disp = std::max(res_.max_abs_disp, std::abs(x_(g)));
    } else {
      const double r0 = side_ * ContactForce(t, x_, v_, a_);
      const double r1 = side_ * ContactForce(t + h, x1, v1, a1);
      // Pulls already: release. A node that the free step at once sends back into the
      // bumper (the two disagree only by the step's truncation error) stays held.
      const bool may_release = flips < 4;
      if (r0 >= 0 && may_release) {
        ++flips;
        contact_ = false;
        Log(ImpactEvent::Kind::kSeparation, t, side_, 0, 0);
        a_ = Acceleration(t);
        continue;
      }
      if (r1 < 0 || !may_release) {
        Commit(t, h, x1, v1, a1);
        return true;
      }
      StepToEvent(t, h, h * (-r0) / (r1 - r0), /*trial_is_full_step=*/false, x1, v1, a1, flips);
      contact_ = false;
      Log(ImpactEvent::Kind::kSeparation, t, side_, 0, 0);
      a_ = Acceleration(t);
    }
  }
  return true;
}

SimulationResult NewmarkRun::Go(const HistorySink& history) {
  const auto start = std::chrono::steady_clock::now();
  res_.duration = r_end_;
  const double h = o_.newmark_dt;
  const auto steps = static_cast<long>(std::ceil(r_end_ / h - 1e-9));
  const double sample_every = r_.dt;
  double next_sample = 0;
  auto emit = [&](double t) {
    res_.max_abs_disp = std::max(res_.max_abs_disp, std::abs(x_(in_.g_)));
    if (!history || t + 1e-12 < next_sample) return;
    next_sample += sample_every;
    HistorySample s;
    s.t = t;
    s.disp = x_(in_.g_);
    s.vel = v_(in_.g_);
    s.e_in = res_.e_in;
    s.e_dam = res_.e_dam;
    s.e_imp = res_.e_imp;
    s.e_kin = 0.5 * v_.dot(in_.m_ * v_);
    s.e_strain = 0.5 * x_.dot(in_.k_ * x_);
    s.in_contact = contact_;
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
  res_.e_kin = 0.5 * v_.dot(in_.m_ * v_);
  res_.e_strain = 0.5 * x_.dot(in_.k_ * x_);
  res_.e_tot = res_.e_dam + res_.e_imp;
  res_.o1 = res_.e_tot > 0 ? res_.e_imp / res_.e_tot : 0.0;
  const double bal = res_.e_in - res_.e_dam - res_.e_imp - res_.e_kin - res_.e_strain;
  res_.energy_balance_residual = res_.e_in != 0 ? bal / res_.e_in : bal;
  res_.cpu_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return res_;
}

SimulationResult NewmarkIntegrator::Run(const motion::Record& record,
                                        const SimulationOptions& options,
                                        const HistorySink& history) const {
  NewmarkRun run(*this, options, record);
  return run.Go(history);
}

}  // namespace vida::dynamics
