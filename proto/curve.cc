#include "proto/curve.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zmq.h>

#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <zmq_addon.hpp>

namespace vida::proto {

namespace fs = std::filesystem;

namespace {

// The value of `name = "..."` in a key file, or "".
std::string Field(const std::string& text, const std::string& name) {
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    const size_t eq = line.find('=');
    if (eq == std::string::npos || line.rfind('#', 0) == 0) continue;
    std::string key = line.substr(0, eq);
    key.erase(0, key.find_first_not_of(" \t"));
    key.erase(key.find_last_not_of(" \t") + 1);
    if (key != name) continue;
    std::string v = line.substr(eq + 1);
    v.erase(0, v.find_first_not_of(" \t\""));
    v.erase(v.find_last_not_of(" \t\"\r") + 1);
    return v;
  }
  return "";
}

std::string Errno(const std::string& path) { return path + ": " + std::strerror(errno); }

// "0755" for an st_mode.
std::string Mode(mode_t m) {
  char buf[8];
  std::snprintf(buf, sizeof buf, "%04o", static_cast<unsigned>(m & 07777));
  return buf;
}

// Creates `dir` (and its parents) if missing; the folder itself gets 0700 whatever the umask
// (parents keep the umask's mode, as mkdir -p does). An existing folder is left as it is.
std::optional<Error> MakePrivateDir(const fs::path& dir) {
  std::error_code ec;
  if (fs::exists(fs::symlink_status(dir, ec))) return std::nullopt;
  ec.clear();  // a missing `dir` sets it; a relative "keys" has no parent to make
  if (dir.has_parent_path()) fs::create_directories(dir.parent_path(), ec);
  if (ec) return Error{dir.parent_path().string() + ": " + ec.message()};
  if (::mkdir(dir.c_str(), 0700) != 0 && errno != EEXIST) return Error{Errno(dir.string())};
  if (::chmod(dir.c_str(), 0700) != 0) return Error{Errno(dir.string())};
  return std::nullopt;
}

// Refuses a keys folder others could write into or own (they could swap keys or the
// allow-list) and a symbolic link to it that someone else owns (they could point it anywhere).
std::optional<Error> CheckKeysDir(const fs::path& dir) {
  struct stat st {};
  if (::lstat(dir.c_str(), &st) != 0) return Error{Errno(dir.string())};
  if (S_ISLNK(st.st_mode) && st.st_uid != ::geteuid() && st.st_uid != 0)
    return Error{dir.string() + ": a symbolic link owned by another user (uid " +
                 std::to_string(st.st_uid) + "): refusing to trust the keys behind it"};
  if (::stat(dir.c_str(), &st) != 0) return Error{Errno(dir.string())};
  if (!S_ISDIR(st.st_mode)) return Error{dir.string() + ": not a folder"};
  if (st.st_uid != ::geteuid() && st.st_uid != 0)
    return Error{dir.string() + ": owned by another user (uid " + std::to_string(st.st_uid) +
                 "), not trusted as a keys folder"};
  if ((st.st_mode & 022) != 0)
    return Error{dir.string() + ": writable by group or others (mode " + Mode(st.st_mode) +
                 "), so anyone could replace its keys: chmod 700 " + dir.string()};
  return std::nullopt;
}

// Writes `text` to a new file created with `mode` (not following a symbolic link, never
// replacing anything: a secret must not land where a planted link points).
std::optional<Error> WriteNewFile(const fs::path& path, const std::string& text, mode_t mode) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, mode);
  if (fd < 0) {
    if (errno == EEXIST) {
      std::error_code ec;
      const bool link = fs::is_symlink(fs::symlink_status(path, ec));
      return Error{path.string() +
                   (link ? ": is a symbolic link (remove it; a key is never written through one)"
                         : ": exists already (delete it to make a new key)")};
    }
    return Error{Errno(path.string())};
  }
  // The umask can only have narrowed `mode`; set it exactly.
  bool ok = ::fchmod(fd, mode) == 0;
  for (size_t done = 0; ok && done < text.size();) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    ok = n > 0;
    if (ok) done += static_cast<size_t>(n);
  }
  ok = ::fsync(fd) == 0 && ok;
  const std::string why = ok ? "" : Errno(path.string());
  ok = ::close(fd) == 0 && ok;
  if (!ok) {
    ::unlink(path.c_str());
    return Error{why.empty() ? Errno(path.string()) : why};
  }
  return std::nullopt;
}

