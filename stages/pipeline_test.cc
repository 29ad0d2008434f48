// The chain carried out (stages/pipeline.h) on a campaign database in memory, through a fake queue
// that runs every pending job at once by storing a made-up result: the log lines and the runs of
// the queue in order, a failed stage named in the error, a stop and the run that resumes it, and
// the stage commands.
#include "stages/pipeline.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "engine/design/design.h"
#include "stages/testing/stage_fixture.h"
#include "store/stage_tables.h"

namespace vida::stages {
namespace {

// Smooth in every factor, records 10 % apart (the validation test's).
testing::Outcome Smooth(const store::JobRow& j) {
  const double n =
      std::exp(2 + 1.2 * j.sa_g - 15 * j.gap_m + j.cor) * (j.record_hash == "ha" ? 1.0 : 1.1);
  return {0.01 + 0.02 * j.cor * (1 - j.cor) + 0.003 * j.sa_g, std::lround(n)};
}

// Runs every pending job by storing its Smooth result, except the run `stop_at` (from 0), which
// stops at once as a signal would; its progress is the store's counts.
class FakeQueue : public JobQueue {
 public:
  explicit FakeQueue(store::Store& st) : st_(st) {}
  Status Run(bool final) override {
    runs.push_back(final);
    if (static_cast<int>(runs.size()) - 1 == stop_at) return Status::Ok();
    for (const store::JobRow& j : testing::PendingOf(st_, "campaign"))
      testing::StoreResult(st_, j, Smooth);
    for (const char* stage : {"validation", "direct", "ida"})
      for (const store::JobRow& j : testing::PendingOf(st_, stage))
        testing::StoreResult(st_, j, Smooth);
    return st_.Flush();
  }
  scheduler::Progress progress() const override {
    auto c = st_.Counts();
    EXPECT_TRUE(c) << c.error();
    scheduler::Progress p;
    p.total = c->total;
    p.done = c->done;
    p.failed = c->failed;
    return p;
  }
  std::vector<bool> runs;  // the `final` of each run
  int stop_at = -1;

