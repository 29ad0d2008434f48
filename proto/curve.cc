#include "proto/curve.h"

#include <sys/stat.h>

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <zmq.h>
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
  if (zmq_curve_keypair(pub, sec) != 0) return Error{std::string("zmq_curve_keypair: ") + zmq_strerror(zmq_errno())};
  return KeyPair{pub, sec};
}

bool ValidKey(const std::string& z85) {
  if (z85.size() != 40) return false;
  std::uint8_t bytes[32];
  return zmq_z85_decode(bytes, z85.c_str()) != nullptr;
}

Expected<std::string> WriteKeyPair(const std::string& dir, const std::string& name, const KeyPair& k) {
  if (name.empty() || name.find('/') != std::string::npos || name[0] == '.')
    return Error{"key name '" + name + "': must be a plain file name"};
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) return Error{dir + ": " + ec.message()};
  const fs::path secret = fs::path(dir) / (name + ".key"), pub = fs::path(dir) / (name + ".pub");
  if (fs::exists(secret)) return Error{secret.string() + ": exists already (delete it to make a new key)"};
  {
    // Created 0600 before the secret is written into it.
    const mode_t old = umask(077);
    std::ofstream out(secret);
    umask(old);
    if (!out) return Error{secret.string() + ": cannot be written"};
    out << "# vida CURVE key pair of '" << name << "': keep this file secret\n"
        << "public-key = \"" << k.public_key << "\"\nsecret-key = \"" << k.secret_key << "\"\n";
  }
  fs::permissions(secret, fs::perms::owner_read | fs::perms::owner_write, ec);
  std::ofstream(pub) << PublicText(name, k.public_key);
  return secret.string();
}

Expected<KeyPair> ReadKeyPair(const std::string& path) {
  auto text = Slurp(path);
  if (!text) return Error{text.error()};
  KeyPair k{Field(*text, "public-key"), Field(*text, "secret-key")};
  if (!ValidKey(k.public_key) || !ValidKey(k.secret_key))
    return Error{path + ": not a vida key pair (public-key and secret-key, 40 Z85 characters each)"};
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
  std::error_code ec;
  fs::create_directories(allowed, ec);
  if (ec) return Error{allowed.string() + ": " + ec.message()};
  const fs::path dest = allowed / (name + ".pub");
  std::ofstream out(dest);
  if (!out) return Error{dest.string() + ": cannot be written"};
  out << PublicText(name, *k);
  return dest.string();
}

Expected<std::set<std::string>> AllowedKeys(const std::string& dir) {
  std::set<std::string> keys;
  const fs::path allowed = fs::path(dir) / "allowed";
  std::error_code ec;
  if (!fs::is_directory(allowed, ec)) return keys;
  for (const auto& e : fs::directory_iterator(allowed, ec)) {
    if (e.path().extension() != ".pub") continue;
    auto k = ReadPublicKey(e.path().string());
    if (!k) return Error{k.error()};
    keys.insert(*k);
  }
  return keys;
}

std::unique_ptr<zmq::socket_t> MonitorSocket(zmq::context_t& ctx, zmq::socket_t& socket, const std::string& name,
                                             int events) {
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
    if (!zmq::recv_multipart(monitor, std::back_inserter(ev), zmq::recv_flags::dontwait)) return std::nullopt;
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
  const std::string host = e.substr(6, colon == std::string::npos || colon < 6 ? std::string::npos : colon - 6);
  if (host == "localhost" || host == "[::1]") return true;
  // 127.a.b.c written as numbers (a name that merely starts with "127." resolves anywhere).
  if (host.rfind("127.", 0) != 0) return false;
  int dots = 0;
  for (char c : host) {
    if (c == '.') ++dots;
    else if (c < '0' || c > '9') return false;
  }
  return dots == 3;
}

}  // namespace vida::proto
