// The surrogate stage (PHYSICS.md par. 7; docs/surrogate.md): (stochastic) Kriging of the record
// means of the transformed O1 and O2 over (gap, COR, Sa) -> surrogate_models, with each campaign
// point's leave-one-out check -> surrogate_loo. It reads the campaign database and rewrites its
// own tables, so it can be re-run alone (`vida surrogate`) without repeating simulations.
#pragma once

#include <string>

#include "config/campaign_config.h"
#include "engine/surrogate/transform.h"
#include "store/store.h"

namespace vida::stages {

Status RunSurrogate(store::Store& st, const config::StagesSpec& s);
// The stored model of `output` (o1 | o2), rebuilt: Predict() answers in the output's units.
Expected<surrogate::TransformedModel> LoadSurrogate(store::Store& st, const std::string& output);

}  // namespace vida::stages
