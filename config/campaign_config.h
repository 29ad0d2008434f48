// A campaign YAML file -> CampaignSpec: model, records, intensity, design, integrator,
// execution. Every fault names the file, line and key path; nothing is run or stored
// before the whole file (records included) is valid.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "config/hazard_config.h"
#include "config/record_io.h"
#include "engine/analysis/ida.h"
#include "engine/chaos/chaos.h"
#include "engine/common/expected.h"
#include "engine/design/design.h"
#include "engine/dynamics/simulation.h"
#include "engine/model/model_spec.h"
#include "engine/motion/intensity.h"
#include "engine/motion/target_spectrum.h"

namespace vida::config {

struct RecordFile {
  std::string path;  // resolved (relative paths are taken from the config's folder)
  RecordFormat format;
};

struct SyntheticRecords {
  int count = 4;
  std::uint64_t seed = 1;
  double duration = 30.0;                                           // s
  double dt = 0.005;                                                // s
  motion::NtcParameters target{0.551, 2.339, 0.547, 'A', 1, 0.05};  // Priolo Gargallo, 2475 yr
};

struct RecordsSpec {
  std::vector<RecordFile> files;
  std::optional<SyntheticRecords> synthetic;
  std::optional<motion::NtcParameters> target;  // what real records were selected for
  // Every record's name as the campaign stores it (files in order, then the synthetic ones).
  std::vector<std::string> names;
};

// The intensity measure (IM) the campaign's levels are in (docs/intensity.md): the design's sa
// factor, the IDA's levels and the fragility's axis, in MeasureUnit (g, or m/s for pgv). Each
// record is scaled so that its IM equals the level.
struct IntensitySpec {
  motion::Measure measure = motion::Measure::kSaT1;
  std::optional<double> period;  // s: sa (required) or sa_t1 (replaces T1); empty = T1
  // sa_avg: `count` periods log-spaced from `from` to `to` (s); each left out is 0.2 T1 / 3 T1.
  std::optional<double> from, to;
  int count = 10;
};

// Harmonic sweeps for bifurcation diagrams (PHYSICS.md par. 10): one job per excitation.
struct BifurcationSpec {
  double gap = 0.02, cor = 0.6;  // the bumper design of every run
  bool sweep_frequency = true;   // sweep the frequency (else the amplitude)
  double from = 3.5, to = 5.5;   // the swept range (Hz or m/s^2)
  int points = 200;
  double amplitude = 1.0;  // m/s^2, when the frequency is swept
  double frequency = 4.0;  // Hz, when the amplitude is swept
  int samples_per_period = 256;
  chaos::PoincareOptions periods;  // transient and kept forcing periods
  // The excitation of point i (evenly spaced from `from` to `to`).
  chaos::Harmonic Point(int i) const;
};

struct DesignSpec {
  enum class Kind { kCcd, kGrid, kBenchmark, kBifurcation };
  Kind kind = Kind::kCcd;
  design::CcdVariant variant = design::CcdVariant::kFaceCentred;
  double alpha = 0;  // 0: 1 for face-centred, rotatable otherwise
  int center_points = 1;
  design::Bounds gap{0.040, 0.080}, cor{0.01, 0.99}, sa{0.6, 3.4};  // Table 1
  std::vector<double> gap_values, cor_values, sa_values;            // grid
  long benchmark_jobs = 0;      // benchmark: jobs that do no simulation
  double benchmark_work_s = 0;  // benchmark: seconds each job sleeps
  BifurcationSpec bifurcation;  // bifurcation
};

// The integrator options a campaign sets; each default is SimulationOptions' own
// (engine/dynamics/simulation.h documents them), and so is what the YAML leaves out.
struct IntegratorSpec {
  dynamics::IntegratorKind kind = dynamics::SimulationOptions{}.integrator;
  const dynamics::ImpactLaw* impact_law = dynamics::SimulationOptions{}.impact_law;
  double newmark_dt = dynamics::SimulationOptions{}.newmark_dt;
  bool free_decay = dynamics::SimulationOptions{}.free_decay;
  double rest_fraction = dynamics::SimulationOptions{}.rest_fraction;
  double max_free_decay = dynamics::SimulationOptions{}.max_free_decay;
};

struct ExecutionSpec {
  double heartbeat_s = 1.0;    // interval of heartbeats both ways
  int liveness = 3;            // heartbeats missed before a peer is declared lost
  double lease_s = 3600.0;     // a job not renewed for this long is leased again
  int max_attempts = 3;        // attempts before a job is marked failed
  int batch_size = 256;        // results per database transaction (at most)
  double job_timeout_s = 600;  // a job still running after this long fails (not retried)
  // Results checked, not trusted (docs/reliability.md): this share of finished jobs is run again
  // on a worker of another name and the two results compared bit for bit (0: none).
  double verify_fraction = 0.01;
  // The generator that picks them; none: a fresh seed each run (a peer cannot predict which).
  std::optional<unsigned long long> verify_seed;
};

// The analysis stages after the campaign (PHYSICS.md par. 7-8). Each is optional.
struct StagesSpec {
  bool surrogate = false;
  std::string trend = "quadratic";  // constant | linear | quadratic
  std::string kernel = "gaussian";  // gaussian | exponential | matern32 | matern52
  bool nugget = false;
  int starts = 8;
  // docs/surrogate.md: the space the count output (O2, n_imp) and O1 are modelled in, and
  // whether each design point's mean carries its sampling variance (stochastic Kriging).
  std::string transform = "log1p";  // counts: none | log1p | log
  // The count that is O2 (one of kCountMeasures): the paper's Eq. 18 is n_imp's; n_contact_steps
  // is a fixed-step code's flip count (docs/demands.md).
  std::string o2 = "n_imp";
  std::string o1_transform = "none";  // O1: none | logit
  bool stochastic = true;
  // Adaptive refinement (stages/refinement.h): rounds of `refine_batch` new design points
  // where the surrogate is uncertain near the front, until its Q^2 reaches `refine_target_q2`
  // or `refine_budget` points were added.
  bool refine = false;
  int refine_budget = 60, refine_batch = 8;
  double refine_target_q2 = 0.8;
  // Out-of-sample check of the surrogate (stages/validation.h): `validation_points` maximin
  // Latin-hypercube designs in the campaign's box, simulated under every record.
  bool validation = false;
  int validation_points = 30;
  unsigned validation_seed = 1;
  bool pareto = false;
  int grid = 41;                  // points per factor of the prediction grid
  std::vector<double> sa_levels;  // per-Sa fronts; empty: 5 levels across the Sa range
  // Where the fronts come from: the surrogate's predictions, the record means of a grid of
  // designs simulated through the queue (the IDA then picks from that front), or both, the
  // surrogate's checked against the simulations (stages/direct_front.h).
  enum class FrontSource { kSurrogate, kSimulations, kBoth };
  FrontSource front_source = FrontSource::kSurrogate;
  std::vector<int> direct_grid = {11, 11, 6};  // points along gap, COR and Sa
  bool ida = false;
  int pick = 3;                                    // designs spread along the global front...
  std::vector<std::pair<double, double>> designs;  // ...or these (gap, COR)
  // Designs run beside those (gap, COR), those already among them left out: a variants
  // campaign (docs/variants.md) puts here the designs the other variants chose.
  std::vector<std::pair<double, double>> also_designs;
  std::vector<std::string> ida_records;  // record names; empty: all campaign records
  std::vector<double> ida_sa;            // Sa levels, g (a fixed grid)...
  bool hunt_fill = false;  // ...or hunt-and-fill per record (Vamvatsikos & Cornell 2002)
  analysis::HuntFill hunt;
  bool fragility = false;
  std::string edp = "n_imp";       // one of kFragilityEdps
  int window = 3;                  // moving average
  std::vector<double> thresholds;  // EDP thresholds; empty: chosen from the IDA (docs/fragility.md)
  int threshold_levels = 10;       // levels: how many, when chosen from the IDA
  std::string method = "mle";      // mle (censored records) | moments (Eqs. 21-22)
  int bootstrap = 200;             // resamples of the records for the intervals; 0: none
  int bootstrap_seed = 1;          // seed
  // What ranks the designs: risk (the annual rate of exceeding the thresholds at the site:
  // needs `hazard:`) or volume (Eq. 23); empty: risk with a hazard, volume without.
  std::string choose_by;
  // A design is chosen only when its fitted cells cover at least this share of its surface and
  // its interval overlaps no other design's (docs/fragility.md); else the decision is none.
  double min_coverage = 0.5;
  // The intensities the volume (Eq. 23) integrates over; none: the IDA's levels. Volumes over
  // different ranges differ by their range: a paper's volume is comparable only over its own.
  std::optional<std::pair<double, double>> sa_range;
  // Sanity limits (stages.checks; scheduler/sanity.h): what `vida status`, the end of a run and
  // the report warn about, with the number and its limit. The pipe is linear-elastic: a bending
  // stress above the steel's yield is beyond what the model can say (235 MPa: S235, EN 10025-2,
  // the lowest common grade; give the pipe's own). A record scaled beyond max_scale is far
  // from the earthquake it was recorded in (10: a bound common in record selection).
  double yield_stress_pa = 235e6;
  double max_scale = 10;
};

// The demand measures fragility.edp may name (the columns of the ida_curves view).
inline constexpr const char* kFragilityEdps[] = {"n_imp",
                                                 "max_abs_disp",
                                                 "o1",
                                                 "n_episodes",
                                                 "max_impact_speed",
                                                 "impulse_sum",
                                                 "max_bending_stress",
                                                 "max_support_force",
                                                 "n_contact_steps",
                                                 "n_imp_all"};

// The counts stages.surrogate.o2 may name (columns of results_view and means of design_means).
inline constexpr const char* kCountMeasures[] = {"n_imp", "n_imp_all", "n_episodes",
                                                 "n_contact_steps"};

struct VariantSpec;

// Every key the YAML leaves out takes the default member initialiser of its struct above (or of
// the engine's options struct it mirrors): each default is written once, there.
struct CampaignSpec {
  std::string name;
  std::string path;         // the YAML file
  std::string config_text;  // its exact text, stored with the campaign
  model::ModelSpec model;
  RecordsSpec records;
  IntensitySpec intensity;
  DesignSpec design;
  IntegratorSpec integrator;
  ExecutionSpec execution;
  StagesSpec stages;
  // The site's hazard (config/hazard_config.h): the fragility stage's risk; none without it.
  std::optional<HazardSpec> hazard;
  // Unit sanity (config/unit_sanity.h): values in range but most likely a unit mistake, each
  // "FILE: key.path: what and the likely mistake". Warnings, not errors: the run goes on.
  std::vector<std::string> warnings;
  // `variants:` (docs/variants.md): the campaigns to run instead of this one, each this one with
  // its overrides; empty for a campaign of one model.
  std::vector<VariantSpec> variants;
};

// One entry of `variants:`: the base config with the entry's model, integrator and stages
// deep-merged into it (maps key by key, a null removing a key, anything else replacing), parsed
// and checked as a campaign of its own. Its config_text is the merged YAML (what its database
// stores), its name the base's and the variant's ("paper.mass-only").
struct VariantSpec {
  std::string name;
  std::string overrides;  // the entry without its name, as flow YAML ("{model: {...}}")
  CampaignSpec spec;
};

struct CampaignOverrides {
  std::optional<std::string> records_root;  // replaces records.root (folder of the files)
};

// The variant's campaign with `also` added to its stages.ida.also (its config text too), for
// the second round of a variants campaign: every variant's IDA runs the designs the others chose.
Expected<CampaignSpec> WithAlsoDesigns(const VariantSpec& v,
                                       const std::vector<std::pair<double, double>>& also,
                                       const CampaignOverrides& overrides = {});

Expected<CampaignSpec> LoadCampaign(const std::string& path,
                                    const CampaignOverrides& overrides = {});
// The same for the file's text already in memory (`path` names it and anchors relative paths).
Expected<CampaignSpec> ParseCampaign(const std::string& text, const std::string& path,
                                     const CampaignOverrides& overrides = {});

// The `stages:` section of a campaign's stored config text (standalone stage commands).
Expected<StagesSpec> StagesFromText(const std::string& text, const std::string& where);
// The target spectrum of a stored config text: records.target, else records.synthetic.target
// (its default when the synthetic section names none), none without either. The record files
// are not read (the report of a database whose records moved still draws the target).
Expected<std::optional<motion::NtcParameters>> TargetFromText(const std::string& text,
                                                              const std::string& where);

// The top-level sections (model, records, stages, ...) whose content differs between two config
// texts, in the order of `after` then those only in `before`; comments and layout do not count.
// Text that is not YAML counts as entirely different ("(not YAML)").
std::vector<std::string> ChangedSections(const std::string& before, const std::string& after);

// dynamics::SimulationOptions for a design point under this integrator spec.
dynamics::SimulationOptions SimulationOptionsFor(const IntegratorSpec& spec, double gap,
                                                 double cor);

}  // namespace vida::config
