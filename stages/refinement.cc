#include "stages/refinement.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <random>
#include <string>
#include <vector>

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

// The Q^2 the surrogate is judged by, the smaller of its two outputs': out of sample when the
// validation stage has run (surrogate_validation), else leave-one-out (surrogate_models). Sets
// row->q2_source and row->q2 (none when neither output has one).
Status JudgeSurrogate(store::Store& st, store::RefinementRow* row) {
  auto validation = store::Validation(st);
  if (!validation) return Error{validation.error()};
  std::optional<double> q2;
  auto smaller = [&q2](std::optional<double> v) {
    if (v) q2 = q2 ? std::min(*q2, *v) : *v;
  };
  if (!validation->empty()) {
    row->q2_source = "validation";
    for (const store::ValidationRow& v : *validation) smaller(v.q2);
  } else {
    row->q2_source = "leave-one-out";
    for (const char* name : {"o1", "o2"}) {
      auto m = store::SurrogateModel(st, name);
      if (!m) return Error{m.error()};
      if (*m) smaller((*m)->q2);
    }
  }
  row->q2 = q2;
  return Status::Ok();
}

// A round's candidates: kCandidates points uniform in the models' box (the generator seeded by
// the round), with both outputs' latent predictive means and variances.
struct Candidates {
  std::vector<Vec> unit, xs;  // in the unit cube; in (gap, COR, Sa)
  std::vector<double> mu1, mu2, v1, v2;
};

Candidates Draw(const surrogate::TransformedModel& m1, const surrogate::TransformedModel& m2,
                long round) {
  const Vec lo = m1.lower(), hi = m1.upper();
  std::mt19937 gen(static_cast<unsigned>(round));
  auto uniform = [&gen] { return (static_cast<double>(gen()) + 0.5) / 4294967296.0; };
  Candidates c;
  for (int k = 0; k < kCandidates; ++k) {
    Vec u(3), x(3);
    for (Index i = 0; i < 3; ++i) {
      u(i) = uniform();
      x(i) = lo(i) + (hi(i) - lo(i)) * u(i);
    }
    const surrogate::Prediction a = m1.latent().Predict(x), b = m2.latent().Predict(x);
    c.unit.push_back(u);
    c.xs.push_back(x);
    c.mu1.push_back(a.mean);
    c.mu2.push_back(b.mean);
    c.v1.push_back(std::max(a.variance, 0.0));
    c.v2.push_back(std::max(b.variance, 0.0));
  }
  return c;
}

// The candidates to add, at most `want`: by the score of refinement.h, greedily, no two closer
// than kMinSeparation in the unit cube. n1, n2: the variances of the outputs' fitted values.
std::vector<size_t> Pick(const Candidates& c, double n1, double n2, long want) {
  const std::vector<size_t> front = analysis::ParetoFront(c.mu1, c.mu2);
  std::vector<double> score(c.xs.size());
  for (size_t i = 0; i < c.xs.size(); ++i) {
    const double s1 = std::sqrt(c.v1[i]) + 1e-300, s2 = std::sqrt(c.v2[i]) + 1e-300;
    double free = 1;
    for (const size_t f : front)
      if (f != i) free *= 1 - Phi((c.mu1[f] - c.mu1[i]) / s1) * Phi((c.mu2[i] - c.mu2[f]) / s2);
    score[i] = (c.v1[i] / n1 + c.v2[i] / n2) * free;
  }
  std::vector<size_t> order(c.xs.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return score[a] > score[b]; });
  std::vector<size_t> chosen;
  for (const size_t i : order) {
    if (static_cast<long>(chosen.size()) >= want) break;
    bool near = false;
    for (const size_t j : chosen) near = near || (c.unit[i] - c.unit[j]).norm() < kMinSeparation;
    if (!near) chosen.push_back(i);
  }
  return chosen;
}

// The chosen points as campaign jobs (point kind "refine") under every campaign record, numbered
// after the campaign's last design point.
Status InsertPoints(store::Store& st, const Candidates& c, const std::vector<size_t>& chosen) {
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
    const Vec& x = c.xs[i];
    for (const store::RecordRow& rec : *recs)
      jobs.Add(
          scheduler::StageJob(prefix, **camp, "campaign", next, "refine", rec, x(0), x(1), x(2)));
    ++next;
  }
  return jobs.Finish();
}

// Stores the round's row (flushed) and returns it.
Expected<store::RefinementRow> AddRound(store::Store& st, const store::RefinementRow& row) {
  VIDA_RETURN_IF_ERROR(store::AddRefinementRound(st, row));
  VIDA_RETURN_IF_ERROR(st.Flush());
  return row;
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
  if (Status j = JudgeSurrogate(st, &row); !j) return j.as_error();
  if (row.q2 && *row.q2 >= s.refine_target_q2) {
    row.stop = "target Q^2 reached";
    return AddRound(st, row);
  }
  const long left = s.refine_budget - row.total;
  if (left <= 0) {
    row.stop = "budget spent";
    return AddRound(st, row);
  }
  auto m1 = LoadSurrogate(st, "o1");
  if (!m1) return Error{"refinement: " + m1.error()};
  auto m2 = LoadSurrogate(st, "o2");
  if (!m2) return Error{"refinement: " + m2.error()};
  const Candidates c = Draw(*m1, *m2, row.round);
  const double n1 = Spread(m1->latent().outputs()), n2 = Spread(m2->latent().outputs());
  const std::vector<size_t> chosen = Pick(c, n1, n2, std::min<long>(s.refine_batch, left));
  if (Status r = InsertPoints(st, c, chosen); !r) return r.as_error();
  row.added = static_cast<long>(chosen.size());
  row.total += row.added;
  return AddRound(st, row);
}

}  // namespace vida::stages
