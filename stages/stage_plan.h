// StagePlan: which stage runs next, as a pure state machine over what is stored (the shape of
// scheduler/job_book.h). It never reads the store, a clock or the queue: each Next() takes what
// the store holds after the step before it (StoredState) and returns the next step, which the
// caller (stages/pipeline.h, or a test) carries out: plan a stage's jobs, run the queue, compute
// a stage from the stored results, or stop.
//
// The chain (Scope::kChain, `vida run` and `vida scheduler`; DESIGN.md, data flow 4):
//  1. the campaign's jobs through the queue; that run is the last (the workers are dismissed)
//     when no later stage adds jobs;
//  2. the simulations that check the surrogate and the fronts, in one run of the queue: the
//     validation designs (stages.validation) and the grid of the simulated fronts
//     (stages.pareto.source: simulations | both), when either added jobs;
//  3. the surrogate, then its validation against those simulations;
//  4. rounds of refinement (surrogate.refine): each adds design points (campaign jobs), runs them
//     and fits the surrogate and its validation again, until a round adds none;
//  5. the surrogate's fronts (stages.pareto with the surrogate), then the simulated fronts;
//  6. the IDA (stages.ida): rounds, each planning the jobs not stored yet (a fixed grid: all in
//     round 1; hunt-and-fill: one more run per record) and running them, until a round plans
//     none; then the last run of the queue (or, without an IDA, that run after step 5 when steps
//     2-4 added jobs);
//  7. the fragility (stages.fragility).
// A run of the queue that ends with jobs unfinished (a stop was asked for) ends the plan: the
// stages after it wait for the next run, which resumes (every step is idempotent over the store:
// planning inserts only the jobs not stored yet, computing rewrites the stage's tables).
//
// The stage commands (`vida surrogate | pareto | ida | fragility`) re-run one stage on a stored
// campaign: Scope::kSurrogate (the surrogate, and its validation against the results stored),
// kPareto (the surrogate's fronts when the config has a surrogate, the simulated fronts when it
// asks for them), kIda (its rounds through the queue, and the last run even after a stop) and
// kFragility.
//
// Not thread-safe: one caller drives it.
#pragma once

#include <string>

#include "config/campaign_config.h"

namespace vida::stages {

// The stages of the chain (stages/*.h).
enum class Stage {
  kCampaign,     // the campaign's own jobs (the queue only)
  kSurrogate,    // RunSurrogate
  kValidation,   // PlanValidation, RunValidation
  kRefinement,   // PlanRefinement (its design points are campaign jobs)
  kPareto,       // RunPareto: the surrogate's fronts
  kDirectFront,  // PlanDirectFront, RunDirectFront: the simulated fronts
  kIda,          // PlanIda
  kFragility,    // RunFragility
};
// The stage's name in log lines and errors: its key under `stages:` ("pareto" for the simulated
// fronts, "refinement" for surrogate.refine, "campaign" for the campaign's jobs).
const char* Name(Stage s);

struct Step {
  enum class Kind {
    kPlanJobs,  // insert the stage's next jobs (those not stored yet)
    kRunQueue,  // run the queue until every stored job is done or failed (or a stop)
    kCompute,   // compute the stage from the stored results, rewriting its tables
    kDone,      // nothing more runs
  };
  Kind kind = Kind::kDone;
  Stage stage = Stage::kCampaign;  // kRunQueue: the stage whose jobs run (the last run: kCampaign)
  int round = 0;                   // kPlanJobs of kIda: the round of this run (from 1)
  // kRunQueue: the progress line this run begins ("campaign", "validation", "refine 2",
  // "ida 1"); empty: the last run, which only finishes what is left and dismisses the workers.
  std::string progress;
  bool final = false;    // kRunQueue: the last run (the workers are told the campaign is over)
  bool stopped = false;  // kDone: a run of the queue ended with jobs unfinished
};

// What the store holds after the step before, as far as the plan decides by it. The caller
// fills the fields of that step's kind; the others are not read.
struct StoredState {
  long unfinished = 0;  // after kRunQueue: jobs neither done nor failed (pending or leased)
  long added = 0;       // after kPlanJobs: the jobs it stored (kRefinement: the design points)
  long round = 0;       // after kPlanJobs of kRefinement: the round it stored
};

enum class Scope { kChain, kSurrogate, kPareto, kIda, kFragility };

class StagePlan {
 public:
  explicit StagePlan(const config::StagesSpec& stages, Scope scope = Scope::kChain);

  // The next step, given what is stored after the one before (the first call: anything). After
  // kDone, kDone again.
  Step Next(const StoredState& stored);

  Scope scope() const { return scope_; }
  // Whether a stage after the campaign adds jobs (then the campaign's run is not the last).
  bool more_jobs() const;

 private:
  // Where the plan stands: the phase whose step comes next (if it applies).
  enum class Phase {
    kCampaign,
    kPlanValidation,
    kPlanDirect,
    kRunChecks,
    kFit,
    kValidate,
    kRefine,
    kRunRefine,
    kPareto,
    kDirect,
    kFinishQueue,
    kPlanIda,
    kRunIda,
    kFinalIda,
    kFragility,
    kDone,
  };
  // Takes in what the last step stored; true when it was a run of the queue that stopped with
  // jobs unfinished, and not one of the last runs (whose stop changes nothing after them).
  bool Absorb(const StoredState& stored);
  // Sets *step to phase_'s step and phase_ to the phase after it; false when phase_ does not
  // apply (phase_ is then the phase to try next). LaterStepAt: the phases from kPareto on.
  bool StepAt(Step* step);
  bool LaterStepAt(Step* step);
  bool Emit(Step* out, Step step, Phase next, bool check_stop = false);
  bool Skip(Phase next);
  static Phase FirstPhase(Scope scope);

  config::StagesSpec s_;
  Scope scope_;
  Phase phase_;
  Step last_;                // the step returned last (kind kDone before the first)
  bool check_stop_ = false;  // last_ is a run of the queue whose stop ends the plan
  bool stopped_ = false;     // a run of the queue stopped with jobs unfinished
  long checks_added_ = 0;    // jobs planned by kPlanValidation and kPlanDirect
  bool validation_added_ = false;
  long refine_added_ = 0, round_ = 0;  // the last refinement round: points added, its number
  long ida_added_ = 0;
  int ida_round_ = 0;  // IDA rounds planned in this run
};

}  // namespace vida::stages
