// vida worker: jobs run for a scheduler.
#include <cmath>
#include <string>
#include <zmq.hpp>

#include "cli/campaign_run.h"
#include "cli/commands.h"
#include "cli/common.h"
#include "cli/connect.h"
#include "cli/progress_view.h"
#include "proto/curve.h"
#include "proto/messages.h"
#include "proto/peer_text.h"
#include "worker/worker.h"

namespace vida::cli {

namespace {

struct WorkerCmd {
  std::string connect, name, keys, key_name = "worker";
  int threads = 0;
  bool allow_test_jobs = false;
  double idle_exit_s = 0;
};

int RunWorker(const WorkerCmd& o) {
  if (auto e = worker::CheckEndpoint(o.connect); !e) BadInput("--connect: " + e.error());
  worker::WorkerOptions wo;
  wo.endpoint = o.connect;
  if (!o.keys.empty()) {
    const ClientKeys k = LoadClientKeys(o.keys, o.key_name);
    wo.server_key = k.server;
    wo.public_key = k.own.public_key;
    wo.secret_key = k.own.secret_key;
  } else if (!proto::IsLoopback(o.connect)) {
    LogLine("worker", "warning: connecting to " + o.connect +
                          " without --keys: traffic is neither authenticated nor encrypted");
  }
  wo.threads = DefaultWorkers(o.threads);
  if (o.name.size() > proto::kMaxNameBytes)
    BadInput("--name: at most " + std::to_string(proto::kMaxNameBytes) +
             " bytes (the scheduler refuses a longer name)");
  wo.name = o.name;
  wo.allow_test_jobs = o.allow_test_jobs;
  if (!(o.idle_exit_s >= 0) || !std::isfinite(o.idle_exit_s))
    BadInput("--idle-exit: must be a number of seconds >= 0 (0: never)");
  wo.idle_exit_s = o.idle_exit_s;
  wo.log = [](const std::string& s) { LogLine("worker", s); };
  zmq::context_t ctx(1);
  worker::Worker w(ctx, wo);
  SetSignalWorker(&w);
  InstallSignals();
  const int code = w.Run();
  SetSignalWorker(nullptr);
  LogLine("worker", std::to_string(w.completed()) + " job(s) completed");
  return code;
}

}  // namespace

void AddWorkerCommand(CLI::App& app, int& exit_code) {
  CLI::App* wk = app.add_subcommand("worker", "run jobs for a scheduler");
  auto wo = std::make_shared<WorkerCmd>();
  wk->add_option("--connect", wo->connect,
                 "the scheduler's endpoint, e.g. tcp://host:5555 (host:5555 means the same)")
      ->required()
      ->transform(Endpoint(false));
  wk->add_option("--threads", wo->threads, "compute threads (default: the number of cores)")
      ->check(Within(0, kMaxThreads));
  wk->add_option("--name", wo->name, "worker name (default host:pid)");
  wk->add_option("--keys", wo->keys, "CURVE keys folder: scheduler.pub and this worker's NAME.key");
  wk->add_option("--key-name", wo->key_name, "this worker's key pair in --keys")
      ->capture_default_str();
  wk->add_flag("--allow-test-jobs", wo->allow_test_jobs,
               "run benchmark (test) jobs: a sleep instead of a simulation; without it they fail");
  wk->add_option(
      "--idle-exit", wo->idle_exit_s,
      "exit (code 0) after SECONDS without a job, e.g. when the scheduler died (0: never)");
  wk->callback([wo, &exit_code] { exit_code = RunWorker(*wo); });
}

}  // namespace vida::cli
