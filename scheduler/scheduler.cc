#include "scheduler/scheduler.h"

#include "proto/curve.h"

#include <netdb.h>
#include <sys/socket.h>

#include <cerrno>
#include <cstdint>
#include <filesystem>
#include <chrono>
#include <cmath>

namespace vida::scheduler {

namespace {

constexpr size_t kJobsPerMessage = 256;
constexpr size_t kLowWater = 4096, kRefill = 8192;

double WallClock() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

}  // namespace

Scheduler::Scheduler(zmq::context_t& ctx, store::Store& store, SchedulerOptions options)
    : ctx_(ctx), store_(store), o_(std::move(options)) {}

Scheduler::~Scheduler() = default;

double Scheduler::Now() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

void Scheduler::Log(const std::string& line) const {
  if (o_.log) o_.log(line);
}

void Scheduler::Send(const std::string& identity, const proto::Message& m) {
  const std::vector<std::string> frames = proto::Encode(m);
  try {
    sock_->send(zmq::buffer(identity), zmq::send_flags::sndmore);
    for (size_t i = 0; i < frames.size(); ++i)
      sock_->send(zmq::buffer(frames[i]), i + 1 < frames.size() ? zmq::send_flags::sndmore : zmq::send_flags::none);
  } catch (const zmq::error_t& e) {
    // The peer has gone (ROUTER_MANDATORY): liveness will notice.
    Log(std::string("cannot send ") + proto::Name(m.type) + " to a worker: " + e.what());
  }
}

Progress Scheduler::progress() const {
  Progress p;
  p.total = total_;
  p.done = done_;
  p.failed = failed_;
  p.running = static_cast<long>(leases_.size());
  p.pending = std::max(0L, total_ - done_ - failed_ - p.running);
  p.duplicates = duplicates_;
  p.workers = static_cast<int>(peers_.size());
  p.elapsed_s = Now() - started_;
  if (rate_.size() >= 2 && rate_.back().first > rate_.front().first)
    p.jobs_per_s = (rate_.back().second - rate_.front().second) / (rate_.back().first - rate_.front().first);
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

Expected<bool> Scheduler::Refill() {
  if (store_exhausted_ || queue_.size() >= kLowWater) return true;
  auto jobs = store_.PendingJobs(window_, static_cast<int>(kRefill));
  if (!jobs) return Error{jobs.error()};
  for (store::JobRow& j : jobs.value()) {
    window_ = j.seq;
    queue_.push_back(std::move(j));
  }
  if (jobs->size() < kRefill) store_exhausted_ = true;
  return true;
}

Expected<bool> Scheduler::Dispatch(Peer& p) {
  if (p.draining) return true;
  std::vector<proto::Job> batch;
  auto flush = [&] {
    if (batch.empty()) return;
    proto::Message m;
    m.type = proto::Type::kJob;
    m.body["jobs"] = nlohmann::json::array();
    for (const proto::Job& j : batch) m.body["jobs"].push_back(proto::ToJson(j));
    Send(p.identity, m);
    batch.clear();
  };
  const double wall = WallClock();
  while (p.credit > 0) {
    if (queue_.empty()) {
      if (auto r = Refill(); !r) return r;
      if (queue_.empty()) break;
    }
    store::JobRow job = std::move(queue_.front());
    queue_.pop_front();
    if (done_while_queued_.erase(job.id)) continue;
    int attempts = job.attempts;
    if (auto it = attempts_.find(job.id); it != attempts_.end()) attempts = it->second;
    ++attempts;
    if (auto r = store_.Lease(job.seq, p.name, wall + o_.execution.lease_s, attempts); !r) return r;
    batch.push_back(o_.make_job(job));
    p.jobs.insert(job.id);
    p.order.push_back(job.id);
    if (p.order.size() > 2 * p.jobs.size() + 64) {  // prune ids no longer held
      std::deque<std::string> kept;
      for (auto& id : p.order)
        if (p.jobs.count(id)) kept.push_back(std::move(id));
      p.order.swap(kept);
    }
    const std::string id = job.id;  // (the right side of = is evaluated first)
    leases_[id] = Lease{p.identity, Now() + o_.execution.lease_s, attempts, std::move(job)};
    --p.credit;
    if (batch.size() >= kJobsPerMessage) flush();
  }
  flush();
  return true;
}

Expected<bool> Scheduler::Requeue(const std::string& job, const std::string& reason, bool count_attempt) {
  auto it = leases_.find(job);
  if (it == leases_.end()) return true;
  Lease l = std::move(it->second);
  leases_.erase(it);
  if (auto p = peers_.find(l.worker); p != peers_.end()) p->second.jobs.erase(job);
  const int attempts = count_attempt ? l.attempts : std::max(0, l.attempts - 1);
  if (count_attempt && attempts >= o_.execution.max_attempts) {
    const std::string why = reason + " (attempt " + std::to_string(attempts) + " of " +
                            std::to_string(o_.execution.max_attempts) + ")";
    if (auto r = store_.Fail(l.job.seq, attempts, why); !r) return r;
    attempts_.erase(job);
    ++failed_;
    Log("job " + job.substr(0, 12) + " failed: " + why);
    return true;
  }
  if (auto r = store_.Requeue(l.job.seq, attempts, reason); !r) return r;
  attempts_[job] = attempts;
  l.job.attempts = attempts;
  // A job charged an attempt goes to the back, so that a poison job does not keep landing in
  // front of the same innocent neighbours; one handed back uncharged goes first.
  if (count_attempt) queue_.push_back(std::move(l.job));
  else queue_.push_front(std::move(l.job));
  return true;
}

Expected<bool> Scheduler::LosePeer(const std::string& identity, const std::string& why) {
  auto it = peers_.find(identity);
  if (it == peers_.end()) return true;
  const bool left = why == "left";
  // Only jobs that may have been running are charged an attempt (a job that kills its
  // worker is among them; the ones queued behind it are not): those its last heartbeat said
  // were running or, when it said none, the first `threads` it held (it runs them in the
  // order it got them).
  std::vector<std::string> held;
  for (const std::string& id : it->second.order)
    if (it->second.jobs.count(id)) held.push_back(id);
  const std::string name = it->second.name;
  std::unordered_set<std::string> charged;
  for (const std::string& id : it->second.running)
    if (it->second.jobs.count(id)) charged.insert(id);
  for (size_t i = 0; charged.empty() && i < held.size() && i < static_cast<size_t>(it->second.threads); ++i)
    charged.insert(held[i]);
  for (const std::string& id : held) {
    const std::string reason = left ? "worker " + name + " left" : "worker " + name + " lost (" + why + ")";
    if (auto r = Requeue(id, reason, !left && charged.count(id)); !r) return r;
  }
  if (auto r = store_.TouchWorker(name, left ? "left" : "lost"); !r) return r;
  peers_.erase(it);
  bad_.erase(identity);
  Log("worker " + name + (left ? " left" : " lost (" + why + ")") +
      (held.empty() ? "" : ": " + std::to_string(held.size()) + " job(s) re-queued"));
  return true;
}

Expected<bool> Scheduler::Handle(const std::string& identity, const proto::Message& m) {
  auto pit = peers_.find(identity);
  if (pit == peers_.end() && m.type != proto::Type::kHello) {
    if (m.type == proto::Type::kResult) stale_ += static_cast<long>(m.body["results"].size());
    if (m.type != proto::Type::kBye) {
      proto::Message bye{proto::Type::kBye, {{"reason", "unknown session: say HELLO again"}}, {}};
      Send(identity, bye);
    }
    return true;
  }
  const double now = Now();
  if (pit != peers_.end()) pit->second.last_seen = now;
  switch (m.type) {
    case proto::Type::kHello: {
      if (pit != peers_.end()) {  // the same socket says HELLO again: a fresh session
        if (auto r = LosePeer(identity, "reconnected"); !r) return r;
      }
      const long threads = m.body["threads"].get<long>();
      if (threads < 1 || threads > 4096) {
        Send(identity, {proto::Type::kRefuse, {{"reason", "threads must be in 1..4096"}}, {}});
        return true;
      }
      Peer p;
      p.identity = identity;
      p.name = m.body["worker"].get<std::string>();
      p.host = m.body["host"].get<std::string>();
      p.threads = static_cast<int>(threads);
      p.last_seen = now;
      if (auto r = store_.UpsertWorker(p.name, p.host, m.body["pid"].get<long>(), p.threads, "active"); !r) return r;
      Log("worker " + p.name + " joined (" + std::to_string(p.threads) + " threads)");
      peers_[identity] = std::move(p);
      proto::Message w{proto::Type::kWelcome,
                       {{"campaign", o_.campaign_name},
                        {"heartbeat_s", o_.execution.heartbeat_s},
                        {"liveness", o_.execution.liveness},
                        {"job_timeout_s", o_.execution.job_timeout_s},
                        {"prefetch_per_thread", o_.prefetch_per_thread},
                        {"model", o_.model_json},
                        {"integrator", o_.integrator_json}},
                       {}};
      Send(identity, w);
      return true;
    }
    case proto::Type::kCredit: {
      pit->second.credit += m.body["credit"].get<long>();
      return Dispatch(pit->second);
    }
    case proto::Type::kResult: {
      Peer& p = pit->second;
      for (const nlohmann::json& jr : m.body["results"]) {
        auto r = proto::ResultFromJson(jr);
        if (!r) {
          const std::string id = jr.is_object() && jr.contains("job") && jr["job"].is_string() ? jr["job"].get<std::string>() : "";
          Log("worker " + p.name + " sent a bad result (" + r.error() + ")");
          if (!id.empty() && leases_.count(id))
            if (auto q = Requeue(id, "bad result from " + p.name + ": " + r.error(), true); !q) return q;
          continue;
        }
        int attempts = 1;
        long seq = -1;
        if (auto l = leases_.find(r->job); l != leases_.end()) {
          attempts = l->second.attempts;
          seq = l->second.job.seq;
          if (auto owner = peers_.find(l->second.worker); owner != peers_.end()) owner->second.jobs.erase(r->job);
          leases_.erase(l);
        } else if (auto a = attempts_.find(r->job); a != attempts_.end()) {
          attempts = a->second;
          done_while_queued_.insert(r->job);
        }
        if (seq < 0) {  // a late result: find the job
          auto found = store_.JobSeq(r->job);
          if (!found) return Error{found.error()};
          seq = *found;
          if (seq < 0) {
            Log("worker " + p.name + " sent a result for an unknown job " + r->job.substr(0, 12));
            continue;
          }
        }
        store::ResultRow row;
        row.job_seq = seq;
        row.job_id = r->job;
        row.n_imp = r->n_imp;
        row.n_contacts = r->n_contacts;
        row.e_in = r->e_in;
        row.e_dam = r->e_dam;
        row.e_imp = r->e_imp;
        row.e_tot = r->e_tot;
        row.o1 = r->o1;
        row.max_abs_disp = r->max_abs_disp;
        row.energy_balance_residual = r->energy_balance_residual;
        row.contact_time = r->contact_time;
        row.decay_time = r->decay_time;
        row.cpu_s = r->cpu_s;
        row.worker = p.name;
        row.attempts = attempts;
        if (r->harmonic) {
          row.harmonic = store::HarmonicOutcome{r->harmonic->orbit_period, r->harmonic->n_imp_kept,
                                                std::move(r->harmonic->poincare)};
        }
        auto stored = store_.Complete(row);
        if (!stored) return Error{stored.error()};
        if (*stored) {
          ++done_;
          attempts_.erase(r->job);
        } else {
          ++duplicates_;
          done_while_queued_.erase(r->job);
        }
      }
      p.credit += m.body["credit"].get<long>();
      return Dispatch(p);
    }
    case proto::Type::kFailure: {
      Peer& p = pit->second;
      const std::string job = m.body["job"].get<std::string>();
      const std::string msg = m.body["message"].get<std::string>();
      if (auto l = leases_.find(job); l != leases_.end()) {
        if (m.body["retryable"].get<bool>()) {
          if (auto r = Requeue(job, msg, true); !r) return r;
        } else {
          const int attempts = l->second.attempts;
          const long seq = l->second.job.seq;
          p.jobs.erase(job);
          leases_.erase(l);
          if (auto r = store_.Fail(seq, attempts, msg); !r) return r;
          ++failed_;
          Log("job " + job.substr(0, 12) + " failed: " + msg);
        }
      }
      p.credit += m.body["credit"].get<long>();
      return Dispatch(p);
    }
    case proto::Type::kHeartbeat: {
      // "held": every job the worker has (renews their leases); "running": those started.
      Peer& p = pit->second;
      if (m.body.contains("held") && m.body["held"].is_array()) {
        for (const auto& id : m.body["held"]) {
          if (!id.is_string()) continue;
          auto l = leases_.find(id.get<std::string>());
          if (l != leases_.end() && l->second.worker == identity) l->second.deadline = now + o_.execution.lease_s;
        }
      }
      if (m.body.contains("running") && m.body["running"].is_array()) {
        p.running.clear();
        for (const auto& id : m.body["running"])
          if (id.is_string() && p.jobs.count(id.get<std::string>())) p.running.insert(id.get<std::string>());
      }
      return true;
    }
    case proto::Type::kRecordRequest: {
      const std::string hash = m.body["hash"].get<std::string>();
      proto::Message rec{proto::Type::kRecord, {}, {}};
      double dt = 0;
      std::string name;
      auto found = store_.RecordSamples(hash, &dt, &rec.samples, &name);
      if (!found) return Error{found.error()};
      if (!*found) {
        Log("worker " + pit->second.name + " asked for an unknown record " + hash.substr(0, 12));
        return true;
      }
      rec.body = {{"hash", hash}, {"dt", dt}, {"name", name}};
      Send(identity, rec);
      return true;
    }
    case proto::Type::kDrain: {
      Peer& p = pit->second;
      p.draining = true;
      p.credit = 0;
      long n = 0;
      for (const auto& id : m.body["returned"])
        if (id.is_string() && p.jobs.count(id.get<std::string>())) {
          if (auto r = Requeue(id.get<std::string>(), "handed back by draining worker " + p.name, false); !r) return r;
          ++n;
        }
      if (auto r = store_.TouchWorker(p.name, "draining"); !r) return r;
      Log("worker " + p.name + " is draining (" + std::to_string(n) + " job(s) handed back)");
      return true;
    }
    case proto::Type::kBye:
      return LosePeer(identity, "left");
    default:
      Log("unexpected " + std::string(proto::Name(m.type)) + " from worker " + pit->second.name);
      return true;
  }
}

Expected<bool> Scheduler::Tick() {
  const double now = Now();
  const double lost_after = o_.execution.heartbeat_s * o_.execution.liveness;
  std::vector<std::string> lost;
  for (auto& [id, p] : peers_) {
    if (now - p.last_seen > lost_after) lost.push_back(id);
  }
  for (const std::string& id : lost) {
    char why[96];
    std::snprintf(why, sizeof why, "no heartbeat for %.1f s", now - peers_[id].last_seen);
    if (auto r = LosePeer(id, why); !r) return r;
  }
  std::vector<std::string> expired;
  for (const auto& [job, l] : leases_)
    if (l.deadline < now) expired.push_back(job);
  for (const std::string& j : expired)
    if (auto r = Requeue(j, "lease expired", true); !r) return r;
  const proto::Message hb{proto::Type::kHeartbeat, nlohmann::json::object(), {}};
  for (auto& [id, p] : peers_) {
    Send(id, hb);
    if (auto r = store_.TouchWorker(p.name, p.draining ? "draining" : "active"); !r) return r;
  }
  // Jobs may have come back while every worker was busy.
  for (auto& [id, p] : peers_)
    if (auto r = Dispatch(p); !r) return r;
  return true;
}

bool Scheduler::Finished() const { return queue_.empty() && leases_.empty() && store_exhausted_; }

Expected<bool> Scheduler::Run(bool final) {
  started_ = Now();
  if (!sock_) {
    sock_ = std::make_unique<zmq::socket_t>(ctx_, zmq::socket_type::router);
    sock_->set(zmq::sockopt::router_mandatory, 1);
    sock_->set(zmq::sockopt::maxmsgsize, static_cast<int64_t>(proto::kMaxMessageBytes));
    sock_->set(zmq::sockopt::linger, 500);
    sock_->set(zmq::sockopt::sndhwm, 100000);
    sock_->set(zmq::sockopt::rcvhwm, 100000);
    if (!o_.keys_dir.empty()) {
      if (auto r = Secure(); !r) {
        sock_.reset();
        return r;
      }
    }
    try {
      sock_->bind(o_.bind);
    } catch (const zmq::error_t& e) {
      sock_.reset();
      return Error{"cannot bind " + o_.bind + ": " + e.what()};
    }
    if (o_.on_bound) o_.on_bound();
  }
  // (Re)read the queue: a later stage may have added jobs.
  queue_.clear();
  window_ = 0;
  store_exhausted_ = false;
  rate_.clear();
  auto reset = store_.ResetLeases();
  if (!reset) return Error{reset.error()};
  if (*reset > 0) Log(std::to_string(*reset) + " job(s) leased by a previous run are pending again");
  auto counts = store_.Counts();
  if (!counts) return Error{counts.error()};
  total_ = counts->total;
  done_ = counts->done;
  failed_ = counts->failed;
  duplicates_ = 0;
  if (auto r = Refill(); !r) return r;
  for (auto& [id, p] : peers_)
    if (auto r = Dispatch(p); !r) return r;
  last_tick_ = last_flush_ = Now();
  Report(true);
  std::vector<zmq::message_t> parts;
  std::vector<std::string> frames;
  while (!stop_.load()) {
    if (o_.exit_when_done && Finished()) break;
    zmq::pollitem_t items[3] = {{sock_->handle(), 0, ZMQ_POLLIN, 0},
                                {zap_ ? zap_->handle() : nullptr, 0, ZMQ_POLLIN, 0},
                                {monitor_ ? monitor_->handle() : nullptr, 0, ZMQ_POLLIN, 0}};
    const long timeout_ms = std::max(1L, std::lround(std::min(0.05, o_.execution.heartbeat_s / 4) * 1000));
    try {
      zmq::poll(items, zap_ ? 3 : 1, std::chrono::milliseconds(timeout_ms));
    } catch (const zmq::error_t& e) {
      if (e.num() == EINTR) continue;  // a signal: the loop checks stop_
      return Error{std::string("polling: ") + e.what()};
    }
    if (zap_ && (items[1].revents & ZMQ_POLLIN)) AnswerZap();
    if (monitor_ && (items[2].revents & ZMQ_POLLIN)) ReadMonitor();
    const zmq::pollitem_t& item = items[0];
    for (int n = 0; n < 4096 && (item.revents & ZMQ_POLLIN); ++n) {
      parts.clear();
      const auto got = zmq::recv_multipart(*sock_, std::back_inserter(parts), zmq::recv_flags::dontwait);
      if (!got) break;
      if (parts.size() < 2) continue;
      const std::string identity = parts[0].to_string();
      frames.clear();
      for (size_t i = 1; i < parts.size(); ++i) frames.push_back(parts[i].to_string());
      auto msg = proto::Decode(frames);
      if (!msg) {
        auto p = peers_.find(identity);
        Log("refused a message from " + (p != peers_.end() ? "worker " + p->second.name : std::string("an unknown peer")) +
            ": " + msg.error());
        if (msg.error().find("protocol version") != std::string::npos)
          Send(identity, {proto::Type::kRefuse, {{"reason", msg.error()}}, {}});
        // A worker that keeps sending garbage is not trusted with jobs: it is dropped.
        if (p != peers_.end() && ++bad_[identity] >= o_.max_bad_messages) {
          const std::string name = p->second.name;
          Send(identity, {proto::Type::kBye, {{"reason", "too many malformed messages"}}, {}});
          if (auto r = LosePeer(identity, "sent " + std::to_string(o_.max_bad_messages) + " malformed messages"); !r)
            return r;
          Log("dropped worker " + name + ": malformed messages");
        }
        continue;
      }
      if (auto r = Handle(identity, *msg); !r) return r;
    }
    const double now = Now();
    if (store_.pending_writes() >= o_.execution.batch_size || now - last_flush_ > 0.05) {
      if (auto f = store_.Flush(); !f) return f;
      last_flush_ = now;
    }
    if (now - last_tick_ >= o_.execution.heartbeat_s) {
      last_tick_ = now;
      if (auto r = Tick(); !r) return r;
    }
    Report(false);
  }
  if (auto f = store_.Flush(); !f) return f;
  Report(true);
  if (Finished() && !final) {
    // Idle workers ask for nothing more; hand them credit again when the next stage starts.
    return true;
  }
  if (Finished()) {
    const proto::Message bye{proto::Type::kBye, {{"reason", "campaign complete"}}, {}};
    for (auto& [id, p] : peers_) {
      Send(id, bye);
      if (auto r = store_.TouchWorker(p.name, "finished"); !r) return r;
    }
    if (auto f = store_.Flush(); !f) return f;
    if (stale_ > 0) Log(std::to_string(stale_) + " stale result(s) from lost sessions were dropped");
  }
  if (refused_ > 0) Log(std::to_string(refused_) + " connection(s) refused by authentication");
  monitor_.reset();
  zap_.reset();
  sock_.reset();
  return true;
}

Expected<bool> Scheduler::Secure() {
  if (!proto::CurveAvailable())
    return Error{"secure mode needs CURVE, and this libzmq was built without it (install libzmq with libsodium)"};
  const std::string key_path = (std::filesystem::path(o_.keys_dir) / "scheduler.key").string();
  auto keys = proto::ReadKeyPair(key_path);
  if (!keys) return Error{keys.error() + " (make it with: vida keys generate --dir " + o_.keys_dir + " --name scheduler)"};
  auto allowed = proto::AllowedKeys(o_.keys_dir);
  if (!allowed) return Error{allowed.error()};
  if (allowed->empty()) Log("no worker keys in " + o_.keys_dir + "/allowed yet: every worker will be refused");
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
  monitor_ = proto::MonitorSocket(ctx_, *sock_,
                                  "vida-scheduler-monitor-" + std::to_string(reinterpret_cast<std::uintptr_t>(this)),
                                  ZMQ_EVENT_ACCEPTED | ZMQ_EVENT_DISCONNECTED | ZMQ_EVENT_HANDSHAKE_SUCCEEDED |
                                      ZMQ_EVENT_HANDSHAKE_FAILED_NO_DETAIL | ZMQ_EVENT_HANDSHAKE_FAILED_PROTOCOL |
                                      ZMQ_EVENT_HANDSHAKE_FAILED_AUTH);
  Log("CURVE on: " + std::to_string(allowed->size()) + " worker key(s) allowed in " + o_.keys_dir + "/allowed");
  return true;
}

void Scheduler::AnswerZap() {
  std::vector<zmq::message_t> req;
  if (!zmq::recv_multipart(*zap_, std::back_inserter(req), zmq::recv_flags::dontwait)) return;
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
    // The allow-list is read at every handshake: `vida keys allow` takes effect at once.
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
    LogRefusal(address, who + " (" + mechanism + "): " + (text == "CURVE required" ? text : "not in " + o_.keys_dir + "/allowed"));
  std::vector<zmq::const_buffer> rep = {zmq::buffer(std::string_view("1.0")), zmq::buffer(id), zmq::buffer(status),
                                        zmq::buffer(text), zmq::buffer(std::string_view("")),
                                        zmq::buffer(std::string_view(""))};
  zmq::send_multipart(*zap_, rep, zmq::send_flags::dontwait);
}

void Scheduler::LogRefusal(const std::string& address, const std::string& what) {
  ++refused_;
  const std::string host = address.substr(0, address.rfind(':') == std::string::npos ? address.size() : address.rfind(':'));
  Refusals& r = refusals_[host + "|" + what];
  const double now = Now();
  if (now - r.last_logged < 10.0) {
    ++r.unlogged;
    return;
  }
  Log("refused " + address + ": " + what +
      (r.unlogged > 0 ? " (and " + std::to_string(r.unlogged) + " more times from this host since the last report)" : ""));
  r.last_logged = now;
  r.unlogged = 0;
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
        connections_[fd] = std::string(host) + ":" + port;
        break;
      }
      case ZMQ_EVENT_HANDSHAKE_SUCCEEDED:
        connections_.clear();  // the pending one is in; fds are matched on failure only
        break;
      case ZMQ_EVENT_HANDSHAKE_FAILED_NO_DETAIL:
      case ZMQ_EVENT_HANDSHAKE_FAILED_PROTOCOL: {
        // No fd with these events: name the connections still shaking hands.
        std::string peers;
        for (const auto& [f, a] : connections_) peers += (peers.empty() ? "" : ", ") + a;
        LogRefusal(peers.empty() ? std::string("an unknown address") : peers,
                   std::string("handshake failed: ") +
                       (value == ZMQ_PROTOCOL_ERROR_ZMTP_MECHANISM_MISMATCH && event == ZMQ_EVENT_HANDSHAKE_FAILED_PROTOCOL
                            ? "a NULL-mechanism client (no CURVE)"
                            : "not a CURVE client holding this scheduler's public key (a NULL client or a wrong server key)") +
                       (event == ZMQ_EVENT_HANDSHAKE_FAILED_PROTOCOL ? ", ZMTP error " : ", errno ") + std::to_string(value));
        break;
      }
      case ZMQ_EVENT_HANDSHAKE_FAILED_AUTH:
        break;  // logged by the ZAP handler, with the key
      case ZMQ_EVENT_DISCONNECTED:
        connections_.erase(fd);
        break;
      default:
        break;
    }
  }
}

}  // namespace vida::scheduler
