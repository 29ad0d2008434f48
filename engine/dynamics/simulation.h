// What one simulation of a span with its bumpers takes and returns, whatever the integrator.
#pragma once

#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "engine/common/clock.h"
#include "engine/common/eigen.h"
#include "engine/dynamics/impact_law.h"
#include "engine/dynamics/result_schema.h"
#include "engine/motion/record.h"

namespace vida::model {
class Structure;
}

namespace vida::dynamics {

enum class IntegratorKind { kExact, kNewmark };
// The kind's name in configs, on the wire and on the command line ("exact"); the registry
// (integrator_registry.h) holds the names and maps them back.
const char* Name(IntegratorKind k);

struct SimulationOptions {
  // The design point: clearance to both sides of each bumper (> 0, m) and coefficient of
  // restitution ([0, 1]), for every bumper that does not fix its own (model::BumperSpec).
  double gap = 0.064;
  double cor = 0.5;
  IntegratorKind integrator = IntegratorKind::kExact;
  // How an impact changes the velocities; one of the registry's laws (MakeImpactLaw), which
  // live for the whole program. Never null.
  const ImpactLaw* impact_law = &DefaultImpactLaw();
  double newmark_dt = 1.0e-5;         // s, fixed step of the Newmark baseline
  bool free_decay = true;             // run free vibration after the record until rest
  double rest_fraction = 1.0e-6;      // rest = mechanical energy below this fraction of E_in
  double max_free_decay = 120.0;      // s, cap on the free-decay tail
  long max_events_per_step = 200000;  // guard against an event cascade
  bool keep_events = false;           // fill SimulationResult::events
  // Cooperative time limit: a run still going when clock->Monotonic() reaches this (s) stops,
  // not ok, with SimulationResult::timed_out. Infinity is none.
  double deadline = std::numeric_limits<double>::infinity();
  // Where the deadline and SimulationResult::cpu_seconds are read. Never null; it outlives the
  // run, and it is thread-safe when runs share it (SystemClock is).
  const Clock* clock = &SystemClock::Default();
};

// Integrators look at the deadline once every this many steps, so the clock read stays off
// the per-step path (a step costs ~100 ns; a clock read ~20 ns).
inline constexpr long kDeadlineStride = 256;

// True when `o` has a deadline and it has passed.
inline bool PastDeadline(const SimulationOptions& o) {
  return o.deadline != std::numeric_limits<double>::infinity() &&
         o.clock->Monotonic() >= o.deadline;
}

// One discrete event at a bumper node (kept when SimulationOptions::keep_events).
struct ImpactEvent {
  enum class Kind { kImpact, kContact, kSeparation };
  Kind kind = Kind::kImpact;
  double t = 0;         // s
  int side = 0;         // +1 upper side of the bumper, -1 lower
  double v_before = 0;  // m/s, node velocity just before
  double v_after = 0;   // m/s, just after
  int node = 0;         // the bumper's node (1-based, model::BumperSpec::node)
  // J, kinetic-energy change T+ - T- of the velocity jump (impacts and contact entries; 0 for
  // a separation). Positive: the impact law added energy (nodal_velocity can).
  double energy_change = 0;
};

// What one bumper saw in a run (engine only; the wire result carries the totals).
struct BumperTally {
  int node = 0;              // 1-based
  long n_imp = 0;            // rebounds approaching at >= count_speed
  long n_imp_all = 0;        // every rebound (approaching at >= v_min)
  long n_episodes = 0;       // impact episodes (demands.h)
  long n_contacts = 0;       // sustained-contact phases entered
  long n_contact_steps = 0;  // steps of count_dt in which the node touched (demands.h)
  double contact_time = 0;   // s held on this bumper
  double e_imp = 0;          // J, dissipated by this bumper's impacts (positive)
  double max_abs_disp = 0;   // m, this node
};

// The bumpers of a model as the integrators hold them, in model::ModelSpec::bumpers order.
struct BumperSet {
  explicit BumperSet(const model::Structure& s);
  size_t size() const { return dof.size(); }
  // A run's gap and COR per bumper: the bumper's own where the model fixes one, else the
  // design's (SimulationOptions::gap and cor).
  std::vector<double> Gaps(const SimulationOptions& o) const;
  std::vector<double> Cors(const SimulationOptions& o) const;
  // One zero tally per bumper, named by its node (SimulationResult::bumpers).
  std::vector<BumperTally> Tallies() const;

  std::vector<Index> dof;                       // its DOF in the span
  std::vector<int> node;                        // 1-based
  std::vector<double> v_min;                    // m/s
  std::vector<double> count_speed;              // m/s
  std::vector<double> episode_gap;              // s, its own or T1 / 4
  std::vector<double> count_dt;                 // s, the step of n_contact_steps
  std::vector<std::optional<double>> gap, cor;  // its own, if the model fixes it
};

// One row of the time history (every record step and the free-decay steps).
struct HistorySample {
  double t = 0;              // s
  double disp = 0, vel = 0;  // the first bumper's node, m and m/s
  double e_in = 0, e_dam = 0, e_imp = 0, e_kin = 0, e_strain = 0;  // J
  bool in_contact = false;  // the first bumper's node is held
};
using HistorySink = std::function<void(const HistorySample&)>;

// The outputs (result_schema.h: n_imp, e_in, o1, ...) and the run's bookkeeping, which stays in
// the engine (not on the wire, not stored).
struct SimulationResult : Outputs {
  bool ok = true;
  std::string message;             // why it failed, when !ok
  bool timed_out = false;          // stopped at SimulationOptions::deadline (then !ok)
  double e_kin = 0, e_strain = 0;  // J, at the end of the run
  double duration = 0;             // s, record length
  double cpu_seconds = 0;          // s, wall time of Run (the worker times a whole job: cpu_s)
  long steps = 0;
  std::vector<ImpactEvent> events;   // when SimulationOptions::keep_events
  std::vector<BumperTally> bumpers;  // per bumper, in model::ModelSpec::bumpers order
};

// An integrator runs one model on one record. Implementations hold only immutable data
// derived from the model, so one instance may run simulations on several threads at once.
class Integrator {
 public:
  virtual ~Integrator() = default;
  virtual IntegratorKind kind() const = 0;
  // `record.accel` is the ground acceleration already scaled (m/s^2).
  virtual SimulationResult Run(const motion::Record& record, const SimulationOptions& options,
                               const HistorySink& history = {}) const = 0;
};

// The integrator of `kind` for the structure, made by the registry (integrator_registry.h).
std::unique_ptr<Integrator> MakeIntegrator(const model::Structure& structure, IntegratorKind kind);

}  // namespace vida::dynamics
