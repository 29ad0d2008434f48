// WorkerBook: every decision a worker makes about its session with the scheduler and the jobs it
// holds, as a pure state machine (the worker side of the ZeroMQ guide's Paranoid Pirate pattern,
// without the sockets; scheduler/job_book.h is the scheduler side). It holds the session (idle,
// saying HELLO, active), the back-off, the jobs held (queued, running, parked), the record cache
// and the results not yet sent; it never reads a clock, a socket or a thread: each call takes
// the time (`now`, monotonic seconds) and appends what must follow to an Effects value, which the
// caller (the ZeroMQ shell, worker.cc, or a test) applies: a socket dropped or made, jobs for the
// compute threads, messages to send, log lines, the exit code.
//
// The rules (DESIGN.md, docs/reliability.md):
//  - connect: at once on start, then after each disconnect at now + the back-off, which starts
//    at kInitialBackoffS, doubles with each disconnect up to max_backoff_s and is reset by a
//    WELCOME. A session says HELLO (name, host, pid, threads) and is active after its WELCOME;
//    a scheduler's BYE (other than "campaign complete") reconnects at once;
//  - liveness: every message from the scheduler counts; with no word for more than heartbeat_s
//    x liveness (the WELCOME's, else 1 s x 3) the session is dropped: the jobs queued are
//    dropped, those running finish but their results are discarded (the scheduler re-leases
//    them), the results not sent are dropped;
//  - heartbeat: every heartbeat_s while connected, listing every job held and those a compute
//    thread has begun;
//  - credit: a window of threads x prefetch_per_thread jobs in hand (the WELCOME's prefetch):
//    the WELCOME asks for the whole window less what is held; every result and failure gives
//    back one credit (none once draining);
//  - parked jobs: a simulation job whose record is not cached waits for it; the first job of a
//    record asks for it (RECORD_REQUEST) once; a record whose samples do not hash to its name
//    is asked for again; the cache lasts across sessions;
//  - results: a result out of its physical range (proto::CheckResult) goes back as a retryable
//    failure; the others go in batches: a RESULT leaves when it holds kResultBatch results or
//    kResultBytes, when as many are done as are still held (the scheduler refills the window
//    while the rest run), result_delay_s after its first result, or at once while draining;
//  - drain: the jobs no compute thread has begun and the parked ones are handed back (DRAIN);
//    the worker finishes the others, sends their results and leaves (BYE drained, exit 0). A
//    drain with no active session exits at once;
//  - exits: 0 on "campaign complete", a drain, or idle_exit_s without a job held (BYE idle to
//    an active session); 1 when the scheduler refuses the worker or its WELCOME carries a model
//    this worker cannot run;
//  - a job that arrives outside an active session (no WELCOME, so no model to run it with) and
//    a malformed job are failed permanently, said back rather than dropped (a silent drop would
//    hold the job until its lease ran out); results of an earlier session are dropped.
//
// Not thread-safe: the worker's I/O thread owns it.
#pragma once

#include <map>
#include <memory>
#include <optional>
#include <string>
#include <unordered_set>
#include <vector>

#include "engine/motion/record.h"
#include "proto/messages.h"
#include "worker/job_runner.h"

namespace vida::worker {

struct BookOptions {
  std::string endpoint;          // the scheduler's (log lines)
  std::string name, host;        // HELLO: this worker's name and host
  long pid = 0;                  // HELLO: this process
  int threads = 1;               // HELLO: compute threads
  double max_backoff_s = 8.0;    // reconnect back-off cap (s)
  double idle_exit_s = 0;        // exit after this long without a job held (s); 0: never
  double result_delay_s = 0.02;  // the longest a finished result waits for its batch (s)
};

// A job for the compute threads, of session `session`.
struct Task {
  long session = 0;
  proto::Job job;
  std::shared_ptr<const motion::Record> record;  // kind "simulation": its record; else null
  double timeout_s = 600;                        // the WELCOME's job_timeout_s
};

// What must follow a call, applied in this order: the socket dropped, a socket made, the tasks
// queued, the messages sent, the lines logged, the exit.
struct Effects {
  // Drop the socket and the tasks no compute thread has begun (the session is over).
  bool disconnect = false;
  // A new socket to the scheduler for this session (its number, > 0; 0: none).
  long connect = 0;
  std::vector<Task> run;              // to the compute threads, in order
  std::vector<proto::Message> sends;  // on the socket, in order
  std::vector<std::string> logs;      // one line each
  std::optional<int> exit;            // leave: Worker::Run() returns this code
};

class WorkerBook {
 public:
  // Results per RESULT message at most, and about their size as JSON: the scheduler cuts an
  // inbound message beyond 8 MiB, and a harmonic result with many kept periods is ~5 MB alone.
  static constexpr size_t kResultBatch = 512;
  static constexpr size_t kResultBytes = 1u << 20;
  // The first reconnect back-off (s), and the longest wait between two ticks (ms).
  static constexpr double kInitialBackoffS = 0.25;
  static constexpr long kMaxWaitMs = 20;

