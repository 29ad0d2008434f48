// The scheduler: one event loop on one thread that owns a ZeroMQ ROUTER socket and the
// campaign database (DESIGN.md; the ZeroMQ guide's Paranoid Pirate pattern).
//
// Workers say HELLO, get the model in WELCOME, and ask for jobs with credit. Each job handed
// out is leased; a worker that misses `liveness` heartbeats is lost and its jobs go back to
// the queue; a lease not renewed by heartbeats for lease_s expires likewise. A job that
// loses its worker, or fails with a retryable error, is tried up to max_attempts times and
// then marked failed with the reason. Results are persisted as they arrive, keyed by job id:
// a duplicate result is counted and not stored twice. Restarting on the same database resumes
// where it stopped.
//
// Trust (DESIGN.md): a result or failure counts only from the session that holds the job's
// lease (one from a session whose lease expired or went to another worker is stale: counted and
// dropped); credit never exceeds threads x prefetch_per_thread jobs in hand; a heartbeat renews
// only the session's own leases; a result out of its physical range is a bad result. Sends
// never block the loop: a message to a peer whose pipe is full is dropped and counted.
//
// The decisions (peers, credit, leases, attempts, liveness, stale and duplicate results) are the
// JobBook's (scheduler/job_book.h); this class is the shell around it: the socket, CURVE, the
// connection monitor, the store and the clock.
//
// Not thread-safe except RequestStop(), which a signal handler may call.
#pragma once

#include <atomic>
#include <deque>
#include <functional>
#include <future>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <unordered_map>
#include <unordered_set>
#include <vector>
#include <zmq.hpp>
#include <zmq_addon.hpp>

#include "config/campaign_config.h"
#include "engine/common/clock.h"
#include "engine/motion/record.h"
#include "proto/messages.h"
#include "scheduler/connections.h"
#include "scheduler/job_book.h"
#include "store/store.h"
#include "store/trust.h"

namespace vida::scheduler {

struct Progress {
  long total = 0, done = 0, failed = 0, running = 0, pending = 0, duplicates = 0;
  int workers = 0;
  double elapsed_s = 0;
  double jobs_per_s = 0;  // results stored per second over the last few seconds
};

struct SchedulerOptions {
  std::string bind = "tcp://127.0.0.1:5555";
  config::ExecutionSpec execution;
  std::string campaign_name;
  nlohmann::json model_json, integrator_json;
  int prefetch_per_thread = 2;
  // Turns a stored job into the message a worker runs (benchmark options included).
  std::function<proto::Job(const store::JobRow&)> make_job;
  bool exit_when_done = true;
  std::function<void(const Progress&)> on_progress;  // called about twice a second
  std::function<void(const std::string&)> log;       // one line, no newline
  std::function<void()> on_bound;                    // after the socket is bound
  // CURVE: the keys folder (scheduler.key, allowed/*.pub); empty = no authentication.
  std::string keys_dir;
  int max_bad_messages = 3;  // protocol violations before a worker is dropped
  // The time (leases, liveness, throttles); null = the machine's. Must outlive the scheduler.
  const Clock* clock = nullptr;
  // The referee of a verification whose two results differ: runs the job here (the code a
  // worker runs; `record` for a simulation job) and returns its result or why it could not. The
  // worker whose result differs from the referee's is quarantined. Called on a thread of its
  // own, one dispute at a time. Null: the first worker is presumed wrong.
  std::function<Expected<proto::Result>(const proto::Job&, const motion::Record* record)> referee;
};

// A status request is answered from a summary at most this old (s), and a peer at most this
// often.
inline constexpr double kStatusEveryS = 0.5;

// How long a scheduler whose campaign is complete still answers HELLOs (s).
inline constexpr double kLateHelloWindow = 1.0;

class Scheduler {
 public:
  Scheduler(zmq::context_t& ctx, store::Store& store, SchedulerOptions options);
  ~Scheduler();

  // Runs until every job is done or failed (or RequestStop). Returns an error when the
  // socket cannot be bound or the database fails (disk full, read-only): the loop stops,
  // nothing stored is lost, and a restart resumes.
  //
  // With final = false the socket stays open and the workers are not dismissed, so that a
  // later stage can add jobs and Run() again; the last Run(true) says BYE.
  Status Run(bool final = true);
  void RequestStop() { stop_.store(true); }
  Progress progress() const;

