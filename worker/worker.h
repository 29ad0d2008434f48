// A worker: one I/O thread that owns the DEALER socket (heartbeats, credit, records, results)
// and N compute threads that run the jobs. Compute threads never touch the socket, so a long
// simulation cannot starve the heartbeats. Every decision (reconnect with back-off, credit,
// parked jobs, batching, drain, exits) is worker/worker_book.h's; worker.cc is the shell that
// turns frames into its events and its effects into frames, sockets and tasks.
//
// Not thread-safe: Run() on one thread; RequestDrain() from anywhere (a signal handler too).
#pragma once

#include <atomic>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <zmq.hpp>

#include "engine/common/clock.h"
#include "engine/common/expected.h"
#include "worker/job_runner.h"

namespace vida::worker {

// Whether libzmq can connect to `endpoint` ("tcp://host:port", "ipc://path", "inproc://name").
// A bare "host:port" gets its fix suggested: "did you mean tcp://host:port?".
Status CheckEndpoint(const std::string& endpoint);

struct WorkerOptions {
  std::string endpoint = "tcp://127.0.0.1:5555";
  int threads = 1;
  std::string name;            // default host:pid
  double max_backoff_s = 8.0;  // reconnect back-off cap
  // CURVE (all three or none): the scheduler's public key and this worker's key pair, Z85.
  std::string server_key, public_key, secret_key;
  // Test jobs (the `benchmark` kind: a sleep instead of a simulation) run only when this is set,
  // by the explicit --allow-test-jobs flag that no campaign file can set; otherwise they fail
  // permanently. Read by the default `runner` only.
  bool allow_test_jobs = false;
  // Builds the runner of a WELCOME's model and integrator, once per model (an error: the worker
  // cannot run that campaign and exits 1). Called on the I/O thread; the runner it returns runs
  // on every compute thread at once. Null: JobRunner::Make (the engine) with allow_test_jobs and
  // `clock`.
  using RunnerFactory = std::function<Expected<std::shared_ptr<const JobRunner>>(
      const nlohmann::json& model, const nlohmann::json& integrator)>;
  RunnerFactory runner;
  // --idle-exit: after this long (s) without a job (no scheduler there, it died, or it has
  // nothing more to hand out), the worker exits with code 0 saying so (a Slurm allocation
  // stops burning). 0: never.
  double idle_exit_s = 0;
  // Results go back in batches: a RESULT leaves when it holds WorkerBook::kResultBatch results,
  // when as many are done as are still to run, or result_delay_s after its first result (s).
  double result_delay_s = 0.02;
  std::function<void(const std::string&)> log;
  // The time (heartbeats, liveness, back-off, a result's cpu_s); null = the machine's. Must
  // outlive the worker and be thread-safe (the compute threads read it too).
  const Clock* clock = nullptr;
};

class Worker {
 public:
  Worker(zmq::context_t& ctx, WorkerOptions options);
  ~Worker();
  // Returns the process exit code: 0 when the campaign completed, the worker drained or it was
  // idle for idle_exit_s; 1 when the scheduler refused it.
  int Run();
  void RequestDrain() { drain_.store(true); }
  // Jobs this worker has completed (results sent).
  long completed() const { return completed_.load(); }

 private:
  struct Impl;
  zmq::context_t& ctx_;
  WorkerOptions o_;
  std::atomic<bool> drain_{false};
  std::atomic<long> completed_{0};
};

}  // namespace vida::worker
