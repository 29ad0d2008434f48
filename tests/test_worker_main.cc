// vida_test_worker: `vida worker` with a runner that fails or dies on the jobs it is told, for
// the multi-process tests (tests/harness.py: test_worker). A job named by --die-on kills this
// process (exit 99) once its work is done, as a job that crashes its worker would; one named by
// --fail-on fails permanently. Every other job runs as `vida worker` runs it. Built with the
// tests only, so that no production binary can be made to die or fail by a job.
//
// Usage: vida_test_worker --connect ENDPOINT [--threads N] [--name NAME] [--allow-test-jobs]
//                         [--idle-exit S] [--die-on JOB_ID]... [--fail-on JOB_ID]...
#include <CLI/CLI.hpp>
#include <atomic>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <set>
#include <string>
#include <utility>
#include <vector>
#include <zmq.hpp>

#include "proto/peer_text.h"
#include "worker/job_runner.h"
#include "worker/worker.h"

namespace {

using vida::worker::JobOutcome;
using vida::worker::JobRunner;

// The real runner, except on the jobs it is told.
class FaultyRunner final : public JobRunner {
 public:
  FaultyRunner(std::shared_ptr<const JobRunner> real, std::set<std::string> die,
               std::set<std::string> fail)
      : real_(std::move(real)), die_(std::move(die)), fail_(std::move(fail)) {}

  JobOutcome Run(const vida::proto::Job& job, const vida::motion::Record* record,
                 double timeout_s) const override {
    JobOutcome out = real_->Run(job, record, timeout_s);
    if (die_.count(job.id)) {
      std::fprintf(stderr, "vida worker: job %s is poison (--die-on): the worker dies\n",
                   job.id.c_str());
      std::_Exit(99);
    }
    if (fail_.count(job.id)) {
      out.result.reset();
      out.retryable = false;
      out.message = "the job fails by design (--fail-on)";
    }
    return out;
  }

 private:
  std::shared_ptr<const JobRunner> real_;
  std::set<std::string> die_, fail_;
};

std::atomic<vida::worker::Worker*> g_worker{nullptr};

extern "C" void OnSignal(int) {
  if (auto* w = g_worker.load()) w->RequestDrain();
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"vida worker with jobs that fail or kill it (tests only)"};
  std::string connect, name;
  int threads = 1;
  bool allow_test_jobs = false;
  double idle_exit_s = 0;
  std::vector<std::string> die_on, fail_on;
  app.add_option("--connect", connect, "the scheduler's endpoint")->required();
  app.add_option("--threads", threads, "compute threads")->check(CLI::Range(1, 512));
  app.add_option("--name", name, "worker name (default host:pid)");
  app.add_flag("--allow-test-jobs", allow_test_jobs, "run benchmark (test) jobs");
  app.add_option("--idle-exit", idle_exit_s, "exit after SECONDS without a job (0: never)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--die-on", die_on, "a job id whose run kills this process (exit 99)");
  app.add_option("--fail-on", fail_on, "a job id that fails permanently");
  CLI11_PARSE(app, argc, argv);

  vida::worker::WorkerOptions wo;
  wo.endpoint = connect;
  wo.threads = threads;
  wo.name = name;
  wo.idle_exit_s = idle_exit_s;
  wo.log = [](const std::string& s) {
    std::fprintf(stderr, "vida worker: %s\n", vida::proto::Printable(s).c_str());
  };
  const std::set<std::string> die(die_on.begin(), die_on.end());
  const std::set<std::string> fail(fail_on.begin(), fail_on.end());
  wo.runner =
      [allow_test_jobs, die, fail](
          const nlohmann::json& model,
          const nlohmann::json& integrator) -> vida::Expected<std::shared_ptr<const JobRunner>> {
    auto real = JobRunner::Make(model, integrator, {allow_test_jobs, /*referee=*/false});
    if (!real) return vida::Error{real.error()};
    return std::shared_ptr<const JobRunner>(
        std::make_shared<FaultyRunner>(std::move(real).value(), die, fail));
  };
  zmq::context_t ctx(1);
  vida::worker::Worker w(ctx, wo);
  g_worker.store(&w);
  struct sigaction sa {};
  sa.sa_handler = OnSignal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  std::signal(SIGPIPE, SIG_IGN);
  const int code = w.Run();
  g_worker.store(nullptr);
  std::fprintf(stderr, "vida worker: %ld job(s) completed\n", w.completed());
  return code;
}
