// result_totals (store/result_totals.h) against the results it sums, on the paths where the
// two could part: a database of an older schema version that has the table, a write of the
// pending sums that fails half-way, a transaction that SQLite itself rolled back, and the
// worker_throughput view of a database whose results were edited by hand.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "store/reads.h"
#include "store/store.h"
#include "store/trust.h"
#include "tests/raw_sql.h"

namespace vida::store {
namespace {

using Rows = std::vector<std::vector<std::string>>;

std::string File(const std::string& name) {
  const std::string d = ::testing::TempDir() + "/result_totals_" + name;
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d + "/c.db";
}

Rows Raw(const std::string& p, const std::string& sql) {
  std::string error;
  Rows rows = testing::RawRows(p, sql, &error);
  EXPECT_EQ(error, "") << sql;
  return rows;
}

// The (stage, worker) rows where result_totals and a scan of the results differ, in either
// direction (count, impacts, CPU to 12 digits): none when they agree.
Rows Disagreements(const std::string& p) {
  const std::string scan =
      "SELECT j.stage, r.worker, count(*), sum(r.n_imp), printf('%.12g', sum(r.cpu_s))"
      " FROM results r JOIN jobs j ON j.seq = r.job_seq GROUP BY j.stage, r.worker";
  const std::string kept =
      "SELECT stage, worker, results, n_imp, printf('%.12g', cpu_s) FROM result_totals";
  return Raw(p, "SELECT * FROM (" + scan + " EXCEPT " + kept + ") UNION ALL SELECT * FROM (" +
                    kept + " EXCEPT " + scan + ")");
}

// An empty campaign database, closed.
void MakeCampaign(const std::string& p) {
  auto s = Store::Open(p);
  ASSERT_TRUE(s) << s.error();
  CampaignRow c;
  c.name = "totals";
  c.model_json = c.integrator_json = "{}";
  c.t1_s = c.period_s = 0.23;
  ASSERT_TRUE((*s)->CreateCampaign(c));
  ASSERT_TRUE((*s)->Flush());
}

// Inserts benchmark jobs (no record) `ids` and commits them.
void AddJobs(Store& st, const std::vector<std::string>& ids) {
  std::vector<JobRow> jobs;
  for (const std::string& id : ids) {
    JobRow j;
    j.id = id;
    j.kind = "benchmark";
    j.point_kind = "benchmark";
    jobs.push_back(j);
  }
  ASSERT_EQ(*st.InsertJobs(jobs), static_cast<long>(ids.size()));
  ASSERT_TRUE(st.Flush());
}

ResultRow Result(Store& st, const std::string& id, const std::string& worker, long n_imp) {
  ResultRow r;
  r.job_seq = *st.JobSeq(id);
  r.job_id = id;
  r.n_imp = n_imp;
  r.cpu_s = 0.25 * static_cast<double>(n_imp);
  r.worker = worker;
  r.attempts = 1;
  return r;
}

// What `vida status` reads, in one line.
std::string StatusLine(Store& st) {
  auto c = st.Counts();
  auto t = Totals(st);
  auto d = Demands(st);
  EXPECT_TRUE(c && t && d);
  if (!c || !t || !d) return "error";
  std::string out = "done " + std::to_string(c->done) + " results " + std::to_string(t->results) +
                    " cpu " + std::to_string(t->cpu_s) + " n_imp " + std::to_string(d->n_imp);
  auto w = Workers(st);
  EXPECT_TRUE(w);
  if (w)
    for (const WorkerStatus& x : *w)
      out += " " + x.id + ":" + std::to_string(x.jobs_done) + "/" + std::to_string(x.cpu_s);
  return out;
}

// A campaign with jobs a, b, c done by w1 (a: n_imp 3) and w2 (b: 5, c: 7), closed.
void ThreeResultsOfTwoWorkers(const std::string& p) {
  MakeCampaign(p);
  {
    auto s = Store::Open(p);
    ASSERT_TRUE(s) << s.error();
    AddJobs(**s, {"a", "b", "c"});
    ASSERT_TRUE((*s)->UpsertWorker("w1", "h", 1, 1, "active"));
    ASSERT_TRUE((*s)->UpsertWorker("w2", "h", 2, 1, "active"));
    ASSERT_TRUE(*(*s)->Complete(Result(**s, "a", "w1", 3)));
    ASSERT_TRUE(*(*s)->Complete(Result(**s, "b", "w2", 5)));
    ASSERT_TRUE(*(*s)->Complete(Result(**s, "c", "w2", 7)));
    ASSERT_TRUE((*s)->Flush());
  }
}

// A sum over results of which some have no value (e_gain NaN, stored NULL) is the sum of those
// that have one, as SQL's sum() is: 2.5 + NULL + 1.0 = 3.5 in result_totals as in the scan, when
// the three are summed in one transaction.
TEST(ResultTotals, ASumOverResultsWithAndWithoutAValueIsTheSumOfTheValues) {
  const std::string p = File("partial_sum");
  MakeCampaign(p);
  {
    auto s = Store::Open(p);
    ASSERT_TRUE(s) << s.error();
    AddJobs(**s, {"a", "b", "c"});
    const double gains[] = {2.5, std::nan(""), 1.0};
    const char* ids[] = {"a", "b", "c"};
    for (int i = 0; i < 3; ++i) {
      ResultRow r = Result(**s, ids[i], "w1", 1);
      r.e_gain = gains[i];
      ASSERT_TRUE(*(*s)->Complete(r));
    }
    ASSERT_TRUE((*s)->Flush());
  }
  EXPECT_EQ(Raw(p, "SELECT printf('%.6f', sum(e_gain_j)) FROM results"), Rows{{"3.500000"}});
  EXPECT_EQ(Raw(p, "SELECT printf('%.6f', e_gain_j) FROM result_totals"), Rows{{"3.500000"}});
}

// A database of schema version 3 may have result_totals (main between 556ed1a and f5fe14f
// made it at version 3) and then have had results written by a vida of version 3 that does not
// keep it: such a table is behind its results. Here: w2's results were stored by that vida.
TEST(ResultTotals, ATableInADatabaseOfAnOlderVersionIsNotTrusted) {
  const std::string p = File("older_version");
  ThreeResultsOfTwoWorkers(p);
  ASSERT_EQ(testing::RawSql(p,
                            "UPDATE meta SET value = '3' WHERE key = 'schema_version';"
                            " DELETE FROM result_totals WHERE worker = 'w2'"),
            "");
  const std::string truth = "done 3 results 3 cpu 3.750000 n_imp 15 w1:1/0.750000 w2:2/3.000000";
  {
    auto reader = Store::OpenReadOnly(p);
    ASSERT_TRUE(reader) << reader.error();
    EXPECT_FALSE(*(*reader)->ResultTotalsCurrent());
    EXPECT_EQ(StatusLine(**reader), truth);
  }
  {
    auto writer = Store::Open(p);  // migrates to the current version: the table summed anew
    ASSERT_TRUE(writer) << writer.error();
    EXPECT_TRUE(*(*writer)->ResultTotalsCurrent());
    EXPECT_EQ(StatusLine(**writer), truth);
  }
  EXPECT_EQ(Disagreements(p), Rows{});
  EXPECT_EQ(Raw(p, "SELECT value FROM meta WHERE key = 'schema_version'"),
            Rows{{std::to_string(kSchemaVersion)}});
}

// A write of the pending sums outside Flush (a read on the writer's connection) that fails
// after some (stage, worker) rows were written: those rows are not added again by the Flush
// that commits. The failure: a trigger that refuses w2's row until w2 is a known worker.
TEST(ResultTotals, APendingWriteThatFailsHalfWayIsNotAddedTwice) {
  const std::string p = File("half_way");
  MakeCampaign(p);
  ASSERT_EQ(testing::RawSql(p,
                            "CREATE TRIGGER refuse_w2 BEFORE INSERT ON result_totals"
                            " WHEN new.worker = 'w2' AND NOT EXISTS"
                            " (SELECT 1 FROM workers WHERE id = 'w2')"
                            " BEGIN SELECT RAISE(ABORT, 'injected'); END"),
            "");
  {
    auto s = Store::Open(p);
    ASSERT_TRUE(s) << s.error();
    AddJobs(**s, {"a", "b"});
    ASSERT_TRUE(*(*s)->Complete(Result(**s, "a", "w1", 3)));
    ASSERT_TRUE(*(*s)->Complete(Result(**s, "b", "w2", 5)));
    auto current = (*s)->ResultTotalsCurrent();  // writes w1's row, then fails on w2's
    ASSERT_FALSE(current);
    EXPECT_NE(current.error().find("injected"), std::string::npos) << current.error();
    // The transaction in which a write failed is not committed (w1's row with it) ...
    auto f = (*s)->Flush();
    ASSERT_FALSE(f);
    EXPECT_NE(f.error().find("a write of this transaction failed"), std::string::npos) << f.error();
    // ... and the results stored again, now that w2's row can be written, count once each.
    ASSERT_TRUE((*s)->UpsertWorker("w2", "h", 2, 1, "active"));
    ASSERT_TRUE(*(*s)->Complete(Result(**s, "a", "w1", 3)));
    ASSERT_TRUE(*(*s)->Complete(Result(**s, "b", "w2", 5)));
    f = (*s)->Flush();
    ASSERT_TRUE(f) << f.error();
  }
  EXPECT_EQ(Raw(p, "SELECT worker, results FROM result_totals ORDER BY worker"),
            (Rows{{"w1", "1"}, {"w2", "1"}}));
  EXPECT_EQ(Disagreements(p), Rows{});
}

// A write that fails half-way through storing a result (its row inserted, its job not marked
// done): the transaction is rolled back, by Flush or by the destructor, never committed with
// a result whose job is not done and whose sums are not kept.
TEST(ResultTotals, ATransactionWithAFailedWriteIsRolledBack) {
  const std::string p = File("failed_write");
  MakeCampaign(p);
  ASSERT_EQ(testing::RawSql(p,
                            "CREATE TRIGGER refuse_done BEFORE UPDATE ON jobs"
                            " WHEN new.status = 'done' AND old.id = 'b'"
                            " BEGIN SELECT RAISE(ABORT, 'injected'); END"),
            "");
  for (const bool flush : {true, false}) {
    SCOPED_TRACE(flush ? "Flush" : "the destructor");
    {
      auto s = Store::Open(p);
      ASSERT_TRUE(s) << s.error();
      const std::string a = flush ? "a1" : "a2", b = "b";
      AddJobs(**s, flush ? std::vector<std::string>{a, b} : std::vector<std::string>{a});
      ASSERT_TRUE(*(*s)->Complete(Result(**s, a, "w1", 3)));
      auto r = (*s)->Complete(Result(**s, b, "w1", 5));
      ASSERT_FALSE(r);
      EXPECT_NE(r.error().find("injected"), std::string::npos) << r.error();
      if (flush) EXPECT_FALSE((*s)->Flush());
    }
    EXPECT_EQ(Raw(p, "SELECT count(*) FROM results"), Rows{{"0"}});
    EXPECT_EQ(Raw(p, "SELECT count(*) FROM jobs WHERE status = 'done'"), Rows{{"0"}});
    EXPECT_EQ(Disagreements(p), Rows{});
  }
}

// SQLite rolls a whole transaction back on some errors (RAISE(ROLLBACK) here; SQLITE_FULL or
// SQLITE_IOERR can too): its results are gone, and so must be their pending sums, neither
// written by the destructor nor by a later Flush, where they would be committed alone.
TEST(ResultTotals, ATransactionThatSqliteRolledBackLeavesNoTotals) {
  const std::string p = File("rolled_back");
  MakeCampaign(p);
  ASSERT_EQ(testing::RawSql(p,
                            "CREATE TRIGGER boom BEFORE INSERT ON results WHEN new.job_id = 'boom'"
                            " BEGIN SELECT RAISE(ROLLBACK, 'injected'); END"),
            "");
  {
    auto s = Store::Open(p);
    ASSERT_TRUE(s) << s.error();
    AddJobs(**s, {"a", "boom", "c"});
    ASSERT_TRUE(*(*s)->Complete(Result(**s, "a", "w1", 3)));
    ASSERT_FALSE((*s)->Complete(Result(**s, "boom", "w1", 5)));
    // The store goes on in a transaction of its own: c is stored with its sum, a is gone.
    ASSERT_TRUE(*(*s)->Complete(Result(**s, "c", "w1", 7)));
    auto f = (*s)->Flush();
    ASSERT_TRUE(f) << f.error();
  }
  EXPECT_EQ(Raw(p, "SELECT job_id FROM results"), Rows{{"c"}});
  EXPECT_EQ(Disagreements(p), Rows{});
  {
    auto s = Store::Open(p);
    ASSERT_TRUE(s) << s.error();
    AddJobs(**s, {"d"});
    ASSERT_TRUE(*(*s)->Complete(Result(**s, "d", "w1", 11)));
    ASSERT_FALSE((*s)->Complete(Result(**s, "boom", "w1", 5)));
    // The destructor commits what is open: nothing, since SQLite rolled d back.
  }
  EXPECT_EQ(Raw(p, "SELECT job_id FROM results"), Rows{{"c"}});
  EXPECT_EQ(Disagreements(p), Rows{});
}

// worker_throughput (a view anyone can query) after a result was edited by hand: the totals
// are stale until a writer sums them anew, so the view reads the results.
TEST(ResultTotals, WorkerThroughputOfAnEditedDatabaseIsTheResults) {
  const std::string p = File("view_stale");
  ThreeResultsOfTwoWorkers(p);
  const std::string view = "SELECT worker, jobs_done, cpu_s FROM worker_throughput ORDER BY worker";
  EXPECT_EQ(Raw(p, view), (Rows{{"w1", "1", "0.75"}, {"w2", "2", "3.0"}}));
  ASSERT_EQ(testing::RawSql(p,
                            "UPDATE results SET cpu_s = 10 WHERE job_id = 'a';"
                            " DELETE FROM results WHERE job_id = 'c'"),
            "");
  EXPECT_EQ(Raw(p, view), (Rows{{"w1", "1", "10.0"}, {"w2", "1", "1.25"}}));
  { ASSERT_TRUE(Store::Open(p)); }  // a writer sums the totals anew
  EXPECT_EQ(Raw(p, "SELECT count(*) FROM meta WHERE key = 'result_totals_stale'"), Rows{{"0"}});
  EXPECT_EQ(Raw(p, view), (Rows{{"w1", "1", "10.0"}, {"w2", "1", "1.25"}}));
}

// A worker found lying has every stored result withdrawn: its rows gone, their jobs pending and
// handed back, result_totals summed anew in the same transaction -- counting once the results
// stored earlier in that transaction and not yet committed.
TEST(ResultTotals, WithdrawingAWorkersResultsKeepsTheTotalsTrue) {
  const std::string p = File("withdraw");
  ThreeResultsOfTwoWorkers(p);
  {
    auto s = Store::Open(p);
    ASSERT_TRUE(s) << s.error();
    AddJobs(**s, {"d"});
    ASSERT_TRUE(*(*s)->Complete(Result(**s, "d", "w1", 11)));  // pending in the transaction
    auto back = (*s)->WithdrawResults("w2", "result withdrawn: worker w2 failed verification");
    ASSERT_TRUE(back) << back.error();
    ASSERT_EQ(back->size(), 2u);
    EXPECT_EQ((*back)[0].id, "b");
    EXPECT_EQ((*back)[1].id, "c");
    EXPECT_EQ(StatusLine(**s),
              "done 2 results 2 cpu 3.500000 n_imp 14 w1:2/3.500000 w2:0/0.000000");
    ASSERT_TRUE((*s)->Flush());
  }
  EXPECT_EQ(Disagreements(p), Rows{});
  EXPECT_EQ(Raw(p, "SELECT job_id FROM results ORDER BY job_id"), (Rows{{"a"}, {"d"}}));
  EXPECT_EQ(Raw(p, "SELECT id, status, error FROM jobs WHERE status != 'done' ORDER BY id"),
            (Rows{{"b", "pending", "result withdrawn: worker w2 failed verification"},
                  {"c", "pending", "result withdrawn: worker w2 failed verification"}}));
  EXPECT_EQ(Raw(p, "SELECT count(*) FROM meta WHERE key = 'result_totals_stale'"), Rows{{"0"}});
}

// --retry-failed: the failed jobs pending again, attempts and error cleared; the others as they
// were.
TEST(ResultTotals, RetryFailedPutsOnlyTheFailedJobsBack) {
  const std::string p = File("retry_failed");
  ThreeResultsOfTwoWorkers(p);
  {
    auto s = Store::Open(p);
    ASSERT_TRUE(s) << s.error();
    AddJobs(**s, {"e", "f"});
    ASSERT_TRUE((*s)->Fail(*(*s)->JobSeq("e"), 3, "no such record (attempt 3 of 3, on 3 workers)"));
    ASSERT_TRUE((*s)->Flush());
    auto n = (*s)->RetryFailed();
    ASSERT_TRUE(n) << n.error();
    EXPECT_EQ(*n, 1);
    ASSERT_TRUE((*s)->Flush());
  }
  EXPECT_EQ(Raw(p, "SELECT id, status, attempts, coalesce(error, 'NULL') FROM jobs ORDER BY id"),
            (Rows{{"a", "done", "1", "NULL"},
                  {"b", "done", "1", "NULL"},
                  {"c", "done", "1", "NULL"},
                  {"e", "pending", "0", "NULL"},
                  {"f", "pending", "0", "NULL"}}));
}

// A verification compares every output bit for bit and names the first that differs.
TEST(ResultTotals, StoredOutputsAreComparedBitForBit) {
  const std::string p = File("stored_outputs");
  ThreeResultsOfTwoWorkers(p);
  auto s = Store::Open(p);
  ASSERT_TRUE(s) << s.error();
  auto stored = StoredOutputs(**s, *(*s)->JobSeq("b"));
  ASSERT_TRUE(stored) << stored.error();
  ASSERT_TRUE(stored->has_value());
  EXPECT_EQ((*stored)->worker, "w2");
  dynamics::Outputs same = (*stored)->outputs;
  EXPECT_EQ(FirstDifference((*stored)->outputs, same), std::nullopt);
  dynamics::Outputs other = same;
  other.e_tot = std::nextafter(other.e_tot, 1.0);  // one ulp
  EXPECT_EQ(FirstDifference((*stored)->outputs, other), "e_tot_j: 0 != 4.9406564584124654e-324");
  other = same;
  other.n_imp = 6;
  EXPECT_EQ(FirstDifference((*stored)->outputs, other), "n_imp: 5 != 6");
  auto none = StoredOutputs(**s, 999);
  ASSERT_TRUE(none);
  EXPECT_FALSE(none->has_value());
}

// StageCounts (`vida status` per stage) reads result_totals and the indexes instead of the jobs
// table: the same counts, in the same order, as a scan of the jobs, for stages named before and
// after "campaign" (jobs_point's ranges), with jobs pending, leased, done and failed in each,
// the campaign's jobs stored after another stage's, and again with the totals stale (the scan).
TEST(ResultTotals, StageCountsEqualAScanOfTheJobs) {
  const std::string p = File("stage_counts");
  MakeCampaign(p);
  const Rows scan = {{"direct", "4", "1", "1", "1", "1"},
                     {"campaign", "5", "2", "1", "1", "1"},
                     {"ida", "3", "0", "1", "1", "1"},
                     {"validation", "1", "0", "0", "1", "0"}};
  const auto counts = [](Store& st) {
    Rows out;
    auto c = StageCounts(st);
    EXPECT_TRUE(c) << c.error();
    if (c)
      for (const StageCount& x : *c)
        out.push_back({x.stage, std::to_string(x.total), std::to_string(x.pending),
                       std::to_string(x.leased), std::to_string(x.done), std::to_string(x.failed)});
    return out;
  };
  {
    auto s = Store::Open(p);
    ASSERT_TRUE(s) << s.error();
    std::vector<JobRow> jobs;
    for (const auto& [stage, n] : std::vector<std::pair<std::string, int>>{
             {"direct", 4}, {"campaign", 5}, {"ida", 3}, {"validation", 1}})
      for (int i = 0; i < n; ++i) {
        JobRow j;
        j.id = stage + std::to_string(i);
        j.stage = stage;
        j.kind = j.point_kind = "benchmark";
        j.design_point = i;
        jobs.push_back(j);
      }
    ASSERT_EQ(*(*s)->InsertJobs(jobs), 13);
    // In each stage: job 0 done, job 1 leased, job 2 failed, the rest pending (validation: done).
    for (const JobRow& j : jobs) {
      const long seq = *(*s)->JobSeq(j.id);
      if (j.design_point == 0) ASSERT_TRUE(*(*s)->Complete(Result(**s, j.id, "w", 1)));
      if (j.design_point == 1) ASSERT_TRUE((*s)->Lease(seq, "w", 1e12, 1));
      if (j.design_point == 2) ASSERT_TRUE((*s)->Fail(seq, 1, "no"));
    }
    ASSERT_TRUE((*s)->Flush());
    EXPECT_EQ(counts(**s), scan);
  }
  EXPECT_EQ(Raw(p,
                "SELECT stage, count(*), sum(status = 'pending'), sum(status = 'leased'),"
                " sum(status = 'done'), sum(status = 'failed') FROM jobs GROUP BY stage"
                " ORDER BY min(seq)"),
            scan);
  ASSERT_EQ(testing::RawSql(p, "UPDATE results SET n_imp = n_imp"), "");  // stale: the scan
  auto ro = Store::OpenReadOnly(p);
  ASSERT_TRUE(ro) << ro.error();
  EXPECT_FALSE(*(*ro)->ResultTotalsCurrent());
  EXPECT_EQ(counts(**ro), scan);
}

}  // namespace
}  // namespace vida::store
