#include "stages/ida.h"

#include <algorithm>
#include <cstdio>
#include <optional>
#include <set>
#include <utility>
#include <vector>

#include "engine/analysis/ida.h"
#include "scheduler/campaign.h"
#include "store/reads.h"
#include "store/stage_tables.h"

namespace vida::stages {

Error EdpNotRecorded(const std::string& edp) {
  return Error{"fragility.edp: " + edp +
               " is not recorded for some IDA runs (a database of vida-engine 0.1, before the "
               "demand measures): choose n_imp, max_abs_disp or o1, or re-run the campaign"};
}

namespace {

using Design = std::pair<double, double>;  // (gap m, COR)

// stages.ida.pick designs spread along the global front (ordered by O2), distinct in (gap, COR):
// the simulated front when the fronts come from simulations only, else the surrogate's.
Expected<std::vector<Design>> FrontDesigns(store::Store& st, const config::StagesSpec& s) {
  const bool simulated = s.front_source == config::StagesSpec::FrontSource::kSimulations;
  std::vector<store::ParetoFrontRow> f;
  if (simulated) {
    auto d = store::DirectFront(st);
    if (!d) return Error{d.error()};
    f.assign(d->begin(), d->end());
  } else {
    auto p = store::ParetoFronts(st);
    if (!p) return Error{p.error()};
    f = std::move(p).value();
  }
  std::vector<Design> all;
  std::set<Design> seen;
  for (const store::ParetoFrontRow& r : f) {
    if (r.front != store::FrontKind::kGlobal) continue;
    const Design d{r.gap_m, r.cor};
    if (seen.insert(d).second) all.push_back(d);
  }
  if (all.empty()) return Error{"ida: the Pareto front is empty: run the pareto stage first"};
  const size_t n = std::min<size_t>(static_cast<size_t>(s.pick), all.size());
  std::vector<Design> designs;
  for (size_t k = 0; k < n; ++k)
    designs.push_back(all[n == 1 ? 0 : k * (all.size() - 1) / (n - 1)]);
  return designs;
}

// The campaign records named in stages.ida.records (all of them when it names none).
Expected<std::vector<store::RecordRow>> IdaRecords(store::Store& st, const config::StagesSpec& s) {
  auto recs = store::Records(st);
  if (!recs) return Error{recs.error()};
  std::vector<store::RecordRow> chosen;
  for (const store::RecordRow& r : *recs)
    if (s.ida_records.empty() ||
        std::find(s.ida_records.begin(), s.ida_records.end(), r.name) != s.ida_records.end())
      chosen.push_back(r);
  if (chosen.empty())
    return Error{"ida: none of the records named in stages.ida.records is in the campaign"};
  return chosen;
}

// A design is its (gap, COR): ida_curves joins the runs to ida_designs on it, so one listed
// twice would show each run twice.
Status CheckDistinct(const std::vector<Design>& designs) {
  std::set<Design> distinct;
  for (const Design& d : designs) {
    if (distinct.insert(d).second) continue;
    char b[96];
    std::snprintf(b, sizeof b, "ida: the design gap %g m, COR %g is listed twice", d.first,
                  d.second);
    return Error{b};
  }
  return Status::Ok();
}

// Hunt-and-fill: the record's next level on the design, from what its curve of `edp` shows so
// far (Vamvatsikos & Cornell 2002); none while one of its runs is still pending, or once its
// hunt has ended.
Expected<std::vector<double>> HuntLevels(store::Store& st, const Design& d,
                                         const store::RecordRow& rec, const std::string& edp,
                                         const analysis::HuntFill& hunt) {
  auto open = store::OpenIdaJobs(st, d.first, d.second, rec.hash);
  if (!open) return Error{open.error()};
  if (*open != 0) return std::vector<double>{};
  auto runs = store::IdaCurve(st, d.first, d.second, rec.hash);
  if (!runs) return Error{runs.error()};
  std::vector<std::pair<double, double>> pts;
  for (const store::IdaPoint& p : *runs) {
    const std::optional<double> v = store::EdpValue(p, edp);
    if (!v) return EdpNotRecorded(edp);
    pts.emplace_back(p.sa_g, *v);
  }
  std::vector<double> levels;
  if (auto next = analysis::NextIntensity(pts, hunt)) levels.push_back(*next);
  return levels;
}

}  // namespace

Expected<long> PlanIda(store::Store& st, const config::StagesSpec& s) {
  auto camp = st.Campaign();
  if (!camp) return Error{camp.error()};
  if (!*camp) return Error{"ida: no campaign in the database"};
  std::vector<Design> designs = s.designs;
  std::string source = "config";
  if (designs.empty()) {
    auto picked = FrontDesigns(st, s);
    if (!picked) return Error{picked.error()};
    designs = std::move(picked).value();
    source = "pareto front";
  }
  auto chosen = IdaRecords(st, s);
  if (!chosen) return Error{chosen.error()};
  if (Status d = CheckDistinct(designs); !d) return d.as_error();
  std::vector<store::IdaDesignRow> design_rows;
  for (size_t d = 0; d < designs.size(); ++d)
    design_rows.push_back({static_cast<long>(d), designs[d].first, designs[d].second, source});
  // stages.ida.also: beside them, each one not among them already.
  for (const Design& d : s.also_designs) {
    if (std::find(designs.begin(), designs.end(), d) != designs.end()) continue;
    design_rows.push_back({static_cast<long>(designs.size()), d.first, d.second, "also"});
    designs.push_back(d);
  }
  VIDA_RETURN_IF_ERROR(store::ReplaceIdaDesigns(st, design_rows));
  scheduler::JobInserter jobs(st);
  const std::string prefix = scheduler::JobIdPrefix(**camp);
  const std::string edp = s.fragility ? s.edp : "n_imp";
  auto decimal = st.DecimalDesignLevels();
  if (!decimal) return Error{decimal.error()};
  const scheduler::DesignLevels stored = scheduler::LevelsOf(*decimal);
  for (size_t d = 0; d < designs.size(); ++d) {
    for (const store::RecordRow& rec : *chosen) {
      // A fixed grid; or hunt-and-fill: one more run per record and round.
      std::vector<double> levels = s.ida_sa;
      if (s.hunt_fill) {
        auto next = HuntLevels(st, designs[d], rec, edp, s.hunt);
        if (!next) return Error{next.error()};
        levels = std::move(next).value();
      }
      // Each level in the campaign's intensity measure: the record is scaled to it. The design
      // number is informative only: a stored job keeps the number it was first planned under,
      // and the design is identified by (gap, COR) (store/schema.sql.h, ida_curves).
      for (double level : levels)
        jobs.Add(scheduler::StageJob(prefix, **camp, "ida", static_cast<long>(d),
                                     s.hunt_fill ? "hunt_fill" : "ida", rec, designs[d].first,
                                     designs[d].second, scheduler::StoredLevel(level, stored)));
    }
  }
  auto added = jobs.Finish();
  if (!added) return added;
  VIDA_RETURN_IF_ERROR(st.Flush());
  return added;
}

}  // namespace vida::stages
