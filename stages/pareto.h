// The Pareto stage from the surrogate (PHYSICS.md par. 8, the paper's Figs. 9-12): the
// back-transformed predictions on a grid over the campaign's box -> pareto_grid, and the global
// and per-Sa fronts of O1 (to maximise) against O2 (to minimise) -> pareto_front. Re-runnable
// alone (`vida pareto`).
#pragma once

#include "config/campaign_config.h"
#include "store/store.h"

namespace vida::stages {

// REQUIRES: the surrogate stage's models stored (else an error says so).
Status RunPareto(store::Store& st, const config::StagesSpec& s);

}  // namespace vida::stages
