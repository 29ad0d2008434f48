// The live status page of a running campaign (`--http HOST:PORT`): GET / is the report page in
// live mode (it polls the API), GET /api/status the job counts, workers and failures as JSON,
// GET /api/report the whole report's data. Reads the database through its own read-only
// connections; serves on its own thread until destroyed. A request whose Host header is not
// the bound HOST:PORT (or, bound to loopback, localhost/127.0.0.1/[::1] with that port; bound
// to every interface, an IP address or this machine's name) gets 421: DNS rebinding.
//
// With a token (`--http-token`) the server may bind any address, and every request must carry
// the token: `?token=TOKEN`, the header `Authorization: Bearer TOKEN` (or `X-Vida-Token`), or
// the cookie a request with the right `?token=` is answered with (so the page's own API calls
// carry it); others get 401. The Host check is then not needed (a rebinding page has no token)
// and is off, so the page answers under any name the machine has. docs/deploy.md.
#pragma once

#include <atomic>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <thread>

#include "engine/common/expected.h"

namespace httplib {
class Server;
struct Request;
}  // namespace httplib

namespace vida::cli {

class StatusServer {
 public:
  // Binds host:port and returns once the listener runs, so that the destructor's stop is never
  // missed (exit 2 when it cannot, or when the host is not loopback and there is no
  // token, or when the token is not 16-256 characters of [A-Za-z0-9._~-]).
  StatusServer(const std::string& address, const std::string& db, const std::string& token = "");
  ~StatusServer();
  const std::string& url() const { return url_; }

 private:
  // The report's data; the dispersion and FRF plots (the model's, which never changes) are
  // computed for the first page and reused by every refresh.
  Expected<nlohmann::json> Report();
  // Whether a request's Host header names this server (see the top of the file).
  bool HostAllowed(const std::string& header) const;
  // Whether a request carries the token (query, header or cookie); true without a token.
  bool Authorized(const httplib::Request& req) const;

  std::string db_;
  std::string host_;  // as bound, e.g. 127.0.0.1 or 0.0.0.0
  int port_ = 0;
  bool loopback_ = false;
  std::string token_;
  std::mutex mu_;
  std::optional<nlohmann::json> waves_;
  std::unique_ptr<httplib::Server> server_;
  std::atomic<bool> listener_done_{false};  // listen_after_bind has returned
  std::thread thread_;
  std::string url_;
};

// `vida status --db DB --http ADDR [--http-token TOKEN]`: the status page and its JSON API for
// DB, served until SIGINT or SIGTERM (then exit 0).
int ServeStatus(const std::string& address, const std::string& db, const std::string& token);

}  // namespace vida::cli
