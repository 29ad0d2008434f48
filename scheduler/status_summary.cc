#include "scheduler/status_summary.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <sstream>

#include "config/campaign_config.h"
#include "config/job_estimate.h"
#include "proto/peer_text.h"
#include "scheduler/sanity.h"
#include "store/config_history.h"
#include "store/reads.h"
#include "store/stage_tables.h"
#include "store/trust.h"

namespace vida::scheduler {

namespace {

template <typename T>
nlohmann::json Opt(const std::optional<T>& v) {
  return v ? nlohmann::json(*v) : nlohmann::json(nullptr);
}

// SQLite's round(v, 2): printf's rounding to two decimals, read back.
double Round2(double v) {
  char b[64];
  std::snprintf(b, sizeof b, "%.2f", v);
  return std::strtod(b, nullptr);
}

// SQLite's datetime(t, 'unixepoch'): UTC, to the second (t rounded to the millisecond first).
std::string UtcTime(double t) {
  const std::time_t s = static_cast<std::time_t>(std::floor(std::floor(t * 1000.0 + 0.5) / 1000.0));
  std::tm tm{};
  gmtime_r(&s, &tm);
  char b[32];
  std::strftime(b, sizeof b, "%Y-%m-%d %H:%M:%S", &tm);
  return b;
}

// The campaign's impact law, from its stored integrator options; null if they do not name one.
nlohmann::json ImpactLawOf(const store::CampaignRow& c) {
  const nlohmann::json j = nlohmann::json::parse(c.integrator_json, nullptr, false);
  if (!j.is_object() || !j.contains("impact_law") || !j["impact_law"].is_string()) return nullptr;
  return j["impact_law"];
}

// The jobs of each stage, stored and still to come, and the pipeline's ETA: "stages" (in the
// order they began, then those the config still has to plan), "running" (the stages with jobs
// pending or running) and "pipeline" {jobs, finished, bound, rate_jobs_per_s, eta_s}. A stage
// the config names but has not planned yet counts with its jobs from the config (config/
// job_estimate.h; "bound" when that is an upper bound: designs picked from the front,
// hunt-and-fill, refinement). The rate is the results so far over the time they took; the ETA
// is null until two results arrived at different times, 0 once every job finished.
Expected<nlohmann::json> StagesSummary(store::Store& st, const config::StagesSpec* spec,
                                       const store::ResultTotals& totals,
                                       const std::vector<store::StageCount>* counts) {
  auto recs = store::Records(st);
  if (!recs) return Error{recs.error()};
  config::JobEstimate e;
  if (spec) config::EstimateStageJobs(*spec, static_cast<long>(recs->size()), &e);
  struct Expect {
    const char* stage;
    long jobs;
    bool bound;
  };
  const Expect expected[] = {{"campaign", e.refinement, e.refinement > 0},
                             {"validation", e.validation, false},
                             {"direct", e.direct, false},
                             {"ida", e.ida, e.ida_bound}};
  nlohmann::json stages = nlohmann::json::array(), running = nlohmann::json::array();
  long jobs = 0, finished = 0;
  bool bound = false;
  auto stored = [&](const std::string& name) -> const store::StageCount* {
    for (const store::StageCount& c : *counts)
      if (c.stage == name) return &c;
    return nullptr;
  };
  for (const store::StageCount& c : *counts) {
    long more = 0;  // jobs the config may still add to the stage
    bool stage_bound = false;
    for (const Expect& x : expected)
      if (c.stage == x.stage) {
        // The campaign's refinement adds up to its budget beyond the design; the other stages'
        // counts are their whole.
        more = c.stage == "campaign" ? x.jobs : std::max(0L, x.jobs - c.total);
        stage_bound = x.bound && more > 0;
      }
    stages.push_back({{"stage", c.stage},
                      {"total", c.total},
                      {"pending", c.pending},
                      {"leased", c.leased},
                      {"done", c.done},
                      {"failed", c.failed},
                      {"to_plan", more},
                      {"to_plan_bound", stage_bound}});
    if (c.pending + c.leased > 0) running.push_back(c.stage);
    jobs += c.total + more;
    finished += c.done + c.failed;
    bound = bound || stage_bound;
  }
  for (const Expect& x : expected) {
    if (x.jobs == 0 || stored(x.stage) != nullptr || std::string(x.stage) == "campaign") continue;
    stages.push_back({{"stage", x.stage},
                      {"total", 0},
                      {"pending", 0},
                      {"leased", 0},
                      {"done", 0},
                      {"failed", 0},
                      {"to_plan", x.jobs},
                      {"to_plan_bound", x.bound}});
    jobs += x.jobs;
    bound = bound || x.bound;
  }
  nlohmann::json rate = nullptr, eta = nullptr;
  if (totals.results > 1 && totals.first_received_s && totals.last_received_s &&
      *totals.last_received_s > *totals.first_received_s) {
    const double r = (totals.results - 1) / (*totals.last_received_s - *totals.first_received_s);
    rate = r;
    eta = (jobs - finished) / r;
  }
  if (jobs == finished) eta = 0.0;
  return nlohmann::json{{"stages", stages},
                        {"running", running},
                        {"pipeline",
                         {{"jobs", jobs},
                          {"finished", finished},
                          {"bound", bound},
                          {"rate_jobs_per_s", rate},
                          {"eta_s", eta}}}};
}

}  // namespace

Expected<nlohmann::json> StatusSummary(store::Store& st) {
  auto camp = st.Campaign();
  if (!camp) return Error{camp.error()};
  if (!*camp) return Error{st.path() + ": holds no campaign"};
  // The jobs by status are the sums of the stages' (one read of the jobs' indexes at 10^7 jobs,
  // where Store::Counts would be a second: store::StageCounts).
  auto counts = store::StageCounts(st);
  if (!counts) return Error{counts.error()};
  store::StatusCounts c;
  for (const store::StageCount& s : *counts) {
    c.total += s.total;
    c.pending += s.pending;
    c.leased += s.leased;
    c.done += s.done;
    c.failed += s.failed;
  }
  auto duplicates = store::DuplicateResults(st);
  if (!duplicates) return Error{duplicates.error()};
  c.duplicates = *duplicates;
  auto workers = store::Workers(st);
  if (!workers) return Error{workers.error()};
  auto failures = store::Failures(st, 20);
  if (!failures) return Error{failures.error()};
  auto totals = store::Totals(st);
  if (!totals) return Error{totals.error()};
  auto d = store::Demands(st);
  if (!d) return Error{d.error()};
  auto validation = store::Validation(st);
  if (!validation) return Error{validation.error()};
  auto history = store::ConfigHistory(st);
  if (!history) return Error{history.error()};
  nlohmann::json j = {{"campaign", (*camp)->name},
                      {"t1_s", (*camp)->t1_s},
                      {"engine_version", (*camp)->engine_version},
                      {"jobs",
                       {{"total", c.total},
                        {"pending", c.pending},
                        {"leased", c.leased},
                        {"done", c.done},
                        {"failed", c.failed}}},
                      {"duplicates", c.duplicates},
                      {"totals",
                       {{"results", totals->results},
                        {"cpu_s", totals->cpu_s},
                        {"first_received_s", Opt(totals->first_received_s)},
                        {"last_received_s", Opt(totals->last_received_s)}}},
                      // The impact demand: null where no result has the measure.
                      {"demands",
                       {{"results", d->results},
                        {"measured_results", d->measured},
                        {"n_imp", d->results ? nlohmann::json(d->n_imp) : nlohmann::json(nullptr)},
                        {"n_imp_all", Opt(d->n_imp_all)},
                        {"n_energy_gain", Opt(d->n_energy_gain)},
                        {"e_gain_j", Opt(d->e_gain_j)},
                        {"max_bending_stress_pa", Opt(d->max_bending_stress_pa)},
                        {"max_support_force_n", Opt(d->max_support_force_n)},
                        {"impact_law", ImpactLawOf(**camp)}}},
                      {"validation", nlohmann::json::array()},
                      {"config_history", nlohmann::json::array()},
                      {"warnings", nlohmann::json::array()},
                      {"workers", nlohmann::json::array()},
                      {"failures", nlohmann::json::array()}};
  // Every run's config (store/config_history.h); "changed" lists the top-level sections that
  // differ from the run before (null for the first). The unit warnings are the latest run's.
  for (const store::ConfigRun& r : *history) {
    nlohmann::json changed = nullptr;
    if (r.changed) {
      changed = nlohmann::json::array();
      std::stringstream in(*r.changed);
      for (std::string k; std::getline(in, k, ',');) changed.push_back(k);
    }
    j["config_history"].push_back({{"run", r.run},
                                   {"time", UtcTime(r.run_at_s)},
                                   {"config_path", r.config_path},
                                   {"config_hash", r.config_hash},
                                   {"changed", changed}});
  }
  if (!history->empty() && history->back().warnings) {
    std::stringstream lines(*history->back().warnings);
    for (std::string l; std::getline(lines, l);) j["warnings"].push_back(l);
  }
  for (const store::ValidationRow& v : *validation)
    j["validation"].push_back({{"output", v.output},
                               {"transform", v.transform},
                               {"q2", Opt(v.q2)},
                               {"q2_original", Opt(v.q2_original)},
                               {"coverage", v.coverage},
                               {"points", v.points},
                               {"warning", Opt(v.warning)}});
  for (const store::WorkerStatus& w : *workers)
    j["workers"].push_back({{"worker", proto::Truncated(w.id, proto::kMaxNameBytes)},
                            {"host", proto::Truncated(w.host, proto::kMaxNameBytes)},
                            {"threads", w.threads},
                            {"status", w.status},
                            {"jobs_done", w.jobs_done},
                            {"jobs_per_s", Round2(w.jobs_per_s.value_or(0))},
                            {"last_seen", UtcTime(w.last_seen_s)}});
  for (const store::FailedJob& f : *failures)
    j["failures"].push_back(
        {{"job", f.job_id},
         {"record", f.record.value_or("")},
         {"attempts", f.attempts},
         {"error", proto::Truncated(f.error.value_or(""), proto::kMaxTextBytes)},
         {"gap_m", f.gap_m},
         {"cor", f.cor},
         {"sa_g", f.sa_g}});
  // The config's stages (a config this vida cannot read: no stages to come, default limits).
  auto spec = config::StagesFromText((*camp)->config_text, (*camp)->config_path);
  auto stages = StagesSummary(st, spec ? &*spec : nullptr, *totals, &*counts);
  if (!stages) return Error{stages.error()};
  for (const char* k : {"stages", "running", "pipeline"}) j[k] = (*stages)[k];
  auto sanity = SanityWarnings(st, spec ? *spec : config::StagesSpec{});
  if (!sanity) return Error{sanity.error()};
  j["sanity"] = *sanity;
  // Results checked, not trusted: the quarantined workers and the verifications by outcome.
  auto trust = store::ReadTrust(st);
  if (!trust) return Error{trust.error()};
  j["verification"] = {
      {"match", trust->matches}, {"mismatch", trust->mismatches}, {"withdrawn", trust->withdrawn}};
  j["quarantined"] = nlohmann::json::array();
  for (const store::QuarantineRow& q : trust->quarantined)
    j["quarantined"].push_back({{"worker", proto::Truncated(q.worker, proto::kMaxNameBytes)},
                                {"reason", proto::Truncated(q.reason, proto::kMaxTextBytes)},
                                {"failures", q.failures},
                                {"outcomes", q.outcomes},
                                {"withdrawn", q.withdrawn},
                                {"at", UtcTime(q.quarantined_at)}});
  return j;
}

}  // namespace vida::scheduler
