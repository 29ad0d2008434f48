#include "report/report_data.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <sstream>

#include "config/campaign_config.h"
#include "engine/model/structure.h"
#include "engine/motion/intensity.h"
#include "engine/motion/spectrum.h"
#include "engine/motion/target_spectrum.h"
#include "engine/waves/dispersion.h"
#include "engine/waves/frf.h"
#include "proto/model_json.h"
#include "proto/peer_text.h"
#include "report/record_label.h"
#include "report/time_history.h"
#include "scheduler/sanity.h"
#include "store/config_history.h"
#include "store/reads.h"
#include "store/stage_tables.h"
#include "store/store.h"
#include "store/trust.h"

namespace vida::report {

namespace {

using nlohmann::json;

template <typename T>
json OrNull(const std::optional<T>& v) {
  return v ? json(*v) : json(nullptr);
}

// A worker's name, host or error as the page shows it: bounded and escaped (proto/peer_text.h).
std::string PeerText(const std::string& s, size_t max) {
  return proto::Printable(proto::Truncated(s, max));
}

Expected<json> Status(store::Store& st, const Clock& clock) {
  json s;
  // One statement: the counts are one snapshot and add up.
  auto c = st.Counts();
  if (!c) return Error{c.error()};
  s["jobs"] = {{"total", c->total},
               {"pending", c->pending},
               {"leased", c->leased},
               {"done", c->done},
               {"failed", c->failed}};
  auto t = store::Totals(st);
  if (!t) return Error{t.error()};
  auto created = store::CampaignCreatedAt(st);
  if (!created) return Error{created.error()};
  const double now = clock.Wall();
  const long n = t->results;
  const bool spread = n > 1 && t->first_received_s && t->last_received_s &&
                      *t->last_received_s > *t->first_received_s;
  s["timing"] = {
      {"first_result", OrNull(t->first_received_s)},
      {"last_result", OrNull(t->last_received_s)},
      {"worker_cpu_s", t->cpu_s},
      {"results", n},
      {"jobs_per_s",
       spread ? json((n - 1) / (*t->last_received_s - *t->first_received_s)) : json(nullptr)},
      {"created_at", OrNull(*created)},
      {"now", now}};
  s["duplicates"] = c->duplicates;
  auto stage_totals = store::StageTotals(st);
  if (!stage_totals) return Error{stage_totals.error()};
  json stages = json::array();
  for (const store::StageTotal& r : *stage_totals)
    stages.push_back({{"stage", r.stage},
                      {"results", r.results},
                      {"cpu_s", r.cpu_s},
                      {"wall_s", r.last_received_s - r.first_received_s},
                      {"impacts", r.impacts}});
  s["stages"] = stages;
  auto worker_rows = store::Workers(st);
  if (!worker_rows) return Error{worker_rows.error()};
  json workers = json::array();
  for (const store::WorkerStatus& w : *worker_rows)
    workers.push_back({{"id", PeerText(w.id, proto::kMaxNameBytes)},
                       {"host", PeerText(w.host, proto::kMaxNameBytes)},
                       {"threads", w.threads},
                       {"status", w.status},
                       {"last_seen_s_ago", now - w.last_seen_s},
                       {"jobs_done", w.jobs_done},
                       {"jobs_per_s", OrNull(w.jobs_per_s)},
                       {"cpu_s", w.cpu_s}});
  s["workers"] = workers;
  auto trust = store::ReadTrust(st);
  if (!trust) return Error{trust.error()};
  json quarantined = json::array();
  for (const store::QuarantineRow& q : trust->quarantined)
    quarantined.push_back({{"worker", PeerText(q.worker, proto::kMaxNameBytes)},
                           {"reason", PeerText(q.reason, proto::kMaxTextBytes)},
                           {"failures", q.failures},
                           {"outcomes", q.outcomes},
                           {"withdrawn", q.withdrawn}});
  s["quarantined"] = quarantined;
  s["verification"] = {
      {"match", trust->matches}, {"mismatch", trust->mismatches}, {"withdrawn", trust->withdrawn}};
  auto failed = store::Failures(st, 500);
  if (!failed) return Error{failed.error()};
  json failures = json::array();
  for (const store::FailedJob& f : *failed)
    failures.push_back({{"job", f.job_id.substr(0, 12)},
                        {"stage", f.stage},
                        {"gap", f.gap_m},
                        {"cor", f.cor},
                        {"sa", f.sa_g},
                        {"record", f.record.value_or("")},
                        {"attempts", f.attempts},
                        {"error", PeerText(f.error.value_or(""), proto::kMaxTextBytes)}});
  s["failures"] = failures;
  return s;
}

Expected<json> Design(store::Store& st) {
  auto rows = store::StageResults(st, "campaign");
  if (!rows) return Error{rows.error()};
  std::map<long, json> pts;
  for (const store::PointResult& r : *rows) {
    if (r.point_kind == "bifurcation" || r.point_kind == "benchmark") continue;
    json& p = pts[r.design_point];
    if (p.is_null())
      p = {{"point", r.design_point},
           {"kind", r.point_kind},
           {"gap", r.gap_m},
           {"cor", r.cor},
           {"sa", r.sa_g},
           {"records", json::array()},
           {"o1", json::array()},
           {"n_imp", json::array()}};
    p["records"].push_back(r.record.value_or(""));
    p["o1"].push_back(r.o1);
    p["n_imp"].push_back(r.n_imp);
  }
  json out = {{"points", json::array()}};
  for (auto& [k, p] : pts) out["points"].push_back(std::move(p));
  if (pts.empty()) out["empty"] = "no seismic campaign results in this database";
  return out;
}

// The demand measures of the campaign stage per design point (docs/demands.md), in the units
// the page shows (MPa, kN); null where a result has not got one (an older engine's), and the
// campaign's energy gains over all its results, for the page's warning.
Expected<json> Demands(store::Store& st, const store::CampaignRow& c) {
  auto totals = store::Demands(st);
  if (!totals) return Error{totals.error()};
  std::string law;
  if (const json ij = json::parse(c.integrator_json, nullptr, false);
      ij.is_object() && ij.contains("impact_law") && ij["impact_law"].is_string())
    law = ij["impact_law"].get<std::string>();
  json out = {{"points", json::array()},
              {"energy_gain",
               {{"results", totals->results},
                {"n_energy_gain", OrNull(totals->n_energy_gain)},
                {"e_gain_j", OrNull(totals->e_gain_j)},
                {"impact_law", law.empty() ? json(nullptr) : json(law)}}}};
  auto rows = store::StageDemands(st, "campaign");
  if (!rows) return Error{rows.error()};
  const auto scaled = [](const std::optional<double>& v, double k) {
    return v ? json(*v * k) : json(nullptr);
  };
  std::map<long, json> pts;
  long measured = 0;
  for (const store::PointDemand& r : *rows) {
    if (r.point_kind == "bifurcation" || r.point_kind == "benchmark") continue;
    json& p = pts[r.design_point];
    if (p.is_null()) {
      p = {{"point", r.design_point},
           {"kind", r.point_kind},
           {"gap", r.gap_m},
           {"cor", r.cor},
           {"sa", r.sa_g},
           {"records", json::array()}};
      for (const char* k : {"n_imp", "n_imp_all", "n_episodes", "max_bending_stress_mpa",
                            "max_support_force_kn", "max_impact_speed_ms"})
        p[k] = json::array();
    }
    p["records"].push_back(r.record.value_or(""));
    p["n_imp"].push_back(r.n_imp);
    p["n_imp_all"].push_back(OrNull(r.n_imp_all));
    p["n_episodes"].push_back(OrNull(r.n_episodes));
    p["max_bending_stress_mpa"].push_back(scaled(r.max_bending_stress_pa, 1e-6));
    p["max_support_force_kn"].push_back(scaled(r.max_support_force_n, 1e-3));
    p["max_impact_speed_ms"].push_back(OrNull(r.max_impact_speed_ms));
    if (r.max_bending_stress_pa) ++measured;
  }
  for (auto& [k, p] : pts) out["points"].push_back(std::move(p));
  if (pts.empty())
    out["empty"] = "no seismic campaign results in this database";
  else if (measured == 0)
    out["empty"] =
        "the campaign's results have no demand measures (n_episodes, stresses, "
        "forces): results of " +
        c.engine_version + ", which did not measure them (docs/demands.md)";
  else if (measured < static_cast<long>(rows->size()))
    out["missing"] = std::to_string(rows->size() - measured) + " of " +
                     std::to_string(rows->size()) +
                     " results have no demand measures (results of an older vida-engine)";
  return out;
}

// An EDP fragility.edp may name (config::kFragilityEdps) in the units the page shows it in.
struct EdpUnit {
  const char* unit;    // "" for a count or a ratio
  double scale;        // stored value x scale = shown value
  const char* stored;  // the unit of the stored value (and of the fragility thresholds)
};
EdpUnit UnitOf(const std::string& edp) {
  if (edp == "max_abs_disp") return {"mm", 1e3, "m"};
  if (edp == "max_impact_speed") return {"m/s", 1, "m/s"};
  if (edp == "impulse_sum") return {"N·s", 1, "N·s"};
  if (edp == "max_bending_stress") return {"MPa", 1e-6, "Pa"};
  if (edp == "max_support_force") return {"kN", 1e-3, "N"};
  return {"", 1, ""};  // n_imp, o1, n_episodes
}

Expected<json> Surfaces(store::Store& st) {
  json out = {{"levels", json::array()}};
  auto grid = store::ParetoGrid(st);
  if (!grid) return Error{grid.error()};
  if (grid->empty()) {
    out["empty"] = "no surrogate predictions: the pareto stage has not run";
    return out;
  }
  auto fronts = store::ParetoFronts(st);
  if (!fronts) return Error{fronts.error()};
  // Each surrogate's quality beside it: leave-one-out and, when validated, out of sample.
  auto validation = store::Validation(st);
  if (!validation) return Error{validation.error()};
  out["quality"] = json::object();
  for (const char* name : {"o1", "o2"}) {
    auto m = store::SurrogateModel(st, name);
    if (!m) return Error{m.error()};
    json q = {{"loo_q2", *m ? json((*m)->q2) : json(nullptr)},
              {"loo_q2_original", *m ? OrNull((*m)->q2_original) : json(nullptr)},
              {"transform", *m ? json((*m)->transform) : json("none")},
              {"validation_q2", nullptr},
              {"coverage", nullptr}};
    for (const store::ValidationRow& v : *validation)
      if (v.output == name) {
        q["validation_q2"] = OrNull(v.q2);
        q["coverage"] = v.coverage;
      }
    out["quality"][name] = q;
  }
  std::vector<double> sas;  // the distinct levels of the grid (ParetoGrid orders by Sa)
  for (const store::ParetoGridRow& r : *grid)
    if (sas.empty() || sas.back() != r.sa_g) sas.push_back(r.sa_g);
  std::vector<double> chosen{sas.front(), sas[sas.size() / 2], sas.back()};
  chosen.erase(std::unique(chosen.begin(), chosen.end()), chosen.end());
  const double step = sas.size() > 1 ? sas[1] - sas[0] : 1.0;
  for (double sa : chosen) {
    std::vector<store::ParetoGridRow> at;
    for (const store::ParetoGridRow& r : *grid)
      if (std::abs(r.sa_g - sa) < 1e-12) at.push_back(r);
    std::stable_sort(at.begin(), at.end(), [](const auto& a, const auto& b) {
      return std::pair(a.gap_m, a.cor) < std::pair(b.gap_m, b.cor);
    });
    std::vector<double> gaps, cors;
    std::map<std::pair<double, double>, store::ParetoGridRow> val;
    for (const store::ParetoGridRow& r : at) {
      const double g = r.gap_m, c = r.cor;
      if (gaps.empty() || gaps.back() != g) gaps.push_back(g);
      if (std::find(cors.begin(), cors.end(), c) == cors.end()) cors.push_back(c);
      val[{g, c}] = r;
    }
    std::sort(cors.begin(), cors.end());
    // Rows: COR, columns: gap; the means and the Kriging standard deviations (sqrt of the
    // predictions' variances, in the outputs' units).
    json o1 = json::array(), o2 = json::array(), o1_sd = json::array(), o2_sd = json::array();
    for (double c : cors) {
      json a = json::array(), b = json::array(), sa_ = json::array(), sb = json::array();
      for (double g : gaps) {
        const store::ParetoGridRow& v = val[{g, c}];
        a.push_back(v.o1);
        b.push_back(v.o2);
        sa_.push_back(std::sqrt(std::max(0.0, v.o1_var)));
        sb.push_back(std::sqrt(std::max(0.0, v.o2_var)));
      }
      o1.push_back(a);
      o2.push_back(b);
      o1_sd.push_back(sa_);
      o2_sd.push_back(sb);
    }
    // The per-Sa front nearest this level (within half a grid step), by rank.
    std::vector<store::ParetoFrontRow> near;
    for (const store::ParetoFrontRow& r : *fronts)
      if (r.front == store::FrontKind::kSa && r.sa_level && std::abs(*r.sa_level - sa) < 0.5 * step)
        near.push_back(r);
    std::stable_sort(near.begin(), near.end(),
                     [](const auto& a, const auto& b) { return a.rank < b.rank; });
    json front = json::array();
    for (const store::ParetoFrontRow& r : near) front.push_back({r.gap_m, r.cor, r.o1, r.o2});
    out["levels"].push_back({{"sa", sa},
                             {"gap", gaps},
                             {"cor", cors},
                             {"o1", o1},
                             {"o2", o2},
                             {"o1_sd", o1_sd},
                             {"o2_sd", o2_sd},
                             {"pareto", front}});
  }
  return out;
}

// The per-Sa fronts by level, then the global one (the rows ordered as ParetoFronts orders them).
json FrontList(const std::vector<store::ParetoFrontRow>& rows) {
  std::vector<json> sa_fronts;
  json global;
  std::optional<double> level;
  for (const store::ParetoFrontRow& r : rows) {
    const bool is_global = r.front == store::FrontKind::kGlobal;
    if (!is_global && (sa_fronts.empty() || r.sa_level != level)) sa_fronts.emplace_back();
    level = r.sa_level;
    json& f = is_global ? global : sa_fronts.back();
    if (f.is_null())
      f = {{"front", is_global ? "global" : "sa"},
           {"sa_level", is_global ? json(nullptr) : OrNull(r.sa_level)},
           {"gap", json::array()},
           {"cor", json::array()},
           {"sa", json::array()},
           {"o1", json::array()},
           {"o2", json::array()}};
    f["gap"].push_back(r.gap_m);
    f["cor"].push_back(r.cor);
    f["sa"].push_back(r.sa_g);
    f["o1"].push_back(r.o1);
    f["o2"].push_back(r.o2);
  }
  json out = json::array();
  for (json& f : sa_fronts) out.push_back(std::move(f));
  if (!global.is_null()) out.push_back(std::move(global));
  return out;
}

// The surrogate checked against new simulations (stages.validation): per output its Q^2 and
// coverage, and each point simulated against predicted (the median and its 95 % interval).
Expected<json> ValidationData(store::Store& st) {
  auto rows = store::Validation(st);
  if (!rows) return Error{rows.error()};
  auto points = store::ValidationPoints(st);
  if (!points) return Error{points.error()};
  json out = {{"outputs", json::array()}, {"loo", json::array()}};
  // Leave-one-out, which every fitted surrogate has: each design point against its prediction
  // from the others.
  auto loo = store::LooPoints(st);
  if (!loo) return Error{loo.error()};
  for (const char* name : {"o1", "o2"}) {
    auto m = store::SurrogateModel(st, name);
    if (!m) return Error{m.error()};
    json o = {{"output", name},
              {"q2", *m ? OrNull((*m)->q2_original) : json(nullptr)},
              {"simulated", json::array()},
              {"predicted", json::array()},
              {"lower", json::array()},
              {"upper", json::array()}};
    long inside = 0, n = 0;
    for (const store::ValidationPointRow& p : *loo) {
      if (p.output != name) continue;
      o["simulated"].push_back(p.simulated);
      o["predicted"].push_back(p.predicted);
      o["lower"].push_back(p.lower);
      o["upper"].push_back(p.upper);
      inside += p.lower <= p.simulated && p.simulated <= p.upper;
      ++n;
    }
    if (n == 0) continue;
    o["coverage"] = static_cast<double>(inside) / static_cast<double>(n);
    out["loo"].push_back(std::move(o));
  }
  if (rows->empty()) {
    out["empty"] =
        "no validation: add stages.validation: {points: 30} to check the surrogate "
        "against new simulations";
    return out;
  }
  for (const store::ValidationRow& r : *rows) {
    json o = {{"output", r.output},
              {"transform", r.transform},
              {"points", r.points},
              {"records", r.records},
              {"q2", OrNull(r.q2)},
              {"q2_original", OrNull(r.q2_original)},
              {"rmse_original", r.rmse_original},
              {"coverage", r.coverage},
              {"warning", r.warning ? json(*r.warning) : json(nullptr)},
              {"simulated", json::array()},
              {"predicted", json::array()},
              {"lower", json::array()},
              {"upper", json::array()}};
    for (const store::ValidationPointRow& p : *points) {
      if (p.output != r.output) continue;
      o["simulated"].push_back(p.simulated);
      o["predicted"].push_back(p.predicted);
      o["lower"].push_back(p.lower);
      o["upper"].push_back(p.upper);
    }
    out["outputs"].push_back(std::move(o));
  }
  return out;
}

// The surrogate's fronts, the fronts of the simulated grid (stages.pareto.source: simulations |
// both) and the checks of the one against the other.
Expected<json> Fronts(store::Store& st) {
  auto rows = store::ParetoFronts(st);
  if (!rows) return Error{rows.error()};
  auto direct = store::DirectFront(st);
  if (!direct) return Error{direct.error()};
  auto checks = store::FrontChecks(st);
  if (!checks) return Error{checks.error()};
  // The cloud of every prediction of the grid (the paper's Fig. 9), at most ~20,000 of them
  // (every k-th grid point beyond).
  auto grid = store::ParetoGrid(st);
  if (!grid) return Error{grid.error()};
  json cloud = {{"o1", json::array()}, {"o2", json::array()}};
  const size_t stride = std::max<size_t>(1, grid->size() / 20000 + 1);
  for (size_t i = 0; i < grid->size(); i += stride) {
    cloud["o1"].push_back((*grid)[i].o1);
    cloud["o2"].push_back((*grid)[i].o2);
  }
  json out = {{"fronts", FrontList(*rows)},
              {"direct", FrontList({direct->begin(), direct->end()})},
              {"cloud", cloud},
              {"checks", json::array()}};
  for (const store::FrontCheckRow& c : *checks)
    out["checks"].push_back({{"sa_level", OrNull(c.sa_level)},
                             {"designs", c.designs},
                             {"direct_size", c.direct_size},
                             {"surrogate_size", c.surrogate_size},
                             {"found", c.found},
                             {"hv_direct", c.hv_direct},
                             {"hv_surrogate", c.hv_surrogate},
                             {"missed", c.missed}});
  if (out["fronts"].empty() && out["direct"].empty())
    out["empty"] = "no Pareto fronts: the pareto stage has not run";
  return out;
}

// The IDA curves in the EDP the fragility stage uses (n_imp without one).
Expected<json> Ida(store::Store& st, int window, const std::string& edp,
                   const std::string& engine) {
  auto rows = store::IdaCurves(st);
  if (!rows) return Error{rows.error()};
  const EdpUnit unit = UnitOf(edp);
  // Each record as a reader knows it: its event, year and magnitude, then the file.
  auto recs = store::Records(st);
  if (!recs) return Error{recs.error()};
  std::map<std::string, std::string> label;
  for (const store::RecordRow& r : *recs) label[r.hash] = RecordLabel(r);
  std::map<std::pair<long, std::string>, json> curves;
  long missing = 0;
  for (const store::IdaPoint& r : *rows) {
    const std::string record = r.record.value_or(r.record_hash);
    json& c = curves[{r.design, record}];
    const auto l = label.find(r.record_hash);
    if (c.is_null())
      c = {{"design", r.design},
           {"gap", r.gap_m},
           {"cor", r.cor},
           {"record", record},
           {"label", l == label.end() ? record : l->second},
           {"sa", json::array()},
           {"n_imp", json::array()},
           {"max_abs_disp", json::array()},
           {"edp", json::array()}};
    c["sa"].push_back(r.sa_g);
    c["n_imp"].push_back(r.n_imp);
    c["max_abs_disp"].push_back(r.max_abs_disp_m);
    const std::optional<double> v = store::EdpValue(r, edp);
    c["edp"].push_back(v ? json(*v * unit.scale) : json(nullptr));
    if (!v) ++missing;
  }
  json out = {{"curves", json::array()},
              {"window", window},
              {"edp", {{"name", edp}, {"unit", unit.unit}, {"scale", unit.scale}}}};
  for (auto& [k, c] : curves) out["curves"].push_back(std::move(c));
  if (curves.empty())
    out["empty"] = "no IDA results: the ida stage has not run";
  else if (missing > 0)
    out["empty"] =
        std::to_string(missing) + " of " + std::to_string(rows->size()) + " IDA runs have no " +
        edp + " (the fragility stage's EDP): results of " +
        (missing == static_cast<long>(rows->size()) ? engine
                                                    : std::string("an older vida-engine")) +
        ", which did not measure it";
  return out;
}

Expected<json> Fragility(store::Store& st, const std::string& edp) {
  auto fits = store::FragilityFits(st);
  if (!fits) return Error{fits.error()};
  auto surface = store::FragilitySurface(st);
  if (!surface) return Error{surface.error()};
  auto choices = store::DesignChoices(st);
  if (!choices) return Error{choices.error()};
  // The fits' (gap, COR) from design_choice, which the fragility stage writes with them:
  // ida_designs may have been replanned since, and renumbers its designs when it is.
  std::map<long, const store::DesignChoiceRow*> design;
  for (const store::DesignChoiceRow& d : *choices) design[d.design] = &d;
  json out = {{"fits", json::array()},
              {"surface", json::array()},
              {"volumes", json::array()},
              {"edp", {{"name", edp}, {"unit", UnitOf(edp).stored}}}};
  for (const store::FragilityRow& f : *fits) {
    const auto d = design.find(f.design);
    const bool known = d != design.end();
    out["fits"].push_back({{"design", f.design},
                           {"gap", known ? json(d->second->gap_m) : json(nullptr)},
                           {"cor", known ? json(d->second->cor) : json(nullptr)},
                           {"threshold", f.threshold},
                           {"method", f.method},
                           {"median_sa", OrNull(f.median_sa)},
                           {"beta", OrNull(f.beta)},
                           {"used", f.used},
                           {"censored", f.censored},
                           {"median_lo", OrNull(f.median_lo)},
                           {"median_hi", OrNull(f.median_hi)},
                           {"beta_lo", OrNull(f.beta_lo)},
                           {"beta_hi", OrNull(f.beta_hi)}});
  }
  std::map<long, json> surf;
  for (const store::FragilitySurfaceRow& r : *surface) {
    json& s = surf[r.design];
    if (s.is_null())
      s = {{"design", r.design},
           {"threshold", json::array()},
           {"sa", json::array()},
           {"p", json::array()},
           {"observed", json::array()}};
    if (s["threshold"].empty() || s["threshold"].back().get<double>() != r.threshold) {
      s["threshold"].push_back(r.threshold);
      s["p"].push_back(json::array());
      s["observed"].push_back(json::array());
    }
    if (s["threshold"].size() == 1) s["sa"].push_back(r.sa_g);
    s["p"].back().push_back(OrNull(r.p));  // NULL where the threshold has no fit: drawn blank
    s["observed"].back().push_back(OrNull(r.observed));
  }
  for (auto& [k, s] : surf) out["surface"].push_back(std::move(s));
  for (const store::DesignChoiceRow& r : *choices)
    out["volumes"].push_back({{"design", r.design},
                              {"gap", r.gap_m},
                              {"cor", r.cor},
                              {"volume", OrNull(r.fitted_volume)},
                              {"coverage", OrNull(r.coverage)},
                              {"volume_lo", OrNull(r.volume_lo)},
                              {"volume_hi", OrNull(r.volume_hi)},
                              {"overlaps", r.overlaps ? json(*r.overlaps) : json(nullptr)},
                              {"smallest_share", OrNull(r.smallest_share)},
                              {"chosen", r.chosen},
                              {"decision", OrNull(r.decision)},
                              {"reason", OrNull(r.reason)},
                              {"choose_by", OrNull(r.choose_by)},
                              {"annual_rate", OrNull(r.annual_rate)}});
  // The site's hazard and the annual rates of exceedance (the risk), when the campaign has one.
  auto hazard = store::HazardCurvePoints(st);
  if (!hazard) return Error{hazard.error()};
  out["hazard"] = json::array();
  for (const store::HazardPoint& h : *hazard)
    out["hazard"].push_back({{"sa", h.sa_g}, {"annual_rate", h.annual_rate}});
  auto risk = store::RiskRows(st);
  if (!risk) return Error{risk.error()};
  out["risk"] = json::array();
  for (const store::RiskRow& r : *risk)
    out["risk"].push_back({{"design", r.design},
                           {"threshold", r.threshold},
                           {"annual_rate", OrNull(r.annual_rate)},
                           {"rate_lo", OrNull(r.rate_lo)},
                           {"rate_hi", OrNull(r.rate_hi)},
                           {"return_period_years", OrNull(r.return_period_years)},
                           {"p_50_years", OrNull(r.p_50_years)}});
  if (out["fits"].empty()) out["empty"] = "no fragility fits: the fragility stage has not run";
  return out;
}

Expected<json> Spectra(store::Store& st, const std::string& config_text,
                       const std::string& config_path, double t1) {
  json out;
  std::vector<double> periods;
  for (int i = 0; i < 60; ++i) periods.push_back(0.02 * std::pow(4.0 / 0.02, i / 59.0));
  auto records = store::Records(st);
  if (!records) return Error{records.error()};
  json recs = json::array();
  for (const store::RecordRow& r : *records) {
    double dt = 0;
    std::vector<double> samples;
    std::string name;
    auto found = st.RecordSamples(r.hash, &dt, &samples, &name);
    if (!found) return Error{found.error()};
    if (!*found || samples.empty()) continue;
    motion::Record rec;
    rec.dt = dt;
    rec.accel = std::move(samples);
    std::vector<double> sa = motion::ResponseSpectrum(rec, periods);
    for (double& v : sa) v /= motion::kStandardGravity;
    recs.push_back({{"name", r.name}, {"sa_g", sa}});
  }
  out["periods"] = periods;
  out["records"] = recs;
  out["t1"] = t1;
  // The target the records were selected for or synthesised to (from the config's text alone:
  // the record files need not be where the config said).
  auto target_of = config::TargetFromText(config_text, config_path);
  const std::optional<motion::NtcParameters> ntc = target_of ? *target_of : std::nullopt;
  if (ntc) {
    if (auto target = motion::TargetSpectrum::Ntc(*ntc); target) {
      std::vector<double> t;
      for (double p : periods) t.push_back(target->SaG(p));
      out["target"] = {
          {"name", "NTC 2018 target (ag " + std::to_string(ntc->ag_g).substr(0, 5) + " g)"},
          {"sa_g", t}};
    }
  }
  if (recs.empty())
    out["empty"] = "no records in this database (a bifurcation or benchmark campaign)";
  return out;
}

json Waves(const std::string& model_json) {
  json out;
  auto spec = proto::ModelFromJson(json::parse(model_json));
  if (!spec) return {{"empty", "the campaign's model cannot be read: " + spec.error()}};
  auto s = model::Structure::Build(*spec);
  if (!s) return {{"empty", "the campaign's model cannot be built: " + s.error()}};
  const waves::PipeCell cell = waves::CellOf(*spec, *s);
  // To 100 Hz, as the paper's Figs. 3 and 4.
  std::vector<double> f;
  for (int i = 1; i <= 1000; ++i) f.push_back(0.1 * i);
  json rigid = json::object(), flex1 = json::object(), flex2 = json::object();
  for (double zeta : {0.0, 0.01, 0.05}) {
    json a = json::array(), b = json::array(), c = json::array();
    for (double x : f) {
      const auto d = zeta > 0 ? waves::Damping::kInternal : waves::Damping::kNone;
      a.push_back(waves::RigidMu(cell, x, d, zeta).real());
      const auto [m1, m2] = waves::FlexibleMu(cell, x, d, zeta);
      b.push_back(m1.real());
      c.push_back(m2.real());
    }
    const std::string key = std::to_string(zeta).substr(0, 4);
    rigid[key] = a;
    flex1[key] = b;
    flex2[key] = c;
  }
  out["f_hz"] = f;
  out["ppr_r"] = rigid;
  out["ppr_f1"] = flex1;
  out["ppr_f2"] = flex2;
  out["ppr_r_edges"] = waves::RigidBandEdges(cell, 100.0, 0.01);
  if (cell.k_support > 0 && cell.m_support > 0)
    out["ppr_f_edges"] = waves::FlexibleBandEdges(cell, 100.0, 0.01);
  std::vector<double> ff;
  for (int i = 1; i <= 500; ++i) ff.push_back(0.2 * i);
  waves::FrfOptions fo;  // 40 spans, rigid supports, zeta 0.01
  out["frf"] = {
      {"f_hz", ff}, {"db", waves::Frf(cell, ff, fo)}, {"spans", fo.spans}, {"zeta", fo.zeta}};
  return out;
}

Expected<json> Bifurcation(store::Store& st) {
  json out = {{"points", json::array()}};
  auto samples = store::BifurcationSamples(st);
  if (!samples) return Error{samples.error()};
  std::map<long, json> pts;
  for (const store::BifurcationSample& r : *samples) {
    json& p = pts[r.point];
    if (p.is_null()) {
      // "period" 0 is the page's "not periodic", which a point without its result yet is.
      p = {{"amplitude", r.amplitude_ms2},
           {"frequency", r.frequency_hz},
           {"period", r.orbit_period.value_or(0)},
           {"disp", json::array()}};
      out["gap"] = r.gap_m;
      out["cor"] = r.cor;
    }
    p["disp"].push_back(r.disp_m);
  }
  bool freq = false;
  for (auto& [k, p] : pts) {
    if (!out["points"].empty() && out["points"][0]["frequency"] != p["frequency"]) freq = true;
    out["points"].push_back(std::move(p));
  }
  out["sweep"] = freq || pts.size() == 1 ? "frequency" : "amplitude";
  if (pts.empty()) out["empty"] = "no bifurcation runs in this database";
  return out;
}

// Whether the stored model is the span of Aloschi, Andreotti & Bursi (2023) (configs/paper.yaml
// and the paper's other campaigns): its pipe, its two rack units (springs, with or without the
// half rack masses) and the bumper at mid-span. The report then compares with the paper.
bool IsPaperSpan(const std::string& model_json) {
  auto spec = proto::ModelFromJson(json::parse(model_json, nullptr, false));
  if (!spec) return false;
  const auto near = [](double a, double b) { return std::abs(a - b) <= 1e-6 * std::abs(b); };
  const model::PipeSpec& p = spec->pipe;
  bool racks = spec->supports.size() == 2;
  for (const model::SupportSpec& s : spec->supports)
    racks = racks && near(s.stiffness, 8.95e6) && (s.mass == 0 || near(s.mass, 11440));
  return racks && near(p.span, 12.0) && near(p.outer_diameter, 0.2731) &&
         near(p.inner_diameter, 0.2639) && near(p.youngs_modulus, 200.0e9) &&
         near(p.density, 7800) && spec->bumpers.size() == 1 && spec->bumpers[0].node == 5;
}

}  // namespace

Expected<nlohmann::json> BuildStatus(const std::string& db_path, const Clock& clock) {
  auto st = store::Store::OpenReadOnly(db_path);
  if (!st) return Error{st.error()};
  return Status(**st, clock);
}

Expected<nlohmann::json> BuildReport(const std::string& db_path, const ReportOptions& o) {
  auto opened = store::Store::OpenReadOnly(db_path);
  if (!opened) return Error{opened.error()};
  store::Store& st = **opened;
  auto camp = st.Campaign();
  if (!camp) return Error{camp.error()};
  if (!*camp) return Error{db_path + ": holds no campaign"};
  const store::CampaignRow& c = **camp;
  json r;
  r["campaign"] = {{"name", c.name},
                   {"config_path", c.config_path},
                   {"config_text", c.config_text},
                   {"t1_s", c.t1_s},
                   {"period_s", c.period_s},
                   {"engine", c.engine_version},
                   {"database", db_path},
                   {"paper", false}};
  // The intensity measure of the levels (docs/intensity.md): the axes' name and unit.
  auto im = store::CampaignIntensity(c);
  if (!im) return Error{db_path + ": " + im.error()};
  r["campaign"]["im"] = {{"measure", motion::MeasureName(im->measure)},
                         {"label", motion::MeasureLabel(*im)},
                         {"unit", motion::MeasureUnit(im->measure)},
                         {"periods_s", im->periods}};
  int window = 3;
  std::string edp = "n_imp";
  config::StagesSpec limits;   // the sanity limits (stages.checks), their defaults without
  json ida_records = nullptr;  // the records stages.ida.records names; null: every record
  if (auto stages = config::StagesFromText(c.config_text, c.config_path); stages) {
    window = stages->window;
    if (stages->fragility) edp = stages->edp;
    limits = *stages;
    if (!stages->ida_records.empty()) ida_records = stages->ida_records;
  }
  // Every warning the page states at its top: the sanity limits (scheduler/sanity.h) and the
  // unit warnings of the latest run's config (config/unit_sanity.h).
  auto sanity = scheduler::SanityWarnings(st, limits);
  if (!sanity) return Error{sanity.error()};
  json units = json::array();
  auto history = store::ConfigHistory(st);
  if (!history) return Error{history.error()};
  if (!history->empty() && history->back().warnings) {
    std::stringstream lines(*history->back().warnings);
    for (std::string l; std::getline(lines, l);) units.push_back(l);
  }
  r["warnings"] = {{"sanity", *sanity}, {"units", units}};
  const std::pair<const char*, Expected<json>> sections[] = {
      {"status", Status(st, *o.clock)},
      {"design", Design(st)},
      {"demands", Demands(st, c)},
      {"surfaces", Surfaces(st)},
      {"fronts", Fronts(st)},
      {"validation", ValidationData(st)},
      {"ida", Ida(st, window, edp, c.engine_version)},
      {"fragility", Fragility(st, edp)},
      {"spectra", Spectra(st, c.config_text, c.config_path, c.t1_s)},
      {"bifurcation", Bifurcation(st)},
      {"histories",
       o.histories ? TimeHistories(st, c, edp) : Expected<json>(json{{"empty", "not computed"}})},
  };
  for (const auto& [name, section] : sections) {
    if (!section) return Error{section.error()};
    r[name] = *section;
  }
  r["ida"]["records_named"] = ida_records;
  // The paper's campaign: its span under real records (the demo's synthesised ones stand for
  // none of the paper's, so its numbers would not compare).
  auto recs = store::Records(st);
  if (!recs) return Error{recs.error()};
  r["campaign"]["paper"] = IsPaperSpan(c.model_json) && !recs->empty() &&
                           std::none_of(recs->begin(), recs->end(), [](const store::RecordRow& x) {
                             return x.metadata_source && *x.metadata_source == "generator";
                           });
  r["waves"] = o.waves_data ? *o.waves_data
               : o.waves    ? Waves(c.model_json)
                            : json{{"empty", "not computed"}};
  return r;
}

}  // namespace vida::report