// Writes `path` whole through a new temporary file renamed over it: a symbolic link at `path`
// is replaced, not followed.
std::optional<Error> ReplaceFile(const fs::path& path, const std::string& text, mode_t mode) {
  const fs::path tmp = path.string() + ".tmp-" + std::to_string(::getpid());
  ::unlink(tmp.c_str());
  if (auto e = WriteNewFile(tmp, text, mode)) return e;
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string why = Errno(path.string());
    ::unlink(tmp.c_str());
    return Error{why};
  }
  return std::nullopt;
}

// A secret key file must be a regular file of this user (or root) that nobody else can read.
std::optional<Error> CheckSecretFile(const fs::path& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0)
    return Error{path.string() + ": cannot be read (" + std::strerror(errno) + ")"};
  if (!S_ISREG(st.st_mode)) return Error{path.string() + ": not a regular file"};
  if (st.st_uid != ::geteuid() && st.st_uid != 0)
    return Error{path.string() + ": owned by another user (uid " + std::to_string(st.st_uid) +
                 "), not trusted as a secret key"};
  if ((st.st_mode & 077) != 0)
    return Error{path.string() + ": readable or writable by group or others (mode " +
                 Mode(st.st_mode) + "), so the secret key may be known: chmod 600 " +
                 path.string() + " (or make a new key)"};
  return std::nullopt;
}

Expected<std::string> Slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Error{path + ": cannot be read"};
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string PublicText(const std::string& name, const std::string& key) {
  return "# vida CURVE public key of '" + name + "'\npublic-key = \"" + key + "\"\n";
}

}  // namespace

bool CurveAvailable() { return zmq_has("curve") != 0; }

Expected<KeyPair> GenerateKeyPair() {
  if (!CurveAvailable()) return Error{"this libzmq has no CURVE support (built without libsodium)"};
  char pub[41], sec[41];
  if (zmq_curve_keypair(pub, sec) != 0)
    return Error{std::string("zmq_curve_keypair: ") + zmq_strerror(zmq_errno())};
  return KeyPair{pub, sec};
}

bool ValidKey(const std::string& z85) {
  if (z85.size() != 40) return false;
  std::uint8_t bytes[32];
  return zmq_z85_decode(bytes, z85.c_str()) != nullptr;
}

Expected<std::string> WriteKeyPair(const std::string& dir, const std::string& name,
                                   const KeyPair& k) {
  if (name.empty() || name.find('/') != std::string::npos || name[0] == '.')
    return Error{"key name '" + name + "': must be a plain file name"};
  if (auto e = MakePrivateDir(dir)) return *e;
  if (auto e = CheckKeysDir(dir)) return *e;
  const fs::path secret = fs::path(dir) / (name + ".key"), pub = fs::path(dir) / (name + ".pub");
  if (auto e = WriteNewFile(secret,
                            "# vida CURVE key pair of '" + name +
                                "': keep this file secret\npublic-key = \"" + k.public_key +
                                "\"\nsecret-key = \"" + k.secret_key + "\"\n",
                            0600))
    return *e;
  if (auto e = ReplaceFile(pub, PublicText(name, k.public_key), 0644)) return *e;
  return secret.string();
}

