// The model and integrator options as JSON, as WELCOME carries them and the campaign table
// stores them. Round-trips exactly (doubles are written with 17 significant digits).
#pragma once

#include <nlohmann/json.hpp>

#include "engine/common/expected.h"
#include "engine/dynamics/simulation.h"
#include "engine/model/model_spec.h"

namespace vida::proto {

nlohmann::json ModelToJson(const model::ModelSpec& m);
Expected<model::ModelSpec> ModelFromJson(const nlohmann::json& j);

// The integrator part of the simulation options (everything but gap and COR).
nlohmann::json IntegratorToJson(const dynamics::SimulationOptions& o);
Expected<dynamics::SimulationOptions> IntegratorFromJson(const nlohmann::json& j);

}  // namespace vida::proto
