#include "scheduler/connections.h"

#include <algorithm>
#include <tuple>

namespace vida::scheduler {

std::string HostOf(const std::string& address) {
  const auto colon = address.rfind(':');
  return colon == std::string::npos ? address : address.substr(0, colon);
}

void Connections::Accepted(int fd, const std::string& address, double now) {
  if (open_.count(fd)) Closed(fd);
  Open c;
  c.address = address;
  c.host = HostOf(address);
  c.seq = next_seq_++;
  c.accepted_at = now;
  ++per_host_[c.host];
  waiting_.emplace(c.seq, fd);
  waiting_by_host_[c.host].emplace(c.seq, fd);
  open_.emplace(fd, std::move(c));
}

void Connections::StopWaiting(int fd, const Open& c) {
  if (waiting_.erase({c.seq, fd}) == 0) return;
  auto h = waiting_by_host_.find(c.host);
  if (h == waiting_by_host_.end()) return;
  h->second.erase({c.seq, fd});
  if (h->second.empty()) waiting_by_host_.erase(h);
}

void Connections::Closed(int fd) {
  const auto it = open_.find(fd);
  if (it == open_.end()) return;
  StopWaiting(fd, it->second);
  if (auto h = per_host_.find(it->second.host); h != per_host_.end() && --h->second <= 0)
    per_host_.erase(h);
  open_.erase(it);
}

void Connections::Read(int fd, unsigned long long bytes, long frames) {
  const auto it = open_.find(fd);
  if (it == open_.end()) return;
  if (it->second.frames == 0) StopWaiting(fd, it->second);  // its first message
  it->second.read += bytes;
  it->second.frames += frames;
}

bool Connections::authenticated(int fd) const {
  const auto it = open_.find(fd);
  return it != open_.end() && it->second.frames > 0;
}

const std::string* Connections::SoleHost() const {
  return per_host_.size() == 1 ? &per_host_.begin()->first : nullptr;
}

Connections::Close Connections::Name(int fd, Open& c, Why why) {
  c.closing = true;
  StopWaiting(fd, c);
  return Close{fd, c.address, why};
}

std::vector<Connections::Close> Connections::Waiting(double now) {
  std::vector<Close> out;
  // The oldest first; a connection younger than the grace, and every one after it, stays.
  const auto overdue = [&](const Queue& q) {
    return !q.empty() && now - open_.at(q.begin()->second).accepted_at >= limits_.grace_s;
  };
  std::vector<std::string> crowded;
  for (const auto& [host, q] : waiting_by_host_)
    if (q.size() > static_cast<size_t>(limits_.max_waiting_per_host)) crowded.push_back(host);
  for (const std::string& host : crowded) {
    while (true) {
      const auto h = waiting_by_host_.find(host);  // erased with its last connection
      if (h == waiting_by_host_.end() ||
          h->second.size() <= static_cast<size_t>(limits_.max_waiting_per_host) ||
          !overdue(h->second))
        break;
      const int fd = h->second.begin()->second;
      out.push_back(Name(fd, open_.at(fd), Why::kHostWaiting));
    }
  }
  while (waiting_.size() > static_cast<size_t>(limits_.max_waiting) && overdue(waiting_)) {
    const int fd = waiting_.begin()->second;
    out.push_back(Name(fd, open_.at(fd), Why::kAllWaiting));
  }
  return out;
}

std::vector<Connections::Close> Connections::Held(const Kernel& kernel, double now) {
  std::vector<Close> out;
  // (since, -excess, fd) of the connections holding more than held_free: the oldest first, of
  // two as old the larger.
  std::vector<std::tuple<double, long long, int>> over;
  unsigned long long excess = 0;
  for (auto& [fd, c] : open_) {
    if (c.closing) continue;
    const std::optional<unsigned long long> received = kernel.received(fd);
    if (!received) continue;
    const unsigned long long read =
        c.read + limits_.frame_overhead * static_cast<unsigned long long>(c.frames);
    unsigned long long held = *received > read ? *received - read : 0;
    if (held > limits_.held_free) {
      const unsigned long long queued = kernel.queued(fd);
      held = held > queued ? held - queued : 0;
    }
    // A message completed since the last look: what it holds now is a new message.
    const bool completed = c.read != c.read_at_check;
    c.read_at_check = c.read;
    if (held > limits_.max_held) {
      out.push_back(Name(fd, c, Why::kMessageTooLarge));
      continue;
    }
    if (held <= limits_.held_free) {
      c.held_since.reset();
      continue;
    }
    if (!c.held_since || completed) c.held_since = now;
    const unsigned long long beyond = held - limits_.held_free;
    excess += beyond;
    over.emplace_back(*c.held_since, -static_cast<long long>(beyond), fd);
  }
  if (excess <= limits_.held_budget) return out;
  std::sort(over.begin(), over.end());
  for (const auto& [since, minus, fd] : over) {
    if (excess <= limits_.held_budget) break;
    excess -= static_cast<unsigned long long>(-minus);
    out.push_back(Name(fd, open_.at(fd), Why::kHeldInAll));
  }
  return out;
}

}  // namespace vida::scheduler
