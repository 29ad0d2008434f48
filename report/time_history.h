// The time histories of a few representative IDA runs, computed when the report is made: each
// run is simulated again with the engine the campaign stored (its model and integrator options),
// its record's stored samples and the job's scale factor, so the page needs no stored history
// (a run takes milliseconds, and the engine is deterministic: the re-run's n_imp is the stored
// one, which the data says).
//
// Per IDA design: the run with the most impacts, and the record whose EDP is nearest the
// records' median at the middle level of the IDA's grid (Vamvatsikos & Cornell 2002 read a
// median curve; this is its most ordinary run). Each run: the first bumper's node displacement
// against time, its gap, the counted impacts (approach speed >= count_speed, as n_imp), and the
// input, damped, impact-dissipated and mechanical energies, thinned to at most
// TimeHistoryOptions::max_points samples (the displacement's extremes of each bin kept).
//
// Not thread-safe: reads `st`, which belongs to one thread.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "engine/common/expected.h"
#include "store/store.h"

namespace vida::report {

struct TimeHistoryOptions {
  int max_designs = 4;     // IDA designs shown (the first by number)
  int max_points = 2000;   // samples per run on the page, at most
  int max_impacts = 3000;  // impact marks per run, at most (the first)
};

// {"runs": [...]} or {"empty": why}; `edp` is the fragility stage's EDP (ida_curves' column).
Expected<nlohmann::json> TimeHistories(store::Store& st, const store::CampaignRow& campaign,
                                       const std::string& edp, const TimeHistoryOptions& o = {});

}  // namespace vida::report
