#include "report/report_data.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>

#include "config/campaign_config.h"
#include "engine/model/structure.h"
#include "engine/motion/spectrum.h"
#include "engine/motion/target_spectrum.h"
#include "engine/waves/dispersion.h"
#include "engine/waves/frf.h"
#include "proto/model_json.h"
#include "store/store.h"

namespace vida::report {

namespace {

using nlohmann::json;
using Rows = std::vector<std::vector<std::string>>;

double Num(const std::string& s) { return s.empty() ? NAN : std::stod(s); }
json NumOrNull(const std::string& s) { return s.empty() ? json(nullptr) : json(std::stod(s)); }

Rows Q(store::Store& st, const std::string& sql) {
  auto r = st.Query(sql);
  return r ? std::move(r).value() : Rows{};
}

bool HasTable(store::Store& st, const std::string& name) {
  return !Q(st, "SELECT 1 FROM sqlite_master WHERE name = '" + name + "'").empty();
}

double Now() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

json Status(store::Store& st) {
  json s;
  // One statement: the counts are one snapshot and add up.
  const Rows c = Q(st, "SELECT count(*), coalesce(sum(status = 'pending'), 0), coalesce(sum(status = 'leased'), 0),"
                       " coalesce(sum(status = 'done'), 0), coalesce(sum(status = 'failed'), 0) FROM jobs");
  if (!c.empty())
    s["jobs"] = {{"total", std::stol(c[0][0])}, {"pending", std::stol(c[0][1])}, {"leased", std::stol(c[0][2])},
                 {"done", std::stol(c[0][3])}, {"failed", std::stol(c[0][4])}};
  const Rows t = Q(st, "SELECT min(received_at), max(received_at), coalesce(sum(cpu_s), 0), count(*) FROM results");
  const Rows camp = Q(st, "SELECT created_at, duplicates FROM campaign");
  const double now = Now();
  if (!t.empty()) {
    const double first = Num(t[0][0]), last = Num(t[0][1]);
    const long n = std::stol(t[0][3]);
    s["timing"] = {{"first_result", NumOrNull(t[0][0])}, {"last_result", NumOrNull(t[0][1])},
                   {"worker_cpu_s", Num(t[0][2])}, {"results", n},
                   {"jobs_per_s", n > 1 && last > first ? json((n - 1) / (last - first)) : json(nullptr)},
                   {"created_at", camp.empty() ? json(nullptr) : NumOrNull(camp[0][0])}, {"now", now}};
  }
  s["duplicates"] = camp.empty() ? 0L : std::stol(camp[0][1]);
  json stages = json::array();
  for (const auto& r : Q(st, "SELECT j.stage, count(*), coalesce(sum(r.cpu_s), 0), min(r.received_at), max(r.received_at),"
                             " coalesce(sum(r.n_imp), 0) FROM results r JOIN jobs j ON j.seq = r.job_seq"
                             " GROUP BY j.stage ORDER BY min(r.received_at)"))
    stages.push_back({{"stage", r[0]}, {"results", std::stol(r[1])}, {"cpu_s", Num(r[2])},
                      {"wall_s", Num(r[4]) - Num(r[3])}, {"impacts", std::stol(r[5])}});
  s["stages"] = stages;
  json workers = json::array();
  for (const auto& r : Q(st, "SELECT w.id, w.host, w.threads, w.status, w.last_seen, coalesce(t.jobs_done, 0),"
                             " t.jobs_per_s, coalesce(t.cpu_s, 0) FROM workers w"
                             " LEFT JOIN worker_throughput t ON t.worker = w.id ORDER BY w.id"))
    workers.push_back({{"id", r[0]}, {"host", r[1]}, {"threads", std::stol(r[2])}, {"status", r[3]},
                       {"last_seen_s_ago", now - Num(r[4])}, {"jobs_done", std::stol(r[5])},
                       {"jobs_per_s", NumOrNull(r[6])}, {"cpu_s", Num(r[7])}});
  s["workers"] = workers;
  json failures = json::array();
  for (const auto& r : Q(st, "SELECT job_id, stage, gap, cor, sa, coalesce(record, ''), attempts, coalesce(error, '')"
                             " FROM failures ORDER BY updated_at LIMIT 500"))
    failures.push_back({{"job", r[0].substr(0, 12)}, {"stage", r[1]}, {"gap", Num(r[2])}, {"cor", Num(r[3])},
                        {"sa", Num(r[4])}, {"record", r[5]}, {"attempts", std::stol(r[6])}, {"error", r[7]}});
  s["failures"] = failures;
  return s;
}

json Design(store::Store& st) {
  std::map<long, json> pts;
  for (const auto& r : Q(st, "SELECT design_point, point_kind, gap, cor, sa, coalesce(record, ''), o1, n_imp FROM results_view"
                             " WHERE stage = 'campaign' AND point_kind != 'bifurcation' AND point_kind != 'benchmark'"
                             " ORDER BY design_point, record")) {
    json& p = pts[std::stol(r[0])];
    if (p.is_null()) p = {{"point", std::stol(r[0])}, {"kind", r[1]}, {"gap", Num(r[2])}, {"cor", Num(r[3])},
                          {"sa", Num(r[4])}, {"records", json::array()}, {"o1", json::array()}, {"n_imp", json::array()}};
    p["records"].push_back(r[5]);
    p["o1"].push_back(Num(r[6]));
    p["n_imp"].push_back(std::stol(r[7]));
  }
  json out = {{"points", json::array()}};
  for (auto& [k, p] : pts) out["points"].push_back(std::move(p));
  if (pts.empty()) out["empty"] = "no seismic campaign results in this database";
  return out;
}

json Surfaces(store::Store& st) {
  json out = {{"levels", json::array()}};
  if (!HasTable(st, "pareto_grid") || Q(st, "SELECT 1 FROM pareto_grid LIMIT 1").empty()) {
    out["empty"] = "no surrogate predictions: the pareto stage has not run";
    return out;
  }
  std::vector<double> sas;
  for (const auto& r : Q(st, "SELECT DISTINCT sa FROM pareto_grid ORDER BY sa")) sas.push_back(Num(r[0]));
  std::vector<double> chosen{sas.front(), sas[sas.size() / 2], sas.back()};
  chosen.erase(std::unique(chosen.begin(), chosen.end()), chosen.end());
  for (double sa : chosen) {
    char where[96];
    std::snprintf(where, sizeof where, "abs(sa - %.17g) < 1e-12", sa);
    std::vector<double> gaps, cors;
    std::map<std::pair<double, double>, std::pair<double, double>> val;
    for (const auto& r : Q(st, std::string("SELECT gap, cor, o1, o2 FROM pareto_grid WHERE ") + where + " ORDER BY gap, cor")) {
      const double g = Num(r[0]), c = Num(r[1]);
      if (gaps.empty() || gaps.back() != g) gaps.push_back(g);
      if (std::find(cors.begin(), cors.end(), c) == cors.end()) cors.push_back(c);
      val[{g, c}] = {Num(r[2]), Num(r[3])};
    }
    std::sort(cors.begin(), cors.end());
    json o1 = json::array(), o2 = json::array();  // rows: COR, columns: gap
    for (double c : cors) {
      json a = json::array(), b = json::array();
      for (double g : gaps) {
        a.push_back(val[{g, c}].first);
        b.push_back(val[{g, c}].second);
      }
      o1.push_back(a);
      o2.push_back(b);
    }
    json front = json::array();
    char near[128];
    std::snprintf(near, sizeof near, "front = 'sa' AND abs(sa_level - %.17g) < 0.5 * %.17g", sa, sas.size() > 1 ? sas[1] - sas[0] : 1.0);
    for (const auto& r : Q(st, std::string("SELECT gap, cor, o1, o2 FROM pareto_front WHERE ") + near + " ORDER BY rank"))
      front.push_back({Num(r[0]), Num(r[1]), Num(r[2]), Num(r[3])});
    out["levels"].push_back({{"sa", sa}, {"gap", gaps}, {"cor", cors}, {"o1", o1}, {"o2", o2}, {"pareto", front}});
  }
  return out;
}

json Fronts(store::Store& st) {
  std::map<std::string, json> fronts;
  for (const auto& r : Q(st, "SELECT front, coalesce(sa_level, ''), gap, cor, sa, o1, o2 FROM pareto_front ORDER BY front, sa_level, rank")) {
    const std::string key = r[0] == "global" ? "global" : r[1];
    json& f = fronts[key];
    if (f.is_null()) f = {{"front", r[0]}, {"sa_level", NumOrNull(r[1])}, {"gap", json::array()}, {"cor", json::array()},
                          {"sa", json::array()}, {"o1", json::array()}, {"o2", json::array()}};
    f["gap"].push_back(Num(r[2]));
    f["cor"].push_back(Num(r[3]));
    f["sa"].push_back(Num(r[4]));
    f["o1"].push_back(Num(r[5]));
    f["o2"].push_back(Num(r[6]));
  }
  json out = {{"fronts", json::array()}};
  for (auto& [k, f] : fronts) out["fronts"].push_back(std::move(f));
  if (fronts.empty()) out["empty"] = "no Pareto fronts: the pareto stage has not run";
  return out;
}

json Ida(store::Store& st, int window) {
  std::map<std::pair<long, std::string>, json> curves;
  for (const auto& r : Q(st, "SELECT design, gap, cor, coalesce(record, record_hash), sa, n_imp, max_abs_disp FROM ida_curves"
                             " ORDER BY design, record, sa")) {
    json& c = curves[{std::stol(r[0]), r[3]}];
    if (c.is_null()) c = {{"design", std::stol(r[0])}, {"gap", Num(r[1])}, {"cor", Num(r[2])}, {"record", r[3]},
                          {"sa", json::array()}, {"n_imp", json::array()}, {"max_abs_disp", json::array()}};
    c["sa"].push_back(Num(r[4]));
    c["n_imp"].push_back(std::stol(r[5]));
    c["max_abs_disp"].push_back(Num(r[6]));
  }
  json out = {{"curves", json::array()}, {"window", window}};
  for (auto& [k, c] : curves) out["curves"].push_back(std::move(c));
  if (curves.empty()) out["empty"] = "no IDA results: the ida stage has not run";
  return out;
}

json Fragility(store::Store& st) {
  json out = {{"fits", json::array()}, {"surface", json::array()}, {"volumes", json::array()}};
  for (const auto& r : Q(st, "SELECT f.design, d.gap, d.cor, f.threshold, f.method, f.median_sa, f.beta, f.used, f.censored"
                             " FROM fragility f LEFT JOIN ida_designs d ON d.design = f.design ORDER BY f.design, f.threshold"))
    out["fits"].push_back({{"design", std::stol(r[0])}, {"gap", NumOrNull(r[1])}, {"cor", NumOrNull(r[2])},
                           {"threshold", Num(r[3])}, {"method", r[4]}, {"median_sa", NumOrNull(r[5])},
                           {"beta", NumOrNull(r[6])}, {"used", std::stol(r[7])}, {"censored", std::stol(r[8])}});
  std::map<long, json> surf;
  for (const auto& r : Q(st, "SELECT design, threshold, sa, probability FROM fragility_surface ORDER BY design, threshold, sa")) {
    json& s = surf[std::stol(r[0])];
    if (s.is_null()) s = {{"design", std::stol(r[0])}, {"threshold", json::array()}, {"sa", json::array()}, {"p", json::array()}};
    const double th = Num(r[1]), sa = Num(r[2]);
    if (s["threshold"].empty() || s["threshold"].back().get<double>() != th) {
      s["threshold"].push_back(th);
      s["p"].push_back(json::array());
    }
    if (s["threshold"].size() == 1) s["sa"].push_back(sa);
    s["p"].back().push_back(Num(r[3]));
  }
  for (auto& [k, s] : surf) out["surface"].push_back(std::move(s));
  for (const auto& r : Q(st, "SELECT design, gap, cor, volume, chosen FROM design_choice ORDER BY design"))
    out["volumes"].push_back({{"design", std::stol(r[0])}, {"gap", Num(r[1])}, {"cor", Num(r[2])}, {"volume", Num(r[3])},
                              {"chosen", r[4] == "1"}});
  if (out["fits"].empty()) out["empty"] = "no fragility fits: the fragility stage has not run";
  return out;
}

json Spectra(store::Store& st, const std::string& config_text, const std::string& config_path, double t1) {
  json out;
  std::vector<double> periods;
  for (int i = 0; i < 60; ++i) periods.push_back(0.02 * std::pow(4.0 / 0.02, i / 59.0));
  json recs = json::array();
  for (const auto& r : Q(st, "SELECT hash, name FROM records ORDER BY name")) {
    double dt = 0;
    std::vector<double> samples;
    std::string name;
    if (!st.RecordSamples(r[0], &dt, &samples, &name) || samples.empty()) continue;
    motion::Record rec;
    rec.dt = dt;
    rec.accel = std::move(samples);
    std::vector<double> sa = motion::ResponseSpectrum(rec, periods);
    for (double& v : sa) v /= motion::kStandardGravity;
    recs.push_back({{"name", r[1]}, {"sa_g", sa}});
  }
  out["periods"] = periods;
  out["records"] = recs;
  out["t1"] = t1;
  // The target, when the campaign synthesised its records to one.
  auto spec = config::ParseCampaign(config_text, config_path);
  std::optional<motion::NtcParameters> ntc;
  if (spec && spec->records.target) ntc = spec->records.target;
  else if (spec && spec->records.synthetic) ntc = spec->records.synthetic->target;
  if (ntc) {
    if (auto target = motion::TargetSpectrum::Ntc(*ntc); target) {
      std::vector<double> t;
      for (double p : periods) t.push_back(target->SaG(p));
      out["target"] = {{"name", "NTC 2018 target (ag " + std::to_string(ntc->ag_g).substr(0, 5) + " g)"}, {"sa_g", t}};
    }
  }
  if (recs.empty()) out["empty"] = "no records in this database (a bifurcation or benchmark campaign)";
  return out;
}

json Waves(const std::string& model_json) {
  json out;
  auto spec = proto::ModelFromJson(json::parse(model_json));
  if (!spec) return {{"empty", "the campaign's model cannot be read: " + spec.error()}};
  auto s = model::Structure::Build(*spec);
  if (!s) return {{"empty", "the campaign's model cannot be built: " + s.error()}};
  const waves::PipeCell cell = waves::CellOf(*spec, *s);
  std::vector<double> f;
  for (int i = 1; i <= 600; ++i) f.push_back(0.1 * i);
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
  out["ppr_r_edges"] = waves::RigidBandEdges(cell, 60.0, 0.01);
  if (cell.k_support > 0 && cell.m_support > 0) out["ppr_f_edges"] = waves::FlexibleBandEdges(cell, 60.0, 0.01);
  std::vector<double> ff;
  for (int i = 1; i <= 300; ++i) ff.push_back(0.2 * i);
  waves::FrfOptions fo;  // 40 spans, rigid supports, zeta 0.01
  out["frf"] = {{"f_hz", ff}, {"db", waves::Frf(cell, ff, fo)}, {"spans", fo.spans}, {"zeta", fo.zeta}};
  return out;
}

json Bifurcation(store::Store& st) {
  json out = {{"points", json::array()}};
  if (!HasTable(st, "poincare")) {
    out["empty"] = "no bifurcation runs in this database";
    return out;
  }
  std::map<long, json> pts;
  for (const auto& r : Q(st, "SELECT point, amplitude, frequency, gap, cor, disp, coalesce(orbit_period, 0) FROM bifurcation ORDER BY point, k")) {
    json& p = pts[std::stol(r[0])];
    if (p.is_null()) {
      p = {{"amplitude", Num(r[1])}, {"frequency", Num(r[2])}, {"period", std::stol(r[6])}, {"disp", json::array()}};
      out["gap"] = Num(r[3]);
      out["cor"] = Num(r[4]);
    }
    p["disp"].push_back(Num(r[5]));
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

}  // namespace

Expected<nlohmann::json> BuildStatus(const std::string& db_path) {
  auto st = store::Store::OpenReadOnly(db_path);
  if (!st) return Error{st.error()};
  return Status(**st);
}

Expected<nlohmann::json> BuildReport(const std::string& db_path, const ReportOptions& o) {
  auto opened = store::Store::OpenReadOnly(db_path);
  if (!opened) return Error{opened.error()};
  store::Store& st = **opened;
  const Rows c = Q(st, "SELECT name, config_path, config_text, t1_s, period_s, engine_version, model_json FROM campaign");
  if (c.empty()) return Error{db_path + ": holds no campaign"};
  json r;
  r["campaign"] = {{"name", c[0][0]}, {"config_path", c[0][1]}, {"config_text", c[0][2]}, {"t1_s", Num(c[0][3])},
                   {"period_s", Num(c[0][4])}, {"engine", c[0][5]}, {"database", db_path}};
  r["status"] = Status(st);
  int window = 3;
  if (auto stages = config::StagesFromText(c[0][2], c[0][1]); stages) window = stages->window;
  r["design"] = Design(st);
  r["surfaces"] = Surfaces(st);
  r["fronts"] = Fronts(st);
  r["ida"] = Ida(st, window);
  r["fragility"] = Fragility(st);
  r["spectra"] = Spectra(st, c[0][2], c[0][1], Num(c[0][3]));
  r["waves"] = o.waves_data ? *o.waves_data : o.waves ? Waves(c[0][6]) : json{{"empty", "not computed"}};
  r["bifurcation"] = Bifurcation(st);
  return r;
}

}  // namespace vida::report
