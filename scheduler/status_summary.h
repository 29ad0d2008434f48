// The summary of a campaign that `vida status` prints, as one JSON document: read from the
// database by `vida status --db`, or by a running scheduler for `vida status --connect` (the
// STATUS message), so that nobody has to read a live database over a shared file system.
//
// The document is `vida status --json`'s: campaign, t1_s, jobs {total, pending, leased, done,
// failed}, duplicates, demands, validation, workers, failures; plus what the text needs:
// engine_version, totals {results, cpu_s, first_received_s, last_received_s} (null without
// results), per failure its gap, COR and Sa, and the stages: "stages" [{stage, total, pending,
// leased, done, failed, to_plan, to_plan_bound}], "running" [stage names] and "pipeline"
// {jobs, finished, bound, rate_jobs_per_s, eta_s} (status_summary.cc, StagesSummary), and
// "sanity" [lines] (scheduler/sanity.h). Peer strings
// are bounded as on the wire (proto/peer_text.h: names cut to kMaxNameBytes, errors to
// kMaxTextBytes), whatever a database written before those bounds holds.
#pragma once

#include <nlohmann/json.hpp>

#include "engine/common/expected.h"
#include "store/store.h"

namespace vida::scheduler {

// REQUIRES: the database holds a campaign. Fails with the store's error (naming the table and
// column of a value it cannot read).
Expected<nlohmann::json> StatusSummary(store::Store& st);

}  // namespace vida::scheduler
