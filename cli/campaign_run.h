// What the campaign commands (vida run, scheduler, worker and the stage commands) share: the
// signals that stop them, local workers, the scheduler's options, the chain's hooks, how a run
// ends, and the help texts and bounds of their flags.
#pragma once

#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>
#include <zmq.hpp>

#include "cli/progress_view.h"
#include "engine/common/expected.h"
#include "scheduler/campaign.h"
#include "scheduler/scheduler.h"
#include "stages/pipeline.h"
#include "store/store.h"
#include "worker/worker.h"

namespace vida::cli {

// SIGINT and SIGTERM stop the scheduler or drain the worker set below (and mark the run
// interrupted); SIGPIPE is ignored.
void InstallSignals();
// The one scheduler or worker a signal should reach (null: none). Set while it runs.
void SetSignalScheduler(scheduler::Scheduler* s);
void SetSignalWorker(worker::Worker* w);
// Asks the scheduler a signal would reach to stop (none: nothing).
void StopScheduler();
// Whether a signal asked for a stop.
bool Interrupted();

// N one-thread workers on threads of this process, for embedded runs.
class LocalWorkers {
 public:
  // Starts `n` workers on `endpoint` of `ctx` (one thread each), named local-1..local-N. A worker
  // that fails (it cannot make its sockets: too many open files) stops the running scheduler.
  void Start(zmq::context_t& ctx, const std::string& endpoint, int n, bool allow_test_jobs);
  // After Stop(): why a worker failed, or "".
  std::string error() {
    std::lock_guard<std::mutex> l(mu_);
    return error_;
  }
  // Drains every worker and joins its thread.
  void Stop();
  ~LocalWorkers() { Stop(); }

 private:
  std::vector<std::unique_ptr<worker::Worker>> workers_;
  std::vector<std::thread> threads_;
  std::mutex mu_;
  std::string error_;  // guarded by mu_
};

// `n`, or the number of cores when n <= 0.
int DefaultWorkers(int n);

// The options of `c`'s scheduler on `bind` (scheduler/campaign_options.h), its lines logged as
// "vida scheduler: ...", with the referee of its verifications. Exit 1 when the campaign's model
// cannot be run.
scheduler::SchedulerOptions Options(const scheduler::PreparedCampaign& c, const std::string& bind);

// How a campaign's run ends (its exit code): the counts line on stdout ("204 jobs: 204 done, ..."),
// the quarantined workers, mismatched verifications and jobs failed for good logged; kRunFailed
// when `run` failed, kInterrupted when a signal stopped it with jobs pending, else kOk.
// `stages`, when given: the config's, whose sanity limits (stages.checks) the stored results
// are checked against (a warning line each, scheduler/sanity.h).
int Finish(store::Store& st, const vida::Status& run, const config::StagesSpec* stages = nullptr);

// The hooks of the chain of stages: they log as "vida stages: ..."; each run of the queue gets
// its own progress line on `view` (null: none), ended after the run (the stages print below it).
stages::PipelineHooks ChainHooks(ProgressView* view);

// Local workers: each is two threads and three ZeroMQ sockets of one context (1023 at most).
inline constexpr int kMaxLocalWorkers = 256;
// Compute threads of one worker (0: the number of cores): a socket and a file descriptor each.
inline constexpr int kMaxThreads = 512;

// Help texts of the flags that more than one command has.
inline constexpr const char* kNewCampaignHelp =
    "when --db holds a campaign computed with other inputs (model, integrator, records, ...), "
    "keep it whole as DB-stem.N.db and start this campaign afresh (without it: refused, exit 2)";
inline constexpr const char* kAllowTestJobsHelp =
    "run a `design: {type: benchmark}` campaign: test jobs that do no simulation (a sleep). A "
    "campaign file cannot ask for them alone";
inline constexpr const char* kRetryFailedHelp =
    "put the jobs that failed for good back in the queue, attempts reset, before running (a "
    "worker misconfigured or quarantined in an earlier run may have failed them)";
inline constexpr const char* kCampaignExitCodes =
    "Exit codes: 0 the campaign is complete; 1 the run failed (a database write, the disk); 2 "
    "bad input, or --db is in use by another vida process, or holds a campaign with other "
    "inputs; 3 interrupted (SIGINT, SIGTERM) with jobs pending: every result is stored, run the "
    "same command again to resume.";
inline constexpr const char* kHttpTokenHelp =
    "a secret every request to the --http page must carry (?token=, or Authorization: Bearer); "
    "allows a non-loopback --http. Also read from VIDA_HTTP_TOKEN";

}  // namespace vida::cli
