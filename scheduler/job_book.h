// JobBook: every decision the scheduler makes about workers and jobs, as a pure state machine
// (the Paranoid Pirate pattern of the ZeroMQ guide without the sockets). It holds the
// peers (their threads, credit and leases), the ready queue, the leases and the attempts; it
// never reads a clock, a socket or the database: each call takes the time (`now`, monotonic
// seconds) and appends what must follow to an Effects value, which the caller (the ZeroMQ shell,
// scheduler.cc, or a test) applies: store writes, jobs to send, log lines, peers gone.
//
// The rules (DESIGN.md, docs/reliability.md):
//  - credit: a peer never holds more than its window of jobs (leased + credit), and the window is
//    earned (slow start): it starts at min(threads x prefetch_per_thread, kInitialWindow) and
//    grows by one job for every result the book accepted from the session, so a peer that
//    returns nothing keeps its first few jobs whatever it declares. Within what it earned, the
//    window is threads x prefetch_per_thread until the book has measured how fast it returns
//    results, then enough for kHoldS of its measured rate (batched leases: a fast peer of
//    trivial jobs holds hundreds, one of minute-long simulations its threads x prefetch), never
//    more than threads x kMaxJobsPerThread nor kMaxWindow. The declared threads are an upper
//    bound, never a grant; the rate is the book's own count over its clock;
//  - a lease ends at now + lease_s and is renewed only by its holder's heartbeat `held` list;
//  - a lease also has an age limit that no heartbeat renews: job_timeout_s, plus the time the
//    jobs held before it take at the peer's measured rate (kAgeSlack x ahead / rate; with no rate
//    yet, job_timeout_s per round of `threads` jobs ahead), plus heartbeat_s x liveness. A lease
//    past it is revoked (charged, the job goes to another worker) and the peer's earned window
//    starts again from kInitialWindow;
//  - a failure (FAILURE, a bad result, a lost worker's running job, a revoked or expired lease)
//    is attributed to the worker (by name) and the job is retried on a worker that has not
//    failed it; it is failed for good when max_attempts distinct workers failed it, or when no
//    other worker is connected to retry it on and the failure was permanent or its attempts
//    reached max_attempts. A job waiting for another worker that no connected one may take is
//    settled by Tick the same way;
//  - a worker whose failures run well above the rest of the campaign's (at least
//    kQuarantineMinFailures, a share of at least kQuarantineShare of its outcomes and
//    kQuarantineRatio times the others', who have at least kQuarantineMinFailures outcomes) is
//    quarantined: no more jobs for any session of that name; the jobs it holds go back
//    uncharged;
//  - verification: with probability verify_fraction (the book's own seeded generator, which a
//    peer cannot predict) a job just completed by worker A is leased again to a worker of
//    another name; its answer is a kVerify write, which the shell compares with A's stored
//    result; on a mismatch the shell calls Mismatch(), which quarantines A;
//  - a peer silent for more than heartbeat_s x liveness is lost; of its jobs, only those that may
//    have been running are charged an attempt (its last heartbeat's `running`, else the first
//    `threads` it held in the order they were sent); the others go back uncharged;
//  - a job charged max_attempts times is failed with the reason and "(attempt N of M)"; one
//    charged less goes to the back of the queue, one handed back uncharged to the front;
//  - a result or failure counts only from the session holding the lease (else stale: counted,
//    dropped), except a session's own second answer to a job it completed: a duplicate, which
//    the store counts and does not store twice.
//
// Jobs come from a Source (the store's pending rows, in order), read when the queue runs low;
// a restart reads them again (leases of a previous run are void: the store made them pending).
//
// Not thread-safe: one event loop owns it.
#pragma once

#include <deque>
#include <functional>
#include <map>
#include <optional>
#include <random>
#include <string>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include "store/store.h"

