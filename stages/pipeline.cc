#include "stages/pipeline.h"

#include <cstdio>
#include <vector>

#include "engine/common/check.h"
#include "stages/direct_front.h"
#include "stages/fragility.h"
#include "stages/ida.h"
#include "stages/pareto.h"
#include "stages/refinement.h"
#include "stages/surrogate.h"
#include "stages/validation.h"
#include "store/reads.h"
#include "store/stage_tables.h"

namespace vida::stages {

namespace {

// The stages with jobs left unfinished, as the progress line names them ("ida",
// "campaign+ida"); "" when there are none or only the campaign's.
Expected<std::string> ResumedStages(store::Store& st) {
  auto counts = store::StageCounts(st);
  if (!counts) return Error{counts.error()};
  std::string names;
  bool other = false;
  for (const store::StageCount& c : *counts) {
    if (c.pending + c.leased == 0) continue;
    names += (names.empty() ? "" : "+") + c.stage;
    other = other || c.stage != "campaign";
  }
  return other ? names : std::string();
}

// One run of a plan: the store, the config's stages, the queue and the hooks it works with.
class Driver {
 public:
  Driver(store::Store& st, const config::StagesSpec& s, JobQueue* queue, const PipelineHooks& hooks,
         bool chain)
      : st_(st), s_(s), queue_(queue), hooks_(hooks), chain_(chain) {}

  // Each carries out one step of its kind and fills what the plan reads of it.
  Status RunQueue(const Step& step, StoredState* out);
  Status Plan(const Step& step, StoredState* out);
  Status Compute(const Step& step);

 private:
  void Log(const std::string& line) const {
    if (hooks_.log) hooks_.log(line);
  }
  // One line per line of a stage that reports in lines, after `prefix`.
  Status LogLines(const Expected<std::vector<std::string>>& lines, const std::string& prefix);
  // "<stage> done" in the chain.
  Status Announce(const Status& r, Stage stage);
  Status PlanRefinementRound(StoredState* out);

  store::Store& st_;
  const config::StagesSpec& s_;
  JobQueue* queue_;
  const PipelineHooks& hooks_;
  bool chain_;
};

Status Driver::RunQueue(const Step& step, StoredState* out) {
  VIDA_CHECK(queue_ != nullptr, "a plan that runs the queue needs one");
  if (hooks_.begin && !step.progress.empty()) {
    scheduler::Progress at;
    std::string label = step.progress;
    if (step.stage == Stage::kCampaign) {
      // The campaign's line counts the jobs this run has to do: a resumed or grown campaign's
      // stored results are not this run's progress.
      auto c = st_.Counts();
      if (!c) return Error{c.error()};
      at.done = c->done;
      at.failed = c->failed;
      // A resumed pipeline runs first the jobs any stage left: the line names their stages.
      auto stages = ResumedStages(st_);
      if (!stages) return Error{stages.error()};
      if (!stages->empty()) label = *stages;
    } else {
      at = queue_->progress();
    }
    hooks_.begin(label, at);
  }
  const Status r = queue_->Run(step.final);
  if (hooks_.end) hooks_.end();
  if (!r) return r;
  const scheduler::Progress p = queue_->progress();
  out->unfinished = p.total - p.done - p.failed;
  return Status::Ok();
}

Status Driver::PlanRefinementRound(StoredState* out) {
  auto round = PlanRefinement(st_, s_);
  if (!round) return Error{round.error()};
  char q2[32] = "n/a";
  if (round->q2) std::snprintf(q2, sizeof q2, "%.3f", *round->q2);
  if (round->added == 0) {
    Log("refinement stops at round " + std::to_string(round->round) + ": " +
        round->stop.value_or("") + " (" + round->q2_source + " Q^2 " + std::string(q2) + ", " +
        std::to_string(round->total) + " point(s) added)");
  } else {
    Log("refinement round " + std::to_string(round->round) + ": " + round->q2_source + " Q^2 " +
        std::string(q2) + ", " + std::to_string(round->added) + " new design point(s)");
  }
  out->added = round->added;
  out->round = round->round;
  return Status::Ok();
}

Status Driver::Plan(const Step& step, StoredState* out) {
  Expected<long> n = 0L;
  switch (step.stage) {
    case Stage::kValidation:
      n = PlanValidation(st_, s_);
      if (n && *n > 0) Log("validation: " + std::to_string(*n) + " new job(s)");
      break;
    case Stage::kDirectFront:
      n = PlanDirectFront(st_, s_);
      if (n && *n > 0) Log("pareto: " + std::to_string(*n) + " new job(s) on the simulated grid");
      break;
    case Stage::kRefinement:
      return PlanRefinementRound(out);
    case Stage::kIda:
      n = PlanIda(st_, s_);
      if (n && *n > 0)
        Log("ida round " + std::to_string(step.round) + ": " + std::to_string(*n) + " new job(s)");
      break;
    default:
      VIDA_CHECK(false, "a stage that plans no jobs");
  }
  if (!n) return Error{n.error()};
  out->added = *n;
  return Status::Ok();
}

Status Driver::LogLines(const Expected<std::vector<std::string>>& lines,
                        const std::string& prefix) {
  if (!lines) return Error{lines.error()};
  for (const std::string& l : *lines) Log(prefix + l);
  return Status::Ok();
}

Status Driver::Announce(const Status& r, Stage stage) {
  if (!r) return Error{r.error()};
  if (chain_) Log(std::string(Name(stage)) + " done");
  return Status::Ok();
}

Status Driver::Compute(const Step& step) {
  switch (step.stage) {
    case Stage::kSurrogate:
      return Announce(RunSurrogate(st_, s_), step.stage);
    case Stage::kValidation:
      return LogLines(RunValidation(st_, s_), "validation, ");
    case Stage::kPareto:
      return Announce(RunPareto(st_, s_), step.stage);
    case Stage::kDirectFront:
      return LogLines(RunDirectFront(st_, s_), "simulated front, ");
    case Stage::kFragility:
      return Announce(RunFragility(st_, s_), step.stage);
    default:
      VIDA_CHECK(false, "a stage with nothing to compute");
  }
  return Status::Ok();
}

}  // namespace

std::optional<StepFailure> RunPlan(StagePlan& plan, store::Store& st, const config::StagesSpec& s,
                                   JobQueue* queue, const PipelineHooks& hooks) {
  Driver d(st, s, queue, hooks, plan.scope() == Scope::kChain);
  StoredState stored;
  for (Step step = plan.Next(stored); step.kind != Step::Kind::kDone; step = plan.Next(stored)) {
    stored = StoredState{};
    Status r;
    switch (step.kind) {
      case Step::Kind::kRunQueue:
        r = d.RunQueue(step, &stored);
        break;
      case Step::Kind::kPlanJobs:
        r = d.Plan(step, &stored);
        break;
      case Step::Kind::kCompute:
        r = d.Compute(step);
        break;
      case Step::Kind::kDone:
        break;
    }
    if (!r) return StepFailure{step, r.as_error()};
  }
  return std::nullopt;
}

Status RunChain(store::Store& st, const config::StagesSpec& s, JobQueue& queue,
                const PipelineHooks& hooks) {
  StagePlan plan(s, Scope::kChain);
  const std::optional<StepFailure> failed = RunPlan(plan, st, s, &queue, hooks);
  if (!failed) return Status::Ok();
  // The queue's own errors say what failed (the database, the socket).
  if (failed->step.kind == Step::Kind::kRunQueue) return failed->error;
  return Error{std::string(Name(failed->step.stage)) + ": " + failed->error.message,
               failed->error.code};
}

}  // namespace vida::stages
