#include "scheduler/status_summary.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <sstream>

#include "proto/peer_text.h"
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

}  // namespace

Expected<nlohmann::json> StatusSummary(store::Store& st) {
  auto camp = st.Campaign();
  if (!camp) return Error{camp.error()};
  if (!*camp) return Error{st.path() + ": holds no campaign"};
  auto c = st.Counts();
  if (!c) return Error{c.error()};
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
                       {{"total", c->total},
                        {"pending", c->pending},
                        {"leased", c->leased},
                        {"done", c->done},
                        {"failed", c->failed}}},
                      {"duplicates", c->duplicates},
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
