// Models and records shared by the engine tests.
#pragma once

#include "engine/model/model_spec.h"
#include "engine/motion/record.h"
#include "engine/waves/dispersion.h"

namespace vida::testing {

// The paper's span (PHYSICS.md par. 3): half a rack unit (k_v/2, m_pr/2) at each end.
model::ModelSpec PaperModel();
// The same span on springs only.
model::ModelSpec SpringsOnlyModel();
// Pinned-pinned by stiff springs, no masses: first frequency ~ 5.244 Hz.
model::ModelSpec PinnedModel(double stiffness = 1e13);
// The paper's periodic cell: the pipe span and the rack (k_v = 17.9 MN/m, m_pr = 22,880 kg).
waves::PipeCell PaperCell();
// A synthetic 5 %-spectrum-compatible record (NTC, Priolo parameters), fixed seed.
motion::Record SyntheticRecord(double duration = 20.0, unsigned seed = 7, double dt = 0.005);
// Path of ../shared, or "" when it is absent.
std::string SharedDir();

}  // namespace vida::testing