 private:
  // What the shell keeps of a peer the book knows: for logging drops of messages to it.
  struct Link {
    std::string name;
    long dropped = 0, dropped_logged = 0;  // messages to it dropped (full pipe), and reported
  };

  double Now() const;                       // monotonic s
  double Wall() const;                      // s since the epoch (lease deadlines as stored)
  void Log(const std::string& line) const;  // escaped (proto::Printable): peers' names are in it
  // Never blocks: false (and counted against the peer) when its pipe is full or it has gone.
  bool Send(const std::string& identity, const proto::Message& m);
  bool SendFrames(const std::string& identity, const std::vector<std::string>& frames);
  // BYE to a session that never said HELLO, at most once per identity per heartbeat interval.
  void ByeUnknown(const std::string& identity);
  void LogDrops(double now);
  // One message from the socket, frame by frame; false when none is waiting. A message of more
  // frames or bytes than any legitimate one is read to its end and discarded (`oversized`).
  bool Receive(std::string* identity, std::vector<std::string>* frames, bool* oversized);
  // Run()'s parts. Bind: the socket made, secured (keys_dir) and bound. Resume: the queue
  // (re)read from the store (leases of an earlier run void) and the first jobs dispatched.
  // ReadMessages: up to kMessagesPerPoll messages handled (`item` polled for input); `*drained`
  // when every complete message was read. Dismiss: after the last stage, BYE to every worker,
  // the late HELLOs answered.
  Status Bind();
  Status Resume();
  Status ReadMessages(const zmq::pollitem_t& item, bool* drained);
  Status Dismiss();
  // After the campaign's end on a network endpoint: for kLateHelloWindow, every HELLO is
  // answered with `bye` (campaign complete) and its worker stored as finished.
  Status AnswerLateHellos(const proto::Message& bye);
  // Counts a protocol violation of a worker; at max_bad_messages it is dropped (BYE, its jobs
  // re-queued). Returns true when it was dropped.
  Expected<bool> Violation(const std::string& identity, const std::string& what);
  // Makes the book's decisions happen: store writes in order (`results` holds the results its
  // kComplete writes name), log lines, then the JOB messages (those that cannot be sent go
  // back to the book). Fails when the store does.
  Status Apply(Effects& fx, const std::vector<proto::Result>* results = nullptr);
  // The book's source: the store's pending jobs after window_ (an error is kept for Apply).
  std::vector<store::JobRow> ReadPending(size_t max);
  // One decoded message: a visit over the On* below (each asks the book, then applies).
  Status Handle(const std::string& identity, const proto::Message& m);
  Status OnHello(const std::string& identity, const proto::Hello& m, double now);
  Status OnCredit(const std::string& identity, const proto::Credit& m, double now);
  Status OnResults(const std::string& identity, const proto::Results& m, double now);
  // A check of a stored result by another worker (a kVerify write): compared bit for bit and
  // recorded; a mismatch quarantines the first worker and withdraws its results.
  Status Verify(const StoreWrite& w, const proto::Result& check);
  // The disputes whose referee has ruled, in order: each quarantines the worker(s) found wrong.
  Status SettleDisputes(bool wait);
  // Quarantines `worker` for `why` and withdraws every result it stored (its jobs run again).
  Status Convict(const std::string& worker, const std::string& job, const std::string& why);
  Status OnFailure(const std::string& identity, const proto::Failure& m, double now);
  Status OnHeartbeat(const std::string& identity, const proto::Heartbeat& m, double now);
  Status OnRecordRequest(const std::string& identity, const proto::RecordRequest& m);
  Status OnDrain(const std::string& identity, const proto::Drain& m);
  Status OnBye(const std::string& identity);
  // STATUS_REQUEST (vida status --connect): the summary of the database, from any peer, at most
  // one answer per kStatusEveryS to each (more often: dropped). The summary is read off the loop
  // (StartStatusRead) and the peers waiting for it are answered once it is there.
  Status OnStatusRequest(const std::string& identity);
  // Starts reading the summary on a thread of its own, with its own read-only connection to the
  // database, after a flush (the summary shows every write so far); a database in memory is read
  // here. No-op while a read runs.
  Status StartStatusRead(double now);
  void AnswerStatusRequests();  // when the read is done: the reply to every peer waiting
  // A REFUSE naming the version, in the header version of the peer's message `frames`.
  void RefuseVersion(const std::string& identity, const std::vector<std::string>& frames,
                     const std::string& why);
  // Liveness and leases (the book), heartbeats out, jobs to whoever has credit.
  Status Tick();
  void Report(bool force);
  Status Secure();  // CURVE server, ZAP handler and handshake monitor
  // One ZAP request, if one is waiting (false: none): admit allowed keys only, however many
  // connections their host holds.
  bool AnswerZap();
  void ReadMonitor();  // connections (conns_) and refused handshakes, with the peer's address
  // Logs a refusal; repeats from the same host and for the same reason (a client that keeps
  // reconnecting, or many connections of one host) are counted and logged at most every 10 s.
  // `detail` is shown, not part of the throttle's key.
  void LogRefusal(const std::string& host, const std::string& what, const std::string& detail = "");
  // Closes the connections that wait too long unauthenticated beyond their host's bound (conns_).
  void CloseWaiting();
  // Cuts the TCP connections holding messages that never end (frames marked MORE for ever), which
  // libzmq would hold in memory without limit: one holding more than a maximal message, and the
  // oldest while all hold more than a budget (conns_).
  void CutEndlessMessages();
  // shutdown(2) of a connection conns_ named, if its descriptor is still that TCP connection;
  // libzmq then closes it and frees what it held. Logged (throttled) with `why`.
  void Shut(const Connections::Close& c, const std::string& why);