 private:
  store::Store& st_;
};

// The face-centred CCD over the demo's box as pending campaign jobs under both records.
std::unique_ptr<store::Store> PendingCampaign() {
  auto st = testing::StageCampaign();
  std::vector<store::JobRow> jobs;
  const auto points = design::CentralComposite({0.04, 0.08}, {0.01, 0.99}, {0.6, 3.4},
                                               design::CcdVariant::kFaceCentred, 0, 1);
  for (size_t p = 0; p < points.size(); ++p)
    for (const char* rec : {"ha", "hb"}) {
      store::JobRow j;
      j.id = "campaign-" + std::to_string(p) + rec;
      j.stage = "campaign";
      j.design_point = static_cast<long>(p);
      j.point_kind = "factorial";
      j.record_hash = rec;
      j.gap_m = points[p].gap;
      j.cor = points[p].cor;
      j.sa_g = points[p].sa;
      jobs.push_back(j);
    }
  EXPECT_EQ(*st->InsertJobs(jobs), static_cast<long>(jobs.size()));
  EXPECT_TRUE(st->Flush());
  return st;
}

config::StagesSpec Chain() {
  config::StagesSpec s;
  s.surrogate = s.validation = s.pareto = s.ida = s.fragility = true;
  s.starts = 3;
  s.validation_points = 6;
  s.grid = 11;
  s.front_source = config::StagesSpec::FrontSource::kBoth;
  s.direct_grid = {2, 2, 2};
  s.pick = 2;
  s.ida_sa = {0.5, 1.0, 2.0};
  s.edp = "n_imp";
  s.window = 1;
  s.thresholds = {20, 40, 80};
  s.method = "moments";
  s.bootstrap = 10;
  return s;
}

// What a run of the stages said: the log lines (those of a stage's own report cut to their
// head), the progress lines begun (with the done count each began from) and the ends.
struct Said {
  std::vector<std::string> log, begun;
  std::vector<long> begun_done;
  int ends = 0;
  PipelineHooks Hooks() {
    PipelineHooks h;
    h.log = [this](const std::string& l) {
      for (const char* head : {"validation, ", "simulated front, "})
        if (l.rfind(head, 0) == 0) return log.push_back(head + std::string("..."));
      log.push_back(l);
    };
    h.begin = [this](const std::string& name, const scheduler::Progress& at) {
      begun.push_back(name);
      begun_done.push_back(at.done);
    };
    h.end = [this] { ++ends; };
    return h;
  }
};

using Lines = std::vector<std::string>;

TEST(Pipeline, TheChainRunsEachStageThroughTheQueueInOrder) {
  auto st = PendingCampaign();
  FakeQueue q(*st);
  Said said;
  const Status r = RunChain(*st, Chain(), q, said.Hooks());
  ASSERT_TRUE(r) << r.error();
  EXPECT_EQ(said.log, (Lines{"validation: 12 new job(s)",                    // 6 points x 2
                             "pareto: 16 new job(s) on the simulated grid",  // 2 x 2 x 2 x 2
                             "surrogate done", "validation, ...", "validation, ...", "pareto done",
                             "simulated front, ...",  // global, then each of the 2 Sa levels
                             "simulated front, ...", "simulated front, ...",
                             "ida round 1: 12 new job(s)",  // 2 designs x 2 records x 3 levels
                             "fragility done"}));
  EXPECT_EQ(q.runs, (std::vector<bool>{false, false, false, true}));
  EXPECT_EQ(said.begun, (Lines{"campaign", "validation", "ida 1"}));
  EXPECT_EQ(said.ends, 4);
  EXPECT_EQ(store::DesignChoices(*st)->size(), 2u);
  EXPECT_EQ(store::FragilityFits(*st)->size(), 2u * 3u);
  EXPECT_TRUE(testing::PendingOf(*st, "ida").empty());
}

TEST(Pipeline, AFailedStageIsNamedInTheErrorAndNothingRunsAfterIt) {
  auto st = PendingCampaign();
  FakeQueue q(*st);
  Said said;
  config::StagesSpec s = Chain();
  s.validation = false;
  s.front_source = config::StagesSpec::FrontSource::kSurrogate;
  s.ida_records = {"nope"};
  const Status r = RunChain(*st, s, q, said.Hooks());
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error(),
            "ida: ida: none of the records named in stages.ida.records is in the campaign");
  EXPECT_EQ(said.log, (Lines{"surrogate done", "pareto done"}));
  EXPECT_EQ(q.runs, (std::vector<bool>{false}));  // the workers are not dismissed
  EXPECT_TRUE(store::FragilityFits(*st)->empty());
}

TEST(Pipeline, AStopLeavesTheStagesToTheNextRunWhichResumesFromTheStore) {
  auto st = PendingCampaign();
  Said stopped;
  FakeQueue q(*st);
  q.stop_at = 0;
  ASSERT_TRUE(RunChain(*st, Chain(), q, stopped.Hooks()));
  EXPECT_TRUE(stopped.log.empty());
  EXPECT_FALSE(*store::SurrogateModel(*st, "o1"));
  // Half the campaign's results arrive before the next run: its progress line starts from them.
  const std::vector<store::JobRow> pending = testing::PendingOf(*st, "campaign");
  for (size_t i = 0; i < pending.size() / 2; ++i) testing::StoreResult(*st, pending[i], Smooth);
  ASSERT_TRUE(st->Flush());
  Said resumed;
  FakeQueue again(*st);
  const Status r = RunChain(*st, Chain(), again, resumed.Hooks());
  ASSERT_TRUE(r) << r.error();
  EXPECT_EQ(resumed.begun_done.front(), static_cast<long>(pending.size() / 2));
  EXPECT_EQ(resumed.log.back(), "fragility done");
  EXPECT_EQ(again.runs.back(), true);
}

TEST(Pipeline, TheStageCommandsReportWithoutSayingDone) {
  auto st = PendingCampaign();
  FakeQueue q(*st);
  Said chain;
  ASSERT_TRUE(RunChain(*st, Chain(), q, chain.Hooks()));
  Said surrogate;
  StagePlan fit(Chain(), Scope::kSurrogate);
  EXPECT_FALSE(RunPlan(fit, *st, Chain(), nullptr, surrogate.Hooks()));
  EXPECT_EQ(surrogate.log, (Lines{"validation, ...", "validation, ..."}));
  // A stage that cannot run gives its own error, unprefixed, and the step it failed at.
  auto bare = testing::StageCampaign();
  StagePlan fragility(Chain(), Scope::kFragility);
  const auto failed = RunPlan(fragility, *bare, Chain(), nullptr, PipelineHooks{});
  ASSERT_TRUE(failed);
  EXPECT_EQ(failed->step.kind, Step::Kind::kCompute);
  EXPECT_EQ(failed->step.stage, Stage::kFragility);
  EXPECT_EQ(failed->error.message, "fragility: no IDA designs: run the ida stage first");
}

}  // namespace
}  // namespace vida::stages
