#include "engine/dynamics/exact_integrator.h"

#include <cmath>
#include <utility>

#include "engine/dynamics/exact_run.h"
#include "engine/model/structure.h"

namespace vida::dynamics {

ExactIntegrator::ExactIntegrator(const model::Structure& s)
    : bumpers_(s),
      sets_(MakeModeSets(s, bumpers_)),
      mr_(s.mass() * s.influence()),
      k_(s.stiffness()) {}

Vec ExactIntegrator::FreeOmega() const {
  const ModeSet& free = sets_[0];
  Vec w(free.osc.size());
  for (size_t i = 0; i < free.osc.size(); ++i) w(static_cast<Index>(i)) = free.osc[i].omega();
  return w;
}

SimulationResult ExactIntegrator::Run(const motion::Record& record,
                                      const SimulationOptions& options,
                                      const HistorySink& history) const {
  ExactRun run(*this, options);
  return run.Go<ModalPath::kPackets>(record, history);
}

SimulationResult ExactIntegrator::RunScalarReference(const motion::Record& record,
                                                     const SimulationOptions& options,
                                                     const HistorySink& history) const {
  ExactRun run(*this, options);
  return run.Go<ModalPath::kScalar>(record, history);
}

ExactTrajectory::ExactTrajectory(const ExactIntegrator& integrator,
                                 const SimulationOptions& options)
    : options_(options), run_(std::make_unique<ExactRun>(integrator, options_)) {
  run_->Start(1.0);
}

ExactTrajectory::~ExactTrajectory() = default;

bool ExactTrajectory::Step(double h, double a0, double slope) {
  ExactRun& r = *run_;
  if (h != r.h_) r.CacheStep(h);
  if (!r.Step<ModalPath::kPackets>(h, a0, slope)) return false;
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
Mat ToFreeSet(const ModeSet* sets, unsigned held, X x, const std::vector<double>& xg,
              bool gap_term) {
  Mat r = x;
  for (size_t b = 0; held; ++b) {
    if (!(held & (1u << b))) continue;
    const ModeSet& s = sets[held];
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
    if (r.held_ == 1u) {
      // Bumper 0 alone held: matrix-vector products (ToFreeSet's matrix products may round
      // otherwise, and one-bumper results are compared bit for bit).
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
  const ModeSet& free = r.in_.sets_[0];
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
  r.steady_end_ = nullptr;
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
