#include "scheduler/job_book.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <utility>

namespace vida::scheduler {

JobBook::JobBook(BookOptions options, Source source)
    : o_(std::move(options)), source_(std::move(source)) {}

void JobBook::Restart() {
  queue_.clear();
  exhausted_ = false;
  Refill();
}

void JobBook::Refill() {
  if (exhausted_ || queue_.size() >= kLowWater) return;
  std::vector<store::JobRow> rows = source_(kRefill);
  if (rows.size() < kRefill) exhausted_ = true;
  for (store::JobRow& j : rows) queue_.push_back(std::move(j));
}

const JobBook::Peer* JobBook::peer(const std::string& identity) const {
  const auto it = peers_.find(identity);
  return it == peers_.end() ? nullptr : &it->second;
}

const JobBook::Lease* JobBook::lease(const std::string& job) const {
  const auto it = leases_.find(job);
  return it == leases_.end() ? nullptr : &it->second;
}

std::optional<std::string> JobBook::Hello(const std::string& identity, const std::string& name,
                                          long threads, double now, Effects* fx) {
  // The same socket says HELLO again: a fresh session.
  if (peers_.count(identity)) Lose(identity, "reconnected", fx);
  if (threads < 1 || threads > 4096) return "threads must be in 1..4096";
  Peer p;
  p.identity = identity;
  p.name = name;
  p.threads = static_cast<int>(threads);
  p.last_seen = now;
  p.rate_since = now;
  p.window = p.peak_window = Window(p);
  fx->logs.push_back("worker " + p.name + " joined (" + std::to_string(p.threads) + " threads)");
  peers_[identity] = std::move(p);
  return std::nullopt;
}

void JobBook::Seen(const std::string& identity, double now) {
  if (auto p = peers_.find(identity); p != peers_.end()) p->second.last_seen = now;
}

long JobBook::Window(const Peer& p) const {
  const long base = static_cast<long>(p.threads) * std::max(1, o_.prefetch_per_thread);
  if (p.rate <= 0) return base;
  const long cap =
      std::max(base, std::min(static_cast<long>(p.threads) * kMaxJobsPerThread, kMaxWindow));
  const double want = std::ceil(p.rate * kHoldS);
  return want >= static_cast<double>(cap) ? cap : std::max(base, static_cast<long>(want));
}

void JobBook::AddCredit(Peer& p, long credit, double now, Effects* fx) {
  // The worker's own window is threads x prefetch_per_thread jobs in hand (WELCOME says so); a
  // claim beyond the book's window would let one peer hoard the queue.
  if (now - p.rate_since >= kRateEveryS) {
    const double measured = (p.accepted - p.accepted_since) / (now - p.rate_since);
    p.rate = p.rate > 0 ? 0.5 * (p.rate + measured) : measured;
    p.rate_since = now;
    p.accepted_since = p.accepted;
  }
  const long room = std::max(0L, p.window - static_cast<long>(p.jobs.size()) - p.credit);
  if (credit > room) {
    // An honest worker gives back one credit per job it finished, so it may ask beyond the room
    // of a window that has just shrunk, never beyond the largest it was granted.
    if (!p.credit_capped && credit > p.peak_window)
      fx->logs.push_back(
          "worker " + p.name + " asked for more jobs than its " + std::to_string(p.window) +
          (p.rate > 0 ? " (its measured rate)" : " (threads x prefetch_per_thread)") +
          ": its credit is capped");
    if (credit > p.peak_window) p.credit_capped = true;
    credit = room;
  }
  p.credit += credit;
  if (credit <= 0) return;  // a draining peer (credit 0) is given nothing more
  // A grown window is credit the peer did not know to ask for (it counts threads x prefetch).
  const long window = Window(p);
  if (window > p.window)
    p.credit = std::min(p.credit + (window - p.window), window - static_cast<long>(p.jobs.size()));
  p.window = window;
  p.peak_window = std::max(p.peak_window, window);
}

void JobBook::Credit(const std::string& identity, long credit, double now, Effects* fx) {
  auto p = peers_.find(identity);
  if (p == peers_.end()) return;
  AddCredit(p->second, credit, now, fx);
  Dispatch(p->second, now, fx);
}

void JobBook::Dispatch(Peer& p, double now, Effects* fx) {
  if (p.draining) return;
  size_t batch = fx->sends.size();  // index of the message being filled (none yet)
  while (p.credit > 0) {
    if (queue_.empty()) {
      Refill();
      if (queue_.empty()) break;
    }
    store::JobRow job = std::move(queue_.front());
    queue_.pop_front();
    int attempts = job.attempts;
    if (auto it = attempts_.find(job.id); it != attempts_.end()) attempts = it->second;
    ++attempts;
    StoreWrite w;
    w.kind = StoreWrite::Kind::kLease;
    w.seq = job.seq;
    w.worker = p.name;
    w.attempts = attempts;
    fx->writes.push_back(std::move(w));
    if (batch == fx->sends.size() || fx->sends[batch].ids.size() >= kJobsPerMessage) {
      batch = fx->sends.size();
      fx->sends.push_back({p.identity, {}});
    }
    fx->sends[batch].ids.push_back(job.id);
    p.jobs.insert(job.id);
    p.order.push_back(job.id);
    if (p.order.size() > 2 * p.jobs.size() + 64) {  // prune ids no longer held
      std::deque<std::string> kept;
      for (auto& id : p.order)
        if (p.jobs.count(id)) kept.push_back(std::move(id));
      p.order.swap(kept);
    }
    const std::string id = job.id;  // (the right side of = is evaluated first)
    leases_[id] = Lease{p.identity, now + o_.lease_s, attempts, std::move(job)};
    --p.credit;
  }
}

void JobBook::DispatchAll(double now, Effects* fx) {
  for (auto& [id, p] : peers_) Dispatch(p, now, fx);
}

void JobBook::Requeue(const std::string& job, const std::string& reason, bool charge, Effects* fx) {
  auto it = leases_.find(job);
  if (it == leases_.end()) return;
  Lease l = std::move(it->second);
  leases_.erase(it);
  if (auto p = peers_.find(l.identity); p != peers_.end()) p->second.jobs.erase(job);
  const int attempts = charge ? l.attempts : std::max(0, l.attempts - 1);
  StoreWrite w;
  w.seq = l.job.seq;
  w.attempts = attempts;
  if (charge && attempts >= o_.max_attempts) {
    w.kind = StoreWrite::Kind::kFail;
    w.reason = reason + " (attempt " + std::to_string(attempts) + " of " +
               std::to_string(o_.max_attempts) + ")";
    fx->logs.push_back("job " + job.substr(0, 12) + " failed: " + w.reason);
    fx->writes.push_back(std::move(w));
    attempts_.erase(job);
    return;
  }
  w.kind = StoreWrite::Kind::kRequeue;
  w.reason = reason;
  fx->writes.push_back(std::move(w));
  attempts_[job] = attempts;
  l.job.attempts = attempts;
  // A job charged an attempt goes to the back, so that a poison job does not keep landing in
  // front of the same innocent neighbours; one handed back uncharged goes first.
  if (charge)
    queue_.push_back(std::move(l.job));
  else
    queue_.push_front(std::move(l.job));
}

void JobBook::Remove(const std::string& identity, bool left, const std::string& why, Effects* fx) {
  auto it = peers_.find(identity);
  if (it == peers_.end()) return;
  const Peer& p = it->second;
  // Only jobs that may have been running are charged an attempt (a job that kills its worker is
  // among them; the ones queued behind it are not): those its last heartbeat said were running
  // or, when it said none, the first `threads` it held (it runs them in the order it got them).
  std::vector<std::string> held;
  for (const std::string& id : p.order)
    if (p.jobs.count(id)) held.push_back(id);
  const std::string name = p.name;
  std::unordered_set<std::string> charged;
  for (const std::string& id : p.running)
    if (p.jobs.count(id)) charged.insert(id);
  if (charged.empty())
    for (size_t i = 0; i < held.size() && i < static_cast<size_t>(p.threads); ++i)
      charged.insert(held[i]);
  const std::string reason =
      left ? "worker " + name + " left" : "worker " + name + " lost (" + why + ")";
  for (const std::string& id : held) Requeue(id, reason, !left && charged.count(id), fx);
  StoreWrite w;
  w.kind = StoreWrite::Kind::kWorker;
  w.worker = name;
  w.status = left ? "left" : "lost";
  fx->writes.push_back(std::move(w));
  peers_.erase(it);
  fx->gone.push_back(identity);
  fx->logs.push_back(
      "worker " + name + (left ? " left" : " lost (" + why + ")") +
      (held.empty() ? "" : ": " + std::to_string(held.size()) + " job(s) re-queued"));
}

void JobBook::Leave(const std::string& identity, Effects* fx) { Remove(identity, true, "", fx); }

void JobBook::Lose(const std::string& identity, const std::string& why, Effects* fx) {
  Remove(identity, false, why, fx);
}

void JobBook::Result(const std::string& identity, const std::string& job, size_t item,
                     Effects* fx) {
  auto pit = peers_.find(identity);
  if (pit == peers_.end()) {
    ++stale_;
    return;
  }
  Peer& p = pit->second;
  StoreWrite w;
  w.kind = StoreWrite::Kind::kComplete;
  w.worker = p.name;
  w.item = item;
  auto l = leases_.find(job);
  if (l == leases_.end() || l->second.identity != identity) {
    // Not this session's job. Its own second answer to a job it completed is a duplicate (the
    // store counts it and keeps the first); anything else is stale or forged: dropped.
    auto done = p.completed.find(job);
    if (done == p.completed.end()) {
      ++stale_;
      return;
    }
    ++duplicates_;
    w.seq = done->second;
    w.attempts = 1;
    w.duplicate = true;
    fx->writes.push_back(std::move(w));
    return;
  }
  w.seq = l->second.job.seq;
  w.attempts = l->second.attempts;
  ++p.accepted;
  p.jobs.erase(job);
  leases_.erase(l);
  attempts_.erase(job);
  p.completed.emplace(job, w.seq);
  p.completed_order.push_back(job);
  if (p.completed_order.size() > kRecentResults) {
    p.completed.erase(p.completed_order.front());
    p.completed_order.pop_front();
  }
  fx->writes.push_back(std::move(w));
}

void JobBook::BadResult(const std::string& identity, const std::string& job, const std::string& why,
                        Effects* fx) {
  auto p = peers_.find(identity);
  if (p == peers_.end()) return;
  fx->logs.push_back("worker " + p->second.name + " sent a bad result (" + why + ")");
  // Only its own job is charged: a peer cannot burn the attempts of another's.
  if (auto l = leases_.find(job); l != leases_.end() && l->second.identity == identity)
    Requeue(job, "bad result from " + p->second.name + ": " + why, true, fx);
}

void JobBook::Failure(const std::string& identity, const std::string& job, bool retryable,
                      const std::string& message, Effects* fx) {
  auto p = peers_.find(identity);
  auto l = leases_.find(job);
  if (p == peers_.end() || l == leases_.end() || l->second.identity != identity) {
    ++stale_;  // not its job: a failure counts only from the session holding the lease
  } else if (retryable) {
    Requeue(job, message, true, fx);
  } else {
    StoreWrite w;
    w.kind = StoreWrite::Kind::kFail;
    w.seq = l->second.job.seq;
    w.attempts = l->second.attempts;
    w.reason = message;
    p->second.jobs.erase(job);
    leases_.erase(l);
    attempts_.erase(job);
    fx->writes.push_back(std::move(w));
    fx->logs.push_back("job " + job.substr(0, 12) + " failed: " + message);
  }
}

void JobBook::Heartbeat(const std::string& identity, const std::vector<std::string>& held,
                        const std::vector<std::string>* running, double now) {
  auto pit = peers_.find(identity);
  if (pit == peers_.end()) return;
  Peer& p = pit->second;
  for (const std::string& id : held) {
    auto l = leases_.find(id);
    if (l != leases_.end() && l->second.identity == identity) l->second.deadline = now + o_.lease_s;
  }
  if (running) {
    p.running.clear();
    for (const std::string& id : *running)
      if (p.jobs.count(id)) p.running.insert(id);
  }
}

void JobBook::Drain(const std::string& identity, const std::vector<std::string>& returned,
                    Effects* fx) {
  auto pit = peers_.find(identity);
  if (pit == peers_.end()) return;
  Peer& p = pit->second;
  p.draining = true;
  p.credit = 0;
  long n = 0;
  for (const std::string& id : returned)
    if (p.jobs.count(id)) {
      Requeue(id, "handed back by draining worker " + p.name, false, fx);
      ++n;
    }
  StoreWrite w;
  w.kind = StoreWrite::Kind::kWorker;
  w.worker = p.name;
  w.status = "draining";
  fx->writes.push_back(std::move(w));
  fx->logs.push_back("worker " + p.name + " is draining (" + std::to_string(n) +
                     " job(s) handed back)");
}

void JobBook::Unsent(const std::string& identity, const std::vector<std::string>& ids,
                     Effects* fx) {
  auto p = peers_.find(identity);
  if (p == peers_.end()) return;
  p->second.credit = 0;
  const std::string reason = "worker " + p->second.name + " does not read its messages";
  for (const std::string& id : ids)
    if (auto l = leases_.find(id); l != leases_.end() && l->second.identity == identity)
      Requeue(id, reason, false, fx);
}

void JobBook::Tick(double now, Effects* fx) {
  const double lost_after = o_.heartbeat_s * o_.liveness;
  std::vector<std::pair<std::string, double>> lost;
  for (const auto& [id, p] : peers_)
    if (now - p.last_seen > lost_after) lost.emplace_back(id, now - p.last_seen);
  for (const auto& [id, silent] : lost) {
    char why[96];
    std::snprintf(why, sizeof why, "no heartbeat for %.1f s", silent);
    Lose(id, why, fx);
  }
  std::vector<std::string> expired;
  for (const auto& [job, l] : leases_)
    if (l.deadline < now) expired.push_back(job);
  for (const std::string& j : expired) Requeue(j, "lease expired", true, fx);
}

}  // namespace vida::scheduler
