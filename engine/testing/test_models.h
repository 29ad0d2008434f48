// Models and records shared by the engine tests.
#pragma once

#include <optional>

#include "engine/common/eigen.h"
#include "engine/model/model_spec.h"
#include "engine/motion/record.h"
#include "engine/waves/dispersion.h"

namespace vida::testing {

// The paper's span (PHYSICS.md par. 3): half a rack unit (k_v/2, m_pr/2) at each end.
model::ModelSpec PaperModel();

// A bumper at `node` with v_min, its own gap and COR when given, and count_speed the default or
// v_min when that is larger (count_speed >= v_min).
model::BumperSpec Bumper(int node, double v_min = 1e-4, std::optional<double> gap = {},
                         std::optional<double> cor = {});
// The same span on springs only.
model::ModelSpec SpringsOnlyModel();
// Pinned-pinned by stiff springs, no masses: first frequency ~ 5.244 Hz.
model::ModelSpec PinnedModel(double stiffness = 1e13);
// The paper's periodic cell: the pipe span and the rack (k_v = 17.9 MN/m, m_pr = 22,880 kg).
waves::PipeCell PaperCell();
// A synthetic 5 %-spectrum-compatible record (NTC, Priolo parameters), fixed seed.
motion::Record SyntheticRecord(double duration = 20.0, unsigned seed = 7, double dt = 0.005);
// One impact and nothing else counted, for exact impact-count and restitution tests: the
// paper's span with bumper v_min = 5 cm/s under a rectangular 5 m/s^2 ground pulse of 0.1 s
// (then 0.9 s of rest), whose response without bumpers peaks at 0.05156 m at t = 0.459 s. The
// bumper at 0.051 m is hit once at ~0.21 m/s; the span's inertia brings the node back at
// < 5 cm/s (a held contact, not an impact) and its later swings stay inside the gap.
struct SingleImpactCase {
  model::ModelSpec spec;
  motion::Record record;
  double gap = 0;  // m
};
SingleImpactCase SingleImpact();
// The paper's 15-point face-centred CCD (Table 1 bounds) as rows of (gap m, COR, Sa g), and a
// smooth made-up response over it, for the surrogate tests.
Mat PaperCcdInputs();
double SmoothResponse(const Vec& x);
// Path of ../shared, or "" when it is absent.
std::string SharedDir();

}  // namespace vida::testing
