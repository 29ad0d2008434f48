// The outputs of one simulation, listed once: the engine's result (SimulationResult), the wire
// message (proto::Result), the database row and its SQL columns (store::ResultRow, the results
// table) and the results table of docs/schema.md are all made from VIDA_RESULT_OUTPUTS.
//
// Adding an output is one entry in VIDA_RESULT_OUTPUTS: the integrators then fill it, the
// worker sends it, the scheduler checks its range and stores it, and docs/schema.md shows it
// once regenerated (`cmake --build build --target schema_doc`; a test fails until then).
#pragma once

#include <tuple>

namespace vida::dynamics {

// Bounds of the physical ranges (PHYSICS.md sections 4-5). A value a peer reports outside its
// range is a corrupt or forged number, never stored.
//
// No pipe on a rack takes a terajoule (a kiloton of TNT is 4.2e12 J).
inline constexpr double kMaxEnergyJ = 1e12;
// How far below zero, relative to e_tot, a valid input energy may end: the exact integrator
// closes the balance to ~1e-6 (PHYSICS.md section 5); 1e-3 leaves room for the Newmark reference.
inline constexpr double kEnergyRoundOff = 1e-3;
// Every impact or contact costs the solver well over 100 ns, and a job stops at its time limit
// (job_timeout_s <= 86400 s): 1e12 events would take more than a day of one core, and the sum
// of a campaign's counts stays far from overflow.
inline constexpr long kMaxCount = 1'000'000'000'000;
// A bumper node 1 km from rest is not a pipe on a rack (gaps are centimetres).
inline constexpr double kMaxDispM = 1e3;
// energy_balance_residual is relative to e_in: the exact integrator closes it to ~1e-6 and a
// diverging Newmark run to O(1); beyond 1e3 the balance means nothing.
inline constexpr double kMaxBalanceResidual = 1e3;
// The longest record and the longest free-decay tail a configuration accepts (s).
inline constexpr double kMaxDurationS = 3600.0;
// A pipe node does not strike its bumper at the speed of sound in air.
inline constexpr double kMaxSpeedMs = 340.0;
// A terajoule at 340 m/s is ~6e9 N s; 1e12 N s leaves room for a campaign's sums.
inline constexpr double kMaxImpulseNs = 1e12;
// 1e13 Pa is fifty times the Young's modulus of steel: a strain no linear model means.
inline constexpr double kMaxStressPa = 1e13;
// A rack spring force of 1e12 N (a hundred million tonnes) is not a pipe rack's.
inline constexpr double kMaxForceN = 1e12;

// The physical range of an output.
enum class Range {
  kCount,         // 0 .. kMaxCount
  kInputEnergy,   // |e| <= kMaxEnergyJ; below zero by at most kEnergyRoundOff of e_tot: a result
                  // is taken after the free decay, when E_in = E_dam + E_imp + E_kin + E_strain
  kEnergy,        // 0 .. kMaxEnergyJ: dissipated, non-negative by definition
  kFraction,      // 0 .. 1
  kDisplacement,  // 0 .. kMaxDispM: an extreme of |x|
  kResidual,      // -kMaxBalanceResidual .. kMaxBalanceResidual
  kDuration,      // 0 .. kMaxDurationS
  kHeldTime,      // 0 .. 2 kMaxDurationS (the record and its free decay); a harmonic job's spans
                  // its forcing periods and has no upper bound
  kSpeed,         // 0 .. kMaxSpeedMs
  kImpulse,       // 0 .. kMaxImpulseNs
  kStress,        // 0 .. kMaxStressPa
  kForce,         // 0 .. kMaxForceN
};

// clang-format off
// One entry per output: X(C++ type, name, SQL column, unit, range, since, doc).
//   type    long for a count, double for a real
//   name    the member of Outputs, and the key of the wire message (JSON)
//   column  the column of the results table (SI unit as its suffix)
//   unit    as docs/schema.md shows it; "" for a pure number
//   since   the database schema version that added it: a database made before holds NULL
//           there for its older rows (store/: the migration adds the column)
//   doc     one line for docs/schema.md (markdown)
// The order is the column order of the results table: new outputs go at the end.
#define VIDA_RESULT_OUTPUTS(X)                                                                     \
  X(long, n_imp, "n_imp", "", kCount, 1,                                                           \
    "rebounds approaching at ≥ count_speed, all bumpers (O2, Eq. 18; the fragility EDP)")          \
  X(long, n_contacts, "n_contacts", "", kCount, 1,                                                 \
    "sustained-contact phases (incoming speed < v_min), all bumpers")                              \
  X(double, e_in, "e_in_j", "J", kInputEnergy, 1,                                                  \
    "input energy −∫ẋᵀMr·üg dt")                                                                   \
  X(double, e_dam, "e_dam_j", "J", kEnergy, 1,                                                     \
    "viscous dissipation ∫ẋᵀCẋ dt (Eq. 14)")                                                       \
  X(double, e_imp, "e_imp_j", "J", kEnergy, 1,                                                     \
    "dissipated by impacts (Eq. 15, positive)")                                                    \
  X(double, e_tot, "e_tot_j", "J", kEnergy, 1,                                                     \
    "e_dam + e_imp (Eq. 16)")                                                                      \
  X(double, o1, "o1", "", kFraction, 1,                                                            \
    "e_imp / e_tot (Eq. 17)")                                                                      \
  X(double, max_abs_disp, "max_abs_disp_m", "m", kDisplacement, 1,                                 \
    "largest |displacement| over the bumper nodes")                                                \
  X(double, energy_balance_residual, "energy_balance_residual", "", kResidual, 1,                  \
    "(e_in − e_dam − e_imp − e_kin − e_strain) / e_in at the end")                                 \
  X(double, contact_time, "contact_time_s", "s", kHeldTime, 1,                                     \
    "time held on the bumpers, summed over them")                                                  \
  X(double, decay_time, "decay_time_s", "s", kDuration, 1,                                         \
    "free vibration simulated after the record")                                                   \
  X(long, n_imp_all, "n_imp_all", "", kCount, 2,                                                   \
    "every rebound (incoming speed ≥ v_min), all bumpers: a diagnostic that grows as v_min falls") \
  X(long, n_episodes, "n_episodes", "", kCount, 2,                                                 \
    "impact episodes: a counted rebound after the node was off its bumper > episode_gap")          \
  X(double, max_impact_speed, "max_impact_speed_ms", "m/s", kSpeed, 2,                             \
    "largest approach speed of a rebound or contact entry")                                        \
  X(double, impulse_sum, "impulse_sum_ns", "N·s", kImpulse, 2,                                     \
    "Σ|J| over the rebounds and contact entries, J = (M Δẋ) at the node")                      \
  X(double, max_bending_stress, "max_bending_stress_pa", "Pa", kStress, 2,                         \
    "largest outer-fibre bending stress |M|c/I over the element ends, sampled")                \
  X(double, max_support_force, "max_support_force_n", "N", kForce, 2,                              \
    "largest |force| in a translational support spring, sampled")                            \
  X(long, n_energy_gain, "n_energy_gain", "", kCount, 2,                                           \
    "velocity jumps that added kinetic energy (the impact law's, never mass_impulse's)")           \
  X(double, e_gain, "e_gain_j", "J", kEnergy, 2,                                                   \
    "kinetic energy those jumps added")                                                            \
  X(long, n_contact_steps, "n_contact_steps", "", kCount, 5,                                       \
    "steps of count_dt in which a node touched its bumper, all bumpers: a fixed-step code's flip " \
    "count (docs/demands.md), not a count of impacts")
// clang-format on

// What every simulation reports, whatever the integrator (SimulationResult adds the run's
// bookkeeping). Plain data; zero until the integrator fills it.
struct Outputs {
#define VIDA_OUTPUT_MEMBER(type, name, column, unit, range, since, doc) type name = 0;
  VIDA_RESULT_OUTPUTS(VIDA_OUTPUT_MEMBER)
#undef VIDA_OUTPUT_MEMBER
};

// One output's description. T is long or double.
template <typename T>
struct OutputField {
  using Type = T;
  T Outputs::*member;
  const char* name;
  const char* column;
  const char* unit;
  Range range;
  int since;  // schema version
  const char* doc;
};

// Every output's description, in table order.
#define VIDA_OUTPUT_FIELD(type, name, column, unit, range, since, doc) \
  std::tuple{OutputField<type>{&Outputs::name, #name, column, unit, Range::range, since, doc}},
inline constexpr auto kOutputFields =
    std::tuple_cat(VIDA_RESULT_OUTPUTS(VIDA_OUTPUT_FIELD) std::tuple<>{});
#undef VIDA_OUTPUT_FIELD

inline constexpr int kOutputCount = static_cast<int>(std::tuple_size_v<decltype(kOutputFields)>);

// Calls f(field) for each output's OutputField<T>, in table order: the loops that map the
// outputs to JSON, SQL and docs are generic lambdas over it.
template <typename F>
constexpr void ForEachOutput(F&& f) {
  std::apply([&](const auto&... field) { (f(field), ...); }, kOutputFields);
}

}  // namespace vida::dynamics
