#include "scheduler/job_book.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <utility>

namespace vida::scheduler {

JobBook::JobBook(BookOptions options, Source source)
    : o_(std::move(options)), source_(std::move(source)), rng_(o_.verify_seed) {}

bool JobBook::quarantined(const std::string& name) const {
  const auto it = stats_.find(name);
  return it != stats_.end() && it->second.quarantined.has_value();
}

bool JobBook::Finished() const {
  if (!queue_.empty() || !leases_.empty() || !retry_.empty() || !exhausted_) return false;
  // A verification waits only while some connected worker may check it.
  for (const Verification& v : verify_)
    for (const auto& [id, p] : peers_)
      if (!p.draining && p.name != v.first_worker && !quarantined(p.name)) return false;
  return true;
}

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
  p.earned =
      std::min(p.threads * static_cast<long>(std::max(1, o_.prefetch_per_thread)), kInitialWindow);
  p.stats = &stats_[name];
  p.window = p.peak_window = Window(p);
  fx->logs.push_back("worker " + p.name + " joined (" + std::to_string(p.threads) + " threads)");
  peers_[identity] = std::move(p);
  return std::nullopt;
}

void JobBook::Seen(const std::string& identity, double now) {
  if (auto p = peers_.find(identity); p != peers_.end()) p->second.last_seen = now;
}

