// The worker's decisions without sockets, threads or sleeps: a WorkerBook driven by a FakeClock
// (worker/worker_book.h states each rule; the multi-process suites test them end to end).
#include "worker/worker_book.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "engine/common/clock.h"
#include "proto/hash.h"

namespace vida::worker {
namespace {

class WorkerBookTest : public ::testing::Test {
 protected:
  WorkerBook& Book() {
    if (!book_) book_ = std::make_unique<WorkerBook>(o_, Now());
    return *book_;
  }
  double Now() const { return clock_.Monotonic(); }
  Effects Tick() {
    Effects fx;
    Book().Tick(Now(), &fx);
    return fx;
  }
  // The messages of type M the effects send, in order.
  template <class M>
  static std::vector<M> Sent(const Effects& fx) {
    std::vector<M> out;
    for (const proto::Message& m : fx.sends)
      if (const M* x = std::get_if<M>(&m)) out.push_back(*x);
    return out;
  }
  static bool Logged(const Effects& fx, const std::string& text) {
    return std::any_of(fx.logs.begin(), fx.logs.end(),
                       [&](const std::string& l) { return l.find(text) != std::string::npos; });
  }
  static std::vector<std::string> Ids(const std::vector<Task>& run) {
    std::vector<std::string> ids;
    for (const Task& t : run) ids.push_back(t.job.id);
    return ids;
  }
  static proto::Welcome Welcome(double heartbeat_s = 1, long liveness = 3, long prefetch = 2) {
    proto::Welcome w;
    w.campaign = "c";
    w.heartbeat_s = heartbeat_s;
    w.liveness = liveness;
    w.prefetch_per_thread = prefetch;
    return w;
  }
  // Connects and is welcomed; returns the WELCOME's effects.
  Effects Join(const proto::Welcome& w = Welcome()) {
    Effects hello = Tick();
    EXPECT_EQ(hello.connect, Book().session());
    Effects fx;
    Book().Seen(Now());
    Book().Welcome(w, &fx);
    return fx;
  }
  static proto::Job Bench(const std::string& id) {
    proto::Job j;
    j.id = id;
    j.kind = "benchmark";
    return j;
  }
  static proto::Job Sim(const std::string& id, const std::string& record) {
    proto::Job j;
    j.id = id;
    j.record = record;
    return j;
  }
  // Jobs b0..b{n-1} received; returns the effects.
  Effects Receive(int n, const std::string& prefix = "b") {
    proto::Jobs m;
    for (int i = 0; i < n; ++i) m.jobs.push_back(Bench(prefix + std::to_string(i)));
    return Receive(m);
  }
  Effects Receive(const proto::Jobs& m) {
    Effects fx;
    Book().Jobs(m, &fx);
    return fx;
  }
  // A record whose name is the hash of its samples (corrupt: it is not).
  static proto::Record Rec(double a, bool corrupt = false) {
    proto::Record r;
    r.dt = 0.01;
    r.name = "r";
    r.samples = {0, a, -a, 0};
    r.hash = proto::RecordHash(r.dt, r.samples);
    if (corrupt) r.samples[1] += 1;
    return r;
  }
  static JobOutcome Done(const std::string& job) {
    JobOutcome o;
    o.job = job;
    o.result = proto::Result{};
    o.result->job = job;
    return o;
  }
  static JobOutcome Failed(const std::string& job, bool retryable) {
    JobOutcome o;
    o.job = job;
    o.retryable = retryable;
    o.message = "simulation failed: x";
    return o;
  }
  Effects Compute(const std::vector<JobOutcome>& outs) {
    Effects fx;
    for (const JobOutcome& o : outs) Book().Computed(Book().session(), o, Now(), &fx);
    Book().Flush(Now(), &fx);
    return fx;
  }
  // Silence until the session is dropped: the time from the disconnect to the next connect.
  double SilenceUntilReconnect() {
    double dropped = -1;
    for (int i = 0; i < 10000; ++i) {
      clock_.Advance(0.01);
      Effects fx = Tick();
      if (fx.disconnect) dropped = Now();
      if (fx.connect) {
        EXPECT_GE(dropped, 0) << "connected without a disconnect";
        return Now() - dropped;
      }
    }
    ADD_FAILURE() << "never reconnected";
    return -1;
  }

