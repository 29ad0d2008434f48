// The IDA stage (Vamvatsikos & Cornell 2002; the paper's Figs. 13-14): designs from the front
// (or given) x IDA records x Sa levels -> jobs of stage "ida", run through the same queue and
// workers as the campaign, a fixed grid at once or hunt-and-fill one run per record per round.
#pragma once

#include <string>

#include "config/campaign_config.h"
#include "store/store.h"

namespace vida::stages {

// Inserts the IDA jobs (those not stored yet); returns how many were new. With hunt-and-fill,
// one more run per record whose runs are all stored (0: every record's hunt has ended).
Expected<long> PlanIda(store::Store& st, const config::StagesSpec& s);

// The error for an EDP that some stored IDA runs do not record (a database of vida-engine 0.1).
Error EdpNotRecorded(const std::string& edp);

}  // namespace vida::stages
