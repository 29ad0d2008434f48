// The scheduler's TCP connections as its monitor and its loop see them: which have not yet
// authenticated, and how much each has sent that the loop has not read as whole messages. A pure
// state machine over file descriptors, byte counts and times (s): no socket, no clock. The shell
// (scheduler.cc) feeds it the monitor's ACCEPTED and DISCONNECTED, the messages it reads and the
// kernel's counts, and closes the connections it names.
//
// Authenticated: a connection from which the loop has read a message. libzmq delivers a message
// only after the handshake (with CURVE, after the ZAP handler admitted the key), and a worker or
// a status client speaks at once. The monitor cannot say it: in event version 1 (the stable one;
// zmq_socket_monitor_versioned is a draft API) HANDSHAKE_SUCCEEDED carries the value 0 and the
// bound endpoint, not the connection's descriptor or address.
//
// Admission. A host may hold at most max_waiting_per_host connections that have not
// authenticated, and all hosts together max_waiting; beyond, the oldest of them that have waited
// at least grace_s are closed (an honest handshake takes a few round trips; an idle connection
// waits for ever). Authenticated connections are neither counted nor closed here, so connections
// that never authenticate cannot keep a host's workers out, and any number of workers of one
// host (one key on a big Slurm node, a NAT) get in.
//
// Unfinished messages. libzmq delivers a message only when its last frame has arrived, holding
// the frames before in memory (a msg_t of 64 bytes for each, even an empty one of 2 bytes on the
// wire: ~32 times the bytes). What a connection holds is the bytes TCP received, less those
// still in the kernel's receive queue, less those of the messages the loop read (with
// frame_overhead each frame). A connection holding more than max_held is cut; so are, while all
// connections together hold more than held_budget beyond held_free each, those whose unfinished
// message is the oldest (the longest held without a message completed), until they do not.
//
// Not thread-safe.
#pragma once

#include <functional>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

namespace vida::scheduler {

// The host part of "host:port" (the whole address when it has no port).
std::string HostOf(const std::string& address);

class Connections {
 public:
  // The scheduler's bounds. A stream of empty frames (2 bytes on the wire, a msg_t of 64 in
  // libzmq) holds ~32x its bytes: ~0.3 GB on one connection at max_held, ~0.6 GB on all of them
  // at held_budget (plus 2 MB for held_free each).
  struct Limits {
    int max_waiting_per_host = 64;  // connections of one host not authenticated
    int max_waiting = 1024;         // of all hosts together
    double grace_s = 2.0;           // a connection is closed for waiting only after this (s)
    // Bytes held by one connection beyond which it is cut: the largest message a worker sends
    // (8 MiB: a RESULT batch, which the worker flushes at 1 MiB, plus one harmonic result of up
    // to 100000 kept periods, ~5 MB of JSON; a HEARTBEAT lists at most threads x prefetch job
    // ids, 4096 x 2 x 35 B x 2), plus libzmq's read buffer and the handshake.
    unsigned long long max_held = (8ull << 20) + (1ull << 20);
    unsigned long long frame_overhead = 64;        // ZMTP header + CURVE box, per frame read
    unsigned long long held_free = 64ull << 10;    // held by each, not counted in the budget
    unsigned long long held_budget = 16ull << 20;  // held beyond held_free, all together
  };

  // Why a connection is to be closed.
  enum class Why {
    kHostWaiting,      // its host holds more than max_waiting_per_host unauthenticated ones
    kAllWaiting,       // all hosts hold more than max_waiting
    kMessageTooLarge,  // it holds more than max_held
    kHeldInAll,        // all connections hold more than held_budget, its message the oldest
  };
  struct Close {
    int fd = -1;
    std::string address;  // host:port as accepted
    Why why = Why::kHostWaiting;
  };

  // What the kernel says of a connection: the bytes TCP received on it (nullopt: not a TCP
  // socket), and of them, those still in its receive queue, not read by libzmq yet (asked only
  // of a connection that holds more than held_free without them).
  struct Kernel {
    std::function<std::optional<unsigned long long>(int fd)> received;
    std::function<unsigned long long(int fd)> queued;
  };

  Connections() = default;
  explicit Connections(Limits limits) : limits_(limits) {}

  // A connection accepted (`address` host:port). A descriptor still known was closed unseen:
  // it is forgotten first.
  void Accepted(int fd, const std::string& address, double now);
  void Closed(int fd);  // the monitor's DISCONNECTED; unknown descriptors are ignored
  // A whole message of `frames` frames (the routing frame not counted) and `bytes` read from
  // `fd`: it has authenticated. -1 and unknown descriptors (inproc, a closed one) are ignored.
  void Read(int fd, unsigned long long bytes, long frames);

  // The connections to close for admission now; each is named once (it counts no more).
  std::vector<Close> Waiting(double now);
  // The connections to cut for what they hold; each is named once. `kernel` is asked about each
  // open connection.
  std::vector<Close> Held(const Kernel& kernel, double now);

  size_t size() const { return open_.size(); }       // open connections (being closed included)
  size_t hosts() const { return per_host_.size(); }  // hosts with open connections
  // The host of every open connection, when they are all from one.
  const std::string* SoleHost() const;
  bool authenticated(int fd) const;
  const Limits& limits() const { return limits_; }

 private:
  struct Open {
    std::string address, host;
    long seq = 0;  // order of acceptance
    double accepted_at = 0;
    unsigned long long read = 0;  // bytes of the messages read
    long frames = 0;
    bool closing = false;  // named by Waiting or Held
    // Held: since when it has held more than held_free without completing a message (or
    // nullopt), and `read` then.
    std::optional<double> held_since;
    unsigned long long read_at_check = 0;
  };
  using Queue = std::set<std::pair<long, int>>;  // (seq, fd), oldest first

  void StopWaiting(int fd, const Open& c);
  Close Name(int fd, Open& c, Why why);

  Limits limits_;
  long next_seq_ = 0;
  std::unordered_map<int, Open> open_;
  std::unordered_map<std::string, int> per_host_;  // host -> open connections
  Queue waiting_;                                  // not authenticated nor closing
  std::map<std::string, Queue> waiting_by_host_;
};

}  // namespace vida::scheduler
