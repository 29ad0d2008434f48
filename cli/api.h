// What the Python module (python/) shares with the command line, so that each result is built
// once: `vida simulate`'s JSON, `vida model info --json`'s and `vida export`'s tables. Each
// throws CommandError (cli/common.h) with the message the command prints, exit code 2 for bad
// input.
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "cli/common.h"
#include "engine/dynamics/simulate.h"
#include "engine/motion/record.h"
#include "store/export.h"

namespace vida::cli {

// The options of `vida simulate`, one field per flag (units as in its --help).
struct SimulateOptions {
  std::string model, record, harmonic, history, integrator = "exact",
                                                impact_law = dynamics::DefaultImpactLaw().name();
  double gap = 0, cor = -1;
  std::optional<double> sa, scale, period, dt, sample_dt, count_speed, episode_gap, count_dt;
  bool no_decay = false;
  RecordOptions rec;
  // Instead of --record or --harmonic: these samples (the Python module's accel + dt), named
  // `samples_label` in the output's "record".
  std::optional<motion::Record> samples;
  std::string samples_label = "array";
};

struct SimulateOutcome {
  nlohmann::json json;  // what `vida simulate` prints
  bool ok = false;      // false: the simulation failed (json["message"] says why)
};

// Runs one simulation as `vida simulate` does (the --history file written when asked).
SimulateOutcome Simulate(const SimulateOptions& o);

// What `vida model info CONFIG --json` prints.
nlohmann::json ModelInfoJson(const std::string& path);

// The table `what` (store::ParseExportKind's names) of the database at `db`, opened read-only,
// as `vida export` writes it.
store::ExportTable ExportTableOf(const std::string& db, const std::string& what);

}  // namespace vida::cli
