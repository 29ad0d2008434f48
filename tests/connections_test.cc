// The scheduler's connections (scheduler/connections.h): admission bounds that count only
// connections not yet authenticated, and the memory held for unfinished messages, bounded on
// each connection and on all together. Descriptors, addresses and times are made up.
#include "scheduler/connections.h"

#include <gtest/gtest.h>

#include <map>
#include <set>
#include <string>
#include <vector>

namespace vida::scheduler {
namespace {

std::string Address(const std::string& host, int fd) {
  return host + ":" + std::to_string(40000 + fd);
}

std::set<int> Fds(const std::vector<Connections::Close>& closes) {
  std::set<int> out;
  for (const auto& c : closes) out.insert(c.fd);
  return out;
}

TEST(Connections, AuthenticatedConnectionsAreNeitherCountedNorClosed) {
  Connections c;
  // One big node: 200 workers with one key, all through the handshake (each said HELLO).
  for (int fd = 0; fd < 200; ++fd) c.Accepted(fd, Address("10.0.0.7", fd), 0.0);
  for (int fd = 0; fd < 200; ++fd) c.Read(fd, 120, 2);
  EXPECT_TRUE(c.Waiting(100.0).empty());
  // 70 idle connections of the same host beside them: only the 6 oldest beyond 64 go.
  for (int fd = 200; fd < 270; ++fd) c.Accepted(fd, Address("10.0.0.7", fd), 10.0 + fd * 1e-3);
  const auto closed = c.Waiting(20.0);
  EXPECT_EQ(Fds(closed), (std::set<int>{200, 201, 202, 203, 204, 205}));
  for (const auto& x : closed) {
    EXPECT_EQ(x.why, Connections::Why::kHostWaiting);
    EXPECT_EQ(x.address, Address("10.0.0.7", x.fd));
  }
  EXPECT_TRUE(c.Waiting(30.0).empty());  // each named once
  for (int fd = 0; fd < 200; ++fd) EXPECT_TRUE(c.authenticated(fd));
  EXPECT_FALSE(c.authenticated(230));
}

TEST(Connections, WaitingOnesAreClosedOnlyAfterTheGraceOldestFirst) {
  Connections c;
  for (int fd = 0; fd < 70; ++fd) c.Accepted(fd, Address("10.0.0.9", fd), 0.0);
  EXPECT_TRUE(c.Waiting(1.9).empty());  // a handshake may take a few round trips
  // One of the oldest authenticates meanwhile: it is not among those closed.
  c.Read(2, 100, 2);
  EXPECT_EQ(Fds(c.Waiting(2.0)), (std::set<int>{0, 1, 3, 4, 5}));
  // A new connection of that host: the oldest waiting one gives way, the new one stays.
  c.Accepted(70, Address("10.0.0.9", 70), 3.0);
  EXPECT_EQ(Fds(c.Waiting(3.0)), (std::set<int>{6}));
  // Another host is not affected by this one's crowd.
  c.Accepted(100, Address("10.0.0.10", 100), 3.0);
  EXPECT_TRUE(c.Waiting(10.0).empty());
}

TEST(Connections, AllHostsTogetherAreBounded) {
  Connections::Limits l;
  l.max_waiting = 100;
  Connections c(l);
  for (int fd = 0; fd < 150; ++fd) c.Accepted(fd, Address("10.1.0." + std::to_string(fd), fd), fd);
  // At t = 151 s every connection has waited 1 s or more: the 50 oldest go.
  const auto closed = c.Waiting(151.0);
  ASSERT_EQ(closed.size(), 50u);
  EXPECT_EQ(*Fds(closed).rbegin(), 49);
  EXPECT_EQ(closed[0].why, Connections::Why::kAllWaiting);
}

TEST(Connections, AReusedDescriptorIsANewConnection) {
  Connections c;
  c.Accepted(5, Address("10.0.0.1", 5), 0.0);
  c.Read(5, 100, 2);
  EXPECT_TRUE(c.authenticated(5));
  // DISCONNECTED missed: the descriptor comes back for another peer, not authenticated.
  c.Accepted(5, Address("10.0.0.2", 5), 1.0);
  EXPECT_FALSE(c.authenticated(5));
  EXPECT_EQ(c.size(), 1u);
  ASSERT_NE(c.SoleHost(), nullptr);
  EXPECT_EQ(*c.SoleHost(), "10.0.0.2");
  c.Closed(5);
  c.Closed(5);  // twice: ignored
  EXPECT_EQ(c.size(), 0u);
  EXPECT_EQ(c.hosts(), 0u);
  c.Read(5, 10, 1);  // a message of a closed connection: ignored
  EXPECT_EQ(c.size(), 0u);
}

// Kernel counts the test sets per descriptor: bytes received, and of them still queued.
struct FakeKernel {
  std::map<int, std::pair<unsigned long long, unsigned long long>> k;
  Connections::Kernel counts() const {
    return {[this](int fd) -> std::optional<unsigned long long> {
              const auto it = k.find(fd);
              if (it == k.end()) return std::nullopt;
              return it->second.first;
            },
            [this](int fd) { return k.at(fd).second; }};
  }
};

TEST(Connections, OneConnectionHoldingMoreThanAMessageIsCut) {
  Connections c;
  FakeKernel kernel;
  c.Accepted(3, Address("10.0.0.1", 3), 0.0);
  c.Read(3, 1000, 2);
  const unsigned long long max = c.limits().max_held;
  // Bytes still in the kernel's queue are not libzmq's: they do not count.
  kernel.k[3] = {1000 + 2 * 64 + max + 1000000, 1000000};
  EXPECT_TRUE(c.Held(kernel.counts(), 1.0).empty());
  kernel.k[3] = {1000 + 2 * 64 + max + 1, 0};
  const auto cut = c.Held(kernel.counts(), 1.0);
  ASSERT_EQ(cut.size(), 1u);
  EXPECT_EQ(cut[0].why, Connections::Why::kMessageTooLarge);
  EXPECT_TRUE(c.Held(kernel.counts(), 2.0).empty());  // named once
  // A connection the kernel says nothing of (not TCP) is left alone.
  c.Accepted(4, Address("10.0.0.1", 4), 0.0);
  EXPECT_TRUE(c.Held(kernel.counts(), 3.0).empty());
}

TEST(Connections, AllTogetherHoldAtMostTheBudgetOldestMessagesCutFirst) {
  Connections c;
  FakeKernel kernel;
  const auto& l = c.limits();
  // 20 connections each holding 2 MiB of a message that never ends (far below max_held, far
  // above what all may hold together), begun one after the other.
  const unsigned long long each = 2ull << 20;
  std::set<int> cut;
  const auto look = [&](double t) {
    for (const auto& x : c.Held(kernel.counts(), t)) {
      EXPECT_EQ(x.why, Connections::Why::kHeldInAll);
      cut.insert(x.fd);
    }
  };
  for (int fd = 0; fd < 20; ++fd) {
    c.Accepted(fd, Address("10.0.0.1", fd), 0.0);
    kernel.k[fd] = {each, 0};
    look(fd);
  }
  for (double t = 20; t < 30; t += 1) look(t);
  // What is left holds at most the budget beyond the free share of each.
  unsigned long long left = 0;
  for (int fd = 0; fd < 20; ++fd)
    if (!cut.count(fd)) left += each - l.held_free;
  EXPECT_LE(left, l.held_budget);
  EXPECT_GT(left + each, l.held_budget);  // and no more was cut than needed
  // The oldest messages went first.
  for (int fd : cut) EXPECT_LT(fd, static_cast<int>(cut.size()));
}

TEST(Connections, AWorkerSendingLargeMessagesKeepsItsPlace) {
  Connections c;
  FakeKernel kernel;
  // Two peers hold 8 MiB each of messages that never end (each below max_held); an honest
  // worker completes a 1 MiB message between looks and has 3 MiB of the next under way. All
  // together they hold more than the budget: the peers holding the oldest messages go.
  for (int fd : {1, 2, 3}) c.Accepted(fd, Address("10.0.0." + std::to_string(fd), fd), 0.0);
  kernel.k[1] = kernel.k[3] = {8ull << 20, 0};
  unsigned long long honest_read = 0;
  std::set<int> cut;
  for (int t = 0; t < 10; ++t) {
    honest_read += 1 << 20;
    c.Read(2, 1 << 20, 2);
    kernel.k[2] = {honest_read + 2 * 64 * (t + 1) + (3ull << 20), 0};
    for (const auto& x : c.Held(kernel.counts(), t)) cut.insert(x.fd);
  }
  EXPECT_FALSE(cut.count(2));
  EXPECT_FALSE(cut.empty());
}

}  // namespace
}  // namespace vida::scheduler
