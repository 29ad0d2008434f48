#include "scheduler/stages.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include <nlohmann/json.hpp>

#include "engine/analysis/fragility.h"
#include "engine/analysis/ida.h"
#include "engine/analysis/pareto.h"
#include "scheduler/campaign.h"

namespace vida::scheduler {

namespace {

using Rows = std::vector<std::vector<std::string>>;

Expected<Rows> Q(store::Store& st, const std::string& sql) { return st.Query(sql); }

nlohmann::json ToJson(const Vec& v) { return std::vector<double>(v.data(), v.data() + v.size()); }
Vec FromJson(const nlohmann::json& j) {
  const std::vector<double> v = j.get<std::vector<double>>();
  return Eigen::Map<const Vec>(v.data(), static_cast<Index>(v.size()));
}

}  // namespace

Expected<bool> RunSurrogate(store::Store& st, const config::StagesSpec& s) {
  auto rows = Q(st, "SELECT gap, cor, sa, mean_o1, mean_n_imp FROM design_means WHERE stage = 'campaign' ORDER BY design_point");
  if (!rows) return Error{rows.error()};
  const Index n = static_cast<Index>(rows->size());
  if (n < 2) return Error{"surrogate: the campaign has no design-point means yet"};
  Mat x(n, 3);
  Vec o1(n), o2(n);
  for (Index i = 0; i < n; ++i) {
    const auto& r = (*rows)[static_cast<size_t>(i)];
    x.row(i) << std::stod(r[0]), std::stod(r[1]), std::stod(r[2]);
    o1(i) = std::stod(r[3]);
    o2(i) = std::stod(r[4]);
  }
  surrogate::KrigingOptions o;
  o.trend = surrogate::TrendFromName(s.trend).value();
  o.kernel = surrogate::KernelFromName(s.kernel).value();
  o.nugget = s.nugget;
  o.starts = s.starts;
  if (auto r = st.Execute("DELETE FROM surrogate_models"); !r) return r;
  for (const auto& [name, y] : {std::pair<std::string, Vec>{"o1", o1}, {"o2", o2}}) {
    auto m = surrogate::KrigingModel::Fit(x, y, o);
    if (!m) return Error{"surrogate (" + name + "): " + m.error()};
    nlohmann::json xs = nlohmann::json::array();
    for (Index i = 0; i < n; ++i) xs.push_back(ToJson(x.row(i).transpose()));
    if (auto r = st.Execute(
            "INSERT INTO surrogate_models (output, trend, kernel, theta_json, nugget, sigma2, beta_json,"
            " lower_json, upper_json, inputs_json, outputs_json, neg_log_likelihood, loo_mse, q2, points)"
            " VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
            {name, std::string(surrogate::Name(m->trend())), std::string(surrogate::Name(m->kernel())),
             ToJson(m->theta()).dump(), m->nugget(), m->sigma2(), ToJson(m->beta()).dump(),
             ToJson(m->lower()).dump(), ToJson(m->upper()).dump(), xs.dump(), ToJson(y).dump(),
             m->neg_log_likelihood(), m->loo_mse(), m->q2(), static_cast<long>(n)});
        !r)
      return r;
  }
  return st.Flush();
}

Expected<surrogate::KrigingModel> LoadSurrogate(store::Store& st, const std::string& output) {
  auto rows = Q(st, "SELECT trend, kernel, theta_json, nugget, lower_json, upper_json, inputs_json, outputs_json"
                    " FROM surrogate_models WHERE output = '" + output + "'");
  if (!rows) return Error{rows.error()};
  if (rows->empty()) return Error{"no surrogate model for " + output + ": run the surrogate stage first"};
  const auto& r = (*rows)[0];
  const nlohmann::json xs = nlohmann::json::parse(r[6]);
  Mat x(static_cast<Index>(xs.size()), 3);
  for (size_t i = 0; i < xs.size(); ++i) x.row(static_cast<Index>(i)) = FromJson(xs[i]).transpose();
  auto trend = surrogate::TrendFromName(r[0]);
  auto kernel = surrogate::KernelFromName(r[1]);
  if (!trend || !kernel) return Error{"surrogate_models: unknown trend or kernel"};
  return surrogate::KrigingModel::WithHyperparameters(
      x, FromJson(nlohmann::json::parse(r[7])), *trend, *kernel, FromJson(nlohmann::json::parse(r[2])),
      std::stod(r[3]), FromJson(nlohmann::json::parse(r[4])), FromJson(nlohmann::json::parse(r[5])));
}

Expected<bool> RunPareto(store::Store& st, const config::StagesSpec& s) {
  auto m1 = LoadSurrogate(st, "o1");
  if (!m1) return Error{m1.error()};
  auto m2 = LoadSurrogate(st, "o2");
  if (!m2) return Error{m2.error()};
  const Vec lo = m1->lower(), hi = m1->upper();
  const int g = s.grid;
  auto at = [&](int k, int i) { return lo(k) + (hi(k) - lo(k)) * i / (g - 1); };
  for (const char* t : {"DELETE FROM pareto_grid", "DELETE FROM pareto_front"})
    if (auto r = st.Execute(t); !r) return r;
  std::vector<double> o1, o2;
  std::vector<Vec> pts;
  for (int i = 0; i < g; ++i)
    for (int j = 0; j < g; ++j)
      for (int k = 0; k < g; ++k) {
        const Vec p = (Vec(3) << at(0, i), at(1, j), at(2, k)).finished();
        const auto a = m1->Predict(p), b = m2->Predict(p);
        o1.push_back(a.mean);
        o2.push_back(b.mean);
        pts.push_back(p);
        if (auto r = st.Execute("INSERT INTO pareto_grid VALUES (?, ?, ?, ?, ?, ?, ?)",
                                {p(0), p(1), p(2), a.mean, b.mean, a.variance, b.variance});
            !r)
          return r;
      }
  const auto front = analysis::ParetoFront(o1, o2);
  for (size_t r = 0; r < front.size(); ++r) {
    const Vec& p = pts[front[r]];
    if (auto e = st.Execute("INSERT INTO pareto_front VALUES ('global', NULL, ?, ?, ?, ?, ?, ?)",
                            {static_cast<long>(r), p(0), p(1), p(2), o1[front[r]], o2[front[r]]});
        !e)
      return e;
  }
  std::vector<double> levels = s.sa_levels;
  if (levels.empty())
    for (int k = 0; k < 5; ++k) levels.push_back(lo(2) + (hi(2) - lo(2)) * k / 4.0);
  for (double sa : levels) {
    std::vector<double> a, b;
    std::vector<Vec> q;
    for (int i = 0; i < g; ++i)
      for (int j = 0; j < g; ++j) {
        const Vec p = (Vec(3) << at(0, i), at(1, j), sa).finished();
        a.push_back(m1->Predict(p).mean);
        b.push_back(m2->Predict(p).mean);
        q.push_back(p);
      }
    const auto f = analysis::ParetoFront(a, b);
    for (size_t r = 0; r < f.size(); ++r)
      if (auto e = st.Execute("INSERT INTO pareto_front VALUES ('sa', ?, ?, ?, ?, ?, ?, ?)",
                              {sa, static_cast<long>(r), q[f[r]](0), q[f[r]](1), sa, a[f[r]], b[f[r]]});
          !e)
        return e;
  }
  return st.Flush();
}

Expected<long> PlanIda(store::Store& st, const config::StagesSpec& s) {
  auto camp = st.Campaign();
  if (!camp || !*camp) return Error{"ida: no campaign in the database"};
  std::vector<std::pair<double, double>> designs = s.designs;
  std::string source = "config";
  if (designs.empty()) {
    // `pick` designs spread along the global front (ordered by O2), distinct in (gap, COR).
    auto f = Q(st, "SELECT gap, cor FROM pareto_front WHERE front = 'global' ORDER BY rank");
    if (!f) return Error{f.error()};
    std::vector<std::pair<double, double>> all;
    std::set<std::pair<double, double>> seen;
    for (const auto& r : *f) {
      const std::pair<double, double> d{std::stod(r[0]), std::stod(r[1])};
      if (seen.insert(d).second) all.push_back(d);
    }
    if (all.empty()) return Error{"ida: the Pareto front is empty: run the pareto stage first"};
    const size_t n = std::min<size_t>(static_cast<size_t>(s.pick), all.size());
    for (size_t k = 0; k < n; ++k) designs.push_back(all[n == 1 ? 0 : k * (all.size() - 1) / (n - 1)]);
    source = "pareto front";
  }
  auto recs = Q(st, "SELECT hash, name, sa_period_g FROM records ORDER BY name");
  if (!recs) return Error{recs.error()};
  std::vector<std::vector<std::string>> chosen;
  for (const auto& r : *recs)
    if (s.ida_records.empty() || std::find(s.ida_records.begin(), s.ida_records.end(), r[1]) != s.ida_records.end())
      chosen.push_back(r);
  if (chosen.empty()) return Error{"ida: none of the records named in stages.ida.records is in the campaign"};
  if (auto r = st.Execute("DELETE FROM ida_designs"); !r) return Error{r.error()};
  std::vector<store::JobRow> jobs;
  const std::string prefix = JobIdPrefix(**camp);
  const std::string edp = s.fragility ? s.edp : "n_imp";
  for (size_t d = 0; d < designs.size(); ++d) {
    if (auto r = st.Execute("INSERT INTO ida_designs VALUES (?, ?, ?, ?)",
                            {static_cast<long>(d), designs[d].first, designs[d].second, source});
        !r)
      return Error{r.error()};
    for (const auto& rec : chosen) {
      std::vector<double> levels = s.ida_sa;
      if (s.hunt_fill) {
        // One more run per record and round, from what this record's curve shows so far;
        // nothing while one of its runs is still pending.
        auto open = Q(st, "SELECT count(*) FROM jobs WHERE stage = 'ida' AND status IN ('pending', 'leased')"
                          " AND design_point = " + std::to_string(d) + " AND record_hash = '" + rec[0] + "'");
        if (!open) return Error{open.error()};
        if ((*open)[0][0] != "0") continue;
        auto runs = Q(st, "SELECT sa, " + edp + " FROM ida_curves WHERE design = " + std::to_string(d) +
                              " AND record_hash = '" + rec[0] + "'");
        if (!runs) return Error{runs.error()};
        std::vector<std::pair<double, double>> pts;
        for (const auto& r : *runs) pts.emplace_back(std::stod(r[0]), std::stod(r[1]));
        levels.clear();
        if (auto next = analysis::NextIntensity(pts, s.hunt)) levels.push_back(*next);
      }
      for (double sa : levels) {
        store::JobRow j;
        j.stage = "ida";
        j.design_point = static_cast<long>(d);
        j.point_kind = s.hunt_fill ? "hunt_fill" : "ida";
        j.record_hash = rec[0];
        j.gap_m = designs[d].first;
        j.cor = designs[d].second;
        j.sa_g = sa;
        j.scale_factor = sa / std::stod(rec[2]);
        j.id = SimulationJobId(prefix, j, (*camp)->period_s);
        jobs.push_back(std::move(j));
      }
    }
  }
  auto added = st.InsertJobs(jobs);
  if (!added) return added;
  if (auto f = st.Flush(); !f) return Error{f.error()};
  return added;
}

Expected<bool> RunFragility(store::Store& st, const config::StagesSpec& s) {
  auto designs = Q(st, "SELECT design, gap, cor FROM ida_designs ORDER BY design");
  if (!designs) return Error{designs.error()};
  if (designs->empty()) return Error{"fragility: no IDA designs: run the ida stage first"};
  for (const char* t : {"DELETE FROM fragility", "DELETE FROM fragility_surface", "DELETE FROM design_choice"})
    if (auto r = st.Execute(t); !r) return r;
  const std::vector<double>& thr = s.thresholds;
  std::vector<std::pair<double, long>> volumes;
  for (const auto& d : *designs) {
    const long design = std::stol(d[0]);
    auto curve = Q(st, "SELECT record_hash, sa, " + s.edp + " FROM ida_curves WHERE design = " + d[0] + " ORDER BY record_hash, sa");
    if (!curve) return Error{curve.error()};
    std::map<std::string, std::pair<std::vector<double>, std::vector<double>>> per_record;
    std::set<double> levels;
    for (const auto& r : *curve) {
      per_record[r[0]].first.push_back(std::stod(r[1]));
      per_record[r[0]].second.push_back(std::stod(r[2]));
      levels.insert(std::stod(r[1]));
    }
    if (per_record.empty()) return Error{"fragility: design " + d[0] + " has no IDA results"};
    const std::vector<double> sa(levels.begin(), levels.end());
    std::vector<std::vector<double>> surface;
    for (double t : thr) {
      std::vector<analysis::Capacity> caps;
      for (auto& [hash, c] : per_record) caps.push_back(analysis::CapacityAt(c.first, analysis::MovingAverage(c.second, s.window), t));
      auto fit = s.method == "mle" ? analysis::FitMaximumLikelihood(caps) : analysis::FitMoments(caps);
      int censored = 0;
      for (const auto& c : caps) censored += c.censored;
      std::vector<double> row(sa.size(), 0.0);
      store::Store::Value median, beta;
      long used = 0;
      if (fit) {
        median = fit->median;
        beta = fit->beta;
        used = fit->used;
        for (size_t i = 0; i < sa.size(); ++i) row[i] = analysis::FragilityAt(*fit, sa[i]);
      } else {
        // Fewer than two records reach this threshold: none is exceeded within the IM range
        // as far as the data can tell (the censored records are counted).
        used = static_cast<long>(caps.size()) - censored;
      }
      if (auto r = st.Execute("INSERT INTO fragility VALUES (?, ?, ?, ?, ?, ?, ?)",
                              {design, t, s.method, median, beta, used, static_cast<long>(censored)});
          !r)
        return r;
      for (size_t i = 0; i < sa.size(); ++i)
        if (auto r = st.Execute("INSERT INTO fragility_surface VALUES (?, ?, ?, ?)", {design, t, sa[i], row[i]}); !r)
          return r;
      surface.push_back(std::move(row));
    }
    volumes.emplace_back(analysis::SurfaceVolume(sa, thr, surface), design);
  }
  const long best = std::min_element(volumes.begin(), volumes.end())->second;
  for (size_t i = 0; i < volumes.size(); ++i) {
    const auto& d = (*designs)[i];
    if (auto r = st.Execute("INSERT INTO design_choice VALUES (?, ?, ?, ?, ?)",
                            {volumes[i].second, std::stod(d[1]), std::stod(d[2]), volumes[i].first,
                             static_cast<long>(volumes[i].second == best)});
        !r)
      return r;
  }
  return st.Flush();
}

}  // namespace vida::scheduler
