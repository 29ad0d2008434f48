// The surrogate checked against simulations it has not seen (stages.validation: {points, seed}):
// `points` maximin Latin-hypercube designs in the campaign's box, simulated under every campaign
// record through the same queue and workers as the campaign (jobs of stage
// "validation"), and for each output the out-of-sample Q^2 and RMSE and the share of points
// inside the model's 95 % prediction interval (table surrogate_validation; each point in
// surrogate_validation_points). A warning when Q^2 < 0.5 or the coverage < 80 %.
//
// The comparison is made where the model lives: a point's simulated value is the mean over its
// records of the transformed per-record values (as the surrogate stage fits them), the
// prediction the Kriging mean of that, and the interval mu +- 1.96 sqrt(s2 + the point mean's
// sampling variance). Q^2 and RMSE are also given back in the output's units (the median
// g^-1 of both; docs/surrogate.md).
#pragma once

#include <string>
#include <vector>

#include "config/campaign_config.h"
#include "store/store.h"

namespace vida::stages {

// The Q^2 and coverage below which the validation warns.
inline constexpr double kWarnQ2 = 0.5;
inline constexpr double kWarnCoverage = 0.8;

// Inserts the validation designs' jobs that are not stored yet; returns how many were new.
Expected<long> PlanValidation(store::Store& st, const config::StagesSpec& s);

// Compares the stored surrogate with the stored validation results; returns one line per
// output for the log, "WARNING: ..." first on a line that warns.
Expected<std::vector<std::string>> RunValidation(store::Store& st, const config::StagesSpec& s);

}  // namespace vida::stages
