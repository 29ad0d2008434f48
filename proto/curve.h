// CURVE keys for authenticated, encrypted scheduler-worker links (DESIGN.md, wire contract).
//
// A keys folder holds key pairs as NAME.key (public and secret key, Z85; mode 0600) and
// NAME.pub (public key only), and the allow-list of the scheduler: allowed/NAME.pub. The
// scheduler uses scheduler.key and admits a worker only if its public key is in allowed/;
// a worker uses its own NAME.key and scheduler.pub (the server key it expects).
//
// Like ssh with ~/.ssh, the files are trusted only when nobody else could have read or planted
// them: a folder vida creates is 0700 whatever the umask, a secret is created 0600 with
// O_EXCL|O_NOFOLLOW (never written through a symbolic link or over a file), and reading a
// secret or the allow-list refuses a folder that another user owns or that group or others
// can write, a symbolic link to it owned by another user, and a NAME.key others can read.
//
// Thread-safety: free functions, no shared state.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <zmq.hpp>

#include "engine/common/expected.h"

namespace vida::proto {

struct KeyPair {
  std::string public_key, secret_key;  // Z85, 40 characters each
};

// Whether this libzmq was built with CURVE (libsodium).
bool CurveAvailable();
Expected<KeyPair> GenerateKeyPair();
// 40 characters of the Z85 alphabet that decode to 32 bytes.
bool ValidKey(const std::string& z85);

// Writes DIR/NAME.key (0600) and DIR/NAME.pub (0644), creating DIR 0700 if missing; refuses
// an existing NAME.key or a symbolic link there, and a DIR writable by group or others.
Expected<std::string> WriteKeyPair(const std::string& dir, const std::string& name,
                                   const KeyPair& keys);
// Reads a key pair from a NAME.key file, refusing one others could read or have planted.
Expected<KeyPair> ReadKeyPair(const std::string& path);
// Reads the public key of a NAME.pub (or NAME.key) file.
Expected<std::string> ReadPublicKey(const std::string& path);
// Copies the public key in `pub_path` to DIR/allowed/NAME.pub (NAME from the file's stem).
Expected<std::string> AllowKey(const std::string& dir, const std::string& pub_path);
// The public keys in DIR/allowed/*.pub. A malformed file, or an allowed/ writable by group or
// others, is an error naming it.
Expected<std::set<std::string>> AllowedKeys(const std::string& dir);

// True for endpoints only this machine can reach: inproc://, ipc://, tcp://127.x.y.z,
// tcp://localhost, tcp://[::1].
bool IsLoopback(const std::string& endpoint);

// Socket events (zmq_socket_monitor), which tell how a CURVE handshake went.
struct SocketEvent {
  std::uint16_t event = 0;  // ZMQ_EVENT_*
  std::uint32_t value = 0;  // a file descriptor, an errno or a ZMTP error code, by event
};
// A PAIR socket that receives the `events` of `socket` (`name` unique in the context), or
// null when libzmq cannot monitor it.
std::unique_ptr<zmq::socket_t> MonitorSocket(zmq::context_t& ctx, zmq::socket_t& socket,
                                             const std::string& name, int events);
// The next event on a monitor socket, without waiting.
std::optional<SocketEvent> NextEvent(zmq::socket_t& monitor);

}  // namespace vida::proto
