// One simulation as a user asks for it: a model, a record, a design point (gap, COR) and an
// intensity, either a target Sa(T1) or a plain scale factor.
#pragma once

#include <optional>

#include "engine/common/expected.h"
#include "engine/dynamics/simulation.h"

namespace vida::model {
class Structure;
}

namespace vida::dynamics {

struct Intensity {
  std::optional<double> sa_g;    // target 5 %-damped Sa at `period` (default T1), g
  double scale = 1.0;            // used when sa_g is empty
  std::optional<double> period;  // s; default: the model's T1
};

struct SimulationReport {
  double t1 = 0;           // s, the model's first period
  double period = 0;       // s, where the intensity is measured
  double sa_record_g = 0;  // Sa(period) of the unscaled record, g
  double sa_target_g = 0;  // Sa(period) after scaling, g
  double scale_factor = 1;
  SimulationResult result;
};

// Checks the options (gap > 0, COR in [0, 1], newmark dt > 0, ...). Messages name the option.
Status Validate(const SimulationOptions& options);

// Scales `record` to the intensity and runs it. Fails (as a value) on invalid options or a
// record with no spectral content at the period.
Expected<SimulationReport> Simulate(const model::Structure& structure, const motion::Record& record,
                                    const Intensity& intensity, const SimulationOptions& options,
                                    const HistorySink& history = {});

}  // namespace vida::dynamics
