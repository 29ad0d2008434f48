#include "stages/stage_plan.h"

#include "stages/direct_front.h"

namespace vida::stages {

const char* Name(Stage s) {
  switch (s) {
    case Stage::kCampaign:
      return "campaign";
    case Stage::kSurrogate:
      return "surrogate";
    case Stage::kValidation:
      return "validation";
    case Stage::kRefinement:
      return "refinement";
    case Stage::kPareto:
    case Stage::kDirectFront:
      return "pareto";
    case Stage::kIda:
      return "ida";
    case Stage::kFragility:
      return "fragility";
  }
  return "?";
}

namespace {

Step Of(Step::Kind kind, Stage stage) {
  Step s;
  s.kind = kind;
  s.stage = stage;
  return s;
}

Step RunQueue(Stage stage, std::string progress, bool final) {
  Step s = Of(Step::Kind::kRunQueue, stage);
  s.progress = std::move(progress);
  s.final = final;
  return s;
}

}  // namespace

StagePlan::StagePlan(const config::StagesSpec& stages, Scope scope)
    : s_(stages), scope_(scope), phase_(FirstPhase(scope)) {}

StagePlan::Phase StagePlan::FirstPhase(Scope scope) {
  switch (scope) {
    case Scope::kChain:
      return Phase::kCampaign;
    case Scope::kSurrogate:
      return Phase::kFit;
    case Scope::kPareto:
      return Phase::kPareto;
    case Scope::kIda:
      return Phase::kPlanIda;
    case Scope::kFragility:
      return Phase::kFragility;
  }
  return Phase::kDone;
}

bool StagePlan::more_jobs() const {
  return s_.ida || WantsDirectFront(s_) || s_.validation || (s_.surrogate && s_.refine);
}

Step StagePlan::Next(const StoredState& stored) {
  if (Absorb(stored)) {
    stopped_ = true;
    // The chain's later stages wait for the next run; `vida ida` still ends the queue's run.
    phase_ = scope_ == Scope::kIda ? Phase::kFinalIda : Phase::kDone;
  }
  Step step;
  while (!StepAt(&step)) {
    // phase_ does not apply here: StepAt moved on to the phase to try next.
  }
  last_ = step;
  return step;
}

bool StagePlan::Absorb(const StoredState& stored) {
  const Step last = last_;
  last_ = Step{};  // a second call without a step between takes nothing in twice
  if (last.kind == Step::Kind::kRunQueue) return check_stop_ && stored.unfinished > 0;
  if (last.kind != Step::Kind::kPlanJobs) return false;
  switch (last.stage) {
    case Stage::kValidation:
      validation_added_ = stored.added > 0;
      checks_added_ += stored.added;
      break;
    case Stage::kDirectFront:
      checks_added_ += stored.added;
      break;
    case Stage::kRefinement:
      refine_added_ = stored.added;
      round_ = stored.round;
      break;
    case Stage::kIda:
      ida_added_ = stored.added;
      break;
    default:
      break;
  }
  return false;
}

bool StagePlan::Emit(Step* out, Step step, Phase next, bool check_stop) {
  *out = std::move(step);
  phase_ = next;
  check_stop_ = check_stop;
  return true;
}

bool StagePlan::Skip(Phase next) {
  phase_ = next;
  return false;
}

bool StagePlan::StepAt(Step* step) {
  const bool chain = scope_ == Scope::kChain;
  switch (phase_) {
    case Phase::kCampaign:
      return Emit(step, RunQueue(Stage::kCampaign, "campaign", !more_jobs()),
                  Phase::kPlanValidation, true);
    case Phase::kPlanValidation:
      if (!s_.validation) return Skip(Phase::kPlanDirect);
      return Emit(step, Of(Step::Kind::kPlanJobs, Stage::kValidation), Phase::kPlanDirect);
    case Phase::kPlanDirect:
      if (!WantsDirectFront(s_)) return Skip(Phase::kRunChecks);
      return Emit(step, Of(Step::Kind::kPlanJobs, Stage::kDirectFront), Phase::kRunChecks);
    case Phase::kRunChecks:
      if (checks_added_ == 0) return Skip(Phase::kFit);
      return Emit(step,
                  validation_added_ ? RunQueue(Stage::kValidation, "validation", false)
                                    : RunQueue(Stage::kDirectFront, "pareto", false),
                  Phase::kFit, true);
    case Phase::kFit:
      if (chain && !s_.surrogate) return Skip(Phase::kPareto);
      return Emit(step, Of(Step::Kind::kCompute, Stage::kSurrogate), Phase::kValidate);
    case Phase::kValidate: {
      const Phase next = chain ? Phase::kRefine : Phase::kDone;
      if (!s_.validation) return Skip(next);
      return Emit(step, Of(Step::Kind::kCompute, Stage::kValidation), next);
    }
    case Phase::kRefine:
      if (!s_.surrogate || !s_.refine) return Skip(Phase::kPareto);
      return Emit(step, Of(Step::Kind::kPlanJobs, Stage::kRefinement), Phase::kRunRefine);
    case Phase::kRunRefine:
      if (refine_added_ == 0) return Skip(Phase::kPareto);
      return Emit(step, RunQueue(Stage::kRefinement, "refine " + std::to_string(round_), false),
                  Phase::kFit, true);
    default:
      return LaterStepAt(step);
  }
}

bool StagePlan::LaterStepAt(Step* step) {
  const bool chain = scope_ == Scope::kChain;
  switch (phase_) {
    case Phase::kPareto:
      // `vida pareto` computes the surrogate's fronts whenever there is a surrogate.
      if (!s_.surrogate || (chain && !s_.pareto)) return Skip(Phase::kDirect);
      return Emit(step, Of(Step::Kind::kCompute, Stage::kPareto), Phase::kDirect);
    case Phase::kDirect: {
      const Phase next = chain ? Phase::kFinishQueue : Phase::kDone;
      if (!WantsDirectFront(s_)) return Skip(next);
      return Emit(step, Of(Step::Kind::kCompute, Stage::kDirectFront), next);
    }
    case Phase::kFinishQueue:
      if (!more_jobs() || s_.ida) return Skip(Phase::kPlanIda);
      return Emit(step, RunQueue(Stage::kCampaign, "", true), Phase::kPlanIda);
    case Phase::kPlanIda: {
      if (chain && !s_.ida) return Skip(Phase::kFragility);
      Step plan = Of(Step::Kind::kPlanJobs, Stage::kIda);
      plan.round = ++ida_round_;
      return Emit(step, plan, Phase::kRunIda);
    }
    case Phase::kRunIda:
      if (ida_added_ == 0) return Skip(Phase::kFinalIda);
      return Emit(step, RunQueue(Stage::kIda, "ida " + std::to_string(ida_round_), false),
                  Phase::kPlanIda, true);
    case Phase::kFinalIda:
      return Emit(step, RunQueue(Stage::kIda, "", true), chain ? Phase::kFragility : Phase::kDone);
    case Phase::kFragility:
      if (chain && !s_.fragility) return Skip(Phase::kDone);
      return Emit(step, Of(Step::Kind::kCompute, Stage::kFragility), Phase::kDone);
    default: {
      Step done;
      done.stopped = stopped_;
      return Emit(step, done, Phase::kDone);
    }
  }
}

}  // namespace vida::stages
