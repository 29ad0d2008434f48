#include "worker/worker_book.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <utility>

#include "engine/common/format.h"
#include "proto/hash.h"

namespace vida::worker {

WorkerBook::WorkerBook(BookOptions options, double now)
    : o_(std::move(options)), next_connect_(now), busy_at_(now) {}

long WorkerBook::Capacity() const {
  const long c = static_cast<long>(prefetch_) * o_.threads - static_cast<long>(held_.size());
  return std::max(0L, c);
}

void WorkerBook::Seen(double now) { last_recv_ = now; }

void WorkerBook::Connect(double now, Effects* fx) {
  ++session_;
  state_ = State::kHello;
  last_recv_ = now;
  fx->connect = session_;
  fx->sends.push_back(proto::Hello{o_.name, o_.host, o_.pid, o_.threads});
}

// The session is over: what it held is dropped (the scheduler re-leases it); the results of its
// tasks still running are dropped when they come (Computed: another session's).
void WorkerBook::Disconnect(const std::string& why, double now, Effects* fx) {
  Log(fx, "disconnected from " + o_.endpoint + ": " + why);
  fx->disconnect = true;
  parked_.clear();
  held_.clear();
  started_.clear();
  results_.clear();
  results_bytes_ = 0;
  freed_ = 0;
  state_ = State::kIdle;
  next_connect_ = now + backoff_;
  backoff_ = std::min(backoff_ * 2, o_.max_backoff_s);
}

void WorkerBook::Tick(double now, Effects* fx) {
  if (!held_.empty()) busy_at_ = now;
  if (state_ != State::kIdle) {
    if (now - last_recv_ > heartbeat_s_ * liveness_) {
      char why[64];
      std::snprintf(why, sizeof why, "no word from the scheduler for %.1f s", now - last_recv_);
      Disconnect(why, now, fx);
    } else if (now - last_hb_ >= heartbeat_s_) {
      last_hb_ = now;
      fx->sends.push_back(
          proto::Heartbeat{std::vector<std::string>(held_.begin(), held_.end()),
                           std::vector<std::string>(started_.begin(), started_.end())});
    }
  }
  if (o_.idle_exit_s > 0 && now - busy_at_ >= o_.idle_exit_s && held_.empty()) {
    Log(fx, "idle for " + Num(o_.idle_exit_s) + " s (" +
                (state_ == State::kActive ? "no job from " : "no scheduler at ") + o_.endpoint +
                "): exiting (--idle-exit)");
    if (state_ == State::kActive) fx->sends.push_back(proto::Bye{proto::ByeReason::kOther, "idle"});
    fx->exit = 0;
    return;
  }
  if (draining_ && held_.empty() && running_ == 0) {
    SendResults(fx);
    if (state_ != State::kIdle) fx->sends.push_back(proto::MakeBye(proto::ByeReason::kDrained));
    Log(fx, "drained; leaving");
    fx->exit = 0;
    return;
  }
  if (state_ == State::kIdle) {
    if (draining_) {  // the session ended while jobs of it still ran: nothing to hand back
      fx->exit = 0;
      return;
    }
    if (now >= next_connect_) Connect(now, fx);
  }
}

long WorkerBook::WaitMs(double now) const {
  if (results_.empty()) return kMaxWaitMs;
  return std::clamp(std::lround((first_result_ + o_.result_delay_s - now) * 1000), 0L, kMaxWaitMs);
}

void WorkerBook::Welcome(const proto::Welcome& m, Effects* fx) {
  heartbeat_s_ = m.heartbeat_s;
  liveness_ = static_cast<int>(m.liveness);
  prefetch_ = static_cast<int>(std::max(1L, m.prefetch_per_thread));
  // A scheduler from before job time limits sends none: keep the default.
  if (m.job_timeout_s && *m.job_timeout_s > 0 && std::isfinite(*m.job_timeout_s))
    job_timeout_s_ = *m.job_timeout_s;
  state_ = State::kActive;
  backoff_ = kInitialBackoffS;
  Log(fx, "connected to " + o_.endpoint + " (campaign " + m.campaign + ")");
  if (!draining_) fx->sends.push_back(proto::Credit{Capacity()});
}

void WorkerBook::Unusable(const std::string& why, Effects* fx) {
  Log(fx, "WELCOME carries a model this worker cannot use: " + why);
  fx->exit = 1;
}

void WorkerBook::Refused(const std::string& reason, Effects* fx) {
  Log(fx, "the scheduler refused this worker: " + reason);
  fx->exit = 1;
}

void WorkerBook::Fail(const std::string& job, proto::FailureKind kind, const std::string& message,
                      Effects* fx) {
  fx->sends.push_back(proto::Failure{job, kind, message, draining_ ? 0 : 1});
}

void WorkerBook::Enqueue(const proto::Job& j, Effects* fx) {
  Task t;
  t.session = session_;
  t.job = j;
  t.timeout_s = job_timeout_s_;
  if (j.kind == "simulation") t.record = records_.at(j.record);
  fx->run.push_back(std::move(t));
}

void WorkerBook::Jobs(const proto::Jobs& m, Effects* fx) {
  for (const proto::Jobs::Bad& bad : m.bad) {
    Log(fx, "refused a malformed job: " + bad.error);
    if (!bad.id.empty())
      Fail(bad.id, proto::FailureKind::kPermanent, "malformed job: " + bad.error, fx);
  }
  if (state_ != State::kActive) {
    if (!m.jobs.empty())
      Log(fx, "refused " + std::to_string(m.jobs.size()) + " job(s) sent before WELCOME");
    for (const proto::Job& j : m.jobs)
      Fail(j.id, proto::FailureKind::kPermanent, "job sent before WELCOME: no model to run it", fx);
    return;
  }
  for (const proto::Job& j : m.jobs) {
    held_.insert(j.id);
    if (j.kind == "simulation" && !records_.count(j.record)) {
      auto& waiting = parked_[j.record];
      if (waiting.empty()) fx->sends.push_back(proto::RecordRequest{j.record});
      waiting.push_back(j);
      continue;
    }
    Enqueue(j, fx);
  }
}

void WorkerBook::Record(const proto::Record& m, Effects* fx) {
  const std::string& hash = m.hash;
  if (proto::RecordHash(m.dt, m.samples) != hash) {
    Log(fx, "record " + hash.substr(0, 12) + " arrived corrupted; asking again");
    fx->sends.push_back(proto::RecordRequest{hash});
    return;
  }
  auto r = std::make_shared<motion::Record>();
  r->dt = m.dt;
  r->name = m.name;
  r->accel = m.samples;
  records_[hash] = std::move(r);
  auto it = parked_.find(hash);
  if (it == parked_.end()) return;
  for (const proto::Job& j : it->second) Enqueue(j, fx);
  parked_.erase(it);
}

void WorkerBook::Bye(const proto::Bye& m, double now, Effects* fx) {
  if (m.reason == proto::ByeReason::kCampaignComplete) {
    Log(fx, "campaign complete");
    fx->exit = 0;
    return;
  }
  Disconnect("scheduler said: " + m.text, now, fx);
  next_connect_ = now;
}

void WorkerBook::Started(long session, std::string job) {
  ++running_;
  if (session == session_ && held_.count(job)) started_.insert(std::move(job));
}

void WorkerBook::Computed(long session, JobOutcome out, double now, Effects* fx) {
  running_ = std::max(0L, running_ - 1);
  if (session != session_ || state_ != State::kActive) return;  // an earlier session's
  started_.erase(out.job);
  held_.erase(out.job);
  if (!out.result) {
    Fail(out.job, out.retryable ? proto::FailureKind::kRetryable : proto::FailureKind::kPermanent,
         out.message, fx);
    return;
  }
  if (auto ok = proto::CheckResult(*out.result); !ok) {
    // Out of its physical range: said as a retryable failure (the scheduler charges an
    // attempt), not sent as a result the scheduler would count against this worker.
    Fail(out.job, proto::FailureKind::kRetryable, "bad result: " + ok.error(), fx);
    return;
  }
  if (results_.empty()) first_result_ = now;
  // About its size as JSON: a row of ~30 numbers, and a harmonic orbit's samples.
  results_bytes_ += 700 + (out.result->harmonic ? 25 * out.result->harmonic->poincare.size() : 0);
  results_.push_back(std::move(*out.result));
  ++freed_;
  ++completed_;
  if (results_.size() >= kResultBatch || results_bytes_ >= kResultBytes) SendResults(fx);
}

bool WorkerBook::ResultsDue(double now) const {
  if (results_.empty()) return false;
  return results_.size() >= kResultBatch || results_bytes_ >= kResultBytes ||
         results_.size() >= held_.size() || now - first_result_ >= o_.result_delay_s || draining_;
}

void WorkerBook::Flush(double now, Effects* fx) {
  if (ResultsDue(now)) SendResults(fx);
}

void WorkerBook::SendResults(Effects* fx) {
  if (results_.empty() || state_ != State::kActive) return;
  fx->sends.push_back(proto::Results{std::move(results_), {}, draining_ ? 0 : freed_});
  results_.clear();
  results_bytes_ = 0;
  freed_ = 0;
}

void WorkerBook::Drain(const std::vector<std::string>& unstarted, Effects* fx) {
  if (draining_) return;
  if (state_ != State::kActive) {  // nothing held: just go
    fx->exit = 0;
    return;
  }
  draining_ = true;
  std::vector<std::string> returned = unstarted;
  for (const auto& [hash, jobs] : parked_)
    for (const proto::Job& j : jobs) returned.push_back(j.id);
  parked_.clear();
  for (const std::string& id : returned) held_.erase(id);
  fx->sends.push_back(proto::Drain{returned});
  Log(fx, "draining: " + std::to_string(returned.size()) + " job(s) handed back, " +
              std::to_string(held_.size()) + " to finish");
}

}  // namespace vida::worker
