#include "scheduler/scheduler.h"

#include <linux/sockios.h>
#include <linux/tcp.h>
#include <netdb.h>
#include <sys/ioctl.h>
#include <sys/resource.h>
#include <sys/socket.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <random>

#include "engine/common/format.h"
#include "engine/common/overloaded.h"
#include "proto/curve.h"
#include "proto/peer_text.h"
#include "scheduler/status_summary.h"
#include "store/trust.h"

namespace vida::scheduler {

namespace {

// Sessions that never said HELLO and were sent a BYE in the last heartbeat interval; beyond
// this many (a flood of identities) no more BYEs go out until Tick forgets the old ones.
constexpr size_t kMaxByes = 4096;
// Messages read from the socket before the loop looks at stop_, the store and the clock.
constexpr int kMessagesPerPoll = 4096;
// The longest legitimate message a worker sends: header, body (RECORD: samples), plus the
// routing identity the ROUTER prepends.
constexpr size_t kMaxFrames = 4;
// Drops of messages to a full pipe are logged at most this often (s).
constexpr double kDropLogEvery = 10.0;
// A connection that has not completed its ZMTP/CURVE handshake in this time is closed (ms):
// an idle connection holds a file descriptor and nothing else until then.
constexpr int kHandshakeMs = 5000;
// ZAP requests answered before the loop reads messages again: every connection waits for its
// answer in its handshake, so the loop answers all waiting (a Slurm node's workers start at once).
constexpr int kZapPerPoll = 1024;
// Refusal throttles remembered (one per host and reason); beyond, the stale ones are forgotten.
constexpr size_t kMaxRefusalKeys = 1024;
constexpr double kRefusalLogEvery = 10.0;
// How often the loop looks at what its connections hold and at those waiting to authenticate,
// against Connections::Limits (s).
constexpr double kHeldCheckEvery = 0.05;
// Peers whose last status answer is remembered (the rate limit) and peers waiting for a
// summary; beyond, requests are dropped until the old entries expire.
constexpr size_t kMaxStatusPeers = 4096;

// Raises the soft limit on open files to the hard one: each connection, idle ones included,
// holds a descriptor, and at the soft limit (often 1024) accept() fails and libzmq's listener
// spins on the pending connection. Returns a line for the log, empty when nothing changed.
std::string RaiseFileLimit() {
  rlimit lim{};
  if (getrlimit(RLIMIT_NOFILE, &lim) != 0 || lim.rlim_cur >= lim.rlim_max) return "";
  const rlim_t before = lim.rlim_cur;
  lim.rlim_cur = lim.rlim_max == RLIM_INFINITY ? std::max<rlim_t>(before, 1 << 20) : lim.rlim_max;
  if (setrlimit(RLIMIT_NOFILE, &lim) != 0) return "";
  return "open-file limit raised from " + std::to_string(before) + " to " +
         std::to_string(lim.rlim_cur);
}

// The STATUS reply of the campaign in `st`, encoded; thread-safe for a store of its own.
Expected<std::vector<std::string>> StatusFrames(store::Store& st) {
  auto summary = StatusSummary(st);
  if (!summary) return Error{summary.error()};
  try {
    return proto::Encode(proto::StatusReply{std::move(summary).value()});
  } catch (const nlohmann::json::exception& e) {
    return Error{std::string("a value the summary cannot encode (") + e.what() + ")"};
  }
}

// Whether descriptor `fd` is still the connection from `address` (host:port): the monitor's
// DISCONNECTED may not have been read yet, and the descriptor reused.
bool StillConnectedTo(int fd, const std::string& address) {
  sockaddr_storage sa{};
  socklen_t len = sizeof sa;
  char host[NI_MAXHOST], port[NI_MAXSERV];
  if (getpeername(fd, reinterpret_cast<sockaddr*>(&sa), &len) != 0 ||
      getnameinfo(reinterpret_cast<sockaddr*>(&sa), len, host, sizeof host, port, sizeof port,
                  NI_NUMERICHOST | NI_NUMERICSERV) != 0)
    return false;
  return address == std::string(host) + ":" + port;
}

// What the kernel received on a TCP connection (TCP_INFO), and of it, what libzmq has not read
// yet (SIOCINQ).
const Connections::Kernel kKernel = {
    [](int fd) -> std::optional<unsigned long long> {
      tcp_info ti{};
      socklen_t len = sizeof ti;
      if (getsockopt(fd, IPPROTO_TCP, TCP_INFO, &ti, &len) != 0 || len < sizeof ti)
        return std::nullopt;
      return ti.tcpi_bytes_received;
    },
    [](int fd) -> unsigned long long {
      int queued = 0;
      return ioctl(fd, SIOCINQ, &queued) == 0 && queued > 0 ? queued : 0;
    },
};

}  // namespace

Scheduler::Scheduler(zmq::context_t& ctx, store::Store& store, SchedulerOptions options)
    : ctx_(ctx),
      store_(store),
      o_(std::move(options)),
      clock_(o_.clock ? *o_.clock : SystemClock::Default()),
      book_(BookOptions{o_.execution.lease_s, o_.execution.heartbeat_s, o_.execution.liveness,
                        o_.execution.max_attempts, o_.prefetch_per_thread,
                        o_.execution.job_timeout_s, o_.execution.verify_fraction,
                        o_.execution.verify_seed ? *o_.execution.verify_seed
                                                 : std::random_device{}()},
            [this](size_t max) { return ReadPending(max); }) {}

Scheduler::~Scheduler() = default;

double Scheduler::Now() const { return clock_.Monotonic(); }

double Scheduler::Wall() const { return clock_.Wall(); }

void Scheduler::Log(const std::string& line) const {
  if (o_.log) o_.log(proto::Printable(line));
}

bool Scheduler::Send(const std::string& identity, const proto::Message& m) {
  return SendFrames(identity, proto::Encode(m));
}

bool Scheduler::SendFrames(const std::string& identity, const std::vector<std::string>& frames) {
  bool sent = false;
  try {
    // With ROUTER_MANDATORY a full pipe says EAGAIN on the identity frame (an empty result
    // here) instead of blocking; once that frame is in, the pipe takes the whole message
    // (its high-water mark counts messages).
    if (sock_->send(zmq::buffer(identity), zmq::send_flags::sndmore | zmq::send_flags::dontwait)) {
      for (size_t i = 0; i < frames.size(); ++i)
        sock_->send(zmq::buffer(frames[i]),
                    (i + 1 < frames.size() ? zmq::send_flags::sndmore : zmq::send_flags::none) |
                        zmq::send_flags::dontwait);
      sent = true;
    }
  } catch (const zmq::error_t&) {
    // EHOSTUNREACH: the peer has gone; liveness will notice.
  }
  if (!sent) {
    auto l = links_.find(identity);
    ++(l != links_.end() ? l->second.dropped : unknown_dropped_);
  }
  return sent;
}

void Scheduler::ByeUnknown(const std::string& identity) {
  const double now = Now();
  auto it = byes_.find(identity);
  if (it != byes_.end() && now - it->second < o_.execution.heartbeat_s) return;
  if (it == byes_.end() && byes_.size() >= kMaxByes) return;
  byes_[identity] = now;
  Send(identity, proto::MakeBye(proto::ByeReason::kUnknownSession));
}

void Scheduler::LogDrops(double now) {
  if (now - last_drop_log_ < kDropLogEvery) return;
  bool logged = false;
  for (auto& [id, p] : links_) {
    if (p.dropped == p.dropped_logged) continue;
    Log(std::to_string(p.dropped - p.dropped_logged) + " message(s) to worker " + p.name +
        " dropped: it does not read them (its pipe is full)");
    p.dropped_logged = p.dropped;
    logged = true;
  }
  if (unknown_dropped_ != unknown_dropped_logged_) {
    Log(std::to_string(unknown_dropped_ - unknown_dropped_logged_) +
        " message(s) to sessions that have gone or do not read were dropped");
    unknown_dropped_logged_ = unknown_dropped_;
    logged = true;
  }
  if (logged) last_drop_log_ = now;
}

bool Scheduler::Receive(std::string* identity, std::vector<std::string>* frames, bool* oversized) {
  zmq::message_t part;
  if (!sock_->recv(part, zmq::recv_flags::dontwait)) return false;
  // ZeroMQ delivers a message whole: once its first frame is here, the others are too.
  *identity = part.to_string();
  frames->clear();
  *oversized = false;
  size_t bytes = 0, count = 1;  // the identity frame is the ROUTER's, not the peer's
  int fd = -1;
  while (part.more()) {
    if (!sock_->recv(part, zmq::recv_flags::none)) break;
    if (fd < 0) fd = zmq_msg_get(part.handle(), ZMQ_SRCFD);  // -1 off TCP (inproc, embedded)
    bytes += part.size();
    if (++count > kMaxFrames || bytes > proto::kMaxMessageBytes) *oversized = true;
    if (!*oversized) frames->push_back(part.to_string());
  }
  if (*oversized) frames->clear();
  conns_.Read(fd, bytes, static_cast<long>(count - 1));
  return true;
}

Expected<bool> Scheduler::Violation(const std::string& identity, const std::string& what) {
  const JobBook::Peer* p = book_.peer(identity);
  if (!p || ++bad_[identity] < o_.max_bad_messages) return false;
  // A worker that keeps breaking the protocol is not trusted with jobs: it is dropped.
  const std::string name = p->name;
  Send(identity, proto::MakeBye(proto::ByeReason::kMalformed));
  Effects fx;
  book_.Lose(identity, "sent " + std::to_string(o_.max_bad_messages) + " malformed messages", &fx);
  if (auto r = Apply(fx); !r) return r.as_error();
  Log("dropped worker " + name + ": malformed messages (the last: " + what + ")");
  return true;
}

Progress Scheduler::progress() const {
  Progress p;
  p.total = total_;
  p.done = done_;
  p.failed = failed_;
  p.running = static_cast<long>(book_.leased());
  p.pending = std::max(0L, total_ - done_ - failed_ - p.running);
  p.duplicates = duplicates_;
  p.workers = static_cast<int>(book_.peers().size());
  p.elapsed_s = Now() - started_;
  if (rate_.size() >= 2 && rate_.back().first > rate_.front().first)
    p.jobs_per_s =
        (rate_.back().second - rate_.front().second) / (rate_.back().first - rate_.front().first);
  return p;
}

void Scheduler::Report(bool force) {
  const double now = Now();
  if (!force && now - last_report_ < 0.5) return;
  last_report_ = now;
  rate_.emplace_back(now, done_ + failed_);
  while (rate_.size() > 2 && now - rate_.front().first > 5.0) rate_.pop_front();
  if (o_.on_progress) o_.on_progress(progress());
}

std::vector<store::JobRow> Scheduler::ReadPending(size_t max) {
  auto jobs = store_.PendingJobs(window_, static_cast<int>(max));
  if (!jobs) {
    source_error_ = Error{jobs.error()};
    return {};
  }
  if (!jobs->empty()) window_ = jobs->back().seq;
  return std::move(jobs).value();
}

namespace {}  // namespace

void Scheduler::RefuseVersion(const std::string& identity, const std::vector<std::string>& frames,
                              const std::string& why) {
  // In the peer's own version when it is a plain number, so that an older worker can read it
  // (its REFUSE has the same single field in every version) and exit saying why.
  const int version = proto::HeaderVersion(frames).value_or(proto::kVersion);
  const std::vector<std::string> out = proto::Encode(proto::Refuse{why}, version);
  try {
    if (sock_->send(zmq::buffer(identity), zmq::send_flags::sndmore | zmq::send_flags::dontwait)) {
      sock_->send(zmq::buffer(out[0]), zmq::send_flags::sndmore | zmq::send_flags::dontwait);
      sock_->send(zmq::buffer(out[1]), zmq::send_flags::dontwait);
    }
  } catch (const zmq::error_t&) {
    // The peer has gone.
  }
}

Status Scheduler::OnStatusRequest(const std::string& identity) {
  // Any peer that got through the handshake (CURVE when on) may ask. The summary is read at most
  // once per kStatusEveryS, off the loop, and each peer is answered at most that often, so that
  // readers in a loop cost the campaign little whatever the size of the database.
  const double now = Now();
  if (status_asked_.size() >= kMaxStatusPeers)
    for (auto it = status_asked_.begin(); it != status_asked_.end();)
      it = now - it->second >= kStatusEveryS ? status_asked_.erase(it) : std::next(it);
  const auto asked = status_asked_.find(identity);
  if ((asked != status_asked_.end() && now - asked->second < kStatusEveryS) ||
      (asked == status_asked_.end() && status_asked_.size() >= kMaxStatusPeers)) {
    ++status_dropped_;
    return Status::Ok();
  }
  status_asked_[identity] = now;
  if (status_frames_ && now - status_at_ < kStatusEveryS) {
    SendFrames(identity, *status_frames_);
    return Status::Ok();
  }
  if (status_waiting_.size() < kMaxStatusPeers) status_waiting_.push_back(identity);
  return StartStatusRead(now);
}

Status Scheduler::StartStatusRead(double now) {
  if (status_read_.valid()) return Status::Ok();
  if (auto f = store_.Flush(); !f) return f;  // the summary shows every write so far
  last_flush_ = now;
  status_read_at_ = now;
  const std::string path = store_.path();
  if (path.empty() || path == ":memory:") {
    // Nobody else can open it: read here (tests and in-memory campaigns only).
    std::promise<Expected<std::vector<std::string>>> here;
    here.set_value(StatusFrames(store_));
    status_read_ = here.get_future();
  } else {
    status_read_ = std::async(std::launch::async, [path]() -> Expected<std::vector<std::string>> {
      auto st = store::Store::OpenReadOnly(path);
      if (!st) return Error{st.error()};
      return StatusFrames(**st);
    });
  }
  AnswerStatusRequests();
  return Status::Ok();
}

void Scheduler::AnswerStatusRequests() {
  if (!status_read_.valid() ||
      status_read_.wait_for(std::chrono::seconds(0)) != std::future_status::ready)
    return;
  Expected<std::vector<std::string>> summary = status_read_.get();
  std::vector<std::string> frames;
  if (summary) {
    status_frames_ = std::move(summary).value();
    status_at_ = status_read_at_;
    frames = *status_frames_;
  } else {
    Log("cannot summarise the campaign for a status request: " + summary.error());
    frames = proto::Encode(proto::Refuse{"status: " + summary.error()});
  }
  for (const std::string& identity : status_waiting_) SendFrames(identity, frames);
  status_waiting_.clear();
  if (status_dropped_ > status_dropped_logged_ &&
      status_read_at_ - status_dropped_at_ >= kDropLogEvery) {
    Log(std::to_string(status_dropped_ - status_dropped_logged_) +
        " status request(s) dropped: each peer is answered at most once every " +
        Num(kStatusEveryS) + " s");
    status_dropped_logged_ = status_dropped_;
    status_dropped_at_ = status_read_at_;
  }
}

Status Scheduler::Handle(const std::string& identity, const proto::Message& m) {
  if (std::holds_alternative<proto::StatusRequest>(m)) return OnStatusRequest(identity);
  if (!book_.peer(identity) && !std::holds_alternative<proto::Hello>(m)) {
    if (const auto* r = std::get_if<proto::Results>(&m))
      book_.CountStale(static_cast<long>(r->results.size() + r->bad.size()));
    if (!std::holds_alternative<proto::Bye>(m)) ByeUnknown(identity);
    return Status::Ok();
  }
  const double now = Now();
  book_.Seen(identity, now);
  return std::visit(Overloaded{
                        [&](const proto::Hello& h) { return OnHello(identity, h, now); },
                        [&](const proto::Credit& c) { return OnCredit(identity, c, now); },
                        [&](const proto::Results& r) { return OnResults(identity, r, now); },
                        [&](const proto::Failure& f) { return OnFailure(identity, f, now); },
                        [&](const proto::Heartbeat& h) { return OnHeartbeat(identity, h, now); },
                        [&](const proto::RecordRequest& r) { return OnRecordRequest(identity, r); },
                        [&](const proto::Drain& d) { return OnDrain(identity, d); },
                        [&](const proto::Bye&) { return OnBye(identity); },
                        [&](const auto&) {  // a message only the scheduler sends
                          Log("unexpected " + std::string(proto::Name(proto::TypeOf(m))) +
                              " from worker " + book_.peer(identity)->name);
                          return Status::Ok();
                        },
                    },
                    m);
}

Status Scheduler::OnHello(const std::string& identity, const proto::Hello& m, double now) {
  Effects fx;
  const auto refused = book_.Hello(identity, m.worker, m.threads, now, &fx);
  VIDA_RETURN_IF_ERROR(Apply(fx));
  if (refused) {
    Send(identity, proto::Refuse{*refused});
    return Status::Ok();
  }
  if (auto r = store_.UpsertWorker(m.worker, m.host, m.pid, static_cast<int>(m.threads),
                                   book_.quarantined(m.worker) ? "quarantined" : "active");
      !r)
    return r;
  links_[identity] = Link{m.worker};
  proto::Welcome w;
  w.campaign = o_.campaign_name;
  w.heartbeat_s = o_.execution.heartbeat_s;
  w.liveness = o_.execution.liveness;
  w.job_timeout_s = o_.execution.job_timeout_s;
  w.prefetch_per_thread = o_.prefetch_per_thread;
  w.model = o_.model_json;
  w.integrator = o_.integrator_json;
  Send(identity, w);
  return Status::Ok();
}

Status Scheduler::OnCredit(const std::string& identity, const proto::Credit& m, double now) {
  Effects fx;
  book_.Credit(identity, m.credit, now, &fx);
  return Apply(fx);
}

Status Scheduler::OnHeartbeat(const std::string& identity, const proto::Heartbeat& m, double now) {
  // "held": every job the worker has (renews their leases); "running": those started.
  static const std::vector<std::string> kNone;
  book_.Heartbeat(identity, m.held ? *m.held : kNone, m.running ? &*m.running : nullptr, now);
  return Status::Ok();
}

Status Scheduler::OnRecordRequest(const std::string& identity, const proto::RecordRequest& m) {
  proto::Record rec;
  rec.hash = m.hash;
  auto found = store_.RecordSamples(m.hash, &rec.dt, &rec.samples, &rec.name);
  if (!found) return Status(found);
  if (!*found) {
    Log("worker " + book_.peer(identity)->name + " asked for an unknown record " +
        m.hash.substr(0, 12));
    return Status::Ok();
  }
  Send(identity, rec);
  return Status::Ok();
}

Status Scheduler::OnDrain(const std::string& identity, const proto::Drain& m) {
  Effects fx;
  book_.Drain(identity, m.returned, &fx);
  return Apply(fx);
}

Status Scheduler::OnBye(const std::string& identity) {
  Effects fx;
  book_.Leave(identity, &fx);
  return Apply(fx);
}

namespace {

store::ResultRow Row(const proto::Result& r, long seq, int attempts, const std::string& worker) {
  store::ResultRow row;
  static_cast<dynamics::Outputs&>(row) = r;  // every engine output (result_schema.h)
  row.job_seq = seq;
  row.job_id = r.job;
  row.cpu_s = r.cpu_s;
  row.worker = worker;
  row.attempts = attempts;
  if (r.harmonic) {
    row.harmonic = store::HarmonicOutcome{r.harmonic->orbit_period, r.harmonic->n_imp_kept,
                                          r.harmonic->poincare};
  }
  return row;
}

}  // namespace

Status Scheduler::Apply(Effects& fx, const std::vector<proto::Result>* results) {
  const double wall = Wall();
  for (size_t i = 0; i < fx.writes.size(); ++i) {
    const StoreWrite& w = fx.writes[i];
    switch (w.kind) {
      case StoreWrite::Kind::kLease: {
        // Consecutive jobs leased to one worker with the same attempts: one statement.
        size_t last = i;
        while (last + 1 < fx.writes.size() &&
               fx.writes[last + 1].kind == StoreWrite::Kind::kLease &&
               fx.writes[last + 1].seq == fx.writes[last].seq + 1 &&
               fx.writes[last + 1].attempts == w.attempts && fx.writes[last + 1].worker == w.worker)
          ++last;
        if (auto r = store_.LeaseRange(w.seq, fx.writes[last].seq, w.worker,
                                       wall + o_.execution.lease_s, w.attempts);
            !r)
          return r;
        i = last;
        break;
      }
      case StoreWrite::Kind::kRequeue:
        VIDA_RETURN_IF_ERROR(store_.Requeue(w.seq, w.attempts, w.reason));
        break;
      case StoreWrite::Kind::kFail:
        VIDA_RETURN_IF_ERROR(store_.Fail(w.seq, w.attempts, w.reason));
        ++failed_;
        break;
      case StoreWrite::Kind::kComplete: {
        // The consecutive completions (a RESULTS message's): one batch.
        size_t last = i;
        while (last + 1 < fx.writes.size() &&
               fx.writes[last + 1].kind == StoreWrite::Kind::kComplete)
          ++last;
        std::vector<store::ResultRow> rows;
        rows.reserve(last - i + 1);
        for (size_t k = i; k <= last; ++k) {
          const StoreWrite& c = fx.writes[k];
          VIDA_CHECK(results && c.item < results->size(), "a completion without its result");
          rows.push_back(Row((*results)[c.item], c.seq, c.attempts, c.worker));
        }
        auto stored = store_.CompleteBatch(rows);
        if (!stored) return Error{stored.error()};
        for (const bool s : *stored) ++(s ? done_ : duplicates_);
        i = last;
        break;
      }
      case StoreWrite::Kind::kWorker:
        if (auto r = store_.TouchWorker(
                w.worker, book_.quarantined(w.worker) ? std::string("quarantined") : w.status);
            !r)
          return r;
        break;
      case StoreWrite::Kind::kVerify: {
        VIDA_CHECK(results && w.item < results->size(), "a verification without its result");
        VIDA_RETURN_IF_ERROR(Verify(w, (*results)[w.item]));
        break;
      }
      case StoreWrite::Kind::kQuarantine:
        if (auto r = store::RecordQuarantine(
                store_, {w.worker, w.reason, w.attempts, static_cast<long>(w.item), 0, Wall()});
            !r)
          return Error{r.error()};
        break;
    }
  }
  for (const std::string& line : fx.logs) Log(line);
  for (const std::string& id : fx.gone) {
    links_.erase(id);
    bad_.erase(id);
  }
  if (source_error_) {
    Error e = std::move(*source_error_);
    source_error_.reset();
    return e;
  }
  for (const Effects::Jobs& batch : fx.sends) {
    proto::Jobs m;
    m.jobs.reserve(batch.ids.size());
    for (const std::string& id : batch.ids) {
      // Leased by this call; skipped if the same call took the lease back (the peer was lost).
      const JobBook::Lease* l = book_.lease(id);
      if (l && l->identity == batch.identity) m.jobs.push_back(o_.make_job(l->job));
    }
    if (m.jobs.empty() || Send(batch.identity, m)) continue;
    // It does not read (its pipe is full): the jobs never left, so they go back uncharged, and
    // it gets no more until it asks again.
    Effects back;
    book_.Unsent(batch.identity, batch.ids, &back);
    VIDA_RETURN_IF_ERROR(Apply(back));
  }
  return Status::Ok();
}

Status Scheduler::Verify(const StoreWrite& w, const proto::Result& check) {
  auto stored = store::StoredOutputs(store_, w.seq);
  if (!stored) return Error{stored.error()};
  store::VerificationRow v{w.seq, check.job, w.first_worker, w.worker, "match", std::nullopt};
  if (!*stored || (*stored)->worker != w.first_worker) {
    v.outcome = "withdrawn";  // the first result has gone since (its worker was found lying)
    return Status(store::RecordVerification(store_, v));
  }
  v.detail = store::FirstDifference((*stored)->outputs, check);
  if (!v.detail) return Status(store::RecordVerification(store_, v));
  v.outcome = "mismatch";
  ++mismatches_;
  Log("verification of job " + check.job.substr(0, 12) + ": " + w.first_worker + "'s result " +
      "differs from " + w.worker + "'s (" + *v.detail + ")" +
      (o_.referee ? "; the scheduler runs it to tell which is wrong" : ""));
  Dispute d{std::move(v), (*stored)->outputs, check, {}};
  if (!o_.referee) {
    // No referee: the first result is presumed wrong.
    d.row.wrong_worker = d.row.first_worker;
    VIDA_RETURN_IF_ERROR(store::RecordVerification(store_, d.row));
    return Convict(
        d.row.first_worker, d.row.job_id,
        "its result of job " + d.row.job_id.substr(0, 12) + " differs from another worker's");
  }
  VIDA_CHECK(w.job.has_value(), "a verification without its job");
  std::shared_ptr<motion::Record> record;
  if (w.job->kind == "simulation") {
    record = std::make_shared<motion::Record>();
    auto found =
        store_.RecordSamples(w.job->record_hash, &record->dt, &record->accel, &record->name);
    if (!found) return Error{found.error()};
    if (!*found) record.reset();
  }
  d.verdict = std::async(std::launch::async, [referee = o_.referee, job = o_.make_job(*w.job),
                                              record] { return referee(job, record.get()); });
  disputes_.push_back(std::move(d));
  return Status::Ok();
}

Status Scheduler::SettleDisputes(bool wait) {
  while (!disputes_.empty()) {
    Dispute& d = disputes_.front();
    if (!wait && d.verdict.wait_for(std::chrono::seconds(0)) != std::future_status::ready)
      return Status::Ok();
    const Expected<proto::Result> ruling = d.verdict.get();
    Dispute settled = std::move(d);
    disputes_.pop_front();
    store::VerificationRow& v = settled.row;
    const std::string job = v.job_id.substr(0, 12);
    if (!ruling) {
      // Nobody is convicted on a ruling that could not be made; the stored result stands.
      v.detail = *v.detail + "; the referee could not run it: " + ruling.error();
      VIDA_RETURN_IF_ERROR(store::RecordVerification(store_, v));
      Log("verification of job " + job + " left open: the referee could not run it (" +
          ruling.error() + ")");
      continue;
    }
    const bool first_right = !store::FirstDifference(*ruling, settled.first);
    const bool check_right = !store::FirstDifference(*ruling, settled.check);
    std::vector<std::string> wrong;
    if (!first_right) wrong.push_back(v.first_worker);
    if (!check_right) wrong.push_back(v.checking_worker);
    v.wrong_worker = wrong.size() == 2   ? v.first_worker + "," + v.checking_worker
                     : wrong.size() == 1 ? wrong[0]
                                         : std::string();
    VIDA_RETURN_IF_ERROR(store::RecordVerification(store_, v));
    for (const std::string& worker : wrong)
      if (auto r = Convict(
              worker, v.job_id,
              "its result of job " + job + " differs from the scheduler's own run (verification)");
          !r)
        return r;
  }
  return Status::Ok();
}

Status Scheduler::Convict(const std::string& worker, const std::string& job,
                          const std::string& why) {
  if (book_.quarantined(worker)) return Status::Ok();
  Effects fx;
  book_.Mismatch(worker, job, &fx);
  for (StoreWrite& w : fx.writes)
    if (w.kind == StoreWrite::Kind::kQuarantine) w.reason = why;
  VIDA_RETURN_IF_ERROR(Apply(fx));
  // Every result of a worker found lying is withdrawn and its job run again.
  auto jobs =
      store_.WithdrawResults(worker, "result withdrawn: worker " + worker + " failed verification");
  if (!jobs) return Error{jobs.error()};
  const long n = static_cast<long>(jobs->size());
  VIDA_RETURN_IF_ERROR(store::AddWithdrawn(store_, worker, n));
  done_ -= n;
  book_.Readd(std::move(jobs).value());
  Log("withdrew the " + std::to_string(n) + " result(s) of worker " + worker +
      ": their jobs run again on other workers");
  return Status::Ok();
}

Status Scheduler::OnResults(const std::string& identity, const proto::Results& m, double now) {
  Effects fx;
  // In the order sent: a bad result may get the peer dropped, and what follows it is not read.
  size_t good = 0, bad = 0;
  for (size_t pos = 0; pos < m.results.size() + m.bad.size(); ++pos) {
    if (bad < m.bad.size() && m.bad[bad].position == pos) {
      const proto::Results::Bad& b = m.bad[bad++];
      book_.BadResult(identity, b.job, b.error, &fx);
      VIDA_RETURN_IF_ERROR(Apply(fx, &m.results));
      fx = Effects{};
      auto dropped = Violation(identity, "bad result: " + b.error);
      if (!dropped) return Status(dropped);
      if (*dropped) return Status::Ok();
      continue;
    }
    book_.Result(identity, m.results[good].job, good, &fx);
    ++good;
  }
  book_.Credit(identity, m.credit, now, &fx);
  return Apply(fx, &m.results);
}

Status Scheduler::OnFailure(const std::string& identity, const proto::Failure& m, double now) {
  Effects fx;
  book_.Failure(identity, m.job, m.kind == proto::FailureKind::kRetryable, m.message, &fx);
  book_.Credit(identity, m.credit, now, &fx);
  return Apply(fx);
}

Status Scheduler::Tick() {
  const double now = Now();
  Effects fx;
  book_.Tick(now, &fx);
  VIDA_RETURN_IF_ERROR(Apply(fx));
  for (auto it = byes_.begin(); it != byes_.end();)
    it = now - it->second >= o_.execution.heartbeat_s ? byes_.erase(it) : std::next(it);
  LogDrops(now);
  const proto::Message hb = proto::Heartbeat{};
  for (const auto& [id, p] : book_.peers()) {
    Send(id, hb);
    const char* status = book_.quarantined(p.name) ? "quarantined"
                         : p.draining              ? "draining"
                                                   : "active";
    VIDA_RETURN_IF_ERROR(store_.TouchWorker(p.name, status));
  }
  // Jobs may have come back while every worker was busy.
  Effects more;
  book_.DispatchAll(now, &more);
  return Apply(more);
}

Status Scheduler::Bind() {
  sock_ = std::make_unique<zmq::socket_t>(ctx_, zmq::socket_type::router);
  sock_->set(zmq::sockopt::router_mandatory, 1);
  sock_->set(zmq::sockopt::maxmsgsize, static_cast<int64_t>(proto::kMaxMessageBytes));
  sock_->set(zmq::sockopt::linger, 500);
  sock_->set(zmq::sockopt::sndhwm, 100000);
  sock_->set(zmq::sockopt::rcvhwm, 100000);
  sock_->set(zmq::sockopt::handshake_ivl, kHandshakeMs);
  if (const std::string raised = RaiseFileLimit(); !raised.empty()) Log(raised);
  if (!o_.keys_dir.empty()) {
    if (auto r = Secure(); !r) {
      sock_.reset();
      return r;
    }
  } else {
    // Connections and their file descriptors, for CutEndlessMessages.
    monitor_ = proto::MonitorSocket(
        ctx_, *sock_,
        "vida-scheduler-monitor-" + std::to_string(reinterpret_cast<std::uintptr_t>(this)),
        ZMQ_EVENT_ACCEPTED | ZMQ_EVENT_DISCONNECTED);
  }
  try {
    sock_->bind(o_.bind);
  } catch (const zmq::error_t& e) {
    sock_.reset();
    return Error{"cannot bind " + o_.bind + ": " + e.what()};
  }
  if (o_.on_bound) o_.on_bound();
  return Status::Ok();
}

Status Scheduler::Resume() {
  // (Re)read the queue: a later stage may have added jobs.
  window_ = 0;
  rate_.clear();
  auto reset = store_.ResetLeases();
  if (!reset) return Error{reset.error()};
  if (*reset > 0)
    Log(std::to_string(*reset) + " job(s) leased by a previous run are pending again");
  auto counts = store_.Counts();
  if (!counts) return Error{counts.error()};
  total_ = counts->total;
  done_ = counts->done;
  failed_ = counts->failed;
  duplicates_ = 0;
  {
    Effects fx;
    book_.Restart();
    book_.DispatchAll(Now(), &fx);
    if (auto r = Apply(fx); !r) return r.as_error();
  }
  last_tick_ = last_flush_ = Now();
  Report(true);
  return Status::Ok();
}

Status Scheduler::ReadMessages(const zmq::pollitem_t& item, bool* drained) {
  std::string identity;
  bool oversized = false;
  std::vector<std::string> frames;
  *drained = !(item.revents & ZMQ_POLLIN);  // every complete message read
  // stop_ is looked at between messages: a flood cannot keep SIGTERM waiting.
  for (int n = 0; n < kMessagesPerPoll && (item.revents & ZMQ_POLLIN) && !stop_.load(); ++n) {
    if (!Receive(&identity, &frames, &oversized)) {
      *drained = true;
      break;
    }
    const JobBook::Peer* p = book_.peer(identity);
    const std::string who = p ? "worker " + p->name : std::string("an unknown peer");
    if (oversized) {
      Log("discarded a message from " + who + ": more than " + std::to_string(kMaxFrames - 1) +
          " frames or " + std::to_string(proto::kMaxMessageBytes) + " bytes");
      VIDA_RETURN_IF_ERROR(Violation(identity, "an oversized message"));
      continue;
    }
    if (frames.empty()) continue;
    auto msg = proto::Decode(frames);
    if (!msg) {
      Log("refused a message from " + who + ": " + msg.error());
      if (msg.code() == ErrorCode::kProtocolVersion) RefuseVersion(identity, frames, msg.error());
      VIDA_RETURN_IF_ERROR(Violation(identity, msg.error()));
      continue;
    }
    if (auto r = Handle(identity, *msg); !r) return r.as_error();
  }
  return Status::Ok();
}

Status Scheduler::Dismiss() {
  const proto::Message bye = proto::MakeBye(proto::ByeReason::kCampaignComplete);
  for (const auto& [id, p] : book_.peers()) {
    Send(id, bye);
    VIDA_RETURN_IF_ERROR(store_.TouchWorker(p.name, "finished"));
  }
  VIDA_RETURN_IF_ERROR(store_.Flush());
  VIDA_RETURN_IF_ERROR(AnswerLateHellos(bye));
  if (book_.stale() > 0)
    Log(std::to_string(book_.stale()) +
        " stale result(s) or failure(s) from sessions not holding the job were dropped");
  return Status::Ok();
}

Status Scheduler::Run(bool final) {
  started_ = Now();
  if (!sock_) VIDA_RETURN_IF_ERROR(Bind());
  VIDA_RETURN_IF_ERROR(Resume());
  while (!stop_.load()) {
    if (auto r = SettleDisputes(/*wait=*/false); !r) return r.as_error();
    if (o_.exit_when_done && book_.Finished() && disputes_.empty()) break;
    // The monitor exists whenever the ZAP handler does (secure mode); absent sockets are left
    // out of the poll (a null socket would mean file descriptor 0).
    zmq::pollitem_t items[3] = {{sock_->handle(), 0, ZMQ_POLLIN, 0},
                                {monitor_ ? monitor_->handle() : nullptr, 0, ZMQ_POLLIN, 0},
                                {zap_ ? zap_->handle() : nullptr, 0, ZMQ_POLLIN, 0}};
    const long timeout_ms =
        std::max(1L, std::lround(std::min(0.05, o_.execution.heartbeat_s / 4) * 1000));
    try {
      zmq::poll(items, zap_ ? 3 : monitor_ ? 2 : 1, std::chrono::milliseconds(timeout_ms));
    } catch (const zmq::error_t& e) {
      if (e.num() == EINTR) continue;  // a signal: the loop checks stop_
      return Error{std::string("polling: ") + e.what()};
    }
    if (zap_ && (items[2].revents & ZMQ_POLLIN))
      for (int n = 0; n < kZapPerPoll; ++n)
        if (!AnswerZap()) break;
    if (monitor_ && (items[1].revents & ZMQ_POLLIN)) ReadMonitor();
    AnswerStatusRequests();
    bool drained = false;
    VIDA_RETURN_IF_ERROR(ReadMessages(items[0], &drained));
    const double now = Now();
    // Only once the complete messages are read does a connection's surplus mean a message
    // that never ends.
    if (drained && now - last_held_check_ >= kHeldCheckEvery) {
      CutEndlessMessages();
      CloseWaiting();
      last_held_check_ = now;
    }
    if (store_.pending_writes() >= o_.execution.batch_size || now - last_flush_ > 0.05) {
      VIDA_RETURN_IF_ERROR(store_.Flush());
      last_flush_ = now;
    }
    if (now - last_tick_ >= o_.execution.heartbeat_s) {
      last_tick_ = now;
      if (auto r = Tick(); !r) return r.as_error();
    }
    Report(false);
  }
  if (stop_.load()) {
    // Interrupted: the disputes still open are settled now (a referee's run takes milliseconds),
    // so that no convicted result outlives the run.
    if (auto r = SettleDisputes(/*wait=*/true); !r) return r.as_error();
  }
  VIDA_RETURN_IF_ERROR(store_.Flush());
  Report(true);
  if (book_.Finished() && !final) {
    // Idle workers ask for nothing more; hand them credit again when the next stage starts.
    return Status::Ok();
  }
  if (book_.Finished()) VIDA_RETURN_IF_ERROR(Dismiss());
  if (refused_ > 0) Log(std::to_string(refused_) + " connection(s) refused by authentication");
  monitor_.reset();
  zap_.reset();
  sock_.reset();
  return Status::Ok();
}

Status Scheduler::AnswerLateHellos(const proto::Message& bye) {
  // Local workers (inproc) are all there when the campaign ends; only a network endpoint can
  // have a worker whose HELLO arrives just after the last result (it started late), which would
  // otherwise wait for an answer for ever.
  if (o_.bind.rfind("inproc://", 0) == 0) return Status::Ok();
  const double until = Now() + kLateHelloWindow;
  std::vector<std::string> frames;
  while (!stop_.load() && Now() < until) {
    zmq::pollitem_t item = {sock_->handle(), 0, ZMQ_POLLIN, 0};
    try {
      zmq::poll(&item, 1, std::chrono::milliseconds(20));
    } catch (const zmq::error_t& e) {
      if (e.num() == EINTR) continue;
      return Error{std::string("polling: ") + e.what()};
    }
    std::string identity;
    bool oversized = false;
    while ((item.revents & ZMQ_POLLIN) && Receive(&identity, &frames, &oversized)) {
      if (oversized || frames.empty()) continue;
      auto msg = proto::Decode(frames);
      if (!msg || !std::holds_alternative<proto::Hello>(*msg)) continue;
      const auto& h = std::get<proto::Hello>(*msg);
      if (auto r =
              store_.UpsertWorker(h.worker, h.host, h.pid, static_cast<int>(h.threads), "finished");
          !r)
        return r;
      Send(identity, bye);
      Log("worker " + h.worker + " joined after the last result: told the campaign is complete");
    }
  }
  return store_.Flush();
}

Status Scheduler::Secure() {
  if (!proto::CurveAvailable())
    return Error{
        "secure mode needs CURVE, and this libzmq was built without it (install libzmq with "
        "libsodium)"};
  const std::string key_path = (std::filesystem::path(o_.keys_dir) / "scheduler.key").string();
  auto keys = proto::ReadKeyPair(key_path);
  if (!keys)
    return Error{keys.error() + " (make it with: vida keys generate --dir " + o_.keys_dir +
                 " --name scheduler)"};
  auto allowed = proto::AllowedKeys(o_.keys_dir);
  if (!allowed) return Error{allowed.error()};
  if (allowed->empty())
    Log("no worker keys in " + o_.keys_dir + "/allowed yet: every worker will be refused");
  // The ZAP handler must be bound before the first connection reaches the CURVE socket.
  zap_ = std::make_unique<zmq::socket_t>(ctx_, zmq::socket_type::rep);
  zap_->set(zmq::sockopt::linger, 0);
  try {
    zap_->bind("inproc://zeromq.zap.01");
  } catch (const zmq::error_t& e) {
    zap_.reset();
    return Error{std::string("cannot start the ZAP handler: ") + e.what()};
  }
  sock_->set(zmq::sockopt::curve_server, 1);
  sock_->set(zmq::sockopt::curve_secretkey, keys->secret_key);
  sock_->set(zmq::sockopt::zap_domain, "vida");
  monitor_ = proto::MonitorSocket(
      ctx_, *sock_,
      "vida-scheduler-monitor-" + std::to_string(reinterpret_cast<std::uintptr_t>(this)),
      ZMQ_EVENT_ACCEPTED | ZMQ_EVENT_DISCONNECTED | ZMQ_EVENT_HANDSHAKE_SUCCEEDED |
          ZMQ_EVENT_HANDSHAKE_FAILED_NO_DETAIL | ZMQ_EVENT_HANDSHAKE_FAILED_PROTOCOL |
          ZMQ_EVENT_HANDSHAKE_FAILED_AUTH);
  Log("CURVE on: " + std::to_string(allowed->size()) + " worker key(s) allowed in " + o_.keys_dir +
      "/allowed");
  return Status::Ok();
}

bool Scheduler::AnswerZap() {
  std::vector<zmq::message_t> req;
  if (!zmq::recv_multipart(*zap_, std::back_inserter(req), zmq::recv_flags::dontwait)) return false;
  // ZAP 1.0: version, request id, domain, address, identity, mechanism, credentials...
  std::string status = "400", text = "not allowed";
  const std::string version = req.size() > 0 ? req[0].to_string() : "";
  const std::string id = req.size() > 1 ? req[1].to_string() : "";
  const std::string address = req.size() > 3 ? req[3].to_string() : "?";
  const std::string mechanism = req.size() > 5 ? req[5].to_string() : "";
  std::string who = "a client";
  if (version == "1.0" && mechanism == "CURVE" && req.size() > 6 && req[6].size() == 32) {
    char z85[41];
    zmq_z85_encode(z85, static_cast<const std::uint8_t*>(req[6].data()), 32);
    who = std::string("key ") + std::string(z85).substr(0, 10) + "...";
    // The allow-list is read at every handshake: `vida keys allow` takes effect at once. An
    // allowed key is admitted however many connections its host holds: those that never
    // authenticate are bounded by CloseWaiting, and authenticated ones are sessions.
    auto allowed = proto::AllowedKeys(o_.keys_dir);
    if (!allowed) Log("cannot read the allow-list: " + allowed.error());
    if (allowed && allowed->count(z85)) {
      status = "200";
      text = "OK";
    }
  } else {
    text = "CURVE required";
  }
  if (status != "200")
    LogRefusal(address, who + " (" + mechanism + "): " +
                            (text == "not allowed" ? "not in " + o_.keys_dir + "/allowed" : text));
  std::vector<zmq::const_buffer> rep = {zmq::buffer(std::string_view("1.0")),
                                        zmq::buffer(id),
                                        zmq::buffer(status),
                                        zmq::buffer(text),
                                        zmq::buffer(std::string_view("")),
                                        zmq::buffer(std::string_view(""))};
  zmq::send_multipart(*zap_, rep, zmq::send_flags::dontwait);
  return true;
}

void Scheduler::LogRefusal(const std::string& host, const std::string& what,
                           const std::string& detail) {
  ++refused_;
  const double now = Now();
  if (refusals_.size() >= kMaxRefusalKeys)  // many hosts: forget those not heard of lately
    for (auto it = refusals_.begin(); it != refusals_.end();)
      it = now - it->second.last_logged >= kRefusalLogEvery ? refusals_.erase(it) : std::next(it);
  Refusals& r = refusals_[host + "|" + what];
  if (now - r.last_logged < kRefusalLogEvery) {
    ++r.unlogged;
    return;
  }
  Log("refused " + host + detail + ": " + what +
      (r.unlogged > 0 ? " (and " + std::to_string(r.unlogged) +
                            " more times from this host since the last report)"
                      : ""));
  r.last_logged = now;
  r.unlogged = 0;
}

void Scheduler::CloseWaiting() {
  for (const Connections::Close& c : conns_.Waiting(Now()))
    Shut(c, "closed a connection not authenticated within " + Num(conns_.limits().grace_s) +
                " s (more than " +
                std::to_string(c.why == Connections::Why::kHostWaiting
                                   ? conns_.limits().max_waiting_per_host
                                   : conns_.limits().max_waiting) +
                (c.why == Connections::Why::kHostWaiting ? " from this host" : " from all hosts") +
                " waiting)");
}

void Scheduler::CutEndlessMessages() {
  for (const Connections::Close& c : conns_.Held(kKernel, Now()))
    Shut(c, c.why == Connections::Why::kMessageTooLarge
                ? "cut a connection holding more than " + std::to_string(conns_.limits().max_held) +
                      " bytes of an unfinished message (frames that never end)"
                : "cut the connection holding the oldest unfinished message: all held more than " +
                      std::to_string(conns_.limits().held_budget >> 20) +
                      " MiB (frames that never end)");
}

void Scheduler::Shut(const Connections::Close& c, const std::string& why) {
  if (!StillConnectedTo(c.fd, c.address) || shutdown(c.fd, SHUT_RDWR) != 0) return;  // gone
  LogRefusal(HostOf(c.address), why);
}

void Scheduler::ReadMonitor() {
  for (int n = 0; n < 256; ++n) {
    const std::optional<proto::SocketEvent> ev = proto::NextEvent(*monitor_);
    if (!ev) return;
    const std::uint16_t event = ev->event;
    const std::uint32_t value = ev->value;
    const int fd = static_cast<int>(value);
    switch (event) {
      case ZMQ_EVENT_ACCEPTED: {
        sockaddr_storage sa{};
        socklen_t len = sizeof sa;
        char host[NI_MAXHOST] = "?", port[NI_MAXSERV] = "?";
        if (getpeername(fd, reinterpret_cast<sockaddr*>(&sa), &len) == 0)
          getnameinfo(reinterpret_cast<sockaddr*>(&sa), len, host, sizeof host, port, sizeof port,
                      NI_NUMERICHOST | NI_NUMERICSERV);
        conns_.Accepted(fd, std::string(host) + ":" + port, Now());
        break;
      }
      case ZMQ_EVENT_HANDSHAKE_FAILED_NO_DETAIL:
      case ZMQ_EVENT_HANDSHAKE_FAILED_PROTOCOL: {
        // These events carry no fd: the host is named when every open connection is from one
        // host, and the throttle keys on the host (or on "unidentified") and the reason.
        const std::string* host = conns_.SoleHost();
        LogRefusal(
            host ? *host : std::string("a host not identified"),
            std::string("handshake failed: ") +
                (value == ZMQ_PROTOCOL_ERROR_ZMTP_MECHANISM_MISMATCH &&
                         event == ZMQ_EVENT_HANDSHAKE_FAILED_PROTOCOL
                     ? "a NULL-mechanism client (no CURVE)"
                 : event == ZMQ_EVENT_HANDSHAKE_FAILED_NO_DETAIL && value == EAGAIN
                     ? "no handshake within " + std::to_string(kHandshakeMs / 1000) +
                           " s (an idle connection, closed)"
                     : "not a CURVE client holding this scheduler's public key (a NULL client or a "
                       "wrong server key)") +
                (event == ZMQ_EVENT_HANDSHAKE_FAILED_PROTOCOL ? ", ZMTP error " : ", errno ") +
                std::to_string(value),
            host ? ""
                 : " (one of " + std::to_string(conns_.size()) + " connections from " +
                       std::to_string(conns_.hosts()) + " hosts)");
        break;
      }
      case ZMQ_EVENT_HANDSHAKE_FAILED_AUTH:
        break;  // logged by the ZAP handler, with the key
      case ZMQ_EVENT_DISCONNECTED:
        conns_.Closed(fd);
        break;
      default:
        break;
    }
  }
}

}  // namespace vida::scheduler
