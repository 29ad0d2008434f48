// What the HTML report and the live status page show, read from a campaign database as one
// JSON document (the front end in report/report.js draws it). Every section is present; a
// section without data in the database says why in its "empty" field.
//
// Thread-safety: each call opens its own read-only connection; safe beside a running
// scheduler (WAL readers see a consistent snapshot).
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>

#include "engine/common/clock.h"
#include "engine/common/expected.h"

namespace vida::report {

struct ReportOptions {
  bool waves = true;  // compute dispersion and the 40-span FRF from the campaign's model...
  std::optional<nlohmann::json>
      waves_data;  // ...or use these, computed before (they depend on the model only)
  // Run a few IDA runs again for their time histories (report/time_history.h).
  bool histories = true;
  // The time the report is made at (status.timing.now, s since the epoch: Wall()). Never null.
  const Clock* clock = &SystemClock::Default();
};

// The whole report: campaign, status, design, demands, surfaces, fronts, ida, fragility, spectra,
// waves, bifurcation, histories.
Expected<nlohmann::json> BuildReport(const std::string& db_path, const ReportOptions& o = {});

// The live part only: job counts (one snapshot), workers, failures, throughput; timing.now is
// `clock`'s wall time.
Expected<nlohmann::json> BuildStatus(const std::string& db_path,
                                     const Clock& clock = SystemClock::Default());

// A self-contained HTML page: plotly.js, the renderer and `data` inlined; `live` makes it poll
// /api/status and /api/report instead.
std::string RenderHtml(const nlohmann::json& data, bool live);

// What the pages share (report/html.cc): an embedded asset's bytes, and JSON text made safe
// inside <script> ("</" would end the element, "<!--" open a comment).
std::string_view Asset(const char* begin, const char* end);
std::string ScriptSafe(std::string s);

}  // namespace vida::report
