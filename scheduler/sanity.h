// Engineering sanity of a stored campaign: values that the run accepted but that an engineer
// must not take at face value, each stated with the number and its limit (stages.checks).
#pragma once

#include <string>
#include <vector>

#include "config/campaign_config.h"
#include "engine/common/expected.h"
#include "store/store.h"

namespace vida::scheduler {

// One line per stage and check: bending stresses above the steel's yield (the pipe is
// linear-elastic) and records scaled beyond stages.checks.max_scale. Empty when none.
Expected<std::vector<std::string>> SanityWarnings(store::Store& st, const config::StagesSpec& s);

}  // namespace vida::scheduler
