// Shared pieces of the vida command line: exit codes, error reporting, record options.
#pragma once

#include <CLI/CLI.hpp>
#include <optional>
#include <string>
#include <vector>

#include "config/record_io.h"
#include "engine/common/format.h"

namespace vida::cli {

// Exit codes (DESIGN.md): 0 success, 1 a run that failed, 2 bad usage or bad input, 3 a
// campaign interrupted (SIGINT, SIGTERM) with jobs still pending: resumable by running the
// same command again (deploy/slurm relies on it).
inline constexpr int kOk = 0;
inline constexpr int kRunFailed = 1;
inline constexpr int kBadInput = 2;
inline constexpr int kInterrupted = 3;

// Thrown by command handlers; main() prints it and exits with `code`.
struct CommandError {
  int code;
  std::string message;
};
[[noreturn]] inline void BadInput(const std::string& message) {
  throw CommandError{kBadInput, message};
}
[[noreturn]] inline void RunFailed(const std::string& message) {
  throw CommandError{kRunFailed, message};
}

// Record-format options a command can attach (--format, --record-dt, --units, ...).
struct RecordOptions {
  std::string format = "auto";
  std::optional<double> dt;
  std::optional<std::string> units;
  int header_lines = 0;
  int column = 1;
  std::optional<int> time_column;
  int fixed_width = 0;
  void Add(CLI::App* app);
  config::RecordFormat Format() const;
};

// Parses "0.2,0.5,1" (commas or spaces); every value must be finite.
std::vector<double> ParseList(const std::string& text, const std::string& what);

// A check for a numeric option (CLI11 `->check(...)`): finite and in [lo, hi], or in (lo, hi]
// when `lo_open`, else "--gap: must be > 0 and <= 10 m, got inf" (exit 2).
CLI::Validator Within(double lo, double hi, const std::string& unit = "", bool lo_open = false);
// The same for (0, hi].
inline CLI::Validator Positive(double hi, const std::string& unit = "") {
  return Within(0, hi, unit, true);
}

}  // namespace vida::cli