  BookOptions o_{"tcp://s:1",
                 "w1",
                 "host",
                 42,
                 /*threads=*/2,
                 /*max_backoff_s=*/8,
                 /*idle_exit_s=*/0,
                 /*result_delay_s=*/0.02};
  FakeClock clock_;
  std::unique_ptr<WorkerBook> book_;
};

TEST_F(WorkerBookTest, ConnectsAtOnceAndSaysHello) {
  Effects fx = Tick();
  EXPECT_EQ(fx.connect, 1);
  EXPECT_FALSE(fx.disconnect);
  const auto hello = Sent<proto::Hello>(fx);
  ASSERT_EQ(hello.size(), 1u);
  EXPECT_EQ(hello[0].worker, "w1");
  EXPECT_EQ(hello[0].host, "host");
  EXPECT_EQ(hello[0].pid, 42);
  EXPECT_EQ(hello[0].threads, 2);
  EXPECT_EQ(Book().state(), WorkerBook::State::kHello);
  EXPECT_EQ(Tick().connect, 0);  // one socket per session
}

TEST_F(WorkerBookTest, BackOffDoublesToItsCapAndAWelcomeResetsIt) {
  o_.max_backoff_s = 2;
  Tick();
  std::vector<double> waits;
  for (int i = 0; i < 5; ++i) waits.push_back(SilenceUntilReconnect());
  const std::vector<double> want = {0.25, 0.5, 1, 2, 2};
  ASSERT_EQ(waits.size(), want.size());
  for (size_t i = 0; i < want.size(); ++i) EXPECT_NEAR(waits[i], want[i], 0.011) << i;
  EXPECT_EQ(Book().session(), 6);
  Effects fx;
  Book().Seen(Now());
  Book().Welcome(Welcome(), &fx);
  EXPECT_DOUBLE_EQ(Book().backoff(), WorkerBook::kInitialBackoffS);
  EXPECT_NEAR(SilenceUntilReconnect(), 0.25, 0.011);
}

TEST_F(WorkerBookTest, SilenceBeyondHeartbeatTimesLivenessDropsTheSessionAndNotBefore) {
  Join(Welcome(/*heartbeat_s=*/0.2, /*liveness=*/5));
  clock_.Advance(1.0);  // exactly 0.2 x 5: not yet
  EXPECT_FALSE(Tick().disconnect);
  clock_.Advance(0.5);
  Effects fx = Tick();
  EXPECT_TRUE(fx.disconnect);
  EXPECT_TRUE(Logged(fx, "disconnected from tcp://s:1: no word from the scheduler for 1.5 s"));
  EXPECT_TRUE(Sent<proto::Heartbeat>(fx).empty());  // nothing more on a dropped session
  EXPECT_EQ(Book().state(), WorkerBook::State::kIdle);
}

TEST_F(WorkerBookTest, AnyMessageKeepsTheSessionAlive) {
  Join();
  for (int i = 0; i < 10; ++i) {
    clock_.Advance(2.5);
    Book().Seen(Now());
    EXPECT_FALSE(Tick().disconnect) << i;
  }
}

TEST_F(WorkerBookTest, HeartbeatListsTheJobsHeldAndThoseBegun) {
  Join();
  Receive(3);
  Book().Started(Book().session(), "b1");
  Book().Started(Book().session() - 1, "b2");  // another session's task with the same id
  clock_.Advance(1.0);
  Effects fx = Tick();
  const auto hb = Sent<proto::Heartbeat>(fx);
  ASSERT_EQ(hb.size(), 1u);
  const std::set<std::string> held(hb[0].held->begin(), hb[0].held->end());
  EXPECT_EQ(held, (std::set<std::string>{"b0", "b1", "b2"}));
  EXPECT_EQ(*hb[0].running, std::vector<std::string>{"b1"});
  clock_.Advance(0.5);
  EXPECT_TRUE(Sent<proto::Heartbeat>(Tick()).empty());  // every heartbeat_s, not every tick
  clock_.Advance(0.5);
  EXPECT_EQ(Sent<proto::Heartbeat>(Tick()).size(), 1u);
}

TEST_F(WorkerBookTest, WelcomeAsksForTheWindowAndEveryOutcomeGivesOneBack) {
  const Effects welcome = Join(Welcome(1, 3, /*prefetch=*/3));
  const auto credit = Sent<proto::Credit>(welcome);
  ASSERT_EQ(credit.size(), 1u);
  EXPECT_EQ(credit[0].credit, 6);  // 2 threads x 3
  EXPECT_TRUE(Logged(welcome, "connected to tcp://s:1 (campaign c)"));
  Receive(6);
  EXPECT_EQ(Book().Capacity(), 0);
  Effects fx = Compute({Done("b0"), Done("b1"), Done("b2"), Failed("b3", true)});
  clock_.Advance(0.02);
  Book().Flush(Now(), &fx);
  const auto results = Sent<proto::Results>(fx);
  ASSERT_EQ(results.size(), 1u);
  EXPECT_EQ(results[0].results.size(), 3u);
  EXPECT_EQ(results[0].credit, 3);
  const auto failures = Sent<proto::Failure>(fx);
  ASSERT_EQ(failures.size(), 1u);
  EXPECT_EQ(failures[0].credit, 1);
  EXPECT_EQ(Book().Capacity(), 4);
  EXPECT_EQ(Book().completed(), 3);
}

TEST_F(WorkerBookTest, AResultWaitsForItsBatchAtMostResultDelay) {
  o_.result_delay_s = 1.0 / 64;  // 15.625 ms (times exact in binary)
  Join();
  Receive(4);
  Effects fx = Compute({Done("b0")});
  EXPECT_TRUE(Sent<proto::Results>(fx).empty());  // 1 done, 3 still held
  EXPECT_EQ(Book().WaitMs(Now()), 16);
  clock_.Advance(1.0 / 128);
  EXPECT_EQ(Book().WaitMs(Now()), 8);
  Book().Flush(Now(), &fx);
  EXPECT_TRUE(Sent<proto::Results>(fx).empty());
  clock_.Advance(1.0 / 128);
  EXPECT_EQ(Book().WaitMs(Now()), 0);
  Book().Flush(Now(), &fx);
  ASSERT_EQ(Sent<proto::Results>(fx).size(), 1u);
  EXPECT_EQ(Book().WaitMs(Now()), WorkerBook::kMaxWaitMs);  // nothing waiting
}

TEST_F(WorkerBookTest, AsManyDoneAsStillHeldGoAtOnce) {
  Join();
  Receive(4);
  Effects fx = Compute({Done("b0"), Done("b1")});
  const auto results = Sent<proto::Results>(fx);
  ASSERT_EQ(results.size(), 1u);  // 2 done, 2 to run: the scheduler refills while they run
  EXPECT_EQ(results[0].results.size(), 2u);
}

TEST_F(WorkerBookTest, AFullBatchLeavesWithoutWaitingForTheFlush) {
  Join(Welcome(1, 3, /*prefetch=*/1000));
  Receive(1500);
  Effects fx;
  for (int i = 0; i < 600; ++i)
    Book().Computed(Book().session(), Done("b" + std::to_string(i)), Now(), &fx);
  const auto results = Sent<proto::Results>(fx);
  ASSERT_EQ(results.size(), 1u);
  EXPECT_EQ(results[0].results.size(), WorkerBook::kResultBatch);
  EXPECT_EQ(results[0].results.front().job, "b0");
  EXPECT_EQ(Book().results_waiting(), 600 - WorkerBook::kResultBatch);
}

TEST_F(WorkerBookTest, AMebibyteOfResultsLeavesAtOnce) {
  Join();
  Receive(4);
  JobOutcome big = Done("b0");
  big.result->harmonic = proto::Result::Harmonic{};
  big.result->harmonic->poincare.assign(WorkerBook::kResultBytes / 25, 0.0);
  Effects fx;
  Book().Computed(Book().session(), big, Now(), &fx);
  EXPECT_EQ(Sent<proto::Results>(fx).size(), 1u);
}

TEST_F(WorkerBookTest, AResultOutOfRangeIsARetryableFailure) {
  Join();
  Receive(2);
  JobOutcome bad = Done("b0");
  bad.result->e_in = std::numeric_limits<double>::quiet_NaN();
  Effects fx = Compute({bad, Failed("b1", false)});
  const auto failures = Sent<proto::Failure>(fx);
  ASSERT_EQ(failures.size(), 2u);
  EXPECT_EQ(failures[0].job, "b0");
  EXPECT_EQ(failures[0].kind, proto::FailureKind::kRetryable);
  EXPECT_EQ(failures[0].message, "bad result: result: 'e_in' is not finite");
  EXPECT_EQ(failures[1].kind, proto::FailureKind::kPermanent);
  EXPECT_EQ(failures[1].message, "simulation failed: x");
  EXPECT_TRUE(Sent<proto::Results>(fx).empty());
  EXPECT_EQ(Book().completed(), 0);
}

TEST_F(WorkerBookTest, ParkedJobsWaitForTheirRecordWhichIsAskedForOnce) {
  Join();
  const proto::Record a = Rec(1), b = Rec(2);
  proto::Jobs m;
  m.jobs = {Sim("s0", a.hash), Sim("s1", b.hash), Sim("s2", a.hash), Bench("b0")};
  Effects fx = Receive(m);
  EXPECT_EQ(Ids(fx.run), std::vector<std::string>{"b0"});
  const auto asked = Sent<proto::RecordRequest>(fx);
  ASSERT_EQ(asked.size(), 2u);
  EXPECT_EQ(asked[0].hash, a.hash);
  EXPECT_EQ(asked[1].hash, b.hash);
  EXPECT_EQ(Book().held().size(), 4u);
  Effects got;
  Book().Record(a, &got);
  EXPECT_EQ(Ids(got.run), (std::vector<std::string>{"s0", "s2"}));
  ASSERT_NE(got.run[0].record, nullptr);
  EXPECT_EQ(got.run[0].record->accel, a.samples);
  EXPECT_EQ(Book().parked().count(b.hash), 1u);
  // A cached record is not asked for again, in this session or the next.
  proto::Jobs again;
  again.jobs = {Sim("s3", a.hash)};
  EXPECT_EQ(Ids(Receive(again).run), std::vector<std::string>{"s3"});
  clock_.Advance(3.1);
  ASSERT_TRUE(Tick().disconnect);
  EXPECT_TRUE(Book().parked().empty());
  clock_.Advance(0.25);
  Join();
  again.jobs = {Sim("s4", a.hash)};
  Effects next = Receive(again);
  EXPECT_EQ(Ids(next.run), std::vector<std::string>{"s4"});
  EXPECT_TRUE(Sent<proto::RecordRequest>(next).empty());
}

TEST_F(WorkerBookTest, ACorruptedRecordIsAskedForAgainAndItsJobsKeepWaiting) {
  Join();
  const proto::Record bad = Rec(1, /*corrupt=*/true);
  proto::Jobs m;
  m.jobs = {Sim("s0", bad.hash)};
  Receive(m);
  Effects fx;
  Book().Record(bad, &fx);
  EXPECT_TRUE(fx.run.empty());
  ASSERT_EQ(Sent<proto::RecordRequest>(fx).size(), 1u);
  EXPECT_TRUE(Logged(fx, "record " + bad.hash.substr(0, 12) + " arrived corrupted; asking again"));
  Effects good;
  Book().Record(Rec(1), &good);
  EXPECT_EQ(Ids(good.run), std::vector<std::string>{"s0"});
}

TEST_F(WorkerBookTest, DrainHandsBackWhatHasNotBegunFinishesTheRestAndLeaves) {
  Join();
  const proto::Record r = Rec(1);
  proto::Jobs m;
  m.jobs = {Bench("b0"), Bench("b1"), Bench("b2"), Sim("s0", r.hash)};
  Receive(m);
  Book().Started(Book().session(), "b0");
  Effects fx;
  Book().Drain({"b1", "b2"}, &fx);  // what the compute queue gave back
  const auto drain = Sent<proto::Drain>(fx);
  ASSERT_EQ(drain.size(), 1u);
  EXPECT_EQ(drain[0].returned, (std::vector<std::string>{"b1", "b2", "s0"}));
  EXPECT_TRUE(Logged(fx, "draining: 3 job(s) handed back, 1 to finish"));
  EXPECT_EQ(Book().held(), (std::unordered_set<std::string>{"b0"}));
  EXPECT_FALSE(Tick().exit);
  Effects done = Compute({Done("b0")});
  const auto results = Sent<proto::Results>(done);
  ASSERT_EQ(results.size(), 1u);
  EXPECT_EQ(results[0].credit, 0);  // no more jobs
  Effects last = Tick();
  ASSERT_TRUE(last.exit);
  EXPECT_EQ(*last.exit, 0);
  const auto bye = Sent<proto::Bye>(last);
  ASSERT_EQ(bye.size(), 1u);
  EXPECT_EQ(bye[0].reason, proto::ByeReason::kDrained);
  EXPECT_TRUE(Logged(last, "drained; leaving"));
}

TEST_F(WorkerBookTest, ADrainWaitsForTasksOfAnEarlierSessionStillRunning) {
  Join();
  Receive(1);
  Book().Started(Book().session(), "b0");
  clock_.Advance(3.1);
  ASSERT_TRUE(Tick().disconnect);  // b0 still runs
  clock_.Advance(0.25);
  Join();
  Effects fx;
  Book().Drain({}, &fx);
  EXPECT_FALSE(Tick().exit);
  EXPECT_EQ(Book().running(), 1);
  Effects stale;
  Book().Computed(Book().session() - 1, Done("b0"), Now(), &stale);
  EXPECT_TRUE(Sent<proto::Results>(stale).empty());  // another session's: dropped
  EXPECT_EQ(Tick().exit, 0);
}

TEST_F(WorkerBookTest, ADrainWithoutASessionLeavesAtOnce) {
  Tick();  // HELLO said, no WELCOME yet
  Effects fx;
  Book().Drain({}, &fx);
  EXPECT_EQ(fx.exit, 0);
  EXPECT_TRUE(fx.sends.empty());
}

TEST_F(WorkerBookTest, ADrainingWorkerAsksForNoCreditAndLeavesWhenItsSessionDrops) {
  Join();
  Receive(2);
  Book().Started(Book().session(), "b0");
  Effects fx;
  Book().Drain({"b1"}, &fx);
  Effects fail = Compute({Failed("b0", true)});
  ASSERT_EQ(Sent<proto::Failure>(fail).size(), 1u);
  EXPECT_EQ(Sent<proto::Failure>(fail)[0].credit, 0);
  clock_.Advance(3.1);
  Effects dropped = Tick();  // the session is gone with nothing left to finish for it
  EXPECT_TRUE(dropped.disconnect);
  EXPECT_EQ(dropped.exit, 0);
  EXPECT_EQ(dropped.connect, 0);
}

TEST_F(WorkerBookTest, IdleExitAfterIdleExitSWithoutAJob) {
  o_.idle_exit_s = 5;
  Join();
  Receive(1);
  clock_.Advance(4);
  Book().Seen(Now());
  EXPECT_FALSE(Tick().exit);
  Compute({Done("b0")});
  clock_.Advance(2);
  Book().Seen(Now());
  EXPECT_FALSE(Tick().exit);  // 2 s without a job
  clock_.Advance(2.75);
  Book().Seen(Now());
  EXPECT_FALSE(Tick().exit);
  clock_.Advance(0.25);
  Book().Seen(Now());
  Effects fx = Tick();
  EXPECT_EQ(fx.exit, 0);
  EXPECT_TRUE(Logged(fx, "idle for 5 s (no job from tcp://s:1): exiting (--idle-exit)"));
  const auto bye = Sent<proto::Bye>(fx);
  ASSERT_EQ(bye.size(), 1u);
  EXPECT_EQ(bye[0].text, "idle");
}

TEST_F(WorkerBookTest, IdleExitWithNoSchedulerThere) {
  o_.idle_exit_s = 0.5;
  Tick();
  clock_.Advance(0.5);
  Effects fx = Tick();
  EXPECT_EQ(fx.exit, 0);
  EXPECT_TRUE(Logged(fx, "idle for 0.5 s (no scheduler at tcp://s:1): exiting (--idle-exit)"));
  EXPECT_TRUE(Sent<proto::Bye>(fx).empty());
}

TEST_F(WorkerBookTest, CampaignCompleteExitsAnyOtherByeReconnectsAtOnce) {
  Join();
  Receive(2);
  Effects fx;
  Book().Bye(proto::MakeBye(proto::ByeReason::kUnknownSession), Now(), &fx);
  EXPECT_TRUE(fx.disconnect);
  EXPECT_EQ(fx.exit, std::nullopt);
  EXPECT_TRUE(Book().held().empty());
  EXPECT_EQ(Tick().connect, 2);  // no back-off
  Effects end;
  Book().Bye(proto::MakeBye(proto::ByeReason::kCampaignComplete), Now(), &end);
  EXPECT_EQ(end.exit, 0);
  EXPECT_TRUE(Logged(end, "campaign complete"));
}

TEST_F(WorkerBookTest, ARefusalOrAModelItCannotRunExitsOne) {
  Tick();
  Effects refused;
  Book().Refused("protocol version 2 is not 3", &refused);
  EXPECT_EQ(refused.exit, 1);
  EXPECT_TRUE(Logged(refused, "the scheduler refused this worker: protocol version 2 is not 3"));
  Effects unusable;
  Book().Unusable("model: no beams", &unusable);
  EXPECT_EQ(unusable.exit, 1);
  EXPECT_TRUE(Logged(unusable, "WELCOME carries a model this worker cannot use: model: no beams"));
}

TEST_F(WorkerBookTest, MalformedJobsAndJobsBeforeWelcomeAreFailedPermanently) {
  Tick();
  proto::Jobs early;
  early.jobs = {Bench("b0")};
  Effects before = Receive(early);
  EXPECT_TRUE(before.run.empty());
  ASSERT_EQ(Sent<proto::Failure>(before).size(), 1u);
  EXPECT_EQ(Sent<proto::Failure>(before)[0].kind, proto::FailureKind::kPermanent);
  EXPECT_TRUE(Book().held().empty());
  Book().Seen(Now());
  Effects w;
  Book().Welcome(Welcome(), &w);
  proto::Jobs m;
  m.bad = {{"x1", "job: unknown kind 'y'"}, {"", "job is not an object"}};
  Effects fx = Receive(m);
  const auto failures = Sent<proto::Failure>(fx);
  ASSERT_EQ(failures.size(), 1u);  // one without an id cannot be named
  EXPECT_EQ(failures[0].job, "x1");
  EXPECT_EQ(failures[0].kind, proto::FailureKind::kPermanent);
  EXPECT_EQ(failures[0].message, "malformed job: job: unknown kind 'y'");
  EXPECT_TRUE(Logged(fx, "refused a malformed job: job is not an object"));
}

TEST_F(WorkerBookTest, TasksCarryTheWelcomesTimeLimitAndSession) {
  proto::Welcome w = Welcome();
  Join(w);
  Effects plain = Receive(1);
  ASSERT_EQ(plain.run.size(), 1u);
  EXPECT_EQ(plain.run[0].timeout_s, 600);  // a scheduler from before time limits sends none
  EXPECT_EQ(plain.run[0].session, 1);
  w.job_timeout_s = std::numeric_limits<double>::infinity();
  Effects ignored;
  Book().Welcome(w, &ignored);
  EXPECT_EQ(Receive(1, "c").run[0].timeout_s, 600);
  w.job_timeout_s = 7;
  Book().Welcome(w, &ignored);
  EXPECT_EQ(Receive(1, "d").run[0].timeout_s, 7);
}

TEST_F(WorkerBookTest, ResultsOfAnEarlierSessionAreDropped) {
  Join();
  Receive(3);
  Effects waiting = Compute({Done("b0")});
  EXPECT_TRUE(Sent<proto::Results>(waiting).empty());
  Effects fx;
  Book().Bye(proto::MakeBye(proto::ByeReason::kUnknownSession), Now(), &fx);
  EXPECT_EQ(Book().results_waiting(), 0u);  // the session that would take it is gone
  Tick();
  Book().Seen(Now());
  Book().Welcome(Welcome(), &fx);
  Effects stale;
  Book().Computed(1, Done("b1"), Now(), &stale);
  Book().Flush(Now() + 1, &stale);
  EXPECT_TRUE(stale.sends.empty());
  EXPECT_EQ(Book().completed(), 1);
}

}  // namespace
}  // namespace vida::worker
