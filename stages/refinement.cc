#include "stages/refinement.h"

#include <algorithm>
#include <cmath>
#include <random>

#include "engine/analysis/pareto.h"
#include "scheduler/campaign.h"
#include "stages/surrogate.h"
#include "store/reads.h"

namespace vida::stages {

namespace {

constexpr int kCandidates = 4000;
constexpr double kMinSeparation = 0.1;  // unit cube

double Phi(double z) { return 0.5 * std::erfc(-z / std::sqrt(2.0)); }

// Variance of a vector's entries (1 when they do not vary).
double Spread(const Vec& v) {
  const double s = (v.array() - v.mean()).square().mean();
  return s > 0 ? s : 1.0;
}

}  // namespace

Expected<store::RefinementRow> PlanRefinement(store::Store& st, const config::StagesSpec& s) {
  auto rounds = store::RefinementRounds(st);
  if (!rounds) return Error{rounds.error()};
  store::RefinementRow row;
  row.round = rounds->empty() ? 1 : rounds->back().round + 1;
  auto done = store::DistinctPoints(st, "campaign", "refine");
  if (!done) return Error{done.error()};
  row.total = *done;
  // The Q^2 the surrogate is judged by.
  auto validation = store::Validation(st);
  if (!validation) return Error{validation.error()};
  std::optional<double> q2;
  auto smaller = [&q2](std::optional<double> v) {
    if (v) q2 = q2 ? std::min(*q2, *v) : *v;
  };
  if (!validation->empty()) {
    row.q2_source = "validation";
    for (const store::ValidationRow& v : *validation) smaller(v.q2);
  } else {
    row.q2_source = "leave-one-out";
    for (const char* name : {"o1", "o2"}) {
      auto m = store::SurrogateModel(st, name);
      if (!m) return Error{m.error()};
      if (*m) smaller((*m)->q2);
    }
  }
  row.q2 = q2;
  auto finish = [&](const std::string& why) -> Expected<store::RefinementRow> {
    row.stop = why;
    if (auto r = store::AddRefinementRound(st, row); !r) return Error{r.error()};
    if (auto r = st.Flush(); !r) return Error{r.error()};
    return row;
  };
  if (q2 && *q2 >= s.refine_target_q2) return finish("target Q^2 reached");
  const long left = s.refine_budget - row.total;
  if (left <= 0) return finish("budget spent");

  auto m1 = LoadSurrogate(st, "o1");
  if (!m1) return Error{"refinement: " + m1.error()};
  auto m2 = LoadSurrogate(st, "o2");
  if (!m2) return Error{"refinement: " + m2.error()};
  const Vec lo = m1->lower(), hi = m1->upper();
  std::mt19937 gen(static_cast<unsigned>(row.round));
  auto uniform = [&gen] { return (static_cast<double>(gen()) + 0.5) / 4294967296.0; };
  std::vector<Vec> unit, xs;
  std::vector<double> mu1, mu2, v1, v2;
  for (int c = 0; c < kCandidates; ++c) {
    Vec u(3), x(3);
    for (Index k = 0; k < 3; ++k) {
      u(k) = uniform();
      x(k) = lo(k) + (hi(k) - lo(k)) * u(k);
    }
    const surrogate::Prediction a = m1->latent().Predict(x), b = m2->latent().Predict(x);
    unit.push_back(u);
    xs.push_back(x);
    mu1.push_back(a.mean);
    mu2.push_back(b.mean);
    v1.push_back(std::max(a.variance, 0.0));
    v2.push_back(std::max(b.variance, 0.0));
  }
  const double n1 = Spread(m1->latent().outputs()), n2 = Spread(m2->latent().outputs());
  const std::vector<size_t> front = analysis::ParetoFront(mu1, mu2);
  std::vector<double> score(xs.size());
  for (size_t i = 0; i < xs.size(); ++i) {
    const double s1 = std::sqrt(v1[i]) + 1e-300, s2 = std::sqrt(v2[i]) + 1e-300;
    double free = 1;
    for (const size_t f : front)
      if (f != i) free *= 1 - Phi((mu1[f] - mu1[i]) / s1) * Phi((mu2[i] - mu2[f]) / s2);
    score[i] = (v1[i] / n1 + v2[i] / n2) * free;
  }
  std::vector<size_t> order(xs.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return score[a] > score[b]; });
  std::vector<size_t> chosen;
  const long want = std::min<long>(s.refine_batch, left);
  for (const size_t i : order) {
    if (static_cast<long>(chosen.size()) >= want) break;
    bool near = false;
    for (const size_t j : chosen) near = near || (unit[i] - unit[j]).norm() < kMinSeparation;
    if (!near) chosen.push_back(i);
  }

  auto camp = st.Campaign();
  if (!camp) return Error{camp.error()};
  if (!*camp) return Error{"refinement: no campaign in the database"};
  auto recs = store::Records(st);
  if (!recs) return Error{recs.error()};
  if (recs->empty()) return Error{"refinement: needs the campaign's records (it has none)"};
  auto last = store::MaxDesignPoint(st, "campaign");
  if (!last) return Error{last.error()};
  long next = last->value_or(-1) + 1;
  const std::string prefix = scheduler::JobIdPrefix(**camp);
  scheduler::JobInserter jobs(st);
  for (const size_t i : chosen) {
    for (const store::RecordRow& rec : *recs)
      jobs.Add(scheduler::StageJob(prefix, **camp, "campaign", next, "refine", rec, xs[i](0),
                                   xs[i](1), xs[i](2)));
    ++next;
  }
  auto added = jobs.Finish();
  if (!added) return Error{added.error()};
  row.added = static_cast<long>(chosen.size());
  row.total += row.added;
  if (auto r = store::AddRefinementRound(st, row); !r) return Error{r.error()};
  if (auto r = st.Flush(); !r) return Error{r.error()};
  return row;
}

}  // namespace vida::stages
