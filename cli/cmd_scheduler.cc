// vida scheduler: a campaign's jobs served to `vida worker` processes, then its stages.
#include <cerrno>
#include <filesystem>
#include <memory>
#include <string>
#include <zmq.hpp>

#include "cli/campaign_db.h"
#include "cli/campaign_run.h"
#include "cli/commands.h"
#include "cli/common.h"
#include "cli/connect.h"
#include "cli/progress_view.h"
#include "cli/status_server.h"
#include "proto/curve.h"
#include "stages/pipeline.h"

namespace vida::cli {

namespace {

struct SchedulerCmd {
  std::string config, db, bind = "tcp://127.0.0.1:5555", records, keys, http, http_token;
  bool quiet = false, insecure = false, new_campaign = false, allow_test_jobs = false;
  bool retry_failed = false;
};

// Off loopback a scheduler authenticates its workers, unless told --insecure.
void CheckSecurity(const SchedulerCmd& o) {
  if (o.keys.empty()) {
    if (!proto::IsLoopback(o.bind) && !o.insecure)
      BadInput("--bind " + o.bind +
               " is reachable from other machines: give --keys DIR (CURVE, workers "
               "admitted from DIR/allowed) or --insecure");
    return;
  }
  if (!proto::CurveAvailable())
    BadInput("--keys: this libzmq was built without CURVE; secure mode is impossible here");
  auto k = proto::ReadKeyPair((std::filesystem::path(o.keys) / "scheduler.key").string());
  if (!k)
    BadInput("--keys: " + k.error() + " (make it with: vida keys generate --dir " + o.keys +
             " --name scheduler)");
  auto allowed = proto::AllowedKeys(o.keys);
  if (!allowed) BadInput("--keys: " + allowed.error());
}

// What a scheduler's endpoint means for who can reach it, for its "listening on" line.
std::string Reach(const std::string& endpoint) {
  if (proto::IsLoopback(endpoint)) return "loopback: only workers on this machine can connect";
  return "reachable from other machines";
}

// Fails (exit 2) when the scheduler could not listen on `endpoint` (a port in use, an address
// not on this machine), before the database is created or touched: a throwaway socket binds it
// and lets it go.
void CheckBindable(const std::string& endpoint) {
  try {
    zmq::context_t ctx(1);
    zmq::socket_t probe(ctx, zmq::socket_type::router);
    probe.set(zmq::sockopt::linger, 0);
    probe.bind(endpoint);
  } catch (const zmq::error_t& e) {
    BadInput("--bind " + endpoint + ": cannot listen there: " + e.what() +
             (e.num() == EADDRINUSE ? " (another scheduler, or another program, has that port: "
                                      "stop it or give another port)"
                                    : ""));
  }
}

int RunScheduler(const SchedulerCmd& o) {
  if (o.db.empty()) BadInput("--db: the campaign database file is required");
  CheckSecurity(o);
  CheckBindable(o.bind);
  std::unique_ptr<StatusServer> http;
  if (!o.http_token.empty() && o.http.empty()) BadInput("--http-token: needs --http HOST:PORT");
  if (!o.http.empty()) http = std::make_unique<StatusServer>(o.http, o.db, o.http_token);
  Opened op = Open(o.config, o.db, o.records, "vida scheduler", o.new_campaign, o.allow_test_jobs,
                   o.retry_failed);
  if (http) LogLine("scheduler", "live status at " + http->url());
  zmq::context_t ctx(1);
  scheduler::SchedulerOptions so = Options(op.campaign, o.bind);
  so.keys_dir = o.keys;
  ProgressView view;
  if (!o.quiet) so.on_progress = [&view](const scheduler::Progress& p) { view.Show(p, false); };
  so.on_bound = [&] {
    LogLine("scheduler", "listening on " + o.bind + " (" + Reach(o.bind) +
                             (o.keys.empty() ? "" : "; CURVE") + ")");
  };
  scheduler::Scheduler s(ctx, *op.store, so);
  SetSignalScheduler(&s);
  InstallSignals();
  if (!o.quiet) SetLogView(&view);
  stages::SchedulerQueue queue(s);
  const vida::Status run = stages::RunChain(*op.store, op.campaign.spec.stages, queue,
                                            ChainHooks(o.quiet ? nullptr : &view));
  SetSignalScheduler(nullptr);
  if (!o.quiet) view.Show(s.progress(), true);
  SetLogView(nullptr);
  return Finish(*op.store, run, &op.campaign.spec.stages);
}

}  // namespace

void AddSchedulerCommand(CLI::App& app, int& exit_code) {
  CLI::App* sch =
      app.add_subcommand("scheduler", "serve a campaign's jobs to `vida worker` processes");
  auto so = std::make_shared<SchedulerCmd>();
  sch->add_option("CONFIG", so->config, "campaign YAML file")->required();
  sch->add_option("--db", so->db, "campaign database")->required();
  sch->add_option("--bind", so->bind,
                  "ZeroMQ endpoint to listen on: tcp://HOST:PORT (HOST:PORT means the same; on "
                  "127.0.0.1 only this machine's workers can connect)")
      ->capture_default_str()
      ->transform(Endpoint(true));
  sch->add_option("--records", so->records, "folder the config's record files are relative to");
  sch->add_flag("--quiet", so->quiet, "no progress output");
  sch->add_option("--keys", so->keys,
                  "CURVE keys folder: scheduler.key, and allowed/*.pub for the workers admitted");
  sch->add_flag("--insecure", so->insecure, "allow a non-loopback --bind without --keys");
  sch->add_option("--http", so->http, "serve the live status page and JSON API on HOST:PORT");
  sch->add_option("--http-token", so->http_token, kHttpTokenHelp)->envname("VIDA_HTTP_TOKEN");
  sch->add_flag("--new-campaign", so->new_campaign, kNewCampaignHelp);
  sch->add_flag("--allow-test-jobs", so->allow_test_jobs, kAllowTestJobsHelp);
  sch->add_flag("--retry-failed", so->retry_failed, kRetryFailedHelp);
  sch->footer(kCampaignExitCodes);
  sch->callback([so, &exit_code] { exit_code = RunScheduler(*so); });
}

}  // namespace vida::cli
