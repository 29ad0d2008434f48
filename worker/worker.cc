#include "worker/worker.h"

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <random>
#include <thread>
#include <unordered_set>
#include <vector>
#include <zmq_addon.hpp>

#include "engine/common/format.h"
#include "engine/common/overloaded.h"
#include "engine/motion/record.h"
#include "proto/curve.h"
#include "proto/hash.h"
#include "proto/messages.h"
#include "worker/job_runner.h"

namespace vida::worker {

namespace {

std::string HostName() {
  char buf[256] = {0};
  if (gethostname(buf, sizeof buf - 1) != 0) return "unknown";
  return buf;
}

// What a compute thread hands the I/O thread: a result or a failure of one job, of a session.
struct Outcome : JobOutcome {
  long session = 0;
};

struct Task {
  long session = 0;
  proto::Job job;
  std::shared_ptr<const JobRunner> engine;  // from the WELCOME: immutable, shared
  std::shared_ptr<const motion::Record> record;
  double timeout_s = 600;  // the campaign's execution.job_timeout_s
};

}  // namespace

Expected<bool> CheckEndpoint(const std::string& e) {
  if (e.find("://") == std::string::npos) {
    const bool host_port = e.find(':') != std::string::npos;
    return Error{"'" + e + "' names no transport" +
                 (host_port ? ": did you mean tcp://" + e + "?" : ": give tcp://HOST:PORT")};
  }
  // libzmq parses it: a trial connect on a throwaway socket refuses what the worker's would.
  try {
    zmq::context_t ctx(1);
    zmq::socket_t probe(ctx, zmq::socket_type::dealer);
    probe.set(zmq::sockopt::linger, 0);
    probe.connect(e);
  } catch (const zmq::error_t& err) {
    return Error{"'" + e + "': " + err.what() + " (expected tcp://HOST:PORT)"};
  }
  return true;
}

struct Worker::Impl {
  Worker& w;
  zmq::context_t& ctx;
  const WorkerOptions& o;
  const Clock& clock;
  std::string name, host;
  std::string results_endpoint;

  std::mutex mu;
  std::condition_variable cv;
  std::deque<Task> queue;                   // guarded by mu
  bool stopping = false;                    // guarded by mu
  std::unordered_set<std::string> started;  // guarded by mu: jobs a compute thread has begun
  std::vector<Outcome> outcomes;            // guarded by mu: done, for the I/O thread
  std::atomic<int> running{0};
  std::vector<std::thread> threads;

  // I/O thread state.
  std::unique_ptr<zmq::socket_t> dealer;
  std::unique_ptr<zmq::socket_t> monitor;  // CURVE handshake events (secure mode)
  bool handshake_reported = false;
  zmq::socket_t pull;
  long session = 0;
  enum class State { kIdle, kHello, kActive } state = State::kIdle;
  double last_recv = 0, last_hb = 0, next_connect = 0, backoff = 0.25;
  double first_result = 0;  // when the oldest result not yet sent was done (monotonic s)
  double busy_at = 0;       // the last time the worker held a job (or started)
  double heartbeat_s = 1.0;
  int liveness = 3;
  int prefetch = 2;
  double job_timeout_s = 600;
  std::shared_ptr<const JobRunner> engine;
  std::string engine_key;
  std::map<std::string, std::shared_ptr<const motion::Record>> records;
  std::map<std::string, std::vector<proto::Job>> parked;  // waiting for a record
  std::unordered_set<std::string> held;                   // job ids queued or running
  std::vector<proto::Result> results;                     // to send
  size_t results_bytes = 0;                               // their size, about (JSON)
  long freed = 0;                                         // credit to give back
  bool draining = false;