  zmq::context_t& ctx_;
  store::Store& store_;
  SchedulerOptions o_;
  const Clock& clock_;
  std::unique_ptr<zmq::socket_t> sock_;
  std::unique_ptr<zmq::socket_t> zap_, monitor_;  // the ZAP handler: secure mode only
  Connections conns_;                             // by descriptor, from the monitor
  double last_held_check_ = 0;
  std::unordered_map<std::string, int> bad_;  // protocol violations per identity
  long refused_ = 0;                          // handshakes refused
  struct Refusals {
    double last_logged = -1e300;
    long unlogged = 0;
  };
  std::map<std::string, Refusals> refusals_;  // host + reason -> throttle
  std::atomic<bool> stop_{false};

  JobBook book_;                                  // peers, queue, leases: every decision
  long window_ = 0;                               // highest seq read from the store
  std::optional<Error> source_error_;             // the last failed read of ReadPending
  std::map<std::string, Link> links_;             // identity -> peer the book knows
  std::unordered_map<std::string, double> byes_;  // unknown identity -> last BYE (pruned by Tick)
  long unknown_dropped_ = 0, unknown_dropped_logged_ = 0;  // sends to sessions gone or unknown
  double last_drop_log_ = -1e300;
  long total_ = 0, done_ = 0, failed_ = 0, duplicates_ = 0, mismatches_ = 0;
  double started_ = 0, last_flush_ = 0, last_tick_ = 0, last_report_ = 0;
  std::deque<std::pair<double, long>> rate_;  // (time, done) samples
  // Verifications whose two results differ, waiting for the referee (oldest first).
  struct Dispute {
    store::VerificationRow row;
    dynamics::Outputs first;
    proto::Result check;
    std::future<Expected<proto::Result>> verdict;
  };
  std::deque<Dispute> disputes_;
  // Status requests (OnStatusRequest): the read under way, the peers waiting for it, the last
  // reply encoded and when its read began (monotonic s), the last answer to each peer.
  std::future<Expected<std::vector<std::string>>> status_read_;
  double status_read_at_ = 0;
  std::vector<std::string> status_waiting_;
  std::optional<std::vector<std::string>> status_frames_;
  double status_at_ = -1e300;
  std::unordered_map<std::string, double> status_asked_;
  long status_dropped_ = 0, status_dropped_logged_ = 0;  // requests more often than allowed
  double status_dropped_at_ = -1e300;                    // when they were last logged
};

}  // namespace vida::scheduler
