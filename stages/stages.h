// The analysis stages after a campaign (PHYSICS.md par. 7-8, the paper's Figs. 9-15). Each
// reads the campaign database and rewrites its own tables, so any stage can be re-run alone
// without repeating simulations:
//   surrogate  (stochastic) Kriging of the record means of the transformed O1 and O2 over
//              (gap, COR, Sa) -> surrogate_models (docs/surrogate.md)
//   pareto     back-transformed predictions on a grid, global and per-Sa fronts -> pareto_grid,
//              pareto_front
//   ida        designs from the front (or given) x IDA records x Sa levels -> jobs (stage ida)
//   fragility  capacities, lognormal fits, surfaces, volumes -> fragility, fragility_surface,
//              design_choice
#pragma once

#include <string>

#include "config/campaign_config.h"
#include "engine/surrogate/transform.h"
#include "store/store.h"

namespace vida::scheduler {

// A stage's per-record results grouped by design point (in design-point order): each point's
// (gap, COR, Sa) and each record's O1 and O2 (n_imp).
struct StagePoints {
  Mat x;
  std::vector<std::vector<double>> o1, o2;
};
Expected<StagePoints> StagePointValues(store::Store& st, const std::string& stage);

Expected<bool> RunSurrogate(store::Store& st, const config::StagesSpec& s);
// The stored model of `output` (o1 | o2), rebuilt: Predict() answers in the output's units.
Expected<surrogate::TransformedModel> LoadSurrogate(store::Store& st, const std::string& output);
Expected<bool> RunPareto(store::Store& st, const config::StagesSpec& s);
// Inserts the IDA jobs (those not stored yet); returns how many were new.
Expected<long> PlanIda(store::Store& st, const config::StagesSpec& s);
Expected<bool> RunFragility(store::Store& st, const config::StagesSpec& s);

}  // namespace vida::scheduler