Expected<KeyPair> ReadKeyPair(const std::string& path) {
  const fs::path dir =
      fs::path(path).parent_path().empty() ? fs::path(".") : fs::path(path).parent_path();
  if (auto e = CheckKeysDir(dir)) return *e;
  if (auto e = CheckSecretFile(path)) return *e;
  auto text = Slurp(path);
  if (!text) return Error{text.error()};
  KeyPair k{Field(*text, "public-key"), Field(*text, "secret-key")};
  if (!ValidKey(k.public_key) || !ValidKey(k.secret_key))
    return Error{path +
                 ": not a vida key pair (public-key and secret-key, 40 Z85 characters each)"};
  char derived[41];
  if (zmq_curve_public(derived, k.secret_key.c_str()) != 0 || k.public_key != derived)
    return Error{path + ": the public key does not belong to the secret key"};
  return k;
}

Expected<std::string> ReadPublicKey(const std::string& path) {
  auto text = Slurp(path);
  if (!text) return Error{text.error()};
  const std::string k = Field(*text, "public-key");
  if (!ValidKey(k)) return Error{path + ": no valid public-key (40 Z85 characters)"};
  return k;
}

Expected<std::string> AllowKey(const std::string& dir, const std::string& pub_path) {
  auto k = ReadPublicKey(pub_path);
  if (!k) return Error{k.error()};
  const std::string name = fs::path(pub_path).stem().string();
  const fs::path allowed = fs::path(dir) / "allowed";
  if (auto e = MakePrivateDir(dir)) return *e;
  if (auto e = MakePrivateDir(allowed)) return *e;
  if (auto e = CheckKeysDir(allowed)) return *e;
  const fs::path dest = allowed / (name + ".pub");
  if (auto e = ReplaceFile(dest, PublicText(name, *k), 0644)) return *e;
  return dest.string();
}

Expected<std::set<std::string>> AllowedKeys(const std::string& dir) {
  std::set<std::string> keys;
  const fs::path allowed = fs::path(dir) / "allowed";
  std::error_code ec;
  if (!fs::is_directory(allowed, ec)) return keys;
  // Whoever can write the allow-list admits workers.
  if (auto e = CheckKeysDir(allowed)) return *e;
  for (const auto& e : fs::directory_iterator(allowed, ec)) {
    if (e.path().extension() != ".pub") continue;
    auto k = ReadPublicKey(e.path().string());
    if (!k) return Error{k.error()};
    keys.insert(*k);
  }
  return keys;
}

std::unique_ptr<zmq::socket_t> MonitorSocket(zmq::context_t& ctx, zmq::socket_t& socket,
                                             const std::string& name, int events) {
  const std::string endpoint = "inproc://" + name;
  if (zmq_socket_monitor(socket.handle(), endpoint.c_str(), events) != 0) return nullptr;
  auto m = std::make_unique<zmq::socket_t>(ctx, zmq::socket_type::pair);
  m->set(zmq::sockopt::linger, 0);
  m->connect(endpoint);
  return m;
}

std::optional<SocketEvent> NextEvent(zmq::socket_t& monitor) {
  // Two frames: 2 bytes of event and 4 of value, then the endpoint.
  while (true) {
    std::vector<zmq::message_t> ev;
    if (!zmq::recv_multipart(monitor, std::back_inserter(ev), zmq::recv_flags::dontwait))
      return std::nullopt;
    if (ev.empty() || ev[0].size() < 6) continue;
    SocketEvent e;
    std::memcpy(&e.event, ev[0].data(), 2);
    std::memcpy(&e.value, static_cast<const char*>(ev[0].data()) + 2, 4);
    return e;
  }
}

bool IsLoopback(const std::string& e) {
  if (e.rfind("inproc://", 0) == 0 || e.rfind("ipc://", 0) == 0) return true;
  if (e.rfind("tcp://", 0) != 0) return false;
  const size_t colon = e.rfind(':');
  const std::string host =
      e.substr(6, colon == std::string::npos || colon < 6 ? std::string::npos : colon - 6);
  if (host == "localhost" || host == "[::1]") return true;
  // 127.a.b.c written as numbers (a name that merely starts with "127." resolves anywhere).
  if (host.rfind("127.", 0) != 0) return false;
  int dots = 0;
  for (char c : host) {
    if (c == '.')
      ++dots;
    else if (c < '0' || c > '9')
      return false;
  }
  return dots == 3;
}

}  // namespace vida::proto
