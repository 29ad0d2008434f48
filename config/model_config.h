// The `model:` section of a vida YAML file -> model::ModelSpec.
#pragma once

#include <string>

#include "engine/common/expected.h"
#include "engine/model/model_spec.h"

namespace YAML {
class Node;
}

namespace vida::config {

class MapReader;

// Reads `model:` from the YAML file at `path`. Errors name the file, line and key path.
Expected<model::ModelSpec> LoadModelConfig(const std::string& path);

// Parses a `model:` mapping (used by campaign configs too). Throws ConfigError.
model::ModelSpec ParseModel(const MapReader& model);

}  // namespace vida::config
