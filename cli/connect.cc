#include "cli/connect.h"

#include <algorithm>
#include <filesystem>

#include "cli/common.h"
#include "worker/worker.h"

namespace vida::cli {

// --bind and --connect: a transport (worker::CheckEndpoint's "did you mean tcp://...?") and, for
// tcp, a port in 1..65535 (libzmq would take 70000 as 4464). A --connect is also parsed by libzmq.
CLI::Validator Endpoint(bool bind) {
  return CLI::Validator(
      [bind](std::string& e) -> std::string {
        // HOST:PORT (a port after the last colon, digits only) is TCP: "127.0.0.1:5555" means
        // tcp://127.0.0.1:5555, as an engineer who writes it means.
        if (e.find("://") == std::string::npos) {
          const size_t colon = e.rfind(':');
          const std::string port = colon == std::string::npos ? "" : e.substr(colon + 1);
          if (colon != std::string::npos && colon > 0 && !port.empty() &&
              std::all_of(port.begin(), port.end(), [](char c) { return c >= '0' && c <= '9'; }))
            e = "tcp://" + e;
        }
        if (e.find("://") == std::string::npos || !bind)
          if (auto ok = worker::CheckEndpoint(e); !ok) return ok.error();
        if (e.rfind("tcp://", 0) != 0) return "";
        const std::string port = e.substr(e.rfind(':') + 1);
        const bool digits =
            !port.empty() && port.size() <= 5 &&
            std::all_of(port.begin(), port.end(), [](char c) { return c >= '0' && c <= '9'; });
        if (digits && std::stoi(port) >= 1 && std::stoi(port) <= 65535) return "";
        return "'" + e + "': the port must be in 1..65535, not '" + port + "'";
      },
      "ENDPOINT");
}

ClientKeys LoadClientKeys(const std::string& dir, const std::string& name) {
  if (!proto::CurveAvailable()) BadInput("--keys: this libzmq was built without CURVE");
  auto server = proto::ReadPublicKey((std::filesystem::path(dir) / "scheduler.pub").string());
  if (!server)
    BadInput("--keys: " + server.error() + " (copy the scheduler's scheduler.pub there)");
  auto own = proto::ReadKeyPair((std::filesystem::path(dir) / (name + ".key")).string());
  if (!own)
    BadInput("--keys: " + own.error() + " (make it with: vida keys generate --dir " + dir +
             " --name " + name + ", and allow it on the scheduler)");
  return {*server, *own};
}

}  // namespace vida::cli
