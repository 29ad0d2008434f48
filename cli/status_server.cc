#include "cli/status_server.h"

#include <arpa/inet.h>
#include <httplib.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <csignal>
#include <cstdio>
#include <filesystem>

#include "cli/common.h"
#include "proto/curve.h"
#include "report/report_data.h"

namespace vida::cli {

namespace {

std::string Lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

// An IPv4 literal or a bracketed IPv6 one: a name no DNS answer can stand behind.
bool IpLiteral(const std::string& host) {
  unsigned char buf[16];
  if (host.size() > 2 && host.front() == '[' && host.back() == ']')
    return inet_pton(AF_INET6, host.substr(1, host.size() - 2).c_str(), buf) == 1;
  return inet_pton(AF_INET, host.c_str(), buf) == 1;
}

// Equal strings, in a time that does not depend on where they first differ.
bool SameSecret(const std::string& a, const std::string& b) {
  if (a.size() != b.size()) return false;
  unsigned char d = 0;
  for (size_t i = 0; i < a.size(); ++i) d |= static_cast<unsigned char>(a[i] ^ b[i]);
  return d == 0;
}

// The value of cookie `name` in a Cookie header ("a=1; b=2"), or "".
std::string CookieValue(const std::string& header, const std::string& name) {
  size_t at = 0;
  while (at < header.size()) {
    size_t end = header.find(';', at);
    if (end == std::string::npos) end = header.size();
    std::string part = header.substr(at, end - at);
    part.erase(0, part.find_first_not_of(' '));
    if (part.rfind(name + "=", 0) == 0) return part.substr(name.size() + 1);
    at = end + 1;
  }
  return "";
}

constexpr const char* kCookie = "vida_token";

}  // namespace

bool StatusServer::Authorized(const httplib::Request& req) const {
  if (token_.empty()) return true;
  if (req.has_param("token") && SameSecret(req.get_param_value("token"), token_)) return true;
  const std::string auth = req.get_header_value("Authorization");
  if (auth.rfind("Bearer ", 0) == 0 && SameSecret(auth.substr(7), token_)) return true;
  if (req.has_header("X-Vida-Token") && SameSecret(req.get_header_value("X-Vida-Token"), token_))
    return true;
  return SameSecret(CookieValue(req.get_header_value("Cookie"), kCookie), token_);
}

// DNS rebinding: a web page the user opens re-points its own name at 127.0.0.1 and reads the
// status page through the browser; only the Host header shows it. So the page answers only to
// the names it was bound under (RFC 9110 §7.4: others get 421 Misdirected Request).
bool StatusServer::HostAllowed(const std::string& header) const {
  const std::string h = Lower(header);
  // host[:port], host possibly [IPv6]; no port means HTTP's 80.
  const size_t colon = h.rfind(':'), bracket = h.rfind(']');
  const bool has_port =
      colon != std::string::npos && (bracket == std::string::npos || colon > bracket);
  const std::string host = has_port ? h.substr(0, colon) : h;
  if ((has_port ? h.substr(colon + 1) : "80") != std::to_string(port_)) return false;
  if (host == Lower(host_)) return true;
  if (loopback_) return host == "localhost" || host == "127.0.0.1" || host == "[::1]";
  if (host_ == "0.0.0.0" || host_ == "::" || host_ == "[::]" || host_ == "*") {
    // Bound to every interface: any address of this machine, and its own name.
    char name[256] = {};
    return IpLiteral(host) || host == "localhost" ||
           (::gethostname(name, sizeof name - 1) == 0 && host == Lower(name));
  }
  return false;
}

StatusServer::StatusServer(const std::string& address, const std::string& db,
                           const std::string& token)
    : db_(db), token_(token), server_(std::make_unique<httplib::Server>()) {
  // host_, port_ and loopback_ are set here, before any request can arrive.
  const size_t colon = address.rfind(':');
  if (colon == std::string::npos) BadInput("--http: expected HOST:PORT, e.g. 127.0.0.1:8080");
  const std::string host = address.substr(0, colon);
  host_ = host;
  int port = 0;
  try {
    port = std::stoi(address.substr(colon + 1));
  } catch (const std::exception&) {
    BadInput("--http: the port of '" + address + "' is not a number");
  }
  if (port < 1 || port > 65535) BadInput("--http: port must be in 1..65535");
  port_ = port;
  loopback_ = proto::IsLoopback("tcp://" + host + ":" + std::to_string(port));
  if (!token.empty()) {
    const bool plain = std::all_of(token.begin(), token.end(), [](unsigned char c) {
      return std::isalnum(c) || c == '.' || c == '_' || c == '~' || c == '-';
    });
    if (token.size() < 16 || token.size() > 256 || !plain)
      BadInput(
          "--http-token: 16 to 256 characters of A-Z a-z 0-9 . _ ~ - (it goes in a URL), "
          "e.g. the output of: openssl rand -hex 16");
  }
  if (!loopback_ && token.empty())
    BadInput("--http " + address +
             " would show the campaign to other machines: bind 127.0.0.1, or give --http-token "
             "TOKEN (the page then requires it; --insecure is for the workers' endpoint only)");
  auto json_reply = [](httplib::Response& res, const Expected<nlohmann::json>& j) {
    if (!j) {
      res.status = 503;
      res.set_content(nlohmann::json({{"error", j.error()}}).dump(), "application/json");
      return;
    }
    res.set_header("Cache-Control", "no-store");
    res.set_content(j->dump(-1, ' ', false, nlohmann::json::error_handler_t::replace),
                    "application/json");
  };
  server_->set_pre_routing_handler([this, address](const httplib::Request& req,
                                                   httplib::Response& res) {
    if (!token_.empty()) {
      if (!Authorized(req)) {
        res.status = 401;
        res.set_header("WWW-Authenticate", "Bearer realm=\"vida\"");
        res.set_content(
            "vida: this status page needs its token: ?token=TOKEN, or the header "
            "Authorization: Bearer TOKEN\n",
            "text/plain");
        return httplib::Server::HandlerResponse::Handled;
      }
      // The page's own requests (/api/...) carry no query: the browser keeps the token.
      if (req.has_param("token"))
        res.set_header("Set-Cookie",
                       std::string(kCookie) + "=" + token_ + "; Path=/; HttpOnly; SameSite=Strict");
      return httplib::Server::HandlerResponse::Unhandled;
    }
    if (HostAllowed(req.get_header_value("Host")))
      return httplib::Server::HandlerResponse::Unhandled;
    res.status = 421;
    res.set_content("vida: this status page answers only to Host " + address + "\n", "text/plain");
    return httplib::Server::HandlerResponse::Handled;
  });
  server_->Get("/api/status", [db, json_reply](const httplib::Request&, httplib::Response& res) {
    json_reply(res, report::BuildStatus(db));
  });
  server_->Get("/api/report", [this, json_reply](const httplib::Request&, httplib::Response& res) {
    json_reply(res, Report());
  });
  server_->Get("/", [this](const httplib::Request&, httplib::Response& res) {
    auto data = Report();
    if (!data) {
      res.status = 503;
      res.set_content("vida: " + data.error() + "\n", "text/plain");
      return;
    }
    res.set_header("Cache-Control", "no-store");
    res.set_content(report::RenderHtml(*data, true), "text/html; charset=utf-8");
  });
  server_->Get("/favicon.ico",
               [](const httplib::Request&, httplib::Response& res) { res.status = 204; });
  if (!server_->bind_to_port(host.c_str(), port)) BadInput("--http: cannot listen on " + address);
  url_ = "http://" + address + "/";
  thread_ = std::thread([this] {
    server_->listen_after_bind();
    listener_done_.store(true);
  });
  // httplib::Server::stop() acts only on a server that is_running(), which listen_after_bind
  // sets on its own thread: a stop before that is lost, and the destructor's join then waits
  // on accept() for ever. So the constructor returns only once the listener runs (or has
  // already returned), and every stop after it is seen.
  while (!server_->is_running() && !listener_done_.load()) std::this_thread::yield();
}

Expected<nlohmann::json> StatusServer::Report() {
  report::ReportOptions o;
  {
    std::lock_guard<std::mutex> l(mu_);
    o.waves_data = waves_;
  }
  auto data = report::BuildReport(db_, o);
  if (data && !o.waves_data) {
    std::lock_guard<std::mutex> l(mu_);
    waves_ = (*data)["waves"];
  }
  return data;
}

int ServeStatus(const std::string& address, const std::string& db, const std::string& token) {
  if (!std::filesystem::exists(db)) BadInput("--db: " + db + ": no such file");
  // SIGINT and SIGTERM are waited for here; blocked first, so the server's thread never takes
  // them.
  sigset_t stop;
  sigemptyset(&stop);
  sigaddset(&stop, SIGINT);
  sigaddset(&stop, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &stop, nullptr);
  {
    StatusServer server(address, db, token);
    std::fprintf(stderr, "vida status: serving %s at %s%s (Ctrl-C stops)\n", db.c_str(),
                 server.url().c_str(), token.empty() ? "" : " (token required: ?token=TOKEN)");
    int sig = 0;
    sigwait(&stop, &sig);
  }
  return kOk;
}

StatusServer::~StatusServer() {
  server_->stop();
  if (thread_.joinable()) thread_.join();
}

}  // namespace vida::cli
