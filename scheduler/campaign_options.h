// What a scheduler runs a campaign with: the options of a prepared campaign's scheduler (vida run,
// vida scheduler) and of one that runs a stored campaign's stage jobs (vida ida), and how each
// stored job becomes the message a worker runs. The caller adds what reaches outside the queue:
// log, progress, on_bound, keys, the referee.
#pragma once

#include <functional>
#include <string>

#include "config/campaign_config.h"
#include "proto/messages.h"
#include "scheduler/campaign.h"
#include "scheduler/scheduler.h"
#include "store/store.h"

namespace vida::scheduler {

// A stored job as the message a worker runs: JobMessage, and for the benchmark jobs of a
// `design: {type: benchmark}` campaign the design's work_s.
std::function<proto::Job(const store::JobRow&)> JobMaker(const config::DesignSpec& design);

// The options of `c`'s scheduler listening on `bind`: its execution settings, name, model and
// integrator, JobMaker of its design, and jobs in hand per worker thread (256 for trivial
// benchmark jobs, which need a deep pipeline; 2 for real ones, spread thinly for balance).
SchedulerOptions CampaignOptions(const PreparedCampaign& c, const std::string& bind);

// The options of a scheduler on `bind` that runs the stage jobs of the campaign `stored` holds:
// its name, model and integrator as stored, JobMessage, the default execution settings.
SchedulerOptions StoredCampaignOptions(const store::CampaignRow& stored, const std::string& bind);

}  // namespace vida::scheduler
