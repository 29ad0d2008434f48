// The scheduler's decisions without sockets, database or sleeps: a JobBook driven by a FakeClock
// (docs/reliability.md states each rule; the multi-process suites test them end to end).
#include "scheduler/job_book.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "engine/common/clock.h"

namespace vida::scheduler {
namespace {

using Kind = StoreWrite::Kind;

class JobBookTest : public ::testing::Test {
 protected:
  // n pending jobs j0..j{n-1} (seq 1..n), each with `attempts` made by an earlier run.
  void Jobs(int n, int attempts = 0) {
    for (int i = 0; i < n; ++i) {
      store::JobRow r;
      r.id = "j" + std::to_string(i);
      r.seq = i + 1;
      r.attempts = attempts;
      rows_.push_back(r);
    }
  }
  JobBook& Book() {
    if (!book_) {
      book_ = std::make_unique<JobBook>(o_, [this](size_t max) {
        std::vector<store::JobRow> out;
        while (next_ < rows_.size() && out.size() < max) out.push_back(rows_[next_++]);
        return out;
      });
      book_->Restart();
    }
    return *book_;
  }
  double Now() const { return clock_.Monotonic(); }
  // A worker joins with `threads` threads and asks for `credit` jobs; returns the ids sent.
  std::vector<std::string> Join(const std::string& who, int threads, long credit) {
    Effects fx;
    EXPECT_FALSE(Book().Hello(who, who, threads, Now(), &fx));
    Book().Credit(who, credit, Now(), &fx);
    return Sent(fx, who);
  }
  static std::vector<std::string> Sent(const Effects& fx, const std::string& who) {
    std::vector<std::string> ids;
    for (const auto& s : fx.sends)
      if (s.identity == who) ids.insert(ids.end(), s.ids.begin(), s.ids.end());
    return ids;
  }
  static std::vector<StoreWrite> Writes(const Effects& fx, Kind kind) {
    std::vector<StoreWrite> out;
    for (const auto& w : fx.writes)
      if (w.kind == kind) out.push_back(w);
    return out;
  }
  static bool Logged(const Effects& fx, const std::string& text) {
    return std::any_of(fx.logs.begin(), fx.logs.end(),
                       [&](const std::string& l) { return l.find(text) != std::string::npos; });
  }
  // The queue's order: the ids a fresh worker gets, one by one.
  std::vector<std::string> NextJobs(int n) { return Join("next", n, n); }
  void Beat(const std::string& who, std::vector<std::string> held,
            std::vector<std::string> running = {}) {
    Book().Seen(who, Now());
    Book().Heartbeat(who, held, &running, Now());
  }

