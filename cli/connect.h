// How the campaign commands reach a scheduler: the check of an --bind or --connect endpoint, and
// the CURVE keys a client (a worker, `vida status --connect`) presents.
#pragma once

#include <CLI/CLI.hpp>
#include <string>

#include "proto/curve.h"

namespace vida::cli {

// --bind and --connect: a transport (worker::CheckEndpoint's "did you mean tcp://...?") and, for
// tcp, a port in 1..65535 (libzmq would take 70000 as 4464). A --connect is also parsed by libzmq.
CLI::Validator Endpoint(bool bind);

// The CURVE keys a client of the scheduler (a worker, `vida status --connect`) presents: the
// scheduler's public key DIR/scheduler.pub and its own pair DIR/NAME.key. Exit 2 naming what
// is missing and how to make it.
struct ClientKeys {
  std::string server;
  proto::KeyPair own;
};
ClientKeys LoadClientKeys(const std::string& dir, const std::string& name);

}  // namespace vida::cli
