// Reading the NTC hazard grid file (Allegato B layout): a '%' comment line naming the return
// periods "TR=30 ... TR=2475", then rows "lon lat" + (ag [g/10], F0, Tc* [s]) per return period.
#pragma once

#include <string>

#include "engine/common/expected.h"
#include "engine/motion/hazard.h"

namespace vida::config {

Expected<motion::HazardGrid> ReadHazardGrid(const std::string& path);

}  // namespace vida::config
