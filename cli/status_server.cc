#include "cli/status_server.h"

#include <httplib.h>

#include "cli/common.h"
#include "proto/curve.h"
#include "report/report_data.h"

namespace vida::cli {

StatusServer::StatusServer(const std::string& address, const std::string& db, bool allow_remote)
    : db_(db), server_(std::make_unique<httplib::Server>()) {
  const size_t colon = address.rfind(':');
  if (colon == std::string::npos) BadInput("--http: expected HOST:PORT, e.g. 127.0.0.1:8080");
  const std::string host = address.substr(0, colon);
  int port = 0;
  try {
    port = std::stoi(address.substr(colon + 1));
  } catch (const std::exception&) {
    BadInput("--http: the port of '" + address + "' is not a number");
  }
  if (port < 1 || port > 65535) BadInput("--http: port must be in 1..65535");
  if (!allow_remote && !proto::IsLoopback("tcp://" + host + ":" + std::to_string(port)))
    BadInput("--http " + address + " would show the campaign to other machines: bind 127.0.0.1 (vida scheduler "
             "also takes --insecure)");
  auto json_reply = [](httplib::Response& res, const Expected<nlohmann::json>& j) {
    if (!j) {
      res.status = 503;
      res.set_content(nlohmann::json({{"error", j.error()}}).dump(), "application/json");
      return;
    }
    res.set_header("Cache-Control", "no-store");
    res.set_content(j->dump(-1, ' ', false, nlohmann::json::error_handler_t::replace), "application/json");
  };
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
  server_->Get("/favicon.ico", [](const httplib::Request&, httplib::Response& res) { res.status = 204; });
  if (!server_->bind_to_port(host.c_str(), port)) BadInput("--http: cannot listen on " + address);
  url_ = "http://" + address + "/";
  thread_ = std::thread([this] { server_->listen_after_bind(); });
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

StatusServer::~StatusServer() {
  server_->stop();
  if (thread_.joinable()) thread_.join();
}

}  // namespace vida::cli
