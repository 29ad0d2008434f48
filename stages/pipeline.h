// The stages carried out: the steps of a StagePlan (stages/stage_plan.h) made to happen against
// the store and the job queue, as scheduler.cc makes the JobBook's decisions happen. Planning a
// stage inserts its jobs (stages/validation.h, direct_front.h, refinement.h, ida.h), a run of
// the queue hands them to the workers, computing a stage rewrites its tables (surrogate.h,
// validation.h, pareto.h, direct_front.h, fragility.h).
//
// What the run says goes out through PipelineHooks, one line per event, as `vida run` prints it:
// "surrogate done", "validation: 24 new job(s)", "refinement round 2: validation Q^2 0.910, 4 new
// design point(s)", "ida round 1: 144 new job(s)", "simulated front, global: ...".
//
// Not thread-safe: runs on the thread that owns the queue.
#pragma once

#include <functional>
#include <optional>
#include <string>

#include "config/campaign_config.h"
#include "engine/common/expected.h"
#include "scheduler/scheduler.h"
#include "stages/stage_plan.h"
#include "store/store.h"

namespace vida::stages {

// The queue the stages' jobs run through: the scheduler's (SchedulerQueue), or a test's.
class JobQueue {
 public:
  virtual ~JobQueue() = default;
  // Hands out the stored jobs until each is done or failed, or a stop is asked for. `final`:
  // the last run: the workers are told the campaign is over. Fails when the queue cannot go on
  // (the database, the socket); what was stored stays.
  virtual Status Run(bool final) = 0;
  virtual scheduler::Progress progress() const = 0;
};

// The scheduler as the stages' queue. `s` must outlive it.
class SchedulerQueue : public JobQueue {
 public:
  explicit SchedulerQueue(scheduler::Scheduler& s) : s_(s) {}
  Status Run(bool final) override { return s_.Run(final); }
  scheduler::Progress progress() const override { return s_.progress(); }

 private:
  scheduler::Scheduler& s_;
};

// What a run of the stages tells the outside; each may be empty.
struct PipelineHooks {
  std::function<void(const std::string& line)> log;  // one line, no newline
  // A run of the queue begins a progress line: its name and the progress it starts from (the
  // campaign's: the store's done and failed jobs, so stored results are not this run's).
  std::function<void(const std::string& name, const scheduler::Progress& at)> begin;
  std::function<void()> end;  // after each run of the queue
};

// A step that failed, and why (the stage's or the queue's error as it gave it).
struct StepFailure {
  Step step;
  Error error;
};

// Carries out `plan`'s steps until kDone; nullopt then, else the step that failed (none after
// it runs). In the chain (Scope::kChain) the surrogate, pareto and fragility stages each log
// "<stage> done". `queue`: null when the plan never runs it (the stage commands but kIda).
std::optional<StepFailure> RunPlan(StagePlan& plan, store::Store& st, const config::StagesSpec& s,
                                   JobQueue* queue, const PipelineHooks& hooks);

// `vida run` and `vida scheduler`: the campaign's jobs, then every stage its config asks for
// (Scope::kChain). A failed stage's error starts with its name ("ida: ..."); a queue stopped
// with jobs unfinished is no error (the later stages wait for the next run).
Status RunChain(store::Store& st, const config::StagesSpec& s, JobQueue& queue,
                const PipelineHooks& hooks);

}  // namespace vida::stages
