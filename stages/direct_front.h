// The Pareto fronts from simulations (stages.pareto.source: simulations | both): a grid of
// designs over the campaign's box (direct_grid points along gap, COR and Sa) simulated under
// every campaign record through the same queue and workers as the campaign (jobs of stage
// "direct"), the non-dominated sets of their record means globally and per Sa level (table
// direct_front), and with the surrogate the check of its fronts on the same grid (front_check:
// the hypervolume of the designs each front picks, scored by their simulated means, and the
// simulated-front designs the surrogate's front misses). docs/fronts.md.
#pragma once

#include <string>

#include "config/campaign_config.h"
#include "store/store.h"

namespace vida::stages {

// True when the stages ask for the simulated fronts.
inline bool WantsDirectFront(const config::StagesSpec& s) {
  return s.pareto && s.front_source != config::StagesSpec::FrontSource::kSurrogate;
}

// Inserts the grid's jobs that are not stored yet; returns how many were new.
Expected<long> PlanDirectFront(store::Store& st, const config::StagesSpec& s);

// The fronts of the stored grid means, and the check of the surrogate's fronts when the
// surrogate stage has a model; returns one line per front for the log.
Expected<std::vector<std::string>> RunDirectFront(store::Store& st, const config::StagesSpec& s);

}  // namespace vida::stages
