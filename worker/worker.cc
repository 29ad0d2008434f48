#include "worker/worker.h"

#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <random>
#include <thread>
#include <utility>
#include <vector>
#include <zmq_addon.hpp>

#include "engine/common/check.h"
#include "engine/common/overloaded.h"
#include "proto/curve.h"
#include "proto/messages.h"
#include "worker/worker_book.h"

namespace vida::worker {

namespace {

std::string HostName() {
  char buf[256] = {0};
  if (gethostname(buf, sizeof buf - 1) != 0) return "unknown";
  return buf;
}

// A task as a compute thread runs it: the book's, with the runner of its session's WELCOME.
struct Work {
  Task task;
  std::shared_ptr<const JobRunner> runner;
};

// What the compute threads did since the I/O thread last looked.
struct Report {
  std::vector<std::pair<long, std::string>> started;  // (session, job) begun
  std::vector<std::pair<long, JobOutcome>> done;      // (session, outcome) finished
};

// The compute threads and their queue. Each thread wakes the I/O thread's poll through its own
// PUSH socket when it finishes a task (the outcome itself is in the Report).
// Thread-safe: Add, TakeQueued, Clear and Collect from the I/O thread while the threads run.
class Pool {
 public:
  // Every socket is made here, before any thread starts: a failure (too many open files) is an
  // exception of the constructor, not a std::terminate on a compute thread.
  Pool(zmq::context_t& ctx, int threads, const std::string& wake) {
    std::vector<zmq::socket_t> pushes;
    for (int i = 0; i < threads; ++i) {
      zmq::socket_t& push = pushes.emplace_back(ctx, zmq::socket_type::push);
      push.set(zmq::sockopt::linger, 0);
      push.connect(wake);
    }
    for (zmq::socket_t& push : pushes)
      threads_.emplace_back([this, p = std::move(push)]() mutable { Compute(p); });
  }
  // Drops the queue; waits for the tasks running.
  ~Pool() {
    {
      std::lock_guard<std::mutex> l(mu_);
      stopping_ = true;
      queue_.clear();
    }
    cv_.notify_all();
    for (auto& t : threads_) t.join();
  }
  void Add(std::vector<Work> work) {
    {
      std::lock_guard<std::mutex> l(mu_);
      for (Work& w : work) queue_.push_back(std::move(w));
    }
    if (work.size() == 1)
      cv_.notify_one();
    else
      cv_.notify_all();
  }
  // The ids of the tasks no thread has begun, taken out of the queue.
  std::vector<std::string> TakeQueued() {
    std::lock_guard<std::mutex> l(mu_);
    std::vector<std::string> ids;
    for (const Work& w : queue_) ids.push_back(w.task.job.id);
    queue_.clear();
    return ids;
  }
  void Clear() {
    std::lock_guard<std::mutex> l(mu_);
    queue_.clear();
  }
  // What happened since the last call (`r` is replaced).
  void Collect(Report* r) {
    r->started.clear();
    r->done.clear();
    std::lock_guard<std::mutex> l(mu_);
    std::swap(*r, report_);
  }

 private:
  void Compute(zmq::socket_t& push) {
    while (true) {
      Work w;
      {
        std::unique_lock<std::mutex> l(mu_);
        cv_.wait(l, [&] { return stopping_ || !queue_.empty(); });
        if (stopping_) return;
        w = std::move(queue_.front());
        queue_.pop_front();
        report_.started.emplace_back(w.task.session, w.task.job.id);
      }
      JobOutcome out = w.runner->Run(w.task.job, w.task.record.get(), w.task.timeout_s);
      {
        std::lock_guard<std::mutex> l(mu_);
        report_.done.emplace_back(w.task.session, std::move(out));
      }
      push.send(zmq::buffer(std::string_view("!")), zmq::send_flags::none);
    }
  }