  Impl(Worker& wk, zmq::context_t& c, const WorkerOptions& opt)
      : w(wk),
        ctx(c),
        o(opt),
        clock(opt.clock ? *opt.clock : SystemClock::Default()),
        pull(c, zmq::socket_type::pull) {
    host = HostName();
    name = o.name.empty() ? host + ":" + std::to_string(getpid()) : o.name;
    results_endpoint =
        "inproc://vida-worker-results-" + std::to_string(reinterpret_cast<uintptr_t>(this));
    pull.bind(results_endpoint);
    // Every socket made here, before any thread starts: a failure (too many open files) is an
    // exception out of Run(), not a std::terminate on a compute thread.
    std::vector<zmq::socket_t> pushes;
    for (int i = 0; i < o.threads; ++i) {
      zmq::socket_t& push = pushes.emplace_back(ctx, zmq::socket_type::push);
      push.set(zmq::sockopt::linger, 0);
      push.connect(results_endpoint);
    }
    for (zmq::socket_t& push : pushes)
      threads.emplace_back([this, p = std::move(push)]() mutable { Compute(p); });
  }

  ~Impl() {
    {
      std::lock_guard<std::mutex> l(mu);
      stopping = true;
      queue.clear();
    }
    cv.notify_all();
    for (auto& t : threads) t.join();
  }

  void Log(const std::string& s) const {
    if (o.log) o.log(s);
  }

  double Now() const { return clock.Monotonic(); }

  // ---- compute threads ----
  void Compute(zmq::socket_t& push) {
    while (true) {
      Task t;
      {
        std::unique_lock<std::mutex> l(mu);
        cv.wait(l, [&] { return stopping || !queue.empty(); });
        if (stopping) return;
        t = std::move(queue.front());
        queue.pop_front();
        started.insert(t.job.id);
        running.fetch_add(1);
      }
      Outcome out;
      static_cast<JobOutcome&>(out) = t.engine->Run(t.job, t.record.get(), t.timeout_s);
      out.session = t.session;
      {
        std::lock_guard<std::mutex> l(mu);
        outcomes.push_back(std::move(out));
      }
      // A wake-up for the I/O thread's poll; the outcome itself is in `outcomes`.
      push.send(zmq::buffer(std::string_view("!")), zmq::send_flags::none);
      running.fetch_sub(1);
    }
  }

  // ---- I/O thread ----
  // Never blocks: with no scheduler to take it (gone, or not there yet) a message is dropped;
  // the heartbeat logic notices the silence and reconnects.
  void Send(const proto::Message& m) {
    if (!dealer) return;
    const auto frames = proto::Encode(m);
    try {
      for (size_t i = 0; i < frames.size(); ++i) {
        const auto flags =
            (i + 1 < frames.size() ? zmq::send_flags::sndmore : zmq::send_flags::none) |
            zmq::send_flags::dontwait;
        if (!dealer->send(zmq::buffer(frames[i]), flags)) return;
      }
    } catch (const zmq::error_t& e) {
      Log(std::string("cannot send ") + proto::Name(proto::TypeOf(m)) + ": " + e.what());
    }
  }

  void Connect() {
    ++session;
    dealer = std::make_unique<zmq::socket_t>(ctx, zmq::socket_type::dealer);
    dealer->set(zmq::sockopt::linger, 0);
    dealer->set(zmq::sockopt::maxmsgsize, static_cast<int64_t>(proto::kMaxMessageBytes));
    dealer->set(zmq::sockopt::sndhwm, 100000);
    dealer->set(zmq::sockopt::rcvhwm, 100000);
    std::random_device rd;
    const std::string identity = name + "#" + std::to_string(session) + "-" + std::to_string(rd());
    dealer->set(zmq::sockopt::routing_id, identity);
    if (!o.server_key.empty()) {
      dealer->set(zmq::sockopt::curve_serverkey, o.server_key);
      dealer->set(zmq::sockopt::curve_publickey, o.public_key);
      dealer->set(zmq::sockopt::curve_secretkey, o.secret_key);
    }
    if (!o.server_key.empty()) {
      // Watch the CURVE handshake: a refusal would otherwise look like a silent scheduler.
      monitor = proto::MonitorSocket(ctx, *dealer, "vida-worker-monitor-" + std::to_string(session),
                                     ZMQ_EVENT_HANDSHAKE_FAILED_NO_DETAIL |
                                         ZMQ_EVENT_HANDSHAKE_FAILED_PROTOCOL |
                                         ZMQ_EVENT_HANDSHAKE_FAILED_AUTH);
    }
    dealer->connect(o.endpoint);
    state = State::kHello;
    last_recv = Now();
    Send(proto::Hello{name, host, static_cast<long>(getpid()), o.threads});
  }

