// Plain option structs describing one pipe span with its supports, damping and bumper.
// SI units throughout. Node numbers are 1-based, as users write them.
#pragma once

#include <optional>
#include <string>
#include <vector>

namespace vida::model {

// Pipe cross-section and material. Area and inertia default to the values of a circular
// hollow section of the given diameters; an explicit positive value overrides them.
struct PipeSpec {
  double outer_diameter = 0.0;         // m
  double inner_diameter = 0.0;         // m
  double area = 0.0;                   // m^2; 0 = from the diameters
  double inertia = 0.0;                // m^4, second moment of area; 0 = from the diameters
  double youngs_modulus = 0.0;         // Pa
  double density = 0.0;                // kg/m^3
  double added_mass_per_length = 0.0;  // kg/m: contents, insulation (mass only, no stiffness)
  double span = 0.0;                   // m
  int elements = 8;                    // Euler-Bernoulli elements along the span
};

// A support: springs to ground at a node, with an optional lumped mass that moves with it.
struct SupportSpec {
  int node = 1;
  double stiffness = 0.0;             // N/m, vertical spring to ground
  double rotational_stiffness = 0.0;  // N m/rad, rotational spring to ground
  double mass = 0.0;                  // kg, lumped on the node's translation (0 = springs only)
  bool fix_translation = false;       // rigid constraint instead of a spring
  bool fix_rotation = false;
};

// Rayleigh damping C = alpha M + beta K, matched to `ratio` at two modes or two frequencies,
// or given directly as coefficients.
struct DampingSpec {
  enum class Kind { kModes, kFrequencies, kCoefficients };
  Kind kind = Kind::kModes;
  double ratio = 0.02;          // modal damping ratio at the two matching points
  int mode_a = 1, mode_b = 3;   // 1-based mode numbers (kModes)
  double frequency_a_hz = 0.0;  // (kFrequencies)
  double frequency_b_hz = 0.0;
  double alpha = 0.0;  // 1/s (kCoefficients)
  double beta = 0.0;   // s (kCoefficients)
};

// BumperSpec::count_dt: its default (the paper's ~1e-5 s step) and its range. The floor keeps
// a count over the longest run (2 kMaxDurationS held on each of kMaxBumpers) within kMaxCount.
inline constexpr double kDefaultCountDt = 1.0e-5;
inline constexpr double kMinCountDt = 1.0e-7;
inline constexpr double kMaxCountDt = 1.0;

// A two-sided rigid bumper acting on one node's translation. The gap and COR of a design
// (SimulationOptions::gap/cor, the campaign's gap x COR grid) apply to every bumper that does
// not fix its own here.
struct BumperSpec {
  int node = 5;
  double v_min = 1.0e-4;      // m/s: below this incoming speed the node stays in contact
  std::optional<double> gap;  // m, clearance to each side; empty = the design's gap
  std::optional<double> cor;  // coefficient of restitution; empty = the design's COR
  // m/s: the rebounds n_imp counts approach at least this fast (the others are the tail of a
  // chatter sequence, whose count depends on v_min; n_imp_all counts them). >= v_min; keep
  // v_min <= count_speed / 10 so that v_min does not move n_imp.
  double count_speed = 1.0e-3;
  // s: a new impact episode starts when the node has been off the bumper for longer than
  // this; empty = a quarter of the first period (Structure::t1() / 4).
  std::optional<double> episode_gap;
  // s: the fixed step of the count n_contact_steps (demands.h): the steps of this length in
  // which the node touches its bumper, as a fixed-step code that reverses the velocity at every
  // step where the node is at or beyond its gap would count them. kMinCountDt .. kMaxCountDt.
  double count_dt = kDefaultCountDt;
};

// The exact integrator precomputes the modes of the span for every subset of held bumper
// nodes (2^n sets), which bounds the number of bumpers.
inline constexpr int kMaxBumpers = 6;

struct ModelSpec {
  PipeSpec pipe;
  std::vector<SupportSpec> supports;
  DampingSpec damping;
  // The bumpers, in the order results list them (engine/chaos follows the first). Distinct
  // nodes, 1..kMaxBumpers of them.
  std::vector<BumperSpec> bumpers{BumperSpec{}};
};

}  // namespace vida::model
