#include "store/store.h"

#include <gtest/gtest.h>

namespace vida::store {
namespace {

std::unique_ptr<Store> Fresh() {
  auto s = Store::Open(":memory:");
  EXPECT_TRUE(s) << s.error();
  CampaignRow c;
  c.name = "t";
  c.config_path = "t.yaml";
  c.config_text = "x";
  c.config_hash = c.model_hash = "h";
  c.model_json = c.integrator_json = "{}";
  c.engine_version = "v";
  c.t1_s = c.period_s = 0.23;
  EXPECT_TRUE((*s)->CreateCampaign(c));
  RecordRow r;
  r.hash = "rec";
  r.name = "r.AT2";
  r.dt_s = 0.01;
  r.npts = 3;
  EXPECT_TRUE((*s)->PutRecord(r, {1.0, 2.0, 3.0}));
  std::vector<JobRow> jobs;
  for (int i = 0; i < 5; ++i) {
    JobRow j;
    j.id = "job" + std::to_string(i);
    j.design_point = i % 2;
    j.record_hash = "rec";
    j.gap_m = 0.04 + 0.02 * (i % 2);
    j.cor = 0.5;
    j.sa_g = 1.3;
    jobs.push_back(j);
  }
  EXPECT_EQ(*(*s)->InsertJobs(jobs), 5);
  EXPECT_EQ(*(*s)->InsertJobs(jobs), 0);  // same ids: nothing new
  EXPECT_TRUE((*s)->Flush());
  return std::move(s).value();
}

ResultRow Result(const std::string& job, long n_imp, double o1) {
  ResultRow r;
  r.job_seq = std::stol(job.substr(3)) + 1;  // jobN was inserted N-th
  r.job_id = job;
  r.n_imp = n_imp;
  r.o1 = o1;
  r.worker = "w";
  r.attempts = 1;
  return r;
}

TEST(Store, ResultsAreStoredExactlyOnceAndDuplicatesCounted) {
  auto s = Fresh();
  ASSERT_TRUE(s->Lease(1, "w", 1e12, 1));
  EXPECT_TRUE(*s->Complete(Result("job0", 10, 0.5)));
  EXPECT_FALSE(*s->Complete(Result("job0", 99, 0.9)));  // late duplicate: ignored, counted
  ASSERT_TRUE(s->Flush());
  auto c = s->Counts();
  ASSERT_TRUE(c);
  EXPECT_EQ(c->done, 1);
  EXPECT_EQ(c->pending, 4);
  EXPECT_EQ(c->duplicates, 1);
  auto rows = s->Query("SELECT n_imp, o1 FROM results_view WHERE job_id = 'job0'");
  ASSERT_TRUE(rows);
  EXPECT_EQ((*rows)[0][0], "10");
  EXPECT_TRUE(*s->IntegrityOk());
}

TEST(Store, LeasesResetOnRestartWithoutChargingTheAttempt) {
  auto s = Fresh();
  ASSERT_TRUE(s->Lease(2, "w", 1e12, 2));
  ASSERT_TRUE(s->Flush());
  EXPECT_EQ(*s->ResetLeases(), 1);
  auto rows = s->Query("SELECT status, attempts FROM jobs WHERE id = 'job1'");
  EXPECT_EQ((*rows)[0][0], "pending");
  EXPECT_EQ((*rows)[0][1], "1");
}

TEST(Store, PendingWindowFailuresAndMeans) {
  auto s = Fresh();
  auto first = s->PendingJobs(0, 3);
  ASSERT_TRUE(first);
  ASSERT_EQ(first->size(), 3u);
  auto rest = s->PendingJobs(first->back().seq, 10);
  EXPECT_EQ(*s->JobSeq("job4"), 5);
  EXPECT_EQ(*s->JobSeq("nope"), -1);
  ASSERT_EQ(rest->size(), 2u);
  ASSERT_TRUE(s->Fail(5, 3, "worker lost (attempt 3 of 3)"));
  for (int i = 0; i < 4; ++i) ASSERT_TRUE(s->Complete(Result("job" + std::to_string(i), i, 0.1 * i)));
  ASSERT_TRUE(s->Flush());
  auto f = s->Query("SELECT job_id, attempts, error FROM failures");
  ASSERT_EQ(f->size(), 1u);
  EXPECT_EQ((*f)[0][2], "worker lost (attempt 3 of 3)");
  auto m = s->Query("SELECT design_point, records, mean_n_imp FROM design_means ORDER BY design_point");
  ASSERT_EQ(m->size(), 2u);
  EXPECT_EQ((*m)[0][1], "2");             // jobs 0 and 2
  EXPECT_EQ(std::stod((*m)[0][2]), 1.0);  // (0 + 2) / 2
  double dt = 0;
  std::vector<double> samples;
  std::string name;
  ASSERT_TRUE(*s->RecordSamples("rec", &dt, &samples, &name));
  EXPECT_EQ(samples, (std::vector<double>{1, 2, 3}));
  EXPECT_FALSE(*s->RecordSamples("nope", &dt, &samples, &name));
}

TEST(Store, HarmonicJobsKeepTheirExcitationAndSamplesOnce) {
  auto s = Fresh();
  JobRow j;
  j.id = "harm0";
  j.kind = "harmonic";
  j.point_kind = "bifurcation";
  j.gap_m = 0.02;
  j.cor = 0.6;
  j.harmonic = HarmonicJob{1.0, 4.25, 128, 30, 3};
  ASSERT_EQ(*s->InsertJobs({j}), 1);
  ASSERT_EQ(*s->InsertJobs({j}), 0);
  ASSERT_TRUE(s->Flush());
  auto pending = s->PendingJobs(5, 10);  // after the five seismic jobs
  ASSERT_TRUE(pending);
  ASSERT_EQ(pending->size(), 1u);
  const JobRow& got = pending->front();
  ASSERT_TRUE(got.harmonic.has_value());
  EXPECT_EQ(got.harmonic->frequency_hz, 4.25);
  EXPECT_EQ(got.harmonic->samples_per_period, 128);
  EXPECT_EQ(got.harmonic->kept_periods, 3);
  auto seismic = s->PendingJobs(0, 1);
  ASSERT_FALSE(seismic->front().harmonic.has_value());

  ResultRow r;
  r.job_seq = got.seq;
  r.job_id = got.id;
  r.worker = "w";
  r.attempts = 1;
  r.harmonic = HarmonicOutcome{1, 12, {0.01, 0.1, 0.011, 0.12, 0.012, 0.13}};
  EXPECT_TRUE(*s->Complete(r));
  EXPECT_FALSE(*s->Complete(r));  // a duplicate adds no samples
  ASSERT_TRUE(s->Flush());
  auto rows = s->Query("SELECT frequency, k, disp, vel, orbit_period, n_imp_kept FROM bifurcation ORDER BY k");
  ASSERT_TRUE(rows);
  ASSERT_EQ(rows->size(), 3u);
  EXPECT_EQ((*rows)[2][1], "2");
  EXPECT_DOUBLE_EQ(std::stod((*rows)[2][2]), 0.012);
  EXPECT_EQ((*rows)[0][4], "1");
  EXPECT_EQ((*rows)[0][5], "12");
}

TEST(Store, RefusesForeignDatabases) {
  const std::string p = ::testing::TempDir() + "/foreign.db";
  std::remove(p.c_str());
  {
    auto s = Store::Open(p);
    ASSERT_TRUE(s);
    ASSERT_TRUE((*s)->Query("DROP TABLE campaign"));
    ASSERT_TRUE((*s)->Query("CREATE TABLE other (x)"));
  }
  auto again = Store::Open(p);
  ASSERT_FALSE(again);
  EXPECT_NE(again.error().find("not a vida campaign"), std::string::npos);
}

}  // namespace
}  // namespace vida::store
