// vida run | check: a campaign here, scheduler and local workers in one process; a campaign file
// checked without running it.
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>
#include <utility>

#include "cli/campaign_db.h"
#include "cli/campaign_run.h"
#include "cli/check_lines.h"
#include "cli/commands.h"
#include "cli/common.h"
#include "cli/progress_view.h"
#include "cli/status_server.h"
#include "cli/variants_run.h"
#include "engine/motion/intensity.h"
#include "stages/pipeline.h"
#include "store/variants.h"

namespace vida::cli {

namespace {

struct RunOptions {
  std::string config, db, records, http;
  int workers = 0;
  bool new_campaign = false, allow_test_jobs = false, retry_failed = false;
};

// One campaign in `db`, embedded, to its end; its exit code.
int RunOne(const RunOptions& o, const config::CampaignSpec& spec, const std::string& db) {
  // The status server first: a bad --http is bad input, before the database is touched.
  std::unique_ptr<StatusServer> http;
  if (!o.http.empty()) http = std::make_unique<StatusServer>(o.http, db);
  Opened op = Open(spec, db, "vida run", o.new_campaign, o.allow_test_jobs, o.retry_failed);
  if (http) LogLine("run", "live status at " + http->url());
  zmq::context_t ctx(1);
  const std::string endpoint = "inproc://vida-run";
  LocalWorkers workers;
  scheduler::SchedulerOptions so = Options(op.campaign, endpoint);
  ProgressView view;
  so.on_progress = [&view](const scheduler::Progress& p) { view.Show(p, false); };
  so.on_bound = [&] { workers.Start(ctx, endpoint, DefaultWorkers(o.workers), o.allow_test_jobs); };
  so.log = [](const std::string& s) {
    if (std::getenv("VIDA_DEBUG")) LogLine("scheduler", s);
  };
  scheduler::Scheduler s(ctx, *op.store, so);
  SetSignalScheduler(&s);
  InstallSignals();
  SetLogView(&view);
  stages::SchedulerQueue queue(s);
  const vida::Status run =
      stages::RunChain(*op.store, op.campaign.spec.stages, queue, ChainHooks(&view));
  SetSignalScheduler(nullptr);
  view.Show(s.progress(), true);
  SetLogView(nullptr);
  workers.Stop();
  if (!workers.error().empty()) RunFailed(workers.error());
  return Finish(*op.store, run, &op.campaign.spec.stages);
}

int Run(const RunOptions& o) {
  const std::string db =
      o.db.empty() ? std::filesystem::path(o.config).stem().string() + ".db" : o.db;
  const config::CampaignSpec spec = LoadSpec(o.config, o.records);
  if (spec.variants.empty()) return RunOne(o, spec, db);
  if (!o.http.empty())
    BadInput(
        "--http: a variants campaign runs one campaign database after another; watch each "
        "with vida status --db (the variants' databases are in " +
        store::VariantsFolder(db) + ")");
  return RunVariants(spec, db, Overrides(o.records), o.new_campaign,
                     [&o](const config::CampaignSpec& s, const std::string& variant_db) {
                       return RunOne(o, s, variant_db);
                     });
}

}  // namespace

void AddRunCommand(CLI::App& app, int& exit_code) {
  CLI::App* run =
      app.add_subcommand("run", "run a campaign here: scheduler and local workers in one process");
  auto ro = std::make_shared<RunOptions>();
  run->add_option("CONFIG", ro->config, "campaign YAML file")->required();
  run->add_option("--db", ro->db, "campaign database (default: CONFIG's name with .db)");
  run->add_option("--workers", ro->workers, "local workers (default: the number of cores)")
      ->check(Within(1, kMaxLocalWorkers));
  run->add_option("--records", ro->records, "folder the config's record files are relative to");
  run->add_option("--http", ro->http,
                  "serve the live status page and JSON API on HOST:PORT (loopback)");
  run->add_flag("--new-campaign", ro->new_campaign, kNewCampaignHelp);
  run->add_flag("--allow-test-jobs", ro->allow_test_jobs, kAllowTestJobsHelp);
  run->add_flag("--retry-failed", ro->retry_failed, kRetryFailedHelp);
  run->footer(kCampaignExitCodes);
  run->callback([ro, &exit_code] { exit_code = Run(*ro); });
}

void AddCheckCommand(CLI::App& app, int& exit_code) {
  CLI::App* check =
      app.add_subcommand("check", "validate a campaign file (records included) without running it");
  auto co = std::make_shared<std::pair<std::string, std::string>>();
  check->add_option("CONFIG", co->first, "campaign YAML file")->required();
  check->add_option("--records", co->second, "folder the config's record files are relative to");
  check->callback([co, &exit_code] {
    const config::CampaignSpec spec = LoadSpec(co->first, co->second);
    for (const config::VariantSpec& v : spec.variants) {
      const scheduler::PreparedCampaign c = Check(v.spec);
      std::printf("%s: variant '%s' (%s) is valid: %ld jobs, T1 = %.6g s\n", co->first.c_str(),
                  v.name.c_str(), v.overrides.c_str(), c.job_count, c.row.t1_s);
    }
    if (!spec.variants.empty()) {
      std::printf(
          "%s: %zu variants; vida run %s runs each as a campaign of its own "
          "(docs/variants.md)\n",
          co->first.c_str(), spec.variants.size(), co->first.c_str());
      exit_code = kOk;
      return;
    }
    const scheduler::PreparedCampaign c = Check(spec);
    std::printf(
        "%s: campaign '%s' is valid: %ld jobs, %zu records, T1 = %.6g s, levels in %s, %s\n",
        co->first.c_str(), c.row.name.c_str(), c.job_count, c.records.size(), c.row.t1_s,
        motion::MeasureLabel(c.intensity).c_str(), motion::MeasureUnit(c.intensity.measure));
    for (const std::string& line : CheckLines(c)) std::printf("%s\n", line.c_str());
    exit_code = kOk;
  });
}

}  // namespace vida::cli
