// The per-record results of a stage's simulations, grouped by design point: what the surrogate
// (stage "campaign") and its validation (stage "validation") fit and check.
#pragma once

#include <string>
#include <vector>

#include "engine/common/eigen.h"
#include "engine/common/expected.h"
#include "store/store.h"

namespace vida::stages {

// A stage's per-record results grouped by design point (in design-point order): each point's
// (gap, COR, Sa) and each record's O1 and O2, the count `o2` names (config::kCountMeasures).
struct StagePoints {
  Mat x;
  std::vector<std::vector<double>> o1, o2;
};
// Fails when a result has no value for `o2` (a row of an engine before that count).
Expected<StagePoints> StagePointValues(store::Store& st, const std::string& stage,
                                       const std::string& o2);

}  // namespace vida::stages
