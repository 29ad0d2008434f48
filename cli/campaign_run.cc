#include "cli/campaign_run.h"

#include <algorithm>
#include <atomic>
#include <csignal>
#include <cstdio>
#include <new>

#include "cli/common.h"
#include "scheduler/campaign_options.h"
#include "scheduler/sanity.h"
#include "store/trust.h"
#include "worker/job_runner.h"

namespace vida::cli {

namespace {

// The one scheduler or worker a signal should reach (set while it runs).
std::atomic<scheduler::Scheduler*> g_scheduler{nullptr};
std::atomic<worker::Worker*> g_worker{nullptr};
// A stop was asked for: a run that ends with jobs pending then exits kInterrupted.
std::atomic<bool> g_interrupted{false};

extern "C" void OnSignal(int) {
  g_interrupted.store(true);
  if (auto* s = g_scheduler.load()) s->RequestStop();
  if (auto* w = g_worker.load()) w->RequestDrain();
}

}  // namespace

void InstallSignals() {
  struct sigaction sa {};
  sa.sa_handler = OnSignal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  signal(SIGPIPE, SIG_IGN);
}

void SetSignalScheduler(scheduler::Scheduler* s) { g_scheduler.store(s); }
void SetSignalWorker(worker::Worker* w) { g_worker.store(w); }

void StopScheduler() {
  if (auto* s = g_scheduler.load()) s->RequestStop();
}

bool Interrupted() { return g_interrupted.load(); }

void LocalWorkers::Start(zmq::context_t& ctx, const std::string& endpoint, int n,
                         bool allow_test_jobs) {
  for (int i = 0; i < n; ++i) {
    worker::WorkerOptions wo;
    wo.endpoint = endpoint;
    wo.threads = 1;
    wo.allow_test_jobs = allow_test_jobs;
    wo.name = "local-" + std::to_string(i + 1);
    workers_.push_back(std::make_unique<worker::Worker>(ctx, wo));
    threads_.emplace_back([this, w = workers_.back().get()] {
      // A worker that cannot make its sockets (too many open files) stops the run cleanly.
      try {
        w->Run();
      } catch (const std::exception& e) {
        std::lock_guard<std::mutex> l(mu_);
        const bool memory = dynamic_cast<const std::bad_alloc*>(&e) != nullptr;
        if (error_.empty())
          error_ = std::string("a local worker failed: ") + (memory ? "out of memory" : e.what());
        StopScheduler();
      }
    });
  }
}

void LocalWorkers::Stop() {
  for (auto& w : workers_) w->RequestDrain();
  for (auto& t : threads_) t.join();
  threads_.clear();
}

int DefaultWorkers(int n) {
  return n > 0 ? n : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
}

scheduler::SchedulerOptions Options(const scheduler::PreparedCampaign& c, const std::string& bind) {
  scheduler::SchedulerOptions o = scheduler::CampaignOptions(c, bind);
  o.log = [](const std::string& s) { LogLine("scheduler", s); };
  // The referee of a verification whose two results differ: the scheduler runs the job itself,
  // with the code a worker runs (test jobs only where the command line allowed them).
  auto runner =
      worker::JobRunner::Make(c.model_json, c.integrator_json, {c.benchmark, /*referee=*/true});
  if (!runner) RunFailed("the campaign's model cannot be run: " + runner.error());
  o.referee = [runner = std::move(runner).value(), timeout = c.spec.execution.job_timeout_s](
                  const proto::Job& job, const motion::Record* record) -> Expected<proto::Result> {
    worker::JobOutcome out = runner->Run(job, record, timeout);
    if (!out.result) return Error{out.message};
    return std::move(*out.result);
  };
  return o;
}

int Finish(store::Store& st, const vida::Status& run, const config::StagesSpec* stages) {
  if (!run) {
    LogLine("scheduler", "stopped: " + run.error());
    // A stage that cannot give a result from this input (a saturating EDP, risk without a
    // hazard): bad input, exit 2; every result stored so far stays.
    return run.code() == ErrorCode::kBadInput ? kBadInput : kRunFailed;
  }
  auto c = st.Counts();
  if (!c) {
    LogLine("scheduler", c.error());
    return kRunFailed;
  }
  std::printf("%ld jobs: %ld done, %ld failed, %ld pending; %ld duplicate result(s) ignored\n",
              c->total, c->done, c->failed, c->pending + c->leased, c->duplicates);
  if (stages) {
    auto sanity = scheduler::SanityWarnings(st, *stages);
    if (!sanity) LogLine("scheduler", sanity.error());
    for (const std::string& w : sanity ? *sanity : std::vector<std::string>{})
      LogLine("scheduler", "WARNING: " + w);
  }
  if (auto trust = store::ReadTrust(st); trust) {
    for (const store::QuarantineRow& q : trust->quarantined)
      LogLine("scheduler", "worker " + q.worker + " quarantined: " + q.reason + "; " +
                               std::to_string(q.withdrawn) + " of its result(s) withdrawn");
    if (trust->mismatches > 0)
      LogLine("scheduler", std::to_string(trust->mismatches) +
                               " verification(s) found results that differ (vida status)");
  }
  if (c->failed > 0)
    LogLine("scheduler", std::to_string(c->failed) +
                             " job(s) failed for good (vida status lists them); the same command "
                             "with --retry-failed runs them again");
  if (Interrupted() && c->pending + c->leased > 0) {
    LogLine(
        "scheduler",
        "interrupted with " + std::to_string(c->pending + c->leased) +
            " job(s) pending; every result so far is stored: run the same command again to resume");
    return kInterrupted;
  }
  return kOk;
}

stages::PipelineHooks ChainHooks(ProgressView* view) {
  stages::PipelineHooks h;
  h.log = [](const std::string& line) { LogLine("stages", line); };
  if (view) {
    h.begin = [view](const std::string& name, const scheduler::Progress& at) {
      view->Begin(name, at);
    };
    h.end = [view] { view->End(); };
  }
  return h;
}

}  // namespace vida::cli
