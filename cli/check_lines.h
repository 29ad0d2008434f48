// What `vida check` prints below its "is valid" line: the jobs of each stage that makes some
// and the jobs in all (config/job_estimate.h), and what the records hold against the limits a
// run would meet (scheduler/campaign.h).
#pragma once

#include <string>
#include <vector>

#include "scheduler/campaign.h"

namespace vida::cli {

std::vector<std::string> CheckLines(const scheduler::PreparedCampaign& c);

}  // namespace vida::cli
