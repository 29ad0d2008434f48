#include "engine/dynamics/demands.h"

#include <algorithm>
#include <cmath>

namespace vida::dynamics {

DemandTracker::DemandTracker(const BumperSet& bumpers, SimulationResult* result)
    : bumpers_(bumpers), result_(result), state_(bumpers.size()) {}

void DemandTracker::Touch(size_t b, double t, double v_in, double impulse, double de,
                          double ke_before, bool rebound) {
  SimulationResult& r = *result_;
  BumperTally& tally = r.bumpers[b];
  State& st = state_[b];
  const bool away = t - st.left_at > bumpers_.episode_gap[b];
  if (rebound) {
    ++r.n_imp_all;
    ++tally.n_imp_all;
    if (v_in >= bumpers_.count_speed[b]) {
      ++r.n_imp;
      ++tally.n_imp;
      if (!st.open || away) {
        ++r.n_episodes;
        ++tally.n_episodes;
      }
      st.open = true;
    } else if (away) {
      st.open = false;
    }
    st.left_at = t;
    CountSteps(b, t, t);
  } else {
    ++r.n_contacts;
    ++tally.n_contacts;
    if (away) st.open = false;
    // Held from now on: Release() says when it leaves.
    st.left_at = std::numeric_limits<double>::infinity();
    st.held = true;
    st.held_since = t;
  }
  r.max_impact_speed = std::max(r.max_impact_speed, v_in);
  r.impulse_sum += std::abs(impulse);
  if (de > kEnergyGainTolerance * ke_before) {
    ++r.n_energy_gain;
    r.e_gain += de;
  }
}

void DemandTracker::Release(size_t b, double t) {
  State& st = state_[b];
  st.left_at = t;
  if (st.held) CountSteps(b, st.held_since, t);
  st.held = false;
}

void DemandTracker::Finish(double t) {
  for (size_t b = 0; b < state_.size(); ++b)
    if (state_[b].held) CountSteps(b, state_[b].held_since, t);
}

void DemandTracker::CountSteps(size_t b, double t0, double t1) {
  State& st = state_[b];
  const double dt = bumpers_.count_dt[b];
  // Step k holds (k-1) dt < t <= k dt; an instant at 0 belongs to the first step.
  const auto step = [dt](double t) { return std::max(1L, static_cast<long>(std::ceil(t / dt))); };
  const long first = std::max(step(t0), st.last_step + 1), last = step(t1);
  if (last < first) return;
  const long n = last - first + 1;
  result_->n_contact_steps += n;
  result_->bumpers[b].n_contact_steps += n;
  st.last_step = last;
}

LinearPeak::LinearPeak(const Mat& a, const Mat& psi, const std::vector<Index>& moving,
                       const std::vector<Index>& held_dof) {
  Mat a_moving(a.rows(), static_cast<Index>(moving.size()));
  for (size_t j = 0; j < moving.size(); ++j) a_moving.col(static_cast<Index>(j)) = a.col(moving[j]);
  of_q = a_moving * psi;
  bound_coef =
      a.rows() > 0 ? Vec(of_q.cwiseAbs().colwise().maxCoeff().transpose()) : Vec::Zero(psi.cols());
  of_x.resize(held_dof.size());
  of_x_max.assign(held_dof.size(), 0.0);
  for (size_t b = 0; b < held_dof.size(); ++b) {
    if (held_dof[b] < 0) continue;
    of_x[b] = a.col(held_dof[b]);
    of_x_max[b] = a.rows() > 0 ? of_x[b].cwiseAbs().maxCoeff() : 0.0;
  }
}

double LinearPeak::Max(const Vec& q, unsigned held, const std::vector<double>& x,
                       double floor) const {
  if (of_q.rows() == 0) return floor;
  double bound = 0;
  for (Index i = 0; i < q.size(); ++i) bound += bound_coef(i) * std::abs(q(i));
  return MaxWithBound(q, bound, held, x, floor);
}

double LinearPeak::MaxWithBound(const Vec& q, double modal_bound, unsigned held,
                                const std::vector<double>& x, double floor) const {
  if (of_q.rows() == 0) return floor;
  double bound = modal_bound;
  for (size_t b = 0; b < of_x.size(); ++b)
    if (held & (1u << b)) bound += of_x_max[b] * std::abs(x[b]);
  if (bound <= floor) return floor;
  Vec y = of_q * q;
  for (size_t b = 0; b < of_x.size(); ++b)
    if (held & (1u << b)) y += of_x[b] * x[b];
  return std::max(floor, y.cwiseAbs().maxCoeff());
}

}  // namespace vida::dynamics