long JobBook::Window(const Peer& p) const {
  if (quarantined(p.name)) return 0;
  const long base = static_cast<long>(p.threads) * std::max(1, o_.prefetch_per_thread);
  long window = base;
  if (p.rate > 0) {
    const long cap =
        std::max(base, std::min(static_cast<long>(p.threads) * kMaxJobsPerThread, kMaxWindow));
    const double want = std::ceil(p.rate * kHoldS);
    window = want >= static_cast<double>(cap) ? cap : std::max(base, static_cast<long>(want));
  }
  return std::min(window, p.earned);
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
    // (Slow start caps an honest worker too: only a claim beyond what it declared is logged.)
    const long declared = static_cast<long>(p.threads) * std::max(1, o_.prefetch_per_thread);
    if (!p.credit_capped && credit > std::max(p.peak_window, declared))
      fx->logs.push_back(
          "worker " + p.name + " asked for more jobs than its " + std::to_string(p.window) +
          (p.rate > 0 ? " (its measured rate)" : " (threads x prefetch_per_thread)") +
          ": its credit is capped");
    if (credit > std::max(p.peak_window, declared)) p.credit_capped = true;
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

double JobBook::AgeLimit(const Peer& p) const {
  const double ahead = static_cast<double>(p.jobs.size());
  const double queued =
      p.rate > 0 ? kAgeSlack * ahead / p.rate : o_.job_timeout_s * std::floor(ahead / p.threads);
  return o_.job_timeout_s + queued + o_.heartbeat_s * o_.liveness;
}

bool JobBook::Eligible(const Peer& p, const std::string& job) const {
  const auto f = failed_.find(job);
  return f == failed_.end() || f->second.anyone || !f->second.failed_on.count(p.name);
}

std::optional<JobBook::Lease> JobBook::Next(const Peer& p) {
  for (auto it = verify_.begin(); it != verify_.end(); ++it)
    if (it->first_worker != p.name) {
      Lease l;
      l.job = std::move(it->job);
      l.verify = true;
      l.first_worker = std::move(it->first_worker);
      verify_.erase(it);
      return l;
    }
  if (queue_.empty()) Refill();
  if (!queue_.empty()) {
    Lease l;
    l.job = std::move(queue_.front());
    queue_.pop_front();
    return l;
  }
  for (auto it = retry_.begin(); it != retry_.end(); ++it)
    if (Eligible(p, it->id)) {
      Lease l;
      l.job = std::move(*it);
      retry_.erase(it);
      return l;
    }
  return std::nullopt;
}

void JobBook::Give(Peer& p, Lease l, double now, size_t* batch, Effects* fx) {
  if (l.verify) {
    l.attempts = 1;  // a check is not an attempt of the job (the store keeps the job done)
  } else {
    int attempts = l.job.attempts;
    if (auto it = attempts_.find(l.job.id); it != attempts_.end()) attempts = it->second;
    l.attempts = attempts + 1;
    StoreWrite w;
    w.kind = StoreWrite::Kind::kLease;
    w.seq = l.job.seq;
    w.worker = p.name;
    w.attempts = l.attempts;
    fx->writes.push_back(std::move(w));
  }
  if (*batch == fx->sends.size() || fx->sends[*batch].ids.size() >= kJobsPerMessage) {
    *batch = fx->sends.size();
    fx->sends.push_back({p.identity, {}});
  }
  fx->sends[*batch].ids.push_back(l.job.id);
  l.identity = p.identity;
  l.leased_at = now;
  l.deadline = now + o_.lease_s;
  l.revoke_at = now + AgeLimit(p);
  p.jobs.insert(l.job.id);
  p.order.push_back(l.job.id);
  if (p.order.size() > 2 * p.jobs.size() + 64) {  // prune ids no longer held
    std::deque<std::string> kept;
    for (auto& id : p.order)
      if (p.jobs.count(id)) kept.push_back(std::move(id));
    p.order.swap(kept);
  }
  const std::string id = l.job.id;  // (the right side of = is evaluated first)
  leases_[id] = std::move(l);
  --p.credit;
}

void JobBook::Dispatch(Peer& p, double now, Effects* fx) {
  if (p.draining || quarantined(p.name)) return;
  size_t batch = fx->sends.size();  // index of the message being filled (none yet)
  while (p.credit > 0) {
    std::optional<Lease> l = Next(p);
    if (!l) break;
    Give(p, std::move(*l), now, &batch, fx);
  }
}

void JobBook::DispatchAll(double now, Effects* fx) {
  for (auto& [id, p] : peers_) Dispatch(p, now, fx);
}

bool JobBook::AnyOther(const std::unordered_set<std::string>& failed_on) const {
  for (const auto& [id, p] : peers_)
    if (!p.draining && !failed_on.count(p.name) && !quarantined(p.name)) return true;
  return false;
}

void JobBook::Requeue(const std::string& job, const std::string& reason, Blame blame, Effects* fx) {
  auto it = leases_.find(job);
  if (it == leases_.end()) return;
  Lease l = std::move(it->second);
  leases_.erase(it);
  std::string holder;
  if (auto p = peers_.find(l.identity); p != peers_.end()) {
    p->second.jobs.erase(job);
    holder = p->second.name;
  }
  if (l.verify) {
    // A check that did not happen: another worker may make it; one that failed is dropped (the
    // job's own result stands) and its failure counted against the checker.
    if (blame == Blame::kNone) {
      verify_.push_front({std::move(l.job), std::move(l.first_worker)});
    } else {
      fx->logs.push_back("verification of job " + job.substr(0, 12) + " by " + holder +
                         " abandoned: " + reason);
      if (!holder.empty()) Outcome(holder, true, fx);
    }
    return;
  }
  if (blame == Blame::kNone) {
    const int attempts = std::max(0, l.attempts - 1);
    StoreWrite w;
    w.kind = StoreWrite::Kind::kRequeue;
    w.seq = l.job.seq;
    w.attempts = attempts;
    w.reason = reason;
    fx->writes.push_back(std::move(w));
    attempts_[job] = attempts;
    l.job.attempts = attempts;
    queue_.push_front(std::move(l.job));  // handed back uncharged: first
    return;
  }
  if (!holder.empty()) {
    failed_[job].failed_on.insert(holder);
    Outcome(holder, true, fx);
  }
  Retry(std::move(l.job), l.attempts, reason, blame, fx);
}

void JobBook::Retry(store::JobRow job, int attempts, const std::string& reason, Blame blame,
                    Effects* fx) {
  RetryInfo& info = failed_[job.id];
  info.permanent = blame == Blame::kPermanent;
  info.reason = reason;
  const int workers = static_cast<int>(info.failed_on.size());
  const bool other = AnyOther(info.failed_on);
  StoreWrite w;
  w.seq = job.seq;
  w.attempts = attempts;
  if (workers >= o_.max_attempts || (!other && (info.permanent || attempts >= o_.max_attempts))) {
    w.kind = StoreWrite::Kind::kFail;
    w.reason = reason;
    if (!info.permanent || workers > 1 || attempts > 1)
      w.reason += " (attempt " + std::to_string(attempts) + " of " +
                  std::to_string(o_.max_attempts) +
                  (workers > 1 ? ", on " + std::to_string(workers) + " workers" : "") + ")";
    fx->logs.push_back("job " + job.id.substr(0, 12) + " failed: " + w.reason);
    fx->writes.push_back(std::move(w));
    attempts_.erase(job.id);
    failed_.erase(job.id);
    return;
  }
  // Retried on a worker that has not failed it (or, with none there, on any): to the back, so
  // that a poison job does not keep landing in front of the same innocent neighbours.
  info.anyone = !other;
  w.kind = StoreWrite::Kind::kRequeue;
  w.reason = reason;
  fx->writes.push_back(std::move(w));
  attempts_[job.id] = attempts;
  job.attempts = attempts;
  retry_.push_back(std::move(job));
}

void JobBook::Outcome(const std::string& name, bool failed, Effects* fx) {
  Outcome(name, stats_[name], failed, fx);
}

void JobBook::Outcome(const std::string& name, WorkerStats& s, bool failed, Effects* fx) {
  ++s.outcomes;
  ++outcomes_;
  if (!failed) return;
  ++s.failures;
  ++failures_;
  if (s.quarantined || s.failures < kQuarantineMinFailures) return;
  const long others = outcomes_ - s.outcomes;
  if (others < kQuarantineMinFailures) return;  // nobody to compare it with
  const double share = static_cast<double>(s.failures) / s.outcomes;
  const double rest = static_cast<double>(failures_ - s.failures) / others;
  if (share < kQuarantineShare || share < kQuarantineRatio * rest) return;
  char why[160];
  std::snprintf(why, sizeof why, "%ld of its %ld jobs failed (%.0f %%; the other workers %.1f %%)",
                s.failures, s.outcomes, 100 * share, 100 * rest);
  Quarantine(name, why, fx);
}

void JobBook::Quarantine(const std::string& name, const std::string& reason, Effects* fx) {
  WorkerStats& s = stats_[name];
  if (s.quarantined) return;
  s.quarantined = reason;
  StoreWrite w;
  w.kind = StoreWrite::Kind::kQuarantine;
  w.worker = name;
  w.reason = reason;
  w.attempts = static_cast<int>(std::min<long>(s.failures, 1L << 30));
  w.item = static_cast<size_t>(s.outcomes);
  fx->writes.push_back(std::move(w));
  fx->logs.push_back("worker " + name + " quarantined: " + reason + "; it gets no more jobs");
  // What its sessions hold goes back uncharged; checks of its results are moot.
  for (auto& [identity, p] : peers_) {
    if (p.name != name) continue;
    p.credit = 0;
    std::vector<std::string> held(p.jobs.begin(), p.jobs.end());
    std::sort(held.begin(), held.end(), [this](const std::string& x, const std::string& y) {
      return leases_.at(x).job.seq > leases_.at(y).job.seq;  // pushed to the front: seq order
    });
    for (const std::string& id : held)
      Requeue(id, "worker " + name + " quarantined", Blame::kNone, fx);
  }
  verify_.erase(std::remove_if(verify_.begin(), verify_.end(),
                               [&](const Verification& v) { return v.first_worker == name; }),
                verify_.end());
}

void JobBook::Mismatch(const std::string& worker, const std::string& job, Effects* fx) {
  Quarantine(
      worker,
      "its result of job " + job.substr(0, 12) + " differs from another worker's (verification)",
      fx);
}

void JobBook::Readd(std::vector<store::JobRow> jobs) {
  for (auto it = jobs.rbegin(); it != jobs.rend(); ++it) {
    attempts_.erase(it->id);
    queue_.push_front(std::move(*it));
  }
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
  for (const std::string& id : held)
    Requeue(id, reason, !left && charged.count(id) ? Blame::kRetryable : Blame::kNone, fx);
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
  p.earned = std::min(p.earned + 1, 2 * kMaxWindow);  // slow start: one more per result
  const bool verify = l->second.verify;
  if (verify) {
    w.kind = StoreWrite::Kind::kVerify;
    w.first_worker = std::move(l->second.first_worker);
    w.job = l->second.job;
  }
  std::optional<store::JobRow> recheck;
  if (!verify && o_.verify_fraction > 0 &&
      std::uniform_real_distribution<double>(0, 1)(rng_) < o_.verify_fraction)
    recheck = l->second.job;
  p.jobs.erase(job);
  leases_.erase(l);
  attempts_.erase(job);
  failed_.erase(job);
  if (!verify) {
    p.completed.emplace(job, w.seq);
    p.completed_order.push_back(job);
    if (p.completed_order.size() > kRecentResults) {
      p.completed.erase(p.completed_order.front());
      p.completed_order.pop_front();
    }
  }
  Outcome(p.name, *p.stats, false, fx);
  if (recheck) {
    // Checked by a worker of another name, if one is there to do it.
    bool other = false;
    for (const auto& [id, q] : peers_)
      if (q.name != p.name && !q.draining && !quarantined(q.name)) other = true;
    if (other)
      verify_.push_back({std::move(*recheck), p.name});
    else
      ++unverified_;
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
    Requeue(job, "bad result from " + p->second.name + ": " + why, Blame::kRetryable, fx);
}

void JobBook::Failure(const std::string& identity, const std::string& job, bool retryable,
                      const std::string& message, Effects* fx) {
  auto p = peers_.find(identity);
  auto l = leases_.find(job);
  if (p == peers_.end() || l == leases_.end() || l->second.identity != identity) {
    ++stale_;  // not its job: a failure counts only from the session holding the lease
    return;
  }
  Requeue(job, message, retryable ? Blame::kRetryable : Blame::kPermanent, fx);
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
      Requeue(id, "handed back by draining worker " + p.name, Blame::kNone, fx);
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
      Requeue(id, reason, Blame::kNone, fx);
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
  std::vector<std::string> expired, revoked;
  for (const auto& [job, l] : leases_) {
    if (l.deadline < now)
      expired.push_back(job);
    else if (l.revoke_at < now)
      revoked.push_back(job);
  }
  for (const std::string& j : expired) Requeue(j, "lease expired", Blame::kRetryable, fx);
  std::map<std::string, std::pair<long, double>> revoked_of;  // holder -> count, longest held
  for (const std::string& j : revoked) {
    const auto l = leases_.find(j);
    if (l == leases_.end()) continue;  // a quarantine took it back
    const double held = now - l->second.leased_at;
    if (auto p = peers_.find(l->second.identity); p != peers_.end()) {
      p->second.earned = std::min(p->second.earned, kInitialWindow);  // slow start again
      auto& [n, longest] = revoked_of[p->second.name];
      ++n;
      longest = std::max(longest, held);
    }
    char why[96];
    std::snprintf(why, sizeof why, "lease revoked: held %.0f s, past its age limit", held);
    Requeue(j, why, Blame::kRetryable, fx);
  }
  for (const auto& [name, r] : revoked_of) {
    char line[160];
    std::snprintf(line, sizeof line,
                  ": %ld lease(s) revoked (held up to %.0f s, past their age limit; "
                  "execution.job_timeout_s is %g s)",
                  r.first, r.second, o_.job_timeout_s);
    fx->logs.push_back("worker " + name + line);
  }
  // Retries no connected worker may take (the others left): settled as if they had just
  // failed, now that the book knows there is no other worker.
  bool anyone = false;  // a connected worker that may take jobs at all
  for (const auto& [id, p] : peers_)
    if (!p.draining && !quarantined(p.name)) anyone = true;
  if (anyone && !retry_.empty()) {
    std::deque<store::JobRow> waiting;
    waiting.swap(retry_);
    for (store::JobRow& job : waiting) {
      RetryInfo& info = failed_[job.id];
      bool takeable = false;
      for (const auto& [id, p] : peers_)
        if (!p.draining && !quarantined(p.name) && Eligible(p, job.id)) takeable = true;
      if (takeable) {
        retry_.push_back(std::move(job));
        continue;
      }
      const int attempts = job.attempts;
      const std::string reason = info.reason;
      Retry(std::move(job), attempts, reason,
            info.permanent ? Blame::kPermanent : Blame::kRetryable, fx);
    }
  }
}

}  // namespace vida::scheduler
