#include "cli/campaign_db.h"

#include <nlohmann/json.hpp>
#include <utility>

#include "cli/common.h"
#include "cli/progress_view.h"
#include "config/campaign_config.h"
#include "store/config_history.h"

namespace vida::cli {

namespace {

// A store failure at start: bad input (exit 2) or the system's (exit 1: a full disk, I/O).
[[noreturn]] void OpenFailed(store::OpenFailure kind, const std::string& message) {
  if (kind == store::OpenFailure::kBadInput) BadInput(message);
  RunFailed(message);
}

// Stores the config this run runs in the database's history and makes it the campaign's (the
// stages, the report and `vida status` read the latest), with the top-level sections that
// changed since the run before.
void RecordConfigRun(store::Store& st, const scheduler::PreparedCampaign& c) {
  auto history = store::ConfigHistory(st);
  if (!history) RunFailed(history.error());
  store::ConfigRun run;
  run.config_path = c.spec.path;
  run.config_hash = c.row.config_hash;
  run.config_text = c.spec.config_text;
  if (!history->empty()) {
    std::string changed;
    for (const std::string& k :
         config::ChangedSections(history->back().config_text, run.config_text))
      changed += (changed.empty() ? "" : ",") + k;
    run.changed = changed;
  }
  std::string warnings;
  for (const std::string& w : c.spec.warnings) warnings += (warnings.empty() ? "" : "\n") + w;
  if (!warnings.empty()) run.warnings = warnings;
  if (auto a = store::AppendConfigRun(st, run); !a) RunFailed(a.error());
  if (auto f = st.Flush(); !f) RunFailed(f.error());
}

}  // namespace

// The one-writer lock of `db` for `holder` ("vida scheduler"), before anything is written.
std::unique_ptr<store::DatabaseLock> LockDatabase(const std::string& db,
                                                  const std::string& holder) {
  store::OpenFailure kind = store::OpenFailure::kSystem;
  auto lock = store::DatabaseLock::Acquire(db, holder, &kind);
  if (!lock) OpenFailed(kind, lock.error());
  return std::move(lock).value();
}

std::unique_ptr<store::Store> OpenStore(const std::string& db) {
  store::OpenFailure kind = store::OpenFailure::kSystem;
  auto st = store::Store::Open(db, &kind);
  if (!st) OpenFailed(kind, st.error());
  return std::move(st).value();
}

config::CampaignOverrides Overrides(const std::string& records_root) {
  config::CampaignOverrides ov;
  if (!records_root.empty()) ov.records_root = records_root;
  return ov;
}

config::CampaignSpec LoadSpec(const std::string& config, const std::string& records_root) {
  auto spec = config::LoadCampaign(config, Overrides(records_root));
  if (!spec) BadInput(spec.error());
  return std::move(spec).value();
}

scheduler::PreparedCampaign Check(const config::CampaignSpec& spec) {
  auto prepared = scheduler::Prepare(spec);
  if (!prepared) BadInput(prepared.error());
  for (const std::string& w : prepared->spec.warnings) LogLine("config", "warning: " + w);
  return std::move(prepared).value();
}

// Loads and validates the config, records included (exit 2 on any fault).
scheduler::PreparedCampaign Check(const std::string& config, const std::string& records_root) {
  const config::CampaignSpec spec = LoadSpec(config, records_root);
  if (!spec.variants.empty())
    BadInput(config + ": variants: a campaign of " + std::to_string(spec.variants.size()) +
             " variants runs with `vida run " + config +
             "` (each variant a campaign database of its own, docs/variants.md); this command "
             "serves one campaign");
  return Check(spec);
}

Opened Open(const std::string& config, const std::string& db, const std::string& records_root,
            const std::string& holder, bool new_campaign, bool allow_test_jobs, bool retry_failed) {
  const config::CampaignSpec spec = LoadSpec(config, records_root);
  if (!spec.variants.empty()) Check(config, records_root);  // refused, as Check says
  return Open(spec, db, holder, new_campaign, allow_test_jobs, retry_failed);
}

Opened Open(const config::CampaignSpec& spec, const std::string& db, const std::string& holder,
            bool new_campaign, bool allow_test_jobs, bool retry_failed) {
  const std::string& config = spec.path;
  auto prepared = Check(spec);
  // Benchmark jobs are test hooks (a sleep instead of a simulation): a campaign file cannot ask
  // for them on its own, the person starting the run must say so.
  if (prepared.benchmark && !allow_test_jobs)
    BadInput(config +
             ": design.type: benchmark makes test jobs (a sleep instead of a simulation): pass "
             "--allow-test-jobs to run them");
  auto lock = LockDatabase(db, holder);
  auto st = OpenStore(db);
  auto differences = scheduler::DifferencesFromStored(*st, prepared);
  if (!differences) RunFailed(differences.error());
  if (!differences->empty()) {
    if (!new_campaign) {
      std::string m = db + " holds a campaign computed with other inputs than " + config +
                      "; running this one there would mix results that cannot be compared "
                      "(every stored result and every stage was computed under the old inputs):";
      for (const std::string& d : *differences) m += "\n  " + d;
      auto stored = st->Campaign();
      if (stored && *stored) {
        std::string sections;
        for (const std::string& k :
             config::ChangedSections((*stored)->config_text, prepared.spec.config_text))
          sections += (sections.empty() ? "" : ", ") + k;
        if (!sections.empty())
          m += "\nsections changed since the last run on " + db + ": " + sections;
      }
      m += "\nnothing was stored";
      BadInput(m + "\nrun it with --new-campaign to keep " + db +
               " intact under a new name and start afresh, "
               "or give another --db");
    }
    st.reset();
    auto moved = store::Store::Archive(db);
    if (!moved) RunFailed(moved.error());
    // The lock went with the file: a new one on the fresh file at `db`, then the archived
    // one's released (no store has that open any more).
    lock = LockDatabase(db, holder);
    LogLine("scheduler",
            db + " holds another campaign: kept as " + *moved + "; starting a new one in " + db);
    st = OpenStore(db);
  }
  // A database made before the config history: its one config becomes run 1 (before Install,
  // which on a fresh database stores this run's config as the campaign's).
  if (auto seeded = store::SeedConfigHistory(*st); !seeded) RunFailed(seeded.error());
  auto added = scheduler::Install(*st, prepared);
  if (!added) RunFailed(added.error());
  RecordConfigRun(*st, prepared);
  if (retry_failed) {
    auto back = st->RetryFailed();
    if (!back) RunFailed(back.error());
    if (auto f = st->Flush(); !f) RunFailed(f.error());
    LogLine("scheduler", std::to_string(*back) + " failed job(s) pending again (--retry-failed)");
  }
  // Workers run what the database's campaign was computed with (the same as the config's,
  // by the identity check; the stored row is what every earlier result used).
  auto stored = st->Campaign();
  if (!stored || !*stored) RunFailed(stored ? db + ": holds no campaign" : stored.error());
  prepared.model_json = nlohmann::json::parse((*stored)->model_json);
  prepared.integrator_json = nlohmann::json::parse((*stored)->integrator_json);
  LogLine("scheduler",
          "campaign '" + prepared.row.name + "': " + std::to_string(prepared.job_count) +
              " jobs (" + std::to_string(*added) +
              " new), T1 = " + std::to_string(prepared.row.t1_s) + " s, database " + db);
  return {std::move(lock), std::move(prepared), std::move(st)};
}

}  // namespace vida::cli