  std::mutex mu_;
  std::condition_variable cv_;
  std::deque<Work> queue_;  // guarded by mu_
  bool stopping_ = false;   // guarded by mu_
  Report report_;           // guarded by mu_
  std::vector<std::thread> threads_;
};

zmq::socket_t Bound(zmq::context_t& ctx, const std::string& endpoint) {
  zmq::socket_t s(ctx, zmq::socket_type::pull);
  s.bind(endpoint);
  return s;
}

}  // namespace

Status CheckEndpoint(const std::string& e) {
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
  return Status::Ok();
}

// The I/O thread: sockets, the runner of the current model, and the book. Members in the order
// they are made (the pool's threads stop before the socket they wake is closed).
struct Worker::Impl {
  Worker& w;
  zmq::context_t& ctx;
  const WorkerOptions& o;
  const Clock& clock;
  const std::string name;
  const std::string wake;  // the compute threads' wake-up endpoint
  zmq::socket_t pull;
  Pool pool;
  WorkerBook book;
  std::unique_ptr<zmq::socket_t> dealer;
  std::unique_ptr<zmq::socket_t> monitor;  // CURVE handshake events (secure mode)
  bool handshake_reported = false;
  WorkerOptions::RunnerFactory make_runner;
  std::string runner_key;  // the model and integrator `runner` was made for
  std::shared_ptr<const JobRunner> runner;

  Impl(Worker& wk, zmq::context_t& c, const WorkerOptions& opt, const std::string& host)
      : w(wk),
        ctx(c),
        o(opt),
        clock(opt.clock ? *opt.clock : SystemClock::Default()),
        name(o.name.empty() ? host + ":" + std::to_string(getpid()) : o.name),
        wake("inproc://vida-worker-results-" + std::to_string(reinterpret_cast<uintptr_t>(this))),
        pull(Bound(c, wake)),
        pool(c, o.threads, wake),
        book(BookOptions{o.endpoint, name, host, static_cast<long>(getpid()), o.threads,
                         o.max_backoff_s, o.idle_exit_s, o.result_delay_s},
             clock.Monotonic()),
        make_runner(o.runner) {
    if (!make_runner) {
      const JobRunner::Options ro{o.allow_test_jobs, /*referee=*/false, &clock};
      make_runner = [ro](const nlohmann::json& model, const nlohmann::json& integrator) {
        return JobRunner::Make(model, integrator, ro);
      };
    }
  }

  void Log(const std::string& s) const {
    if (o.log) o.log(s);
  }

  double Now() const { return clock.Monotonic(); }

  // Never blocks: with no scheduler to take it (gone, or not there yet) a message is dropped;
  // the book notices the silence and reconnects.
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

  void Connect(long session) {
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
      // Watch the CURVE handshake: a refusal would otherwise look like a silent scheduler.
      monitor = proto::MonitorSocket(ctx, *dealer, "vida-worker-monitor-" + std::to_string(session),
                                     ZMQ_EVENT_HANDSHAKE_FAILED_NO_DETAIL |
                                         ZMQ_EVENT_HANDSHAKE_FAILED_PROTOCOL |
                                         ZMQ_EVENT_HANDSHAKE_FAILED_AUTH);
    }
    dealer->connect(o.endpoint);
  }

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

  // The runner of a WELCOME's model (made once per model); else why it cannot be made.
  std::optional<std::string> UseRunner(const proto::Welcome& m) {
    std::string key = m.model.dump() + m.integrator.dump();
    if (key == runner_key && runner) return std::nullopt;
    auto made = make_runner(m.model, m.integrator);
    if (!made) return made.error();
    runner = std::move(made).value();
    runner_key = std::move(key);
    return std::nullopt;
  }

