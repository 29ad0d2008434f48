// The config history of a campaign database: every `vida run` or `vida
// scheduler` on it stores the config it ran (text, hash, time, the top-level sections that
// changed since the run before, its unit warnings), and the campaign row follows the latest, so
// the stages, the report and `vida status` read what was run last. Not thread-safe (a Store).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "store/store.h"

namespace vida::store {

struct ConfigRun {
  long run = 0;         // 1, 2, ... in the order of the runs (filled by reads)
  double run_at_s = 0;  // s since the epoch, UTC (filled by reads)
  std::string config_path;
  std::string config_hash;  // SHA-256 of config_text
  std::string config_text;
  // The top-level sections that differ from the run before, comma-separated: "" none, NULL for
  // the first run of the database (nothing to compare with).
  std::optional<std::string> changed;
  // Unit sanity warnings of that config, one per line; NULL when there were none.
  std::optional<std::string> warnings;
};

// A database made before the history existed holds one config, its campaign row's: it becomes
// run 1 (at the campaign's creation time) when the history is empty. Writes nothing otherwise.
Status SeedConfigHistory(Store& st);
// Appends a run and makes its config the campaign's (config_text, config_hash, config_path).
// REQUIRES: the store holds a campaign. Committed by Store::Flush.
Status AppendConfigRun(Store& st, const ConfigRun& run);
// Every run, oldest first (none in a database made before the history, opened read-only).
Expected<std::vector<ConfigRun>> ConfigHistory(Store& st);

}  // namespace vida::store
