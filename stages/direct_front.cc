#include "stages/direct_front.h"

#include <algorithm>
#include <cstdio>
#include <map>
#include <set>

#include "engine/analysis/pareto.h"
#include "scheduler/campaign.h"
#include "stages/surrogate.h"
#include "store/reads.h"
#include "store/stage_tables.h"

namespace vida::stages {

namespace {

constexpr const char* kStage = "direct";

// Point i of n from lo to hi (n == 1: the middle).
double Along(double lo, double hi, int i, int n) {
  return n == 1 ? 0.5 * (lo + hi) : lo + (hi - lo) * i / (n - 1);
}

// The simulated means of the grid's designs at one Sa level (or all of them).
struct Means {
  std::vector<const store::DesignMean*> points;
  std::vector<double> o1, o2;
  // REQUIRES: m.MeanCount(measure) has a value.
  void Add(const store::DesignMean& m, const std::string& measure) {
    points.push_back(&m);
    o1.push_back(m.mean_o1);
    o2.push_back(*m.MeanCount(measure));
  }
};

std::string Describe(const std::optional<double>& sa) {
  if (!sa) return "global";
  char b[32];
  std::snprintf(b, sizeof b, "Sa %.3g g", *sa);
  return b;
}

// The simulated front of `g` (at Sa `level`, or global) as rows of direct_front.
std::vector<store::DirectFrontRow> FrontRows(const Means& g, const std::vector<size_t>& front,
                                             std::optional<double> level) {
  std::vector<store::DirectFrontRow> rows;
  for (size_t r = 0; r < front.size(); ++r) {
    const store::DesignMean& p = *g.points[front[r]];
    store::DirectFrontRow row;
    static_cast<store::ParetoFrontRow&>(row) = {
        level ? store::FrontKind::kSa : store::FrontKind::kGlobal,
        level,
        static_cast<long>(r),
        p.gap_m,
        p.cor,
        p.sa_g,
        p.mean_o1,
        g.o2[front[r]]};
    row.records = p.records;
    rows.push_back(row);
  }
  return rows;
}

// The check of the surrogate's front (m1, m2: predictions in the outputs' units) on the designs
// of `g`, whose simulated front is `front`: the surrogate's front on the same grid, scored by
// the simulated means of its designs.
store::FrontCheckRow Check(const Means& g, const std::vector<size_t>& front,
                           std::optional<double> level, const surrogate::TransformedModel& m1,
                           const surrogate::TransformedModel& m2) {
  std::vector<double> p1, p2;
  for (const store::DesignMean* p : g.points) {
    const Vec x = (Vec(3) << p->gap_m, p->cor, p->sa_g).finished();
    p1.push_back(m1.Predict(x).mean);
    p2.push_back(m2.Predict(x).mean);
  }
  const std::vector<size_t> picked = analysis::ParetoFront(p1, p2);
  const std::set<size_t> on_surrogate(picked.begin(), picked.end());
  std::vector<double> s1, s2;
  for (const size_t i : picked) {
    s1.push_back(g.o1[i]);
    s2.push_back(g.o2[i]);
  }
  // Reference: the worst O1 and n_imp of the grid (every design dominates it or ties).
  const double r1 = *std::min_element(g.o1.begin(), g.o1.end());
  const double r2 = *std::max_element(g.o2.begin(), g.o2.end());
  store::FrontCheckRow c;
  c.sa_level = level;
  c.designs = static_cast<long>(g.points.size());
  c.direct_size = static_cast<long>(front.size());
  c.surrogate_size = static_cast<long>(picked.size());
  for (const size_t i : front) {
    if (on_surrogate.count(i)) {
      ++c.found;
    } else {
      c.missed.push_back({g.points[i]->gap_m, g.points[i]->cor, g.points[i]->sa_g});
    }
  }
  c.hv_direct = analysis::Hypervolume(g.o1, g.o2, r1, r2);
  c.hv_surrogate = analysis::Hypervolume(s1, s2, r1, r2);
  return c;
}

}  // namespace

Expected<long> PlanDirectFront(store::Store& st, const config::StagesSpec& s) {
  if (!WantsDirectFront(s)) return 0L;
  auto camp = st.Campaign();
  if (!camp) return Error{camp.error()};
  if (!*camp) return Error{"pareto: no campaign in the database"};
  auto box = store::StageBox(st, "campaign");
  if (!box) return Error{box.error()};
  if (!*box) return Error{"pareto: the campaign has no jobs to take the design box from"};
  auto recs = store::Records(st);
  if (!recs) return Error{recs.error()};
  if (recs->empty())
    return Error{"pareto: source simulations needs the campaign's records (it has none)"};
  const store::DesignBox& b = **box;
  const int ng = s.direct_grid[0], nc = s.direct_grid[1], ns = s.direct_grid[2];
  const std::string prefix = scheduler::JobIdPrefix(**camp);
  auto decimal = st.DecimalDesignLevels();
  if (!decimal) return Error{decimal.error()};
  const scheduler::DesignLevels stored = scheduler::LevelsOf(*decimal);
  auto along = [stored](double lo, double hi, int i, int n) {
    return scheduler::StoredLevel(Along(lo, hi, i, n), stored);
  };
  scheduler::JobInserter jobs(st);
  for (int i = 0; i < ng; ++i)
    for (int j = 0; j < nc; ++j)
      for (int k = 0; k < ns; ++k)
        for (const store::RecordRow& rec : *recs)
          jobs.Add(scheduler::StageJob(
              prefix, **camp, kStage, (static_cast<long>(i) * nc + j) * ns + k, "direct", rec,
              along(b.gap_lo, b.gap_hi, i, ng), along(b.cor_lo, b.cor_hi, j, nc),
              along(b.sa_lo, b.sa_hi, k, ns)));
  auto added = jobs.Finish();
  if (!added) return added;
  VIDA_RETURN_IF_ERROR(st.Flush());
  return added;
}

Expected<std::vector<std::string>> RunDirectFront(store::Store& st, const config::StagesSpec& s) {
  auto means = store::DesignMeans(st, kStage);
  if (!means) return Error{means.error()};
  if (means->empty())
    return Error{"pareto: no simulated grid results (source: simulations runs them in vida run)"};
  // The levels, and the surrogate's models when the surrogate stage has stored them.
  std::map<double, Means> by_level;
  Means all;
  for (const store::DesignMean& m : *means) {
    if (!m.MeanCount(s.o2))
      return Error{"pareto: the simulated grid's results hold no " + s.o2 +
                   " (stored by an older vida): choose another stages.surrogate.o2 or run the "
                   "grid again in a new database"};
    by_level[m.sa_g].Add(m, s.o2);
    all.Add(m, s.o2);
  }
  std::optional<surrogate::TransformedModel> m1, m2;  // predictions in the outputs' units
  if (s.surrogate) {
    auto a = LoadSurrogate(st, "o1");
    auto b = LoadSurrogate(st, "o2");
    if (a && b) {
      m1 = std::move(a).value();
      m2 = std::move(b).value();
    }
  }
  std::vector<store::DirectFrontRow> rows;
  std::vector<store::FrontCheckRow> checks;
  std::vector<std::string> log;
  auto one = [&](const Means& g, std::optional<double> level) {
    const std::vector<size_t> front = analysis::ParetoFront(g.o1, g.o2);
    const std::vector<store::DirectFrontRow> r = FrontRows(g, front, level);
    rows.insert(rows.end(), r.begin(), r.end());
    std::string line = Describe(level) + ": " + std::to_string(front.size()) + " of " +
                       std::to_string(g.points.size()) + " designs on the simulated front";
    if (m1 && m2) {
      store::FrontCheckRow c = Check(g, front, level, *m1, *m2);
      char b[160];
      std::snprintf(b, sizeof b,
                    "; the surrogate's front holds %ld of them, its designs reach %.1f %% of the "
                    "simulated hypervolume",
                    c.found, c.hv_direct > 0 ? 100 * c.hv_surrogate / c.hv_direct : 100.0);
      line += b;
      checks.push_back(std::move(c));
    }
    log.push_back(line);
  };
  one(all, std::nullopt);
  for (const auto& [level, g] : by_level) one(g, level);
  VIDA_RETURN_IF_ERROR(store::ReplaceDirectFront(st, rows));
  VIDA_RETURN_IF_ERROR(store::ReplaceFrontChecks(st, checks));
  VIDA_RETURN_IF_ERROR(st.Flush());
  return log;
}

}  // namespace vida::stages