  BookOptions o_{/*lease_s=*/60, /*heartbeat_s=*/1, /*liveness=*/3, /*max_attempts=*/3,
                 /*prefetch_per_thread=*/2};
  FakeClock clock_;
  std::vector<store::JobRow> rows_;
  size_t next_ = 0;
  std::unique_ptr<JobBook> book_;
};

TEST_F(JobBookTest, LeaseExpiresWhenNotRenewedAndIsChargedAndQueuedAgain) {
  Jobs(1);
  ASSERT_EQ(Join("a", 1, 1), std::vector<std::string>{"j0"});
  clock_.Advance(59);
  Beat("a", {});  // alive, but not renewing j0
  Effects fx;
  Book().Tick(Now(), &fx);
  EXPECT_TRUE(fx.writes.empty());
  clock_.Advance(2);  // 61 s after the lease
  Beat("a", {});
  Book().Tick(Now(), &fx);
  const auto requeued = Writes(fx, Kind::kRequeue);
  ASSERT_EQ(requeued.size(), 1u);
  EXPECT_EQ(requeued[0].seq, 1);
  EXPECT_EQ(requeued[0].attempts, 1);
  EXPECT_EQ(requeued[0].reason, "lease expired");
  EXPECT_EQ(Book().lease("j0"), nullptr);
  EXPECT_EQ(Book().queued(), 1u);
}

TEST_F(JobBookTest, HeartbeatRenewsOnlyItsOwnLeases) {
  Jobs(2);
  Join("a", 1, 1);  // j0
  Join("b", 1, 1);  // j1
  clock_.Advance(50);
  Beat("a", {"j0", "j1"});  // a claims b's job too
  Beat("b", {});
  EXPECT_DOUBLE_EQ(Book().lease("j0")->deadline, Now() + 60);
  EXPECT_DOUBLE_EQ(Book().lease("j1")->deadline, Now() - 50 + 60);
  clock_.Advance(11);
  Beat("a", {"j0"});
  Beat("b", {});
  Effects fx;
  Book().Tick(Now(), &fx);
  ASSERT_EQ(Writes(fx, Kind::kRequeue).size(), 1u);
  EXPECT_EQ(Writes(fx, Kind::kRequeue)[0].seq, 2);  // j1 expired; j0 still a's
  EXPECT_NE(Book().lease("j0"), nullptr);
}

TEST_F(JobBookTest, WorkerLostAfterHeartbeatTimesLivenessOfSilenceAndNotBefore) {
  Jobs(1);
  Join("a", 1, 1);
  Effects fx;
  clock_.Advance(3.0);  // exactly heartbeat_s x liveness: not yet
  Book().Tick(Now(), &fx);
  EXPECT_NE(Book().peer("a"), nullptr);
  EXPECT_TRUE(fx.gone.empty());
  clock_.Advance(0.2);
  Book().Tick(Now(), &fx);
  EXPECT_EQ(Book().peer("a"), nullptr);
  EXPECT_EQ(fx.gone, std::vector<std::string>{"a"});
  EXPECT_TRUE(Logged(fx, "worker a lost (no heartbeat for 3.2 s): 1 job(s) re-queued"));
  const auto lost = Writes(fx, Kind::kWorker);
  ASSERT_EQ(lost.size(), 1u);
  EXPECT_EQ(lost[0].status, "lost");
}

TEST_F(JobBookTest, AMessageKeepsAWorkerAlive) {
  Join("a", 1, 0);
  Effects fx;
  for (int i = 0; i < 10; ++i) {
    clock_.Advance(2.5);
    Book().Seen("a", Now());
    Book().Tick(Now(), &fx);
  }
  EXPECT_NE(Book().peer("a"), nullptr);
}

TEST_F(JobBookTest, LostWorkerChargesOnlyTheJobsItsHeartbeatSaidWereRunning) {
  Jobs(4);
  ASSERT_EQ(Join("a", 2, 4).size(), 4u);  // j0..j3
  Beat("a", {"j0", "j1", "j2", "j3"}, {"j2"});
  Effects fx;
  Book().Lose("a", "test", &fx);
  for (const auto& w : Writes(fx, Kind::kRequeue))
    EXPECT_EQ(w.attempts, w.seq == 3 ? 1 : 0) << "seq " << w.seq;
  EXPECT_EQ(Writes(fx, Kind::kRequeue).size(), 4u);
  EXPECT_TRUE(Logged(fx, "worker a lost (test): 4 job(s) re-queued"));
}

TEST_F(JobBookTest, LostWorkerWithoutRunningListChargesTheFirstThreadsJobsSent) {
  Jobs(4);
  Join("a", 2, 4);
  Effects fx;
  Book().Lose("a", "test", &fx);
  for (const auto& w : Writes(fx, Kind::kRequeue))
    EXPECT_EQ(w.attempts, w.seq <= 2 ? 1 : 0) << "seq " << w.seq;
  // Uncharged jobs go in front, charged ones to the back.
  EXPECT_EQ(NextJobs(4), (std::vector<std::string>{"j3", "j2", "j0", "j1"}));
}

TEST_F(JobBookTest, MaxAttemptsFailsTheJobWithTheReason) {
  Jobs(1);
  for (int attempt = 1; attempt <= 3; ++attempt) {
    const std::string who = "w" + std::to_string(attempt);
    ASSERT_EQ(Join(who, 1, 1), std::vector<std::string>{"j0"}) << attempt;
    EXPECT_EQ(Book().lease("j0")->attempts, attempt);
    Effects fx;
    Book().Lose(who, "killed", &fx);
    if (attempt < 3) {
      ASSERT_EQ(Writes(fx, Kind::kRequeue).size(), 1u);
      continue;
    }
    const auto failed = Writes(fx, Kind::kFail);
    ASSERT_EQ(failed.size(), 1u);
    EXPECT_EQ(failed[0].attempts, 3);
    EXPECT_EQ(failed[0].reason, "worker w3 lost (killed) (attempt 3 of 3, on 3 workers)");
    EXPECT_TRUE(
        Logged(fx, "job j0 failed: worker w3 lost (killed) (attempt 3 of 3, on 3 workers)"));
  }
  EXPECT_TRUE(Book().Finished());
}

TEST_F(JobBookTest, RetryableFailureIsChargedPermanentOneFailsAtOnce) {
  Jobs(2);
  Join("a", 2, 2);
  Effects fx;
  Book().Failure("a", "j0", /*retryable=*/true, "worker error: x", &fx);
  Book().Failure("a", "j1", /*retryable=*/false, "simulation failed: y", &fx);
  ASSERT_EQ(Writes(fx, Kind::kRequeue).size(), 1u);
  EXPECT_EQ(Writes(fx, Kind::kRequeue)[0].attempts, 1);
  ASSERT_EQ(Writes(fx, Kind::kFail).size(), 1u);
  EXPECT_EQ(Writes(fx, Kind::kFail)[0].reason, "simulation failed: y");
}

TEST_F(JobBookTest, DrainHandsBackUnchargedAndInFront) {
  Jobs(5);
  Join("a", 1, 2);  // j0, j1
  Effects fx;
  Book().Drain("a", {"j1", "j4"}, &fx);  // j4 is not its job: ignored
  const auto back = Writes(fx, Kind::kRequeue);
  ASSERT_EQ(back.size(), 1u);
  EXPECT_EQ(back[0].seq, 2);
  EXPECT_EQ(back[0].attempts, 0);
  EXPECT_EQ(back[0].reason, "handed back by draining worker a");
  EXPECT_TRUE(Logged(fx, "worker a is draining (1 job(s) handed back)"));
  Book().Credit("a", 1, Now(), &fx);
  EXPECT_TRUE(Sent(fx, "a").empty());  // draining: no more jobs
  EXPECT_EQ(NextJobs(2), (std::vector<std::string>{"j1", "j2"}));
}

TEST_F(JobBookTest, ResultsOfAnotherSessionAreStaleAndDropped) {
  Jobs(1);
  Join("a", 1, 1);
  Join("b", 1, 1);  // nothing left for b
  Effects fx;
  Book().Result("b", "j0", 0, &fx);
  Book().Failure("b", "j0", false, "forged", &fx);
  EXPECT_TRUE(fx.writes.empty());
  EXPECT_EQ(Book().stale(), 2);
  EXPECT_NE(Book().lease("j0"), nullptr);
}

TEST_F(JobBookTest, ResultAfterTheLeaseExpiredAndWentElsewhereIsStale) {
  Jobs(1);
  Join("a", 1, 1);
  clock_.Advance(61);
  Beat("a", {});
  Effects fx;
  Book().Tick(Now(), &fx);
  ASSERT_EQ(Join("b", 1, 1), std::vector<std::string>{"j0"});
  Effects late;
  Book().Result("a", "j0", 0, &late);
  EXPECT_TRUE(late.writes.empty());
  EXPECT_EQ(Book().stale(), 1);
  Book().Result("b", "j0", 0, &late);
  const auto done = Writes(late, Kind::kComplete);
  ASSERT_EQ(done.size(), 1u);
  EXPECT_EQ(done[0].worker, "b");
  EXPECT_EQ(done[0].attempts, 2);
  EXPECT_FALSE(done[0].duplicate);
}

TEST_F(JobBookTest, ASessionsSecondAnswerIsADuplicateNotStoredTwice) {
  Jobs(1);
  Join("a", 1, 1);
  Effects fx;
  Book().Result("a", "j0", 0, &fx);
  Book().Result("a", "j0", 1, &fx);
  const auto done = Writes(fx, Kind::kComplete);
  ASSERT_EQ(done.size(), 2u);
  EXPECT_FALSE(done[0].duplicate);
  EXPECT_TRUE(done[1].duplicate);  // the store keeps the first
  EXPECT_EQ(done[1].seq, done[0].seq);
  EXPECT_EQ(Book().duplicates(), 1);
  EXPECT_EQ(Book().stale(), 0);
  EXPECT_TRUE(Book().Finished());
}

TEST_F(JobBookTest, BadResultChargesOnlyTheSendersOwnJob) {
  Jobs(2);
  Join("a", 1, 1);  // j0
  Join("b", 1, 1);  // j1
  Effects fx;
  Book().BadResult("a", "j1", "result: 'o1' is outside [0, 1]", &fx);
  EXPECT_TRUE(fx.writes.empty());
  Book().BadResult("a", "j0", "result: 'o1' is outside [0, 1]", &fx);
  ASSERT_EQ(Writes(fx, Kind::kRequeue).size(), 1u);
  EXPECT_EQ(Writes(fx, Kind::kRequeue)[0].reason,
            "bad result from a: result: 'o1' is outside [0, 1]");
}

TEST_F(JobBookTest, RestartResumesStoredPendingJobsWithTheirAttempts) {
  Jobs(2, /*attempts=*/2);  // two attempts made by a previous run
  ASSERT_EQ(Join("a", 2, 2).size(), 2u);
  const auto* lease = Book().lease("j0");
  ASSERT_NE(lease, nullptr);
  EXPECT_EQ(lease->attempts, 3);
  Effects fx;
  Book().Lose("a", "killed", &fx);  // both were running (2 threads): charged
  EXPECT_EQ(Writes(fx, Kind::kFail).size(), 2u);
  EXPECT_TRUE(Book().Finished());
  // A later stage adds jobs: Restart reads the source again.
  Jobs(1);
  rows_.back().id = "k";
  Book().Restart();
  EXPECT_FALSE(Book().Finished());
  EXPECT_EQ(NextJobs(1), std::vector<std::string>{"k"});
}

TEST_F(JobBookTest, CreditIsCappedAtThreadsTimesPrefetch) {
  Jobs(100);
  Effects fx;
  ASSERT_FALSE(Book().Hello("a", "a", 3, Now(), &fx));
  Book().Credit("a", 50, Now(), &fx);
  EXPECT_EQ(Sent(fx, "a").size(), 6u);  // 3 threads x 2
  EXPECT_TRUE(
      Logged(fx, "worker a asked for more jobs than its 6 (threads x prefetch_per_thread)"));
  Effects more;
  Book().Credit("a", 1, Now(), &more);
  EXPECT_TRUE(Sent(more, "a").empty());
  Book().Result("a", "j0", 0, &more);
  Book().Credit("a", 5, Now(), &more);
  EXPECT_EQ(Sent(more, "a"), std::vector<std::string>{"j6"});
}

TEST_F(JobBookTest, HelloRefusesThreadsOutOfRangeAndReplacesTheSameIdentity) {
  Jobs(1);
  Effects fx;
  EXPECT_EQ(Book().Hello("a", "a", 0, Now(), &fx), "threads must be in 1..4096");
  EXPECT_EQ(Book().peer("a"), nullptr);
  Join("a", 1, 1);
  Effects again;
  EXPECT_FALSE(Book().Hello("a", "a", 1, Now(), &again));
  EXPECT_TRUE(Logged(again, "worker a lost (reconnected): 1 job(s) re-queued"));
}

TEST_F(JobBookTest, UnsentJobsGoBackUnchargedAndTheCreditIsCut) {
  Jobs(3);
  const auto ids = Join("a", 2, 2);
  Effects fx;
  Book().Unsent("a", ids, &fx);
  for (const auto& w : Writes(fx, Kind::kRequeue)) EXPECT_EQ(w.attempts, 0);
  EXPECT_EQ(Book().peer("a")->credit, 0);
  EXPECT_EQ(Book().leased(), 0u);
}

TEST_F(JobBookTest, JobsGoInMessagesOfAtMost256) {
  Jobs(5000);
  std::vector<std::string> held = Join("a", 300, 600);
  size_t most = 0;
  for (int round = 0; round < 12; ++round) {
    Effects fx;
    for (size_t i = 0; i < held.size(); ++i) Book().Result("a", held[i], i, &fx);
    Book().Credit("a", static_cast<long>(held.size()), Now(), &fx);
    for (const auto& m : fx.sends) EXPECT_LE(m.ids.size(), JobBook::kJobsPerMessage);
    held = Sent(fx, "a");
    if (held.size() > JobBook::kJobsPerMessage) EXPECT_GE(fx.sends.size(), 2u);
    most = std::max(most, held.size());
  }
  EXPECT_EQ(most, 600u);  // 300 threads x 2, earned by the results returned
}

// Batched leases: a peer that returns its results earns a window of kHoldS of its measured rate
// (the book's count, over its clock), up to threads x kMaxJobsPerThread; a peer that returns
// nothing keeps threads x prefetch_per_thread however much it asks for.
TEST_F(JobBookTest, WindowGrowsWithTheMeasuredRateUpToItsCapAndNotForAHoarder) {
  Jobs(100000);
  std::vector<std::string> held = Join("fast", 1, 2);
  ASSERT_EQ(held.size(), 2u);
  ASSERT_EQ(Join("hoarder", 1, 1000000000).size(), 2u);
  size_t most = 0;
  for (int round = 0; round < 40; ++round) {
    clock_.Advance(0.1);
    Effects fx;
    for (size_t i = 0; i < held.size(); ++i) Book().Result("fast", held[i], i, &fx);
    Book().Credit("fast", static_cast<long>(held.size()), Now(), &fx);
    Book().Credit("hoarder", 1000000000, Now(), &fx);
    EXPECT_TRUE(Sent(fx, "hoarder").empty()) << "round " << round;
    held = Sent(fx, "fast");
    most = std::max(most, held.size());
    EXPECT_LE(held.size(), static_cast<size_t>(JobBook::kMaxJobsPerThread));
    EXPECT_EQ(static_cast<long>(held.size()), Book().Window(*Book().peer("fast")));
  }
  EXPECT_EQ(most, static_cast<size_t>(JobBook::kMaxJobsPerThread));
  EXPECT_EQ(Book().Window(*Book().peer("hoarder")), 2);
  EXPECT_EQ(Book().peer("hoarder")->jobs.size(), 2u);
}

// Fifty simulated workers (one thread each) on one book, heartbeat by heartbeat: each returns
// what it holds and asks again. None starves: every one has jobs from its first heartbeat on,
// including one that joins late while the others hold grown windows.
TEST_F(JobBookTest, NoneOfFiftyWorkersStarves) {
  Jobs(200000);
  std::map<std::string, std::vector<std::string>> held;
  std::map<std::string, int> first_jobs_at;
  auto name = [](int i) { return "w" + std::to_string(i); };
  for (int i = 0; i < 49; ++i) held[name(i)] = Join(name(i), 1, 2);
  for (int beat = 1; beat <= 20; ++beat) {
    clock_.Advance(1.0);
    if (beat == 10) held[name(49)] = Join(name(49), 1, 2);
    Effects fx;
    for (auto& [who, ids] : held) {
      if (!ids.empty() && !first_jobs_at.count(who)) first_jobs_at[who] = beat;
      Beat(who, ids);
      for (size_t k = 0; k < ids.size(); ++k) Book().Result(who, ids[k], k, &fx);
      Book().Credit(who, static_cast<long>(ids.size()), Now(), &fx);
    }
    Book().Tick(Now(), &fx);
    EXPECT_TRUE(Writes(fx, Kind::kRequeue).empty()) << "beat " << beat;
    for (auto& [who, ids] : held) ids = Sent(fx, who);
  }
  ASSERT_EQ(first_jobs_at.size(), 50u);
  for (const auto& [who, beat] : first_jobs_at)
    EXPECT_LE(beat, who == name(49) ? 10 + 2 : 2) << who << " waited";
  for (const auto& [who, ids] : held) EXPECT_FALSE(ids.empty()) << who << " starved at the end";
}

// Slow start: the window is earned by results returned, whatever the peer declares. A peer that
// says 4096 threads and returns nothing keeps kInitialWindow jobs; an honest worker that joins
// after it gets the rest of the campaign.
TEST_F(JobBookTest, DeclaredThreadsAreABoundNotAGrant) {
  Jobs(3000);
  const auto hoarded = Join("hoarder", 4096, 8192);
  EXPECT_EQ(static_cast<long>(hoarded.size()), JobBook::kInitialWindow);
  std::vector<std::string> held = Join("honest", 2, 4);
  ASSERT_EQ(held.size(), 4u);
  long done = 0;
  for (int round = 0; round < 200 && !held.empty(); ++round) {
    clock_.Advance(0.05);
    Effects fx;
    Beat("hoarder", hoarded);
    for (size_t i = 0; i < held.size(); ++i) Book().Result("honest", held[i], i, &fx);
    done += static_cast<long>(held.size());
    Book().Credit("honest", static_cast<long>(held.size()), Now(), &fx);
    Book().Credit("hoarder", 8192, Now(), &fx);
    EXPECT_TRUE(Sent(fx, "hoarder").empty()) << "round " << round;
    held = Sent(fx, "honest");
  }
  EXPECT_EQ(done, 3000 - JobBook::kInitialWindow);
  EXPECT_EQ(Book().peer("hoarder")->jobs.size(), static_cast<size_t>(JobBook::kInitialWindow));
}

// A lease has an age limit that heartbeats do not renew: job_timeout_s (+ heartbeat_s x liveness
// with nothing held before it). Past it the job goes to another worker, charged, and the holder's
// earned window starts again.
TEST_F(JobBookTest, LeaseRevokedPastItsAgeLimitWhateverTheHeartbeats) {
  o_.job_timeout_s = 100;
  Jobs(1);
  ASSERT_EQ(Join("a", 1, 1), std::vector<std::string>{"j0"});
  Join("b", 1, 0);
  Effects fx;
  for (int s = 0; s < 103; ++s) {  // 100 + 1 x 3
    clock_.Advance(1);
    Beat("a", {"j0"}, {"j0"});
    Beat("b", {});
    Book().Tick(Now(), &fx);
  }
  EXPECT_TRUE(Writes(fx, Kind::kRequeue).empty());
  clock_.Advance(1);
  Beat("a", {"j0"}, {"j0"});
  Beat("b", {});
  Book().Tick(Now(), &fx);
  const auto back = Writes(fx, Kind::kRequeue);
  ASSERT_EQ(back.size(), 1u);
  EXPECT_EQ(back[0].seq, 1);
  EXPECT_EQ(back[0].attempts, 1);
  EXPECT_EQ(back[0].reason, "lease revoked: held 104 s, past its age limit");
  EXPECT_EQ(Book().peer("a")->earned, std::min(JobBook::kInitialWindow, 2L));
  Effects late;
  Book().Credit("a", 1, Now(), &late);
  EXPECT_TRUE(Sent(late, "a").empty());  // a is not given j0 again while b may take it
  Book().Credit("b", 1, Now(), &late);
  EXPECT_EQ(Sent(late, "b"), std::vector<std::string>{"j0"});
}

// A job a worker fails is retried on another worker, even when the failure is permanent, and is
// failed for good when max_attempts distinct workers failed it.
TEST_F(JobBookTest, AFailedJobIsRetriedOnOtherWorkersUpToMaxAttemptsDistinct) {
  Jobs(1);
  Join("a", 1, 1);
  Join("b", 1, 1);  // nothing for b yet
  Join("c", 1, 1);
  Effects fx;
  Book().Failure("a", "j0", /*retryable=*/false, "simulation failed: y", &fx);
  EXPECT_TRUE(Writes(fx, Kind::kFail).empty());
  ASSERT_EQ(Writes(fx, Kind::kRequeue).size(), 1u);
  Effects again;
  Book().Credit("a", 1, Now(), &again);
  EXPECT_TRUE(Sent(again, "a").empty());  // a failed it: not a's again
  Book().Credit("b", 1, Now(), &again);
  ASSERT_EQ(Sent(again, "b"), std::vector<std::string>{"j0"});
  Book().Failure("b", "j0", /*retryable=*/true, "worker error: x", &again);
  Book().Credit("b", 1, Now(), &again);
  Book().Credit("c", 1, Now(), &again);
  EXPECT_EQ(Sent(again, "c"), std::vector<std::string>{"j0"});
  Effects last;
  Book().Failure("c", "j0", /*retryable=*/false, "simulation failed: y", &last);
  const auto failed = Writes(last, Kind::kFail);
  ASSERT_EQ(failed.size(), 1u);
  EXPECT_EQ(failed[0].reason, "simulation failed: y (attempt 3 of 3, on 3 workers)");
  EXPECT_TRUE(Book().Finished());
}

// A job waiting for another worker when the others leave is settled by Tick: a permanent failure
// fails for good, a retryable one may go back to the worker that failed it.
TEST_F(JobBookTest, ARetryNoConnectedWorkerMayTakeIsSettledByTick) {
  Jobs(2);
  Join("a", 1, 2);  // j0, j1
  Join("b", 1, 0);
  Effects fx;
  Book().Failure("a", "j0", /*retryable=*/false, "simulation failed: y", &fx);
  Book().Failure("a", "j1", /*retryable=*/true, "worker error: x", &fx);
  EXPECT_TRUE(Writes(fx, Kind::kFail).empty());
  Effects gone;
  Book().Leave("b", &gone);
  Beat("a", {});
  Book().Tick(Now(), &gone);
  const auto failed = Writes(gone, Kind::kFail);
  ASSERT_EQ(failed.size(), 1u);
  EXPECT_EQ(failed[0].seq, 1);
  EXPECT_EQ(failed[0].reason, "simulation failed: y");
  Book().Credit("a", 2, Now(), &gone);
  EXPECT_EQ(Sent(gone, "a"), std::vector<std::string>{"j1"});
}

// A worker that fails every job while another returns results is quarantined after
// kQuarantineMinFailures failures: no more jobs for it (nor for a new session of its name), and
// every job it failed is done by the honest worker.
TEST_F(JobBookTest, AWorkerFailingFarMoreThanTheRestIsQuarantined) {
  Jobs(300);
  std::vector<std::string> bad = Join("bad", 4, 8);
  std::vector<std::string> good = Join("good", 2, 4);
  bool quarantined = false;
  long failed_for_good = 0, done = 0;
  for (int round = 0; round < 400; ++round) {
    clock_.Advance(0.01);
    Effects fx;
    for (const auto& id : bad) Book().Failure("bad", id, /*retryable=*/false, "no records", &fx);
    for (size_t i = 0; i < good.size(); ++i) Book().Result("good", good[i], i, &fx);
    done += static_cast<long>(good.size());
    Book().Credit("bad", static_cast<long>(bad.size()), Now(), &fx);
    Book().Credit("good", static_cast<long>(good.size()), Now(), &fx);
    failed_for_good += static_cast<long>(Writes(fx, Kind::kFail).size());
    if (!Writes(fx, Kind::kQuarantine).empty()) {
      quarantined = true;
      EXPECT_EQ(Writes(fx, Kind::kQuarantine)[0].worker, "bad");
      EXPECT_TRUE(Logged(fx, "worker bad quarantined: "));
    }
    bad = Sent(fx, "bad");
    good = Sent(fx, "good");
    if (quarantined) EXPECT_TRUE(bad.empty());
    if (Book().Finished()) break;
  }
  EXPECT_TRUE(quarantined);
  EXPECT_TRUE(Book().quarantined("bad"));
  EXPECT_EQ(failed_for_good, 0);
  EXPECT_EQ(done, 300);
  EXPECT_GE(Book().workers().at("bad").failures, JobBook::kQuarantineMinFailures);
  Jobs(1);
  Book().Restart();
  Effects fx;
  EXPECT_FALSE(Book().Hello("bad2", "bad", 1, Now(), &fx));  // a new session, the same name
  Book().Credit("bad2", 2, Now(), &fx);
  EXPECT_TRUE(Sent(fx, "bad2").empty());
}

// When every worker fails (a broken campaign), nobody is quarantined: the jobs fail for good.
TEST_F(JobBookTest, NobodyIsQuarantinedWhenEveryWorkerFails) {
  Jobs(200);
  std::map<std::string, std::vector<std::string>> held;
  held["a"] = Join("a", 2, 4);
  held["b"] = Join("b", 2, 4);
  long failed = 0;
  for (int round = 0; round < 500 && !Book().Finished(); ++round) {
    Effects fx;
    for (auto& [who, ids] : held)
      for (const auto& id : ids) Book().Failure(who, id, /*retryable=*/false, "bad model", &fx);
    for (auto& [who, ids] : held) Book().Credit(who, static_cast<long>(ids.size()), Now(), &fx);
    EXPECT_TRUE(Writes(fx, Kind::kQuarantine).empty());
    failed += static_cast<long>(Writes(fx, Kind::kFail).size());
    for (auto& [who, ids] : held) ids = Sent(fx, who);
  }
  EXPECT_EQ(failed, 200);  // each on both workers
}

// Verification: a completed job is run again by a worker of another name (never its own), and the
// answer comes back as a kVerify write naming both; a mismatch quarantines the first worker.
TEST_F(JobBookTest, VerificationRunsAJobAgainOnAnotherWorker) {
  o_.verify_fraction = 1.0;
  Jobs(2);
  ASSERT_EQ(Join("a", 1, 1), std::vector<std::string>{"j0"});
  Join("b", 1, 0);
  Effects fx;
  Book().Result("a", "j0", 0, &fx);
  ASSERT_EQ(Writes(fx, Kind::kComplete).size(), 1u);
  EXPECT_FALSE(Book().Finished());
  Book().Credit("a", 1, Now(), &fx);
  EXPECT_EQ(Sent(fx, "a"), std::vector<std::string>{"j1"});  // not its own check
  Book().Credit("b", 1, Now(), &fx);
  EXPECT_EQ(Sent(fx, "b"), std::vector<std::string>{"j0"});
  EXPECT_TRUE(Writes(fx, Kind::kLease).size() == 1u) << "a check is not a lease of the job";
  Effects check;
  Book().Result("b", "j0", 3, &check);
  const auto v = Writes(check, Kind::kVerify);
  ASSERT_EQ(v.size(), 1u);
  EXPECT_EQ(v[0].seq, 1);
  EXPECT_EQ(v[0].worker, "b");
  EXPECT_EQ(v[0].first_worker, "a");
  EXPECT_EQ(v[0].item, 3u);
  EXPECT_TRUE(Writes(check, Kind::kComplete).empty());
  Book().Mismatch("a", "j0", &check);
  EXPECT_TRUE(Book().quarantined("a"));
  ASSERT_EQ(Writes(check, Kind::kQuarantine).size(), 1u);
  EXPECT_EQ(Writes(check, Kind::kRequeue).size(), 1u);  // j1 back, uncharged
  EXPECT_EQ(Writes(check, Kind::kRequeue)[0].attempts, 0);
}

TEST_F(JobBookTest, AloneAWorkerIsNotVerifiedAndTheCampaignEnds) {
  o_.verify_fraction = 1.0;
  Jobs(3);
  auto held = Join("a", 1, 3);
  Effects fx;
  for (size_t i = 0; i < held.size(); ++i) Book().Result("a", held[i], i, &fx);
  EXPECT_EQ(Book().unverified(), static_cast<long>(held.size()));
  Book().Credit("a", 3, Now(), &fx);
  for (size_t i = 0; i < Sent(fx, "a").size(); ++i) Book().Result("a", Sent(fx, "a")[i], i, &fx);
  EXPECT_TRUE(Book().Finished());
}

TEST_F(JobBookTest, VerificationPicksTheShareAskedFor) {
  o_.verify_fraction = 0.1;
  Jobs(20000);
  std::vector<std::string> held = Join("a", 4, 8);
  Join("b", 1, 0);
  long picked = 0, completed = 0;
  while (!held.empty()) {
    Effects fx;
    for (size_t i = 0; i < held.size(); ++i) Book().Result("a", held[i], i, &fx);
    completed += static_cast<long>(held.size());
    Book().Credit("a", static_cast<long>(held.size()), Now(), &fx);
    held = Sent(fx, "a");
  }
  picked = static_cast<long>(Book().verifications_waiting());
  EXPECT_EQ(completed, 20000);
  // Binomial(20000, 0.1): sd 42; the seeded generator gives the same count on every run.
  EXPECT_NEAR(picked, 2000, 170);
}

}  // namespace
}  // namespace vida::scheduler