  // Forget the session: queued jobs are dropped, running ones finish but their results are
  // discarded (the scheduler re-leases them).
  // Handshake failures of the CURVE link, said once per session with what to check.
  void ReadMonitor() {
    while (monitor) {
      const std::optional<proto::SocketEvent> ev = proto::NextEvent(*monitor);
      if (!ev) return;
      if (!handshake_reported) {
        Log(ev->event == ZMQ_EVENT_HANDSHAKE_FAILED_AUTH
                ? "the scheduler refused this worker's key: ask for it to be allowed (vida keys "
                  "allow on the scheduler)"
                : "the CURVE handshake with " + o.endpoint +
                      " failed: check that --keys holds the scheduler's own scheduler.pub and that "
                      "the scheduler runs with --keys");
        handshake_reported = true;
      }
    }
  }

  void Disconnect(const std::string& why) {
    Log("disconnected from " + o.endpoint + ": " + why);
    {
      std::lock_guard<std::mutex> l(mu);
      queue.clear();
      started.clear();
    }
    dealer.reset();
    monitor.reset();
    parked.clear();
    held.clear();
    results.clear();
    results_bytes = 0;
    freed = 0;
    state = State::kIdle;
    next_connect = Now() + backoff;
    backoff = std::min(backoff * 2, o.max_backoff_s);
  }

  long Capacity() const {
    long c = static_cast<long>(prefetch) * o.threads - static_cast<long>(held.size());
    return std::max(0L, c);
  }

  void Enqueue(const proto::Job& j) {
    Task t;
    t.session = session;
    t.job = j;
    t.engine = engine;
    t.timeout_s = job_timeout_s;
    if (j.kind == "simulation") t.record = records.at(j.record);
    {
      std::lock_guard<std::mutex> l(mu);
      queue.push_back(std::move(t));
    }
    cv.notify_one();
  }

  bool OnWelcome(const proto::Welcome& m) {
    heartbeat_s = m.heartbeat_s;
    liveness = static_cast<int>(m.liveness);
    prefetch = static_cast<int>(std::max(1L, m.prefetch_per_thread));
    // A scheduler from before job time limits sends none: keep the default.
    if (m.job_timeout_s && *m.job_timeout_s > 0 && std::isfinite(*m.job_timeout_s))
      job_timeout_s = *m.job_timeout_s;
    const std::string key = m.model.dump() + m.integrator.dump();
    if (key != engine_key) {
      auto e = JobRunner::Make(m.model, m.integrator, {o.allow_test_jobs, /*referee=*/false});
      if (!e) {
        Log("WELCOME carries a model this worker cannot use: " + e.error());
        return false;
      }
      engine = std::move(e).value();
      engine_key = key;
    }
    state = State::kActive;
    backoff = 0.25;
    Log("connected to " + o.endpoint + " (campaign " + m.campaign + ")");
    if (!draining) Send(proto::Credit{Capacity()});
    return true;
  }

  void OnJobs(const proto::Jobs& m) {
    for (const proto::Jobs::Bad& bad : m.bad) {
      // Said back, not dropped: a silent drop would hold the job until its lease ran out.
      Log("refused a malformed job: " + bad.error);
      if (!bad.id.empty())
        Send(proto::Failure{bad.id, proto::FailureKind::kPermanent, "malformed job: " + bad.error,
                            draining ? 0 : 1});
    }
    for (const proto::Job& j : m.jobs) {
      held.insert(j.id);
      if (j.kind == "simulation" && !records.count(j.record)) {
        auto& waiting = parked[j.record];
        if (waiting.empty()) Send(proto::RecordRequest{j.record});
        waiting.push_back(j);
        continue;
      }
      Enqueue(j);
    }
  }

