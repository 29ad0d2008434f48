// JobRunner: runs one job of the wire contract (proto::Job). JobRunner::Make builds the real
// one, the engine a campaign's model and integrator options describe, as a vida worker's compute
// threads run it. The scheduler's referee (a verification whose two results differ) runs the
// same code, so the three results of a disputed job come from one implementation. A worker is
// given a factory of runners (WorkerOptions::runner), so a test can inject one that fails or
// kills its process on the jobs it names (tests/test_worker_main.cc).
//
// Thread-safe: Run() is const; an implementation shares nothing mutable between calls, so many
// threads may run jobs at once.
#pragma once

#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "engine/common/clock.h"
#include "engine/common/expected.h"
#include "engine/motion/record.h"
#include "proto/messages.h"

namespace vida::worker {

// What one job gave: a result, or a failure with whether a retry makes sense.
struct JobOutcome {
  std::string job;
  std::optional<proto::Result> result;  // else a failure:
  bool retryable = false;
  std::string message;
};

class JobRunner {
 public:
  struct Options {
    // Test jobs (the `benchmark` kind: a sleep of the job's work_s instead of a simulation) run
    // only when this is set (--allow-test-jobs); otherwise they fail permanently.
    bool allow_test_jobs = false;
    // The scheduler's referee: a benchmark job's sleep is skipped (its result does not depend on
    // it), so a dispute cannot stall the scheduler.
    bool referee = false;
    // What a result's cpu_s is measured with (the wall time of the job); null: the machine's.
    // Read from every thread that runs jobs: it must be thread-safe (SystemClock is). The
    // engine reads its deadline (the job's timeout) and its run time on it too.
    const Clock* clock = nullptr;
  };

  virtual ~JobRunner() = default;

  // The engine of a WELCOME's model and integrator (proto/model_json.h); an error names what is
  // wrong.
  static Expected<std::shared_ptr<const JobRunner>> Make(const nlohmann::json& model,
                                                         const nlohmann::json& integrator,
                                                         Options options);

  // Runs `job` (its record, scaled by the job, for a simulation: REQUIRES record for kind
  // "simulation"), stopped at `timeout_s` (a permanent failure "time limit of N s exceeded").
  virtual JobOutcome Run(const proto::Job& job, const motion::Record* record,
                         double timeout_s) const = 0;
};

}  // namespace vida::worker