namespace vida::scheduler {

struct BookOptions {
  double lease_s = 3600.0;             // a lease not renewed for this long expires (s)
  double heartbeat_s = 1.0;            // heartbeat interval (s)
  int liveness = 3;                    // heartbeats missed before a peer is lost
  int max_attempts = 3;                // attempts before a job is failed
  int prefetch_per_thread = 2;         // jobs in hand per worker thread (values below 1 count as 1)
  double job_timeout_s = 600;          // the base of a lease's age limit (s)
  double verify_fraction = 0;          // share of completed jobs run again on another worker (0..1)
  unsigned long long verify_seed = 1;  // the generator that picks them
};

// A store write the book has decided; the shell makes it, in order.
struct StoreWrite {
  enum class Kind {
    kLease,     // seq leased to `worker` with `attempts`; deadline: wall time + lease_s
    kRequeue,   // seq pending again with `attempts`, `reason`
    kFail,      // seq failed after `attempts`, `reason`
    kComplete,  // result number `item` of the call for seq, by `worker`, with `attempts`
    kWorker,    // worker `worker` now has `status` (left, lost, draining, quarantined)
    // Result number `item` of the call is `worker`'s check of seq, whose stored result came from
    // `first_worker`: the shell compares them (and calls Mismatch when they differ).
    kVerify,
    // `worker` is quarantined for `reason` (after `attempts` failures of `item` outcomes).
    kQuarantine,
  };
  Kind kind = Kind::kLease;
  long seq = 0;
  int attempts = 0;
  std::string worker, reason, status;
  size_t item = 0;
  bool duplicate = false;    // kComplete: the session's second answer (the store keeps the first)
  std::string first_worker;  // kVerify
  std::optional<store::JobRow> job;  // kVerify: the job checked
};

struct Effects {
  struct Jobs {
    std::string identity;          // to this peer
    std::vector<std::string> ids;  // one JOB message: these leased jobs (JobBook::lease)
  };
  std::vector<StoreWrite> writes;
  std::vector<Jobs> sends;
  std::vector<std::string> logs;  // one line each
  std::vector<std::string> gone;  // identities of peers removed (left, lost, dropped)
};

class JobBook {
 public:
  // Up to `max` more pending jobs after those already returned (fewer: no more for now).
  using Source = std::function<std::vector<store::JobRow>(size_t max)>;
  // Jobs per JOB message, and the queue's refill thresholds.
  static constexpr size_t kJobsPerMessage = 256;
  static constexpr size_t kLowWater = 4096, kRefill = 8192;
  // Completed jobs a session remembers, to tell its duplicates from stale results.
  static constexpr size_t kRecentResults = 1024;
  // Batched leases: a peer's window holds kHoldS of its measured rate of results (s), measured
  // over intervals of at least kRateEveryS (s), within threads x kMaxJobsPerThread and
  // kMaxWindow jobs (a heartbeat lists them all: 8192 ids are ~300 kB).
  static constexpr double kHoldS = 0.25, kRateEveryS = 0.2;
  static constexpr long kMaxJobsPerThread = 512, kMaxWindow = 8192;
  // Slow start: the most jobs a session holds before it has returned any result.
  static constexpr long kInitialWindow = 8;
  // A lease's age limit allows this many times the measured time of the jobs held before it.
  static constexpr double kAgeSlack = 4.0;
  // Quarantine: failures of a worker before it can be judged, the share of its outcomes they must
  // be, and how many times the rest of the campaign's share.
  static constexpr long kQuarantineMinFailures = 10;
  static constexpr double kQuarantineShare = 0.5, kQuarantineRatio = 4.0;

