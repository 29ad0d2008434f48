// The tables `vida export` writes and the Python module's DataFrames hold: the results, the
// design means, the IDA runs, the fragility fits and surfaces, the Pareto fronts and grid, the
// records, the validation and the risk of a campaign database, each as named columns with units.
// docs/python.md lists the columns.
//
// Column names carry their unit as a suffix (gap_m, sa_g, e_imp_j, max_impact_speed_ms), as the
// results table does; a column without a unit (counts, COR, ratios, text) keeps its view name.
// Every value is read as stored: NULL stays NULL (a missing value is never 0).
//
// Not thread-safe (one Store, one thread).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "store/statement.h"
#include "store/store.h"

namespace vida::store {

// surface: the fragility surfaces (fragility_surface, with each design's gap and COR);
// pareto_grid: the surrogate's predictions on the Pareto stage's grid; records: the records'
// metadata (no samples); validation: the surrogate's out-of-sample points with their output's
// Q² and coverage.
enum class ExportKind {
  kResults,
  kDesignMeans,
  kIda,
  kFragility,
  kFronts,
  kRisk,
  kSurface,
  kParetoGrid,
  kRecords,
  kValidation
};

// "results" | "design_means" | "ida" | "fragility" | "fronts" | "risk" | "surface" |
// "pareto_grid" | "records" | "validation".
Expected<ExportKind> ParseExportKind(const std::string& what);
// "results, design_means, ida, fragility, fronts, risk, ...", for messages.
std::string ExportKindList();

struct ExportColumn {
  std::string name;  // with the unit suffix: "gap_m"
  std::string unit;  // "m", "g", "J", "m/s", "N s", "Pa", "N", "s"; "" when none
  std::string type;  // the stored column's declared type: "REAL", "INTEGER", "TEXT"; "" for an
                     // aggregate (design_means) or a constant
};

struct ExportTable {
  std::vector<ExportColumn> columns;
  std::vector<std::vector<Cell>> rows;  // one Cell per column
};

// A column of a read named for an export: `view_name` with its unit's suffix ("gap" -> "gap_m",
// unit "m"), the thresholds in the units of `edp` when given; its type left to the caller.
ExportColumn ExportColumnOf(const std::string& view_name, const std::optional<std::string>& edp);

// The table `what` of the database, in a stable order (stage, design point, record, ...).
// `fragility_edp` names the EDP of the fragility thresholds (stages.fragility.edp, an
// ida_curves column), when known: the threshold column then has its unit. A table that an
// older vida did not make is an error naming it.
Expected<ExportTable> ReadExport(Store& st, ExportKind what,
                                 const std::optional<std::string>& fragility_edp = std::nullopt);

// Whether `output` may receive an export of the database `db`. Refused (an error naming the
// path and why) when `output` is `db` itself (the same device and inode: another spelling of
// the path, a hard link or a symlink to it), any existing SQLite file (a database, a WAL or a
// rollback journal, by its first bytes), a folder, anything but a regular file, or a name in
// /dev or /proc (/dev/stdout), or when its folder does not exist or is not writable. A path that
// does not exist yet is fine. The file is checked as the path names it (a symlink is followed
// here); WriteReplacing never follows one.
Status CheckExportOutput(const std::string& output, const std::string& db);

// Writes `text` to `path` without following a symlink there: into a new file in path's folder
// (O_CREAT | O_EXCL | O_NOFOLLOW, mode 0666 less the umask), synced, then renamed over `path`.
// rename(2) replaces a symlink itself, never its target, and `path` holds either its old content
// or all of `text`, never a part. On failure the new file is removed and the error names `path`.
Status WriteReplacing(const std::string& path, const std::string& text);

// The fragility fits as a pelicun damage-model table (pelicun's fragility CSV: ID, Incomplete,
// Demand-Type, Demand-Unit, Demand-Offset, Demand-Directional, then LSk-Family, LSk-Theta_0,
// LSk-Theta_1 per limit state): one component per design ("vida.design-D", its gap and COR in
// the Comment column), whose demand is the campaign's Sa in g and whose limit states are its
// fitted thresholds in ascending order (lognormal, Theta_0 the median Sa, Theta_1 beta: coherent
// fits, so the medians rise from one limit state to the next). A threshold without a fit is left
// out (the Comment names the thresholds of LS1..LSn). An error when no design has a fit.
Expected<std::string> PelicunFragilityCsv(Store& st, const std::string& edp);

}  // namespace vida::store
