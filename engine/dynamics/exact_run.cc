#include "engine/dynamics/exact_run.h"

namespace vida::dynamics {

ExactRun::ExactRun(const ExactIntegrator& in, const SimulationOptions& o)
    : in_(in),
      o_(o),
      demands_(in.bumpers_, &res_),
      seg_(in.sets_[0].osc.size()),
      locator_(in.sets_, seg_, in.bumpers_.size()) {
  const size_t nb = in_.bumpers_.dof.size();
  side_.assign(nb, 0);
  first_.resize(nb);
  gap_ = in_.bumpers_.Gaps(o_);
  cor_ = in_.bumpers_.Cors(o_);
  res_.bumpers = in_.bumpers_.Tallies();
  x_held_.assign(nb, 0.0);
  step_.resize(in_.sets_.size());
  tables_.resize(in_.sets_.size());
  dir_.resize(in_.sets_.size() * nb);
}

void ExactRun::CacheStep(double h) {
  h_ = h;
  for (StepArrays& a : step_) a.Clear();
  for (std::vector<TransitionTable>& t : tables_) t.clear();
}

void ExactRun::Start(double h) {
  const Index n = static_cast<Index>(in_.sets_[0].osc.size());
  q_ = Vec::Zero(n);
  qd_ = Vec::Zero(n);
  CacheStep(h);
}

inline const StepArrays* ExactRun::StepFor(double tau) {
  if (tau != 0) return nullptr;
  StepArrays& a = step_[held_];
  if (a.empty()) a.Fill(set(), h_);
  return &a;
}

void ExactRun::BuildTables(std::vector<TransitionTable>& t) const {
  for (const Oscillator& o : set().osc) t.emplace_back(o, h_);
}

template <ModalPath kPath>
inline void ExactRun::StartSegment(double a0, double slope, double tau) {
  a0_ = a0;
  slope_ = slope;
  // After a steady step the state is its end: its end displacements are this segment's start
  // (and its sums stay as they are: the new ones go to the other slot).
  const double* start_disp = steady_end_ ? steady_end_->end_disp : nullptr;
  StepSums* sums = steady_end_ == &sums_[0] ? &sums_[1] : &sums_[0];
  steady_end_ = nullptr;
  const ModeSet& s = set();
  // p0 = -gamma a - lx, lx: the held nodes' displacements loading the moving modes (none in
  // the free span: the modal step writes p0 itself).
  const bool load = held_ != 0;
  if (load) {
    for (size_t i = 0; i < s.osc.size(); ++i) {
      double lx = 0;
      for (size_t b = 0; b < bumpers(); ++b)
        if (held(b)) lx += s.load[b](static_cast<Index>(i)) * xg(b);
      seg_.p0[i] = s.neg_gamma[i] * a0 - lx;
    }
  }
  seg_step_ = StepFor(tau);
  if (!seg_step_) {
    BeginSegment<kPath>(s, load, a0, slope, q_.data(), qd_.data(), seg_);
    locator_.BeginSegment(held_, nullptr, h_, TablesFor(), nullptr, start_disp);
    return;
  }
  // A whole step: its end state and energies now, kept in (q1_, qd1_) until no event is found.
  if (q1_.size() != q_.size()) {
    q1_.resize(q_.size());
    qd1_.resize(q_.size());
  }
  // The segment arrays are written only if event location reads them (FillSegment).
  SteadyStep<kPath>(s, *seg_step_, load, h_, a0, slope, q_.data(), qd_.data(), seg_, bumpers(),
                    q1_.data(), qd1_.data(), sums, /*write_segment=*/false);
  seg_sums_ = sums;
  locator_.BeginSegment(held_, seg_step_, h_, TablesFor(), sums, start_disp,
                        {&ExactRun::FillSegment<kPath>, this});
}

template <ModalPath kPath>
void ExactRun::FillSegment(void* run) {
  ExactRun& r = *static_cast<ExactRun*>(run);
  // The segment starts at q_ (the steady step's end is still in q1_); p0 is written when held.
  BeginSegment<kPath>(r.set(), r.held_ != 0, r.a0_, r.slope_, r.q_.data(), r.qd_.data(), r.seg_);
}

inline Event ExactRun::FirstEvent(double len) {
  Event ev;
  for (size_t b = 0; b < bumpers(); ++b) {
    Event& mine = first_[b];
    if (held(b)) {
      mine = {locator_.FirstRelease(HeldProbe(b), len), b, side_[b]};
    } else {
      const bool fresh = (fresh_ & (1u << b)) != 0;
      if (!fresh && locator_.ClearOfBumper(b, gap_[b], len)) {
        mine = {kNoEvent, b, 0};
        continue;  // no earlier event than ev's
      }
      mine = locator_.FirstImpact({b, gap_[b], side_[b], fresh}, len, q_, qd_);
    }
    if (mine.t < ev.t) ev = mine;
  }
  return ev;
}

template <ModalPath kPath>
inline void ExactRun::AdvanceSegment(double len) {
  if (!seg_step_) {
    AdvanceTo(len);
    return;
  }
  q_.swap(q1_);
  qd_.swap(qd1_);
  res_.e_in += seg_sums_->de_in;
  res_.e_dam += seg_sums_->de_dam;
  steady_end_ = seg_sums_;
  if (tangent_) AdvanceTangents(len, seg_step_->tr.data());
}

void ExactRun::AdvanceTo(double t) {
  locator_.EnsureSegment();
  const ModeSet& s = set();
  double* q = q_.data();
  double* qd = qd_.data();
  // The energies summed mode by mode in ascending order. The arrays through local pointers
  // (a mode without a table calls libm, after which members would be reloaded).
  const double *u0 = seg_.u0.data(), *v0 = seg_.v0.data(), *c0 = seg_.c0.data(),
               *c1 = seg_.c1.data(), *p0 = seg_.p0.data(), *p1 = seg_.p1.data(),
               *ng = s.neg_gamma.data(), *ts = s.two_sigma.data(), *iw2 = s.inv_w2.data();
  const TransitionTable* tab = tables_[held_].data();
  const double a0 = a0_, slope = slope_;
  double e_in = res_.e_in, e_dam = res_.e_dam;
  for (size_t i = 0; i < s.osc.size(); ++i) {
    const Transition tr = tab[i].tabulated() ? tab[i].AtWithG(t) : s.osc[i].AtWithIntegrals(t);
    double de_in, de_dam;
    AdvanceModeNoJ(tr, u0[i], v0[i], c0[i], c1[i], p0[i], p1[i], t, a0, slope, ng[i], ts[i], iw2[i],
                   q[i], qd[i], de_in, de_dam);
    e_in += de_in;
    e_dam += de_dam;
  }
  res_.e_in = e_in;
  res_.e_dam = e_dam;
  if (tangent_) AdvanceTangents(t, nullptr);
}

void ExactRun::AdvanceTangents(double t, const Transition* cached) {
  // The variational flow: the homogeneous transition of each mode.
  const ModeSet& s = set();
  for (size_t i = 0; i < s.osc.size(); ++i) {
    const Transition tr = cached ? cached[i] : TransitionAt(i, t);
    const Index r = static_cast<Index>(i);
    for (Index c = 0; c < dq_.cols(); ++c) {
      const double u = dq_(r, c), v = dqd_(r, c);
      dq_(r, c) = tr.t11 * u + tr.t12 * v;
      dqd_(r, c) = tr.t21 * u + tr.t22 * v;
    }
  }
}

void ExactRun::StruckWith(const Event& ev, std::vector<size_t>& group) {
  // Free nodes that are within kSimultaneous of their gap and closing when the first one
  // strikes are struck with it, as one event: symmetric spans reach symmetric bumpers at
  // the same instant to rounding, and one impulse after the other would break the symmetry
  // through their coupling. Tangents follow one event at a time. Releases stay one by one:
  // each node leaves when its own contact force vanishes.
  // When the first is a contact entry, a node on its gap that leaves slower than v_min
  // is stopped and held with it too (if it pulls, it is released at once).
  group.assign(1, ev.b);
  if (tangent_ || held(ev.b)) return;
  const bool entry = std::max(0.0, ev.side * Velocity(ev.b)) < in_.bumpers_.v_min[ev.b];
  for (size_t b = 0; b < bumpers(); ++b) {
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

void ExactRun::HandleEvent(const Event& ev) {
  std::vector<size_t>& group = group_;
  StruckWith(ev, group);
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
    std::vector<int>& sides = group_sides_;
    std::vector<double>& v_in = group_v_in_;
    sides.clear();
    v_in.clear();
    for (const size_t b : group) {
      const int side = first_[b].side;
      sides.push_back(side);
      v_in.push_back(std::max(0.0, side * Velocity(b)));
    }
    Strike(group, sides, v_in);
  }
}

template <ModalPath kPath>
bool ExactRun::Step(double h, double a0, double slope) {
  double tau = 0;
  tau_ = 0;
  long events = 0;
  while (true) {
    const double len = h - tau;
    StartSegment<kPath>(a0 + slope * tau, slope, tau);
    const Event ev = FirstEvent(len);
    if (!(ev.t <= len)) {  // no event in this segment
      AdvanceSegment<kPath>(len);
      AddContactTime(len);
      // With one bumper every step starts afresh. With several, a node still on its bumper
      // stays fresh: a rounding-level f >= 0 there would otherwise be taken for a new
      // contact at one of two symmetric nodes and not at the other.
      if (bumpers() == 1) {
        fresh_ = 0;
      } else {
        ClearFreshOffBumpers();
      }
      return true;
    }
    if (++events > o_.max_events_per_step) return false;
    if (ev.t > 0) {
      AdvanceTo(ev.t);
      AddContactTime(ev.t);
      tau += ev.t;
      // A node that left its bumper just before (another node's event came within a few
      // 1e-15 s, e.g. the second of two symmetric releases) still starts on it.
      ClearFreshOffBumpers();
    }
    tau_ = tau;
    a_now_ = a0 + slope * tau;
    HandleEvent(ev);
    TrackPeaks();
    if (tau >= h) return true;
  }
}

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

void ExactRun::StopAtDeadline(const std::string& where) {
  res_.ok = false;
  res_.timed_out = true;
  res_.message = "stopped at its deadline at t = " + std::to_string(t_) + " s " + where;
}

template <ModalPath kPath>
SimulationResult ExactRun::Go(const motion::Record& rec, const HistorySink& history) {
  const double start = o_.clock->Monotonic();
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
    if (!Step<kPath>(h, a[k], (a[k + 1] - a[k]) / h)) {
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
      if (!Step<kPath>(h, 0.0, 0.0)) {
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
  demands_.Finish(t_);
  const double mech = Mechanical();
  res_.e_kin = 0.5 * qd_.squaredNorm();
  res_.e_strain = mech - res_.e_kin;
  res_.e_tot = res_.e_dam + res_.e_imp;
  res_.o1 = res_.e_tot > 0 ? res_.e_imp / res_.e_tot : 0.0;
  const double bal = res_.e_in - res_.e_dam - res_.e_imp - mech;
  res_.energy_balance_residual = res_.e_in != 0 ? bal / res_.e_in : bal;
  res_.cpu_seconds = o_.clock->Monotonic() - start;
  return res_;
}

template SimulationResult ExactRun::Go<ModalPath::kPackets>(const motion::Record&,
                                                            const HistorySink&);
template SimulationResult ExactRun::Go<ModalPath::kScalar>(const motion::Record&,
                                                           const HistorySink&);
template bool ExactRun::Step<ModalPath::kPackets>(double, double, double);

}  // namespace vida::dynamics
