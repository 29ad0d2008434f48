// The fragility stage (paper Eqs. 20-23; docs/fragility.md): the IDA curves smoothed, each
// record's capacity at each EDP threshold, lognormal fits (Baker 2015 for the MLE with censored
// records, or the moments) -> fragility, the surface P[EDP >= threshold | Sa] per design ->
// fragility_surface, its volume with bootstrap intervals and the design of the smallest ->
// design_choice. Re-runnable alone (`vida fragility`).
#pragma once

#include "config/campaign_config.h"
#include "store/store.h"

namespace vida::stages {

// REQUIRES: the IDA designs and their runs stored (else an error says so). Prints the chosen
// thresholds and each design's volume to stderr.
Status RunFragility(store::Store& st, const config::StagesSpec& s);

}  // namespace vida::stages
