#include "store/store.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <type_traits>

#include "engine/common/clock.h"
#include "scheduler/campaign.h"
#include "store/lock.h"
#include "store/reads.h"
#include "tests/raw_sql.h"
#include "tests/test_rows.h"

namespace vida::store {
namespace {

std::unique_ptr<Store> Fresh(const std::string& path = ":memory:") {
  auto s = Store::Open(path);
  EXPECT_TRUE(s) << s.error();
  EXPECT_TRUE((*s)->CreateCampaign(testing::SmallCampaignRow()));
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

// Each output lands in its own column (engine/dynamics/result_schema.h), and the job's fields
// in theirs: a value of its own per column shows a column bound to the wrong value.
TEST(Store, CompleteStoresEveryOutputInItsColumn) {
  const std::string path = ::testing::TempDir() + "/every-output.db";
  std::remove(path.c_str());
  auto s = Fresh(path);
  ResultRow r = Result("job2", 0, 0);
  r.cpu_s = 0.75;
  r.worker = "w7";
  int i = 0;
  dynamics::ForEachOutput([&](const auto& f) {
    using T = typename std::decay_t<decltype(f)>::Type;
    r.*f.member = std::is_integral_v<T> ? T(100 + i) : T(0.5 + 0.25 * i);  // exact in text
    ++i;
  });
  ASSERT_TRUE(*s->Complete(r));
  ASSERT_TRUE(s->Flush());
  dynamics::ForEachOutput([&](const auto& f) {
    std::string error;
    auto got = testing::RawRows(path,
                                std::string("SELECT ") + f.column + ", typeof(" + f.column +
                                    ") FROM results WHERE job_id = 'job2'",
                                &error);
    ASSERT_EQ(error, "");
    ASSERT_EQ(got.size(), 1u);
    EXPECT_EQ(std::stod(got[0][0]), static_cast<double>(r.*f.member)) << f.column;
    using T = typename std::decay_t<decltype(f)>::Type;
    EXPECT_EQ(got[0][1], std::is_integral_v<T> ? "integer" : "real") << f.column;
  });
  std::string error;
  auto rest = testing::RawRows(
      path, "SELECT job_seq, cpu_s, worker FROM results WHERE job_id = 'job2'", &error);
  ASSERT_EQ(error, "");
  ASSERT_EQ(rest.size(), 1u);
  EXPECT_EQ(rest[0], (std::vector<std::string>{"3", "0.75", "w7"}));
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
  auto rows = StageResults(*s, "campaign");
  ASSERT_TRUE(rows);
  ASSERT_EQ(rows->size(), 1u);
  EXPECT_EQ((*rows)[0].n_imp, 10);
  EXPECT_TRUE(*s->IntegrityOk());
}

// Batched completions (one RESULTS message): a duplicate of a stored result and a second row
// for a job inside the batch are counted once each and never overwrite, the jobs' attempts
// and worker come from the stored rows, and the runs of consecutive jobs are split where the
// attempts or the worker change (and found in any order).
TEST(Store, CompleteBatchCountsEveryDuplicateAndNeverOverwrites) {
  const std::string path = ::testing::TempDir() + "/complete-batch.db";
  std::remove(path.c_str());
  auto s = Fresh(path);  // job0..job4, seq 1..5
  ASSERT_TRUE(*s->Complete(Result("job0", 10, 0.5)));
  ResultRow dup_stored = Result("job0", 99, 0.9);  // a result for job0 is stored already
  dup_stored.worker = "late";
  ResultRow job1 = Result("job1", 1, 0.1);
  ResultRow dup_batch = Result("job1", 77, 0.7);  // job1 again, later in the same batch
  dup_batch.worker = "late";
  dup_batch.attempts = 3;
  ResultRow job3 = Result("job3", 3, 0.3);  // before job2: the runs are found in seq order
  ResultRow job2 = Result("job2", 2, 0.2);
  ResultRow job4 = Result("job4", 4, 0.4);
  job4.attempts = 2;  // consecutive with job3, but another attempt: its own run
  auto stored = s->CompleteBatch({job1, dup_stored, dup_batch, job3, job2, job4});
  ASSERT_TRUE(stored) << stored.error();
  EXPECT_EQ(*stored, (std::vector<bool>{true, false, false, true, true, true}));
  ASSERT_TRUE(s->Flush());
  auto c = s->Counts();
  ASSERT_TRUE(c);
  EXPECT_EQ(c->done, 5);
  EXPECT_EQ(c->pending, 0);
  EXPECT_EQ(c->duplicates, 2);
  std::string error;
  auto results = testing::RawRows(
      path, "SELECT job_id, n_imp, o1, worker FROM results ORDER BY job_seq", &error);
  ASSERT_EQ(error, "");
  EXPECT_EQ(results, (std::vector<std::vector<std::string>>{{"job0", "10", "0.5", "w"},
                                                            {"job1", "1", "0.1", "w"},
                                                            {"job2", "2", "0.2", "w"},
                                                            {"job3", "3", "0.3", "w"},
                                                            {"job4", "4", "0.4", "w"}}));
  auto jobs = testing::RawRows(
      path, "SELECT id, status, attempts, worker, lease_deadline IS NULL FROM jobs ORDER BY seq",
      &error);
  ASSERT_EQ(error, "");
  EXPECT_EQ(jobs, (std::vector<std::vector<std::string>>{{"job0", "done", "1", "w", "1"},
                                                         {"job1", "done", "1", "w", "1"},
                                                         {"job2", "done", "1", "w", "1"},
                                                         {"job3", "done", "1", "w", "1"},
                                                         {"job4", "done", "2", "w", "1"}}));
  // A batch of duplicates only changes nothing but the count.
  auto again = s->CompleteBatch({dup_batch, dup_stored});
  ASSERT_TRUE(again);
  EXPECT_EQ(*again, (std::vector<bool>{false, false}));
  ASSERT_TRUE(s->Flush());
  EXPECT_EQ(s->Counts()->duplicates, 4);
  EXPECT_EQ(
      testing::RawRows(path, "SELECT n_imp, worker FROM results WHERE job_id = 'job1'", &error),
      (std::vector<std::vector<std::string>>{{"1", "w"}}));
  EXPECT_TRUE(*s->IntegrityOk());
}

// A batch stores what one Complete() per row stores, harmonic results (their orbit and
// stroboscopic samples) included, and a duplicate harmonic result in the batch adds no samples.
TEST(Store, CompleteBatchStoresWhatCompleteStoresOneByOne) {
  auto rows = [] {
    std::vector<ResultRow> v;
    for (int i = 0; i < 5; ++i) {
      ResultRow r = Result("job" + std::to_string(i), 10 + i, 0.1 * i);
      r.worker = i < 3 ? "w1" : "w2";
      r.cpu_s = 0.25 * i;
      if (i == 1) r.harmonic = HarmonicOutcome{2, 7, {0.01, 0.1, 0.02, 0.2}};
      v.push_back(r);
    }
    v.push_back(v[1]);  // the harmonic one again
    return v;
  }();
  const std::string one = ::testing::TempDir() + "/complete-one.db";
  const std::string batch = ::testing::TempDir() + "/complete-batch-equal.db";
  std::remove(one.c_str());
  std::remove(batch.c_str());
  auto a = Fresh(one);
  auto b = Fresh(batch);
  std::vector<bool> by_one;
  for (const ResultRow& r : rows) by_one.push_back(*a->Complete(r));
  auto by_batch = b->CompleteBatch(rows);
  ASSERT_TRUE(by_batch);
  EXPECT_EQ(*by_batch, by_one);
  EXPECT_EQ(by_one, (std::vector<bool>{true, true, true, true, true, false}));
  ASSERT_TRUE(a->Flush());
  ASSERT_TRUE(b->Flush());
  for (const char* sql :
       {"SELECT * FROM results ORDER BY job_seq",
        "SELECT seq, id, status, attempts, worker, lease_deadline, error FROM jobs ORDER BY seq",
        "SELECT * FROM harmonic_results ORDER BY job_seq",
        "SELECT * FROM poincare ORDER BY job_seq, k", "SELECT duplicates FROM campaign"}) {
    std::string ea, eb;
    auto ra = testing::RawRows(one, sql, &ea);
    auto rb = testing::RawRows(batch, sql, &eb);
    ASSERT_EQ(ea, "");
    ASSERT_EQ(eb, "");
    if (std::string(sql).find("results ORDER") != std::string::npos)
      for (auto* t : {&ra, &rb})
        for (auto& row : *t) row.pop_back();  // received_at: when each was stored
    EXPECT_EQ(ra, rb) << sql;
    EXPECT_FALSE(ra.empty()) << sql;
  }
  std::string error;
  EXPECT_EQ(testing::RawRows(batch, "SELECT count(*) FROM poincare", &error),
            (std::vector<std::vector<std::string>>{{"2"}}));
}

// Batched leases: one statement leases a run of consecutive jobs, never a done one; the counts
// (read without scanning the jobs) agree with the rows, status by status.
TEST(Store, LeaseRangeAndCountsByStatus) {
  auto s = Fresh();  // job0..job4, seq 1..5
  ASSERT_TRUE(s->Lease(1, "w", 1e12, 1));
  EXPECT_TRUE(*s->Complete(Result("job0", 10, 0.5)));
  ASSERT_TRUE(s->LeaseRange(1, 4, "w2", 1e12, 1));  // job0 is done: left so
  ASSERT_TRUE(s->Fail(4, 1, "broken"));
  ASSERT_TRUE(s->Flush());
  auto c = s->Counts();
  ASSERT_TRUE(c);
  EXPECT_EQ(c->total, 5);
  EXPECT_EQ(c->done, 1);
  EXPECT_EQ(c->leased, 2);   // job1, job2
  EXPECT_EQ(c->failed, 1);   // job3
  EXPECT_EQ(c->pending, 1);  // job4
  auto pending = s->PendingJobs(0, 10);
  ASSERT_TRUE(pending);
  ASSERT_EQ(pending->size(), 1u);
  EXPECT_EQ((*pending)[0].id, "job4");
}

TEST(Store, LeasesResetOnRestartWithoutChargingTheAttempt) {
  auto s = Fresh();
  ASSERT_TRUE(s->Lease(2, "w", 1e12, 2));
  ASSERT_TRUE(s->Flush());
  EXPECT_EQ(*s->ResetLeases(), 1);
  auto rows = s->PendingJobs(1, 1);
  ASSERT_TRUE(rows);
  ASSERT_EQ(rows->size(), 1u);
  EXPECT_EQ((*rows)[0].id, "job1");  // pending again
  EXPECT_EQ((*rows)[0].attempts, 1);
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
  for (int i = 0; i < 4; ++i)
    ASSERT_TRUE(s->Complete(Result("job" + std::to_string(i), i, 0.1 * i)));
  ASSERT_TRUE(s->Flush());
  auto f = Failures(*s, 10);
  ASSERT_EQ(f->size(), 1u);
  EXPECT_EQ((*f)[0].error, "worker lost (attempt 3 of 3)");
  auto m = DesignMeans(*s, "campaign");
  ASSERT_EQ(m->size(), 2u);
  EXPECT_EQ((*m)[0].records, 2);       // jobs 0 and 2
  EXPECT_EQ((*m)[0].mean_n_imp, 1.0);  // (0 + 2) / 2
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
  auto rows = BifurcationSamples(*s);
  ASSERT_TRUE(rows);
  ASSERT_EQ(rows->size(), 3u);
  EXPECT_EQ((*rows)[2].k, 2);
  EXPECT_EQ((*rows)[2].disp_m, 0.012);
  EXPECT_EQ((*rows)[0].orbit_period, 1);
  EXPECT_EQ((*rows)[0].n_imp_kept, 12);
}

TEST(Store, RefusesForeignDatabases) {
  const std::string p = ::testing::TempDir() + "/foreign.db";
  std::remove(p.c_str());
  ASSERT_TRUE(Store::Open(p));
  ASSERT_EQ(testing::RawSql(p, "DROP TABLE campaign; CREATE TABLE other (x)"), "");
  auto again = Store::Open(p);
  ASSERT_FALSE(again);
  EXPECT_NE(again.error().find("not a vida campaign"), std::string::npos);
}

// A fresh folder under the test's temporary directory.
std::string Folder(const std::string& name) {
  const std::string d = ::testing::TempDir() + "/" + name;
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

// A campaign database on disk, closed (its WAL checkpointed and removed by SQLite).
std::string OnDisk(const std::string& folder) {
  const std::string p = folder + "/c.db";
  auto s = Store::Open(p);
  EXPECT_TRUE(s) << s.error();
  CampaignRow c;
  c.name = "disk";
  c.model_json = c.integrator_json = "{}";
  EXPECT_TRUE((*s)->CreateCampaign(c));
  EXPECT_TRUE((*s)->Flush());
  return p;
}

TEST(Store, ReadsWhereTheWalIndexCannotBeCreated) {
  const std::string p = OnDisk(Folder("ro"));
  ASSERT_FALSE(std::filesystem::exists(p + "-wal"));
  // A symbolic link where SQLite wants to create c.db-shm: it opens it with O_NOFOLLOW, so it
  // can neither open nor create it, as on a read-only folder; that holds for root too (a chmod
  // of the folder would not).
  std::filesystem::create_symlink("/nonexistent/vida-test-shm", p + "-shm");
  auto s = Store::OpenReadOnly(p);
  ASSERT_TRUE(s) << s.error();
  auto c = (*s)->Campaign();
  ASSERT_TRUE(c && *c);
  EXPECT_EQ((*c)->name, "disk");
}

TEST(Store, RefusesToReadAroundAWalItCannotIndex) {
  const std::string a = Folder("wal-a"), b = Folder("wal-b");
  auto s = Store::Open(a + "/c.db");
  ASSERT_TRUE(s);
  CampaignRow c;
  c.name = "in the wal";
  c.model_json = c.integrator_json = "{}";
  ASSERT_TRUE((*s)->CreateCampaign(c));
  ASSERT_TRUE((*s)->Flush());  // committed to c.db-wal, not yet checkpointed
  for (const char* f : {"/c.db", "/c.db-wal"}) std::filesystem::copy_file(a + f, b + f);
  std::filesystem::create_symlink("/nonexistent/vida-test-shm", b + "/c.db-shm");
  // Immutable would read c.db alone and miss the campaign in c.db-wal: an error that says so.
  auto r = Store::OpenReadOnly(b + "/c.db");
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().find("c.db-wal holds results not yet in"), std::string::npos) << r.error();
}

TEST(Store, FlushFailsOnceTheFileIsDeletedOrMoved) {
  for (const bool move : {false, true}) {
    const std::string p = Folder(move ? "moved" : "deleted") + "/c.db";
    auto s = Store::Open(p);
    ASSERT_TRUE(s);
    CampaignRow c;
    c.model_json = c.integrator_json = "{}";
    ASSERT_TRUE((*s)->CreateCampaign(c));
    ASSERT_TRUE((*s)->Flush());
    if (move)
      std::filesystem::rename(p, p + ".elsewhere");
    else
      std::filesystem::remove(p);
    ASSERT_TRUE((*s)->UpsertWorker("w", "h", 1, 1, "connected"));
    auto f = (*s)->Flush();
    ASSERT_FALSE(f);
    EXPECT_NE(f.error().find("the database file " + p +
                             " was moved or deleted while the campaign ran; results since"),
              std::string::npos)
        << f.error();
  }
}

TEST(Store, OpenSaysWhetherTheFileOrTheSystemIsAtFault) {
  const std::string d = Folder("faults");
  OpenFailure kind = OpenFailure::kSystem;
  {
    std::FILE* f = std::fopen((d + "/text.db").c_str(), "w");
    std::fputs("this is not a database, but it is long enough to have a header of sorts........\n",
               f);
    std::fclose(f);
  }
  EXPECT_FALSE(Store::Open(d + "/text.db", &kind));
  EXPECT_EQ(kind, OpenFailure::kBadInput);
  kind = OpenFailure::kSystem;
  EXPECT_FALSE(Store::Open(d + "/no/such/folder/c.db", &kind));
  EXPECT_EQ(kind, OpenFailure::kBadInput);
  // A folder SQLite cannot create files in (a directory in the database's place): the system's.
  std::filesystem::create_directory(d + "/dir.db");
  kind = OpenFailure::kBadInput;
  EXPECT_FALSE(Store::Open(d + "/dir.db", &kind));
  EXPECT_EQ(kind, OpenFailure::kSystem);
}

TEST(Store, ArchiveKeepsEveryResultUnderTheNextFreeName) {
  const std::string d = Folder("archive");
  const std::string p = OnDisk(d);
  {
    auto s = Store::Open(p);
    ASSERT_TRUE(s);
    ASSERT_TRUE((*s)->UpsertWorker("w7", "h", 7, 1, "connected"));
    ASSERT_TRUE((*s)->Flush());
    std::FILE* f = std::fopen((d + "/c.1.db").c_str(), "w");  // taken: the next free is c.2.db
    std::fclose(f);
    auto moved = Store::Archive(p);  // while this connection still has it open
    ASSERT_TRUE(moved) << moved.error();
    EXPECT_EQ(*moved, d + "/c.2.db");
  }
  EXPECT_FALSE(std::filesystem::exists(p));
  EXPECT_FALSE(std::filesystem::exists(p + "-wal"));
  auto kept = Store::OpenReadOnly(d + "/c.2.db");
  ASSERT_TRUE(kept) << kept.error();
  auto workers = Workers(**kept);
  ASSERT_TRUE(workers) << workers.error();
  ASSERT_EQ(workers->size(), 1u);
  EXPECT_EQ((*workers)[0].id, "w7");
  EXPECT_EQ((*(*kept)->Campaign())->name, "disk");
}

TEST(DatabaseLock, OneHolderNamedToTheNextAndReleasedWithIt) {
  const std::string p = Folder("lock") + "/c.db";
  auto first = DatabaseLock::Acquire(p, "vida scheduler");
  ASSERT_TRUE(first) << first.error();
  OpenFailure kind = OpenFailure::kSystem;
  auto second = DatabaseLock::Acquire(p, "vida run", &kind);  // another open file: flock refuses it
  ASSERT_FALSE(second);
  EXPECT_EQ(kind, OpenFailure::kBadInput);
  EXPECT_NE(second.error().find(p + " is in use by vida scheduler pid " + std::to_string(getpid()) +
                                " (started 20"),
            std::string::npos)
      << second.error();
  first = Error{"released"};
  EXPECT_TRUE(DatabaseLock::Acquire(p, "vida run"));
  EXPECT_TRUE(DatabaseLock::Acquire(":memory:", "vida run"));
}

// The holder's note is stamped with the wall time of the clock it is given (1.7e9 s is
// 2023-11-14 22:13:20 UTC), so that the refusal a second writer meets can be checked in full.
TEST(DatabaseLock, TheHoldersNoteCarriesItsClocksTime) {
  const std::string p = Folder("lock-clock") + "/c.db";
  const FakeClock clock(1000.0, 1.7e9);
  auto first = DatabaseLock::Acquire(p, "vida scheduler", nullptr, clock);
  ASSERT_TRUE(first) << first.error();
  std::ifstream note(p + ".lock");
  std::string line;
  std::getline(note, line);
  const std::string holder =
      "vida scheduler pid " + std::to_string(getpid()) + " (started 2023-11-14 22:13:20 UTC)";
  EXPECT_EQ(line, holder);
  auto second = DatabaseLock::Acquire(p, "vida run");
  ASSERT_FALSE(second);
  EXPECT_NE(second.error().find(p + " is in use by " + holder + ";"), std::string::npos)
      << second.error();
}

// The lock is on the database file, not its name: a hard link meets it, and so does the
// original after DB.lock has been moved away (the refusal then names no holder).
TEST(DatabaseLock, FollowsTheFileThroughAHardLinkAndAMovedLockFile) {
  const std::string d = Folder("lock-link");
  std::fclose(std::fopen((d + "/a.db").c_str(), "w"));
  auto first = DatabaseLock::Acquire(d + "/a.db", "vida scheduler");
  ASSERT_TRUE(first) << first.error();
  ASSERT_EQ(link((d + "/a.db").c_str(), (d + "/hard.db").c_str()), 0) << std::strerror(errno);
  OpenFailure kind = OpenFailure::kSystem;
  auto hard = DatabaseLock::Acquire(d + "/hard.db", "vida run", &kind);
  ASSERT_FALSE(hard);
  EXPECT_EQ(kind, OpenFailure::kBadInput);
  EXPECT_NE(hard.error().find(d + "/hard.db is in use by another vida process"), std::string::npos)
      << hard.error();
  std::filesystem::rename(d + "/a.db.lock", d + "/moved");
  auto again = DatabaseLock::Acquire(d + "/a.db", "vida run");
  ASSERT_FALSE(again);
  EXPECT_NE(again.error().find("is in use by another vida process"), std::string::npos)
      << again.error();
  first = Error{"released"};
  EXPECT_TRUE(DatabaseLock::Acquire(d + "/hard.db", "vida run"));
}

// The identity of a small prepared campaign, as the scheduler computes it.
scheduler::PreparedCampaign Prepared() {
  scheduler::PreparedCampaign c;
  c.spec.path = "paper.yaml";
  c.row.engine_version = scheduler::kEngineVersion;
  c.row.period_s = 0.23;
  c.model_json = {{"bumper", {{"node", 5}, {"v_min", 1e-4}, {"count_speed", 1e-3}}}};
  c.integrator_json = {
      {"integrator", "exact"}, {"impact_law", "mass_impulse"}, {"newmark_dt", 1e-5}};
  c.row.model_json = c.model_json.dump();
  c.row.integrator_json = c.integrator_json.dump();
  scheduler::LoadedRecord r;
  r.row.hash = "aaaaaaaaaaaaaaaa";
  r.row.name = "a.AT2";
  r.row.sa_period_g = 0.5;
  r.record.dt = 0.01;
  r.record.accel = {0.0, 1.0, 0.0};
  c.records.push_back(r);
  return c;
}

TEST(CampaignIdentity, NamesEachInputThatDiffersAndIgnoresTheRest) {
  const auto base = Prepared();
  EXPECT_TRUE(scheduler::IdentityDifferences(scheduler::Identity(base), scheduler::Identity(base),
                                             "paper.db", "paper.yaml")
                  .empty());
  auto renamed = base;  // a name, stages, execution, the design's extent: not in it
  renamed.row.name = "other";
  renamed.records[0].row.name = "renamed.AT2";
  renamed.spec.execution.heartbeat_s = 7;
  renamed.spec.stages.surrogate = true;
  renamed.points.resize(40);
  EXPECT_TRUE(scheduler::IdentityDifferences(scheduler::Identity(base),
                                             scheduler::Identity(renamed), "paper.db", "paper.yaml")
                  .empty());
  auto other = base;
  other.integrator_json["impact_law"] = "nodal_velocity";
  other.model_json["bumper"]["v_min"] = 2e-4;
  other.model_json["bumper"]["count_speed"] = 3e-3;  // n_imp counts differently: another campaign
  other.row.period_s = 0.5;
  other.records[0].row.hash = "bbbbbbbbbbbbbbbb";
  other.records[0].row.name = "b.AT2";
  const auto d = scheduler::IdentityDifferences(
      scheduler::Identity(base), scheduler::Identity(other), "paper.db", "paper.yaml");
  ASSERT_EQ(d.size(), 5u);
  EXPECT_EQ(d[0], "integrator.impact_law: mass_impulse in paper.db, nodal_velocity in paper.yaml");
  EXPECT_EQ(d[1], "intensity.period_s: 0.23 in paper.db, 0.5 in paper.yaml");
  EXPECT_EQ(d[2], "model.bumper.count_speed: 0.001 in paper.db, 0.003 in paper.yaml");
  EXPECT_EQ(d[3], "model.bumper.v_min: 0.0001 in paper.db, 0.0002 in paper.yaml");
  EXPECT_EQ(d[4],
            "records (by content): 1 only in paper.db (a.AT2 aaaaaaaa), 1 only in paper.yaml "
            "(b.AT2 bbbbbbbb)");
}

TEST(CampaignIdentity, InstallRefusesAStoreOfAnotherIdentityAndGrowsItsOwn) {
  auto s = Store::Open(":memory:");
  ASSERT_TRUE(s);
  auto base = Prepared();
  base.points = {{0.04, 0.5, 1.0, "grid"}};
  auto first = scheduler::Install(**s, base);
  ASSERT_TRUE(first) << first.error();
  EXPECT_EQ(*first, 1);
  auto stored = scheduler::StoredIdentity(**s);
  ASSERT_TRUE(stored);
  EXPECT_EQ(*stored, scheduler::Identity(base));  // what is stored is what was prepared
  auto grown = base;
  grown.points.push_back({0.06, 0.5, 1.0, "grid"});
  auto added = scheduler::Install(**s, grown);
  ASSERT_TRUE(added) << added.error();
  EXPECT_EQ(*added, 1);  // the first point's job is the same job
  auto other = grown;
  other.integrator_json["impact_law"] = "nodal_velocity";
  other.row.integrator_json = other.integrator_json.dump();
  auto refused = scheduler::Install(**s, other);
  ASSERT_FALSE(refused);
  EXPECT_NE(refused.error().find(
                "integrator.impact_law: mass_impulse in :memory:, nodal_velocity in paper.yaml"),
            std::string::npos)
      << refused.error();
  EXPECT_EQ((*s)->Counts()->total, 2);
  // Belt and braces: the integrator is in every job id, so the two laws never share a job.
  std::vector<std::string> a, b;
  scheduler::ForEachJobChunk(grown, 10, [&](std::vector<JobRow>& j) {
    for (auto& x : j) a.push_back(x.id);
  });
  scheduler::ForEachJobChunk(other, 10, [&](std::vector<JobRow>& j) {
    for (auto& x : j) b.push_back(x.id);
  });
  ASSERT_EQ(a.size(), 2u);
  EXPECT_NE(a[0], b[0]);
  EXPECT_NE(a[1], b[1]);
}

}  // namespace
}  // namespace vida::store

namespace vida::store {
namespace {

TEST(Store, PageCacheIsSetAndRestoredInKiB) {
  auto s = Store::Open(":memory:");
  ASSERT_TRUE(s) << s.error();
  auto initial = (*s)->CacheKiB();
  ASSERT_TRUE(initial) << initial.error();
  EXPECT_EQ(*initial, 2000);  // SQLite's default, -2000
  ASSERT_TRUE((*s)->SetCacheKiB(128 * 1024));
  EXPECT_EQ(*(*s)->CacheKiB(), 128 * 1024);
  ASSERT_TRUE((*s)->SetCacheKiB(*initial));
  EXPECT_EQ(*(*s)->CacheKiB(), 2000);
}

}  // namespace
}  // namespace vida::store