  // What the book knows of a worker (by name, across its sessions).
  struct WorkerStats {
    long outcomes = 0, failures = 0;         // results accepted + failures attributed; failures
    std::optional<std::string> quarantined;  // why, once quarantined
  };
  struct Peer {
    std::string identity, name;
    int threads = 1;
    long credit = 0;
    double last_seen = 0;
    bool draining = false;
    std::unordered_set<std::string> jobs;     // leased to this peer
    std::deque<std::string> order;            // the same, in the order sent (lazily pruned)
    std::unordered_set<std::string> running;  // running at its last heartbeat
    // Its last completed jobs (id -> seq), bounded by kRecentResults.
    std::unordered_map<std::string, long> completed;
    std::deque<std::string> completed_order;
    bool credit_capped = false;    // logged once per session
    long window = 0;               // jobs it may hold now (Window), as last granted
    long peak_window = 0;          // the largest window granted this session
    long accepted = 0;             // results accepted from this session
    double rate = 0;               // results per second, measured (0: not yet)
    double rate_since = 0;         // start of the current measuring interval (monotonic s)
    long accepted_since = 0;       // `accepted` then
    long earned = 0;               // slow start: the window it has earned by results returned
    WorkerStats* stats = nullptr;  // its name's entry of workers() (a std::map: stable)
  };
  struct Lease {
    std::string identity;  // the holder
    double deadline = 0;   // monotonic s (renewed by heartbeats)
    double leased_at = 0;  // monotonic s
    double revoke_at = 0;  // monotonic s: the age limit (never renewed)
    int attempts = 0;      // this one included
    store::JobRow job;
    // A verification lease: `first_worker` stored the job's result; this one checks it.
    bool verify = false;
    std::string first_worker;
  };

  JobBook(BookOptions options, Source source);

  // Forgets the queue and where the source ended, then reads it again (Run after a restart or
  // between stages). Leases in memory stay.
  void Restart();
  // Reads the source when the queue is below kLowWater.
  void Refill();

  // A HELLO. A peer of the same identity is lost first ("reconnected"). Returns the refusal
  // reason when it cannot join (threads outside 1..4096), else nullopt.
  std::optional<std::string> Hello(const std::string& identity, const std::string& name,
                                   long threads, double now, Effects* fx);
  // Any message from a known peer: it is alive.
  void Seen(const std::string& identity, double now);
  // More credit (capped at the peer's window), then jobs to it. The window is re-measured here
  // (`now`); when it has grown, the growth is credit too.
  void Credit(const std::string& identity, long credit, double now, Effects* fx);
  // One good result of a RESULT message, `item` its index there.
  void Result(const std::string& identity, const std::string& job, size_t item, Effects* fx);
  // A result that failed validation: its job is charged only when this peer holds it.
  void BadResult(const std::string& identity, const std::string& job, const std::string& why,
                 Effects* fx);
  void Failure(const std::string& identity, const std::string& job, bool retryable,
               const std::string& message, Effects* fx);
  // `held` renews the peer's own leases; `running` says which may be running.
  void Heartbeat(const std::string& identity, const std::vector<std::string>& held,
                 const std::vector<std::string>* running, double now);
  // The peer leaves after its jobs: no more credit; `returned` go back uncharged, in front.
  void Drain(const std::string& identity, const std::vector<std::string>& returned, Effects* fx);
  // BYE from the peer: its jobs go back uncharged.
  void Leave(const std::string& identity, Effects* fx);
  // The peer is gone (`why` is logged); the jobs that may have run are charged.
  void Lose(const std::string& identity, const std::string& why, Effects* fx);
  // Jobs of a JOB message that could not be sent (the peer's pipe is full): back uncharged,
  // and the peer gets no more until it asks again.
  void Unsent(const std::string& identity, const std::vector<std::string>& ids, Effects* fx);
  // Peers silent too long are lost; expired and revoked leases are charged and re-queued; jobs
  // waiting for a worker that no connected one may take are settled (module comment).
  void Tick(double now, Effects* fx);
  // A verification found that `worker`'s result of `job` differs from another worker's: the
  // worker is quarantined (its sessions get no more jobs; what they hold goes back).
  void Mismatch(const std::string& worker, const std::string& job, Effects* fx);
  // Jobs made pending again outside the source (results withdrawn): to the front of the queue.
  void Readd(std::vector<store::JobRow> jobs);
  // Jobs to every peer with credit (some may have come back).
  void DispatchAll(double now, Effects* fx);
  // Results from sessions the book does not know (they never said HELLO).
  void CountStale(long n) { stale_ += n; }