  void OnRecord(const proto::Record& m) {
    const std::string& hash = m.hash;
    if (proto::RecordHash(m.dt, m.samples) != hash) {
      Log("record " + hash.substr(0, 12) + " arrived corrupted; asking again");
      Send(proto::RecordRequest{hash});
      return;
    }
    auto r = std::make_shared<motion::Record>();
    r->dt = m.dt;
    r->name = m.name;
    r->accel = m.samples;
    records[hash] = std::move(r);
    auto it = parked.find(hash);
    if (it == parked.end()) return;
    for (const proto::Job& j : it->second) Enqueue(j);
    parked.erase(it);
  }

  void OnComputed(Outcome out) {
    {
      std::lock_guard<std::mutex> l(mu);
      started.erase(out.job);
    }
    if (out.session != session || state != State::kActive) return;  // stale
    held.erase(out.job);
    if (out.result) {
      if (auto ok = proto::CheckResult(*out.result); !ok) {
        // Out of its physical range: said as a retryable failure (the scheduler charges an
        // attempt), not sent as a result the scheduler would count against this worker.
        Send(proto::Failure{out.job, proto::FailureKind::kRetryable, "bad result: " + ok.error(),
                            draining ? 0 : 1});
        return;
      }
      if (results.empty()) first_result = Now();
      // About its size as JSON: a row of ~30 numbers, and a harmonic orbit's samples.
      results_bytes +=
          700 + (out.result->harmonic ? 25 * out.result->harmonic->poincare.size() : 0);
      results.push_back(std::move(*out.result));
      ++freed;
      w.completed_.fetch_add(1);
    } else {
      Send(proto::Failure{
          out.job, out.retryable ? proto::FailureKind::kRetryable : proto::FailureKind::kPermanent,
          out.message, draining ? 0 : 1});
    }
  }

  void FlushResults() {
    if (results.empty() || state != State::kActive) return;
    Send(proto::Results{std::move(results), {}, draining ? 0 : freed});
    results.clear();
    results_bytes = 0;
    freed = 0;
  }

  void StartDrain() {
    draining = true;
    std::vector<std::string> returned;
    {
      std::lock_guard<std::mutex> l(mu);
      for (const Task& t : queue) returned.push_back(t.job.id);
      queue.clear();
    }
    for (auto& [hash, jobs] : parked)
      for (const auto& j : jobs) returned.push_back(j.id);
    parked.clear();
    for (const auto& id : returned) held.erase(id);
    Send(proto::Drain{returned});
    Log("draining: " + std::to_string(returned.size()) + " job(s) handed back, " +
        std::to_string(held.size()) + " to finish");
  }

  // Whether the results waiting should leave now: a full batch, as many done as still to run
  // (the scheduler refills the window while the rest run), nothing left to run, the delay
  // passed, or a drain.
  bool ResultsDue(double now) const {
    if (results.empty()) return false;
    return results.size() >= kResultBatch || results_bytes >= (1u << 20) ||
           results.size() >= held.size() || now - first_result >= o.result_delay_s || draining;
  }