  enum class State { kIdle, kHello, kActive };

  // The worker starts at `now` (monotonic s): its first Tick connects.
  WorkerBook(BookOptions options, double now);

  // The time passes: heartbeat, liveness, idle exit, the end of a drain, a connect due.
  void Tick(double now, Effects* fx);
  // How long (ms) the shell may wait for a message or a result before the next Tick: until the
  // oldest result not sent is due, kMaxWaitMs at most.
  long WaitMs(double now) const;

  // Any message from the scheduler, good or bad: it is alive.
  void Seen(double now);
  // WELCOME: the session is active; its parameters hold from now on. REQUIRES: the shell has a
  // runner for its model (else Unusable).
  void Welcome(const proto::Welcome& m, Effects* fx);
  // A WELCOME whose model or integrator this worker cannot run (`why`): exit 1.
  void Unusable(const std::string& why, Effects* fx);
  // REFUSE: exit 1.
  void Refused(const std::string& reason, Effects* fx);
  void Jobs(const proto::Jobs& m, Effects* fx);
  void Record(const proto::Record& m, Effects* fx);
  void Bye(const proto::Bye& m, double now, Effects* fx);

  // A compute thread has begun a task of `session`.
  void Started(long session, std::string job);
  // A compute thread has finished a task of `session` (at `now`).
  void Computed(long session, JobOutcome out, double now, Effects* fx);
  // After a round of Computed: the results due go (the batching rule).
  void Flush(double now, Effects* fx);

  // A drain (SIGTERM): `unstarted` are the tasks taken back from the compute queue, which no
  // thread had begun (REQUIRES: the shell took them so that none can begin).
  void Drain(const std::vector<std::string>& unstarted, Effects* fx);

  State state() const { return state_; }
  long session() const { return session_; }
  bool draining() const { return draining_; }
  double backoff() const { return backoff_; }
  double next_connect() const { return next_connect_; }
  // Jobs held: queued, running or parked.
  const std::unordered_set<std::string>& held() const { return held_; }
  // Jobs waiting for a record, by record hash.
  const std::map<std::string, std::vector<proto::Job>>& parked() const { return parked_; }
  size_t results_waiting() const { return results_.size(); }
  // Tasks a compute thread has begun and not finished, of any session.
  long running() const { return running_; }
  // Results accepted for sending (jobs completed), over every session.
  long completed() const { return completed_; }
  // The window: jobs the worker asks for beyond those held.
  long Capacity() const;

 private:
  void Connect(double now, Effects* fx);
  void Disconnect(const std::string& why, double now, Effects* fx);
  void Enqueue(const proto::Job& j, Effects* fx);
  void Fail(const std::string& job, proto::FailureKind kind, const std::string& message,
            Effects* fx);
  void SendResults(Effects* fx);
  bool ResultsDue(double now) const;
  void Log(Effects* fx, std::string line) const { fx->logs.push_back(std::move(line)); }

  BookOptions o_;
  State state_ = State::kIdle;
  long session_ = 0;
  bool draining_ = false;
  // Session timing (monotonic s): the last message received, the last heartbeat sent, the next
  // connect, the back-off after the next disconnect, the last time a job was held.
  double last_recv_ = 0, last_hb_ = 0, next_connect_ = 0, backoff_ = kInitialBackoffS;
  double busy_at_ = 0;
  // From the WELCOME.
  double heartbeat_s_ = 1.0;
  int liveness_ = 3;
  int prefetch_ = 2;
  double job_timeout_s_ = 600;

  std::map<std::string, std::shared_ptr<const motion::Record>> records_;  // hash -> record
  std::map<std::string, std::vector<proto::Job>> parked_;                 // waiting for a record
  std::unordered_set<std::string> held_;     // job ids queued, running or parked
  std::unordered_set<std::string> started_;  // held jobs a compute thread has begun
  long running_ = 0;                         // tasks begun and not finished, any session
  std::vector<proto::Result> results_;       // to send
  size_t results_bytes_ = 0;                 // their size, about (JSON)
  double first_result_ = 0;                  // when the oldest of them was done (monotonic s)
  long freed_ = 0;                           // credit to give back with them
  long completed_ = 0;
};

}  // namespace vida::worker