  // In the order Effects states; returns its exit code, if any.
  std::optional<int> Apply(Effects& fx) {
    if (fx.disconnect) {
      pool.Clear();
      dealer.reset();
      monitor.reset();
    }
    if (fx.connect) Connect(fx.connect);
    if (!fx.run.empty()) {
      VIDA_CHECK(runner != nullptr, "the book runs jobs only in a session that has a WELCOME");
      std::vector<Work> work;
      work.reserve(fx.run.size());
      for (Task& t : fx.run) work.push_back({std::move(t), runner});
      pool.Add(std::move(work));
    }
    for (const proto::Message& m : fx.sends) Send(m);
    for (const std::string& line : fx.logs) Log(line);
    w.completed_.store(book.completed());
    return fx.exit;
  }

  // One message from the scheduler, as the book's event.
  void OnMessage(const proto::Message& m, double now, Effects* fx) {
    std::visit(Overloaded{
                   [&](const proto::Welcome& welcome) {
                     if (auto why = UseRunner(welcome))
                       book.Unusable(*why, fx);
                     else
                       book.Welcome(welcome, fx);
                   },
                   [&](const proto::Refuse& r) { book.Refused(r.reason, fx); },
                   [&](const proto::Jobs& j) { book.Jobs(j, fx); },
                   [&](const proto::Record& r) { book.Record(r, fx); },
                   [&](const proto::Heartbeat&) {},
                   [&](const proto::Bye& bye) { book.Bye(bye, now, fx); },
                   [&](const auto&) {  // a message only workers send
                     Log(std::string("ignored an unexpected ") + proto::Name(proto::TypeOf(m)));
                   },
               },
               m);
  }

  // Messages waiting on the socket (1000 at most); returns an exit code when one says leave.
  std::optional<int> ReadMessages() {
    for (int k = 0; dealer && k < 1000; ++k) {
      std::vector<zmq::message_t> parts;
      if (!zmq::recv_multipart(*dealer, std::back_inserter(parts), zmq::recv_flags::dontwait))
        break;
      std::vector<std::string> frames;
      for (auto& p : parts) frames.push_back(p.to_string());
      const auto m = proto::Decode(frames);
      const double now = Now();
      book.Seen(now);
      if (!m) {
        Log("ignored a bad message from the scheduler: " + m.error());
        continue;
      }
      Effects fx;
      OnMessage(*m, now, &fx);
      if (auto code = Apply(fx)) return code;
    }
    return std::nullopt;
  }

  int Loop() {
    Report report;
    while (true) {
      if (w.drain_.load() && !book.draining()) {
        Effects fx;
        book.Drain(pool.TakeQueued(), &fx);
        if (auto code = Apply(fx)) return *code;
      }
      {
        Effects fx;
        book.Tick(Now(), &fx);
        if (auto code = Apply(fx)) return *code;
      }
      zmq::pollitem_t items[2] = {{pull.handle(), 0, ZMQ_POLLIN, 0},
                                  {dealer ? dealer->handle() : nullptr, 0, ZMQ_POLLIN, 0}};
      try {
        zmq::poll(items, dealer ? 2 : 1, std::chrono::milliseconds(book.WaitMs(Now())));
      } catch (const zmq::error_t& e) {
        if (e.num() != EINTR) throw;
        continue;  // a signal (SIGTERM: drain), checked at the top of the loop
      }
      // Results first, so that a batch goes out with its credit.
      for (int k = 0; k < 100000; ++k) {
        zmq::message_t msg;
        if (!pull.recv(msg, zmq::recv_flags::dontwait)) break;
      }
      pool.Collect(&report);
      {
        Effects fx;
        const double now = Now();
        for (auto& [session, job] : report.started) book.Started(session, std::move(job));
        for (auto& [session, out] : report.done) book.Computed(session, std::move(out), now, &fx);
        book.Flush(Now(), &fx);
        Apply(fx);
      }
      if (monitor) ReadMonitor();
      if (auto code = ReadMessages()) return *code;
    }
  }
};

Worker::Worker(zmq::context_t& ctx, WorkerOptions options) : ctx_(ctx), o_(std::move(options)) {}
Worker::~Worker() = default;

int Worker::Run() {
  Impl impl(*this, ctx_, o_, HostName());
  return impl.Loop();
}

}  // namespace vida::worker
