// The job runner a worker is given by default (worker/job_runner.h): test jobs only when allowed,
// a result's cpu_s measured with the injected clock, time limits, and a simulation that is a
// function of its job (the basis of verification: two runs agree bit for bit).
#include "worker/job_runner.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <string>

#include "config/campaign_config.h"
#include "proto/model_json.h"

namespace vida::worker {
namespace {

// A clock that moves on by `step` at every reading (the wall time a job takes, to the runner).
class TickingClock final : public Clock {
 public:
  explicit TickingClock(double step) : step_(step) {}
  double Monotonic() const override { return t_ += step_; }
  double Wall() const override { return 1.7e9 + t_; }

 private:
  double step_;
  mutable double t_ = 0;
};

class JobRunnerTest : public ::testing::Test {
 protected:
  static std::shared_ptr<const JobRunner> Runner(JobRunner::Options o) {
    auto spec = config::LoadCampaign(std::string(VIDA_SOURCE_DIR) + "/configs/demo.yaml");
    EXPECT_TRUE(spec) << spec.error();
    auto r = JobRunner::Make(proto::ModelToJson(spec->model),
                             proto::IntegratorToJson(config::SimulationOptionsFor(
                                 spec->integrator, /*gap=*/1, /*cor=*/0)),
                             o);
    EXPECT_TRUE(r) << r.error();
    return *r;
  }
  static proto::Job Bench(double work_s) {
    proto::Job j;
    j.id = "b";
    j.kind = "benchmark";
    j.work_s = work_s;
    return j;
  }
  static proto::Job Sim(double scale) {
    proto::Job j;
    j.id = "s";
    j.record = "r";
    j.gap = 0.04;
    j.cor = 0.5;
    j.scale = scale;
    return j;
  }
  // 4 s of a 2 Hz sine of 3 m/s^2, every 5 ms.
  static motion::Record Sine() { return motion::Harmonic(3.0, 2.0, 4.0, 0.005); }
};

TEST_F(JobRunnerTest, BenchmarkJobsRunOnlyWhereTheCommandLineAllowsThem) {
  const JobOutcome refused = Runner({})->Run(Bench(0), nullptr, 600);
  ASSERT_FALSE(refused.result);
  EXPECT_FALSE(refused.retryable);
  EXPECT_NE(refused.message.find("--allow-test-jobs"), std::string::npos) << refused.message;
  const JobOutcome ran = Runner({/*allow_test_jobs=*/true})->Run(Bench(0), nullptr, 600);
  ASSERT_TRUE(ran.result) << ran.message;
  EXPECT_EQ(ran.result->job, "b");
  EXPECT_EQ(ran.result->n_imp, 0);
}

TEST_F(JobRunnerTest, CpuSecondsAreTheInjectedClocksReadings) {
  const TickingClock clock(0.25);
  const auto runner = Runner({/*allow_test_jobs=*/true, /*referee=*/false, &clock});
  const JobOutcome bench = runner->Run(Bench(0), nullptr, 600);
  ASSERT_TRUE(bench.result);
  EXPECT_EQ(bench.result->cpu_s, 0.25);  // one step between its two readings
  const motion::Record r = Sine();
  // The engine reads the same clock (its start, its deadline every kDeadlineStride steps, its
  // end) between the runner's two readings: a whole number of steps, at least three.
  const JobOutcome sim = runner->Run(Sim(1), &r, 600);
  ASSERT_TRUE(sim.result) << sim.message;
  EXPECT_EQ(std::fmod(sim.result->cpu_s, 0.25), 0.0) << sim.result->cpu_s;
  EXPECT_GE(sim.result->cpu_s, 0.75);
}

TEST_F(JobRunnerTest, BenchmarkWorkBeyondTheTimeLimitFailsPermanently) {
  const JobOutcome out = Runner({/*allow_test_jobs=*/true})->Run(Bench(2), nullptr, 0.001);
  ASSERT_FALSE(out.result);
  EXPECT_FALSE(out.retryable);
  EXPECT_EQ(out.message, "time limit of 0.001 s exceeded (benchmark work of 2 s)");
}

TEST_F(JobRunnerTest, TheRefereeDoesNotSleepABenchmarksWork) {
  const auto start = std::chrono::steady_clock::now();
  const JobOutcome out =
      Runner({/*allow_test_jobs=*/true, /*referee=*/true})->Run(Bench(120), nullptr, 600);
  ASSERT_TRUE(out.result) << out.message;
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 60);
}

TEST_F(JobRunnerTest, ASimulationIsAFunctionOfItsJobAndRecord) {
  const auto runner = Runner({});
  const motion::Record r = Sine();
  const JobOutcome a = runner->Run(Sim(1), &r, 600), b = runner->Run(Sim(1), &r, 600);
  ASSERT_TRUE(a.result && b.result) << a.message << b.message;
  EXPECT_GT(a.result->e_in, 0);
  dynamics::ForEachOutput(
      [&](const auto& f) { EXPECT_EQ((*a.result).*f.member, (*b.result).*f.member) << f.name; });
  // No ground motion: no energy in, no impact.
  const JobOutcome still = runner->Run(Sim(0), &r, 600);
  ASSERT_TRUE(still.result) << still.message;
  EXPECT_EQ(still.result->e_in, 0);
  EXPECT_EQ(still.result->n_imp, 0);
  const JobOutcome none = runner->Run(Sim(1), nullptr, 600);
  ASSERT_FALSE(none.result);
  EXPECT_EQ(none.message, "no record for a simulation job");
}

}  // namespace
}  // namespace vida::worker