  int Loop() {
    next_connect = Now();
    busy_at = Now();
    while (true) {
      const double now = Now();
      if (!held.empty()) busy_at = now;
      if (o.idle_exit_s > 0 && now - busy_at >= o.idle_exit_s && held.empty()) {
        Log("idle for " + Num(o.idle_exit_s) + " s (" +
            (state == State::kActive ? "no job from " : "no scheduler at ") + o.endpoint +
            "): exiting (--idle-exit)");
        if (state == State::kActive) Send(proto::Bye{proto::ByeReason::kOther, "idle"});
        return 0;
      }
      if (w.drain_.load() && !draining) {
        if (state != State::kActive) return 0;  // nothing held: just go
        StartDrain();
      }
      if (draining && held.empty() && running.load() == 0) {
        FlushResults();
        Send(proto::MakeBye(proto::ByeReason::kDrained));
        Log("drained; leaving");
        return 0;
      }
      if (state == State::kIdle) {
        if (draining) return 0;
        if (now >= next_connect) Connect();
      }
      zmq::pollitem_t items[2] = {{pull.handle(), 0, ZMQ_POLLIN, 0},
                                  {dealer ? dealer->handle() : nullptr, 0, ZMQ_POLLIN, 0}};
      const int n = dealer ? 2 : 1;
      // Wake when the oldest waiting result is due, 20 ms at most.
      long wait_ms = 20;
      if (!results.empty())
        wait_ms = std::clamp(std::lround((first_result + o.result_delay_s - now) * 1000), 0L, 20L);
      try {
        zmq::poll(items, n, std::chrono::milliseconds(wait_ms));
      } catch (const zmq::error_t& e) {
        if (e.num() != EINTR) throw;
        continue;  // a signal (SIGTERM: drain), checked at the top of the loop
      }
      // Results first, so that a batch goes out with its credit.
      for (int k = 0; k < 100000; ++k) {
        zmq::message_t msg;
        if (!pull.recv(msg, zmq::recv_flags::dontwait)) break;
      }
      std::vector<Outcome> done;
      {
        std::lock_guard<std::mutex> l(mu);
        done.swap(outcomes);
      }
      for (Outcome& out : done) {
        OnComputed(std::move(out));
        // The scheduler cuts an inbound message beyond 8 MiB: a batch goes at 1 MiB (a harmonic
        // result with many kept periods is ~5 MB on its own).
        if (results.size() >= kResultBatch || results_bytes >= (1u << 20)) FlushResults();
      }
      if (ResultsDue(Now())) FlushResults();
      if (monitor) ReadMonitor();
      if (dealer) {
        for (int k = 0; k < 1000; ++k) {
          std::vector<zmq::message_t> parts;
          if (!zmq::recv_multipart(*dealer, std::back_inserter(parts), zmq::recv_flags::dontwait))
            break;
          std::vector<std::string> frames;
          for (auto& p : parts) frames.push_back(p.to_string());
          auto m = proto::Decode(frames);
          last_recv = Now();
          if (!m) {
            Log("ignored a bad message from the scheduler: " + m.error());
            continue;
          }
          // Each type has its handler; false: leave with that exit code.
          const std::optional<int> exit = std::visit(
              Overloaded{
                  [&](const proto::Welcome& w) -> std::optional<int> {
                    if (!OnWelcome(w)) return 1;
                    return std::nullopt;
                  },
                  [&](const proto::Refuse& r) -> std::optional<int> {
                    Log("the scheduler refused this worker: " + r.reason);
                    return 1;
                  },
                  [&](const proto::Jobs& j) -> std::optional<int> {
                    OnJobs(j);
                    return std::nullopt;
                  },
                  [&](const proto::Record& r) -> std::optional<int> {
                    OnRecord(r);
                    return std::nullopt;
                  },
                  [&](const proto::Heartbeat&) -> std::optional<int> { return std::nullopt; },
                  [&](const proto::Bye& bye) -> std::optional<int> {
                    if (bye.reason == proto::ByeReason::kCampaignComplete) {
                      Log("campaign complete");
                      return 0;
                    }
                    Disconnect("scheduler said: " + bye.text);
                    next_connect = Now();
                    return std::nullopt;
                  },
                  [&](const auto&) -> std::optional<int> {  // a message only workers send
                    Log(std::string("ignored an unexpected ") + proto::Name(proto::TypeOf(*m)));
                    return std::nullopt;
                  },
              },
              *m);
          if (exit) return *exit;
          if (!dealer) break;
        }
      }
      const double t = Now();
      if (dealer && t - last_hb >= heartbeat_s) {
        last_hb = t;
        std::vector<std::string> now_running;
        {
          std::lock_guard<std::mutex> l(mu);
          for (const auto& id : started)
            if (held.count(id)) now_running.push_back(id);
        }
        Send(proto::Heartbeat{std::vector<std::string>(held.begin(), held.end()),
                              std::move(now_running)});
      }
      if (dealer && t - last_recv > heartbeat_s * liveness) {
        char why[64];
        std::snprintf(why, sizeof why, "no word from the scheduler for %.1f s", t - last_recv);
        Disconnect(why);
      }
    }
  }
};

Worker::Worker(zmq::context_t& ctx, WorkerOptions options) : ctx_(ctx), o_(std::move(options)) {}
Worker::~Worker() = default;

int Worker::Run() {
  Impl impl(*this, ctx_, o_);
  return impl.Loop();
}

}  // namespace vida::worker