  // Nothing queued, leased or left in the source.
  // Verifications wait only while a connected worker may take them.
  bool Finished() const;
  const Peer* peer(const std::string& identity) const;
  // The jobs `p` may hold (leased + credit), from its threads and its measured rate.
  long Window(const Peer& p) const;
  const std::map<std::string, Peer>& peers() const { return peers_; }
  const Lease* lease(const std::string& job) const;
  size_t leased() const { return leases_.size(); }
  size_t queued() const { return queue_.size() + retry_.size(); }
  long stale() const { return stale_; }
  long duplicates() const { return duplicates_; }
  // Completed jobs picked for verification when no other worker was there to check them.
  long unverified() const { return unverified_; }
  size_t verifications_waiting() const { return verify_.size(); }
  size_t retries_waiting() const { return retry_.size(); }
  const std::map<std::string, WorkerStats>& workers() const { return stats_; }
  bool quarantined(const std::string& name) const;

 private:
  void AddCredit(Peer& p, long credit, double now, Effects* fx);
  void Dispatch(Peer& p, double now, Effects* fx);
  // Who is to blame for a lease that ends without a result: nobody (handed back, unsent, left),
  // its holder for a failure that may pass (a retryable failure, a lost worker, an expired or
  // revoked lease, a bad result), or its holder for one that will not (a permanent failure).
  enum class Blame { kNone, kRetryable, kPermanent };
  void Requeue(const std::string& job, const std::string& reason, Blame blame, Effects* fx);
  void Remove(const std::string& identity, bool left, const std::string& why, Effects* fx);
  // A job failed by a worker, out of its lease: failed for good or waiting in retry_.
  void Retry(store::JobRow job, int attempts, const std::string& reason, Blame blame, Effects* fx);
  // The next job for `p` (verifications first, then the queue, then the retries it may take).
  std::optional<Lease> Next(const Peer& p);
  void Give(Peer& p, Lease l, double now, size_t* batch, Effects* fx);
  void Outcome(const std::string& name, bool failed, Effects* fx);
  void Outcome(const std::string& name, WorkerStats& s, bool failed, Effects* fx);
  void Quarantine(const std::string& name, const std::string& reason, Effects* fx);
  // Whether a connected, non-quarantined, non-draining peer whose name is not in `failed_on`
  // exists.
  bool AnyOther(const std::unordered_set<std::string>& failed_on) const;
  bool Eligible(const Peer& p, const std::string& job) const;
  double AgeLimit(const Peer& p) const;

  struct RetryInfo {
    std::unordered_set<std::string> failed_on;  // workers (by name) that failed the job
    bool anyone = false;     // no other worker was there: its own failed workers may take it
    bool permanent = false;  // its last failure was permanent
    std::string reason;      // its last failure
  };
  struct Verification {  // a check to hand out
    store::JobRow job;
    std::string first_worker;
  };

  BookOptions o_;
  Source source_;
  bool exhausted_ = false;
  std::deque<store::JobRow> queue_;                    // ready to hand out
  std::deque<store::JobRow> retry_;                    // failed by some worker, waiting for another
  std::deque<Verification> verify_;                    // completed jobs to run again elsewhere
  std::unordered_map<std::string, Lease> leases_;      // job id -> lease
  std::map<std::string, Peer> peers_;                  // identity -> peer (ordered: stable ticks)
  std::unordered_map<std::string, int> attempts_;      // attempts of jobs re-queued in memory
  std::unordered_map<std::string, RetryInfo> failed_;  // job id -> its failures (in retry_)
  std::map<std::string, WorkerStats> stats_;           // worker name -> outcomes
  long outcomes_ = 0, failures_ = 0;                   // of every worker
  std::mt19937_64 rng_;
  long stale_ = 0, duplicates_ = 0, unverified_ = 0;
};

}  // namespace vida::scheduler
