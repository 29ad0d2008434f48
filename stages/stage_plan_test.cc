// The stage plan's decisions without a database, a queue or workers: a StagePlan driven by a fake
// store (what each planning step stores, which run of the queue a stop interrupts), its steps
// read back as text.
#include "stages/stage_plan.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <deque>
#include <map>
#include <string>
#include <vector>

namespace vida::stages {
namespace {

using Kind = Step::Kind;

// What a fake campaign database holds, as far as the plan asks.
struct FakeStore {
  std::map<Stage, std::deque<long>> adds;  // what each kPlanJobs of a stage stores, in order
  int stop_at_run = -1;                    // the run of the queue (from 0) a stop interrupts
  long pending = 60;                       // jobs stored and not finished (the campaign's)
  long refine_round = 0;                   // the last refinement round stored
  int runs = 0;

  StoredState After(const Step& step) {
    StoredState out;
    if (step.kind == Kind::kPlanJobs) {
      std::deque<long>& q = adds[step.stage];
      out.added = q.empty() ? 0 : q.front();
      if (!q.empty()) q.pop_front();
      pending += out.added;
      if (step.stage == Stage::kRefinement) out.round = ++refine_round;  // a row per round
    } else if (step.kind == Kind::kRunQueue) {
      if (runs++ == stop_at_run) {
        out.unfinished = pending;
      } else {
        pending = 0;
      }
    }
    return out;
  }
};

std::string Text(Stage s) {
  // Name() says "pareto" for both fronts; the test tells them apart.
  return s == Stage::kDirectFront ? "direct" : Name(s);
}

std::string Text(const Step& s) {
  switch (s.kind) {
    case Kind::kPlanJobs:
      return "plan " + Text(s.stage) +
             (s.stage == Stage::kIda ? " " + std::to_string(s.round) : "");
    case Kind::kRunQueue:
      return "run " + (s.progress.empty() ? std::string("-") : s.progress) +
             (s.final ? " final" : "");
    case Kind::kCompute:
      return "compute " + Text(s.stage);
    case Kind::kDone:
      return s.stopped ? "done (stopped)" : "done";
  }
  return "?";
}

// The plan's steps until kDone (at most 100), as text.
std::vector<std::string> Trace(const config::StagesSpec& s, FakeStore store,
                               Scope scope = Scope::kChain) {
  StagePlan plan(s, scope);
  std::vector<std::string> out;
  StoredState stored;
  for (int i = 0; i < 100; ++i) {
    const Step step = plan.Next(stored);
    out.push_back(Text(step));
    if (step.kind == Kind::kDone) break;
    stored = store.After(step);
  }
  return out;
}

// configs/demo.yaml's stages: surrogate, pareto, a fixed IDA grid, fragility.
config::StagesSpec Demo() {
  config::StagesSpec s;
  s.surrogate = s.pareto = s.ida = s.fragility = true;
  s.ida_sa = {0.5, 1.0};
  return s;
}

using Steps = std::vector<std::string>;

TEST(StagePlan, TheDemoChainRunsTheIdaThroughTheQueueThenTheFragility) {
  FakeStore st;
  st.adds[Stage::kIda] = {144};
  EXPECT_EQ(Trace(Demo(), st),
            (Steps{"run campaign", "compute surrogate", "compute pareto", "plan ida 1", "run ida 1",
                   "plan ida 2", "run - final", "compute fragility", "done"}));
}

TEST(StagePlan, WithoutStagesTheCampaignsRunIsTheLast) {
  EXPECT_EQ(Trace(config::StagesSpec{}, FakeStore{}), (Steps{"run campaign final", "done"}));
}

TEST(StagePlan, StagesThatAddNoJobsComputeAfterTheLastRun) {
  config::StagesSpec s;
  s.surrogate = s.pareto = true;
  EXPECT_EQ(Trace(s, FakeStore{}),
            (Steps{"run campaign final", "compute surrogate", "compute pareto", "done"}));
}

TEST(StagePlan, TheChecksRunInOneRunOfTheQueueBeforeTheSurrogate) {
  config::StagesSpec s;
  s.surrogate = s.validation = s.pareto = true;
  s.front_source = config::StagesSpec::FrontSource::kBoth;
  FakeStore st;
  st.adds[Stage::kValidation] = {24};
  st.adds[Stage::kDirectFront] = {72};
  EXPECT_EQ(Trace(s, st), (Steps{"run campaign", "plan validation", "plan direct", "run validation",
                                 "compute surrogate", "compute validation", "compute pareto",
                                 "compute direct", "run - final", "done"}));
}

TEST(StagePlan, ARerunWithTheChecksStoredRunsTheQueueOnlyToEndIt) {
  config::StagesSpec s;
  s.surrogate = s.validation = s.pareto = true;
  s.front_source = config::StagesSpec::FrontSource::kBoth;
  EXPECT_EQ(
      Trace(s, FakeStore{}),
      (Steps{"run campaign", "plan validation", "plan direct", "compute surrogate",
             "compute validation", "compute pareto", "compute direct", "run - final", "done"}));
}

TEST(StagePlan, TheSimulatedFrontsAloneNameTheirRunPareto) {
  config::StagesSpec s;  // configs like stages: {pareto: {source: simulations}, ida: ...}
  s.pareto = s.ida = true;
  s.front_source = config::StagesSpec::FrontSource::kSimulations;
  FakeStore st;
  st.adds[Stage::kDirectFront] = {16};
  st.adds[Stage::kIda] = {12};
  EXPECT_EQ(Trace(s, st), (Steps{"run campaign", "plan direct", "run pareto", "compute direct",
                                 "plan ida 1", "run ida 1", "plan ida 2", "run - final", "done"}));
}

TEST(StagePlan, RefinementRoundsRunAndRefitUntilOneAddsNoPoint) {
  config::StagesSpec s;
  s.surrogate = s.refine = s.validation = true;
  FakeStore st;
  st.adds[Stage::kValidation] = {24};
  st.adds[Stage::kRefinement] = {4, 4, 0};
  EXPECT_EQ(Trace(s, st),
            (Steps{"run campaign", "plan validation", "run validation", "compute surrogate",
                   "compute validation", "plan refinement", "run refine 1", "compute surrogate",
                   "compute validation", "plan refinement", "run refine 2", "compute surrogate",
                   "compute validation", "plan refinement", "run - final", "done"}));
}

TEST(StagePlan, RefinementRoundsAreNumberedAsStored) {
  config::StagesSpec s;
  s.surrogate = s.refine = true;
  FakeStore st;
  st.refine_round = 3;  // a database refined in an earlier run
  st.adds[Stage::kRefinement] = {8, 0};
  EXPECT_EQ(Trace(s, st),
            (Steps{"run campaign", "compute surrogate", "plan refinement", "run refine 4",
                   "compute surrogate", "plan refinement", "run - final", "done"}));
}

TEST(StagePlan, HuntAndFillRoundsUntilOnePlansNone) {
  config::StagesSpec s = Demo();
  s.ida_sa.clear();
  s.hunt_fill = true;
  FakeStore st;
  st.adds[Stage::kIda] = {8, 8, 8, 0};
  EXPECT_EQ(Trace(s, st),
            (Steps{"run campaign", "compute surrogate", "compute pareto", "plan ida 1", "run ida 1",
                   "plan ida 2", "run ida 2", "plan ida 3", "run ida 3", "plan ida 4",
                   "run - final", "compute fragility", "done"}));
}

TEST(StagePlan, AStopInTheCampaignLeavesEveryStageToTheNextRun) {
  FakeStore st;
  st.stop_at_run = 0;
  EXPECT_EQ(Trace(Demo(), st), (Steps{"run campaign", "done (stopped)"}));
  // The same when the campaign's run is the last one.
  EXPECT_EQ(Trace(config::StagesSpec{}, st), (Steps{"run campaign final", "done (stopped)"}));
}

TEST(StagePlan, AStopInARoundEndsTheChainWithoutItsLastRun) {
  FakeStore st;
  st.adds[Stage::kIda] = {144};
  st.stop_at_run = 1;
  EXPECT_EQ(Trace(Demo(), st), (Steps{"run campaign", "compute surrogate", "compute pareto",
                                      "plan ida 1", "run ida 1", "done (stopped)"}));
  config::StagesSpec s;
  s.surrogate = s.refine = true;
  FakeStore r;
  r.adds[Stage::kRefinement] = {8};
  r.stop_at_run = 1;
  EXPECT_EQ(Trace(s, r), (Steps{"run campaign", "compute surrogate", "plan refinement",
                                "run refine 1", "done (stopped)"}));
}

TEST(StagePlan, AStopInTheChecksRunLeavesTheSurrogateToTheNextRun) {
  config::StagesSpec s;
  s.surrogate = s.validation = true;
  FakeStore st;
  st.adds[Stage::kValidation] = {24};
  st.stop_at_run = 1;
  EXPECT_EQ(Trace(s, st),
            (Steps{"run campaign", "plan validation", "run validation", "done (stopped)"}));
}

TEST(StagePlan, TheIdaCommandRunsItsRoundsAndEndsTheQueuesRunEvenAfterAStop) {
  FakeStore st;
  st.adds[Stage::kIda] = {8, 8, 0};
  EXPECT_EQ(Trace(Demo(), st, Scope::kIda),
            (Steps{"plan ida 1", "run ida 1", "plan ida 2", "run ida 2", "plan ida 3",
                   "run - final", "done"}));
  FakeStore stopped;
  stopped.adds[Stage::kIda] = {8, 8, 0};
  stopped.stop_at_run = 0;
  EXPECT_EQ(Trace(Demo(), stopped, Scope::kIda),
            (Steps{"plan ida 1", "run ida 1", "run - final", "done (stopped)"}));
}

TEST(StagePlan, TheStageCommandsComputeFromWhatIsStored) {
  config::StagesSpec s;
  s.surrogate = s.validation = s.pareto = true;
  s.front_source = config::StagesSpec::FrontSource::kBoth;
  EXPECT_EQ(Trace(s, FakeStore{}, Scope::kSurrogate),
            (Steps{"compute surrogate", "compute validation", "done"}));
  EXPECT_EQ(Trace(s, FakeStore{}, Scope::kPareto),
            (Steps{"compute pareto", "compute direct", "done"}));
  EXPECT_EQ(Trace(Demo(), FakeStore{}, Scope::kFragility), (Steps{"compute fragility", "done"}));
  // `vida surrogate` fits whatever the config says; `vida pareto` computes the surrogate's fronts
  // whenever there is a surrogate, and only the simulated ones without it.
  EXPECT_EQ(Trace(config::StagesSpec{}, FakeStore{}, Scope::kSurrogate),
            (Steps{"compute surrogate", "done"}));
  config::StagesSpec fit;
  fit.surrogate = true;
  EXPECT_EQ(Trace(fit, FakeStore{}, Scope::kPareto), (Steps{"compute pareto", "done"}));
  config::StagesSpec sims;
  sims.pareto = true;
  sims.front_source = config::StagesSpec::FrontSource::kSimulations;
  EXPECT_EQ(Trace(sims, FakeStore{}, Scope::kPareto), (Steps{"compute direct", "done"}));
  EXPECT_EQ(Trace(config::StagesSpec{}, FakeStore{}, Scope::kPareto), (Steps{"done"}));
}

TEST(StagePlan, DoneStaysDone) {
  StagePlan plan(config::StagesSpec{}, Scope::kFragility);
  EXPECT_EQ(plan.Next({}).kind, Kind::kCompute);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(plan.Next({}).kind, Kind::kDone);
}

// Over every combination of the stages a config can ask for, with and without jobs added and a
// stop in any run: the plan ends; the queue's last run (and only it) is final, and no stage plans
// jobs after it; a stop ends the chain right after the run it interrupted; without a stop every
// configured stage computes.
TEST(StagePlan, EveryCombinationEndsWithOneFinalRunAndComputesWhatItAsksFor) {
  using Source = config::StagesSpec::FrontSource;
  int plans = 0;
  for (int bits = 0; bits < 128; ++bits) {
    config::StagesSpec s;
    s.surrogate = bits & 1;
    s.refine = s.surrogate && (bits & 2);
    s.validation = s.surrogate && (bits & 4);
    s.pareto = bits & 8;
    s.front_source =
        (bits & 16) ? (s.surrogate ? Source::kBoth : Source::kSimulations) : Source::kSurrogate;
    if (s.pareto && !s.surrogate && s.front_source == Source::kSurrogate) continue;  // refused
    s.ida = s.pareto && (bits & 32);
    s.fragility = s.ida && (bits & 64);
    for (long added : {0L, 5L})
      for (int stop = -1; stop < 4; ++stop) {
        FakeStore st;
        st.stop_at_run = stop;
        for (Stage g : {Stage::kValidation, Stage::kDirectFront, Stage::kRefinement, Stage::kIda})
          st.adds[g] = {added, added, 0};
        const Steps t = Trace(s, st);
        SCOPED_TRACE("bits " + std::to_string(bits) + ", added " + std::to_string(added) +
                     ", stop at run " + std::to_string(stop));
        ASSERT_LT(t.size(), 100u);
        ASSERT_TRUE(t.back() == "done" || t.back() == "done (stopped)");
        const bool stopped = t.back() == "done (stopped)";
        long finals = 0, last_run = -1, final_at = -1;
        for (size_t i = 0; i < t.size(); ++i) {
          if (t[i].rfind("run ", 0) == 0) last_run = static_cast<long>(i);
          if (t[i].size() > 6 && t[i].substr(t[i].size() - 6) == " final")
            ++finals, final_at = static_cast<long>(i);
          if (final_at >= 0) EXPECT_NE(t[i].rfind("plan ", 0), 0u) << t[i];
        }
        if (!stopped) {
          EXPECT_EQ(finals, 1);
          EXPECT_EQ(final_at, last_run);
        } else {
          EXPECT_EQ(last_run, static_cast<long>(t.size()) - 2);
        }
        auto computes = [&t](const std::string& what) {
          return std::find(t.begin(), t.end(), "compute " + what) != t.end();
        };
        if (!stopped) {
          EXPECT_EQ(computes("surrogate"), s.surrogate);
          EXPECT_EQ(computes("validation"), s.validation);
          EXPECT_EQ(computes("pareto"), s.pareto && s.surrogate);
          EXPECT_EQ(computes("direct"), s.pareto && s.front_source != Source::kSurrogate);
          EXPECT_EQ(computes("fragility"), s.fragility);
        }
        ++plans;
      }
  }
  EXPECT_GT(plans, 300);
}

}  // namespace
}  // namespace vida::stages
