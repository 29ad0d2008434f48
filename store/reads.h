// Typed reads of a campaign database: what the stages, `vida report` and `vida status` read,
// as structs. Every statement is prepared with bound parameters; a column that may be NULL is
// a std::optional (never 0 for "no data"); every failure is returned, never an empty result.
// The stage tables (surrogate models, fronts, fragility, ...) are in store/stage_tables.h.
//
// Not thread-safe: a Store belongs to one thread. Units as in docs/schema.md.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "engine/motion/intensity.h"
#include "store/store.h"

namespace vida::store {

// One row of the design_means view: the record means of a design point.
struct DesignMean {
  long design_point = 0;
  std::string point_kind;
  double gap_m = 0, cor = 0, sa_g = 0;
  long records = 0;  // results averaged
  double mean_o1 = 0, mean_n_imp = 0, mean_max_abs_disp_m = 0;
  long min_n_imp = 0, max_n_imp = 0;
  // The other counts O2 may be (stages.surrogate.o2); none where the rows have no value.
  std::optional<double> mean_n_imp_all, mean_n_episodes, mean_n_contact_steps;
  // The mean of the count named `measure` (one of config::kCountMeasures).
  std::optional<double> MeanCount(const std::string& measure) const;
};
// The means of one stage's design points, by design point.
Expected<std::vector<DesignMean>> DesignMeans(Store& st, const std::string& stage);

// One stored result of a stage with its design point (results_view).
struct PointResult {
  long design_point = 0;
  std::string point_kind;
  double gap_m = 0, cor = 0, sa_g = 0;
  std::optional<std::string> record;  // the record's name; none for harmonic or benchmark jobs
  double o1 = 0;
  long n_imp = 0;
  double max_abs_disp_m = 0;
  // The other counts O2 may be (stages.surrogate.o2); none in the rows of an older engine.
  std::optional<long> n_imp_all, n_episodes, n_contact_steps;
  // The count named `measure` (one of kCountMeasures); none when this row has no value for it.
  std::optional<double> Count(const std::string& measure) const;
};
// By design point, then record name.
Expected<std::vector<PointResult>> StageResults(Store& st, const std::string& stage);

// The stored records (metadata only; RecordSamples() reads the samples), by name.
Expected<std::vector<RecordRow>> Records(Store& st);

// The intensity measure a stored campaign holds (docs/intensity.md); a version-2 database's is
// Sa at period_s (sa_t1 when that is T1). Fails on an unknown measure or damaged periods.
Expected<motion::IntensityMeasure> CampaignIntensity(const CampaignRow& row);

// One run of the ida_curves view: a design under one record scaled to one Sa. Only the runs
// of the designs now in ida_designs, matched by (gap, COR).
struct IdaPoint {
  long design = 0;  // the design's number in ida_designs now
  double gap_m = 0, cor = 0;
  std::optional<std::string> record;  // the record's name, when the record is stored
  std::string record_hash;
  double sa_g = 0;
  long n_imp = 0;
  double max_abs_disp_m = 0, o1 = 0;
  // The demand measures of schema version 2; none for the runs of an older engine.
  std::optional<double> n_episodes, max_impact_speed, impulse_sum, max_bending_stress,
      max_support_force;
  // Schema version 5 (n_imp_all: in ida_curves since then); none in an older database's rows.
  std::optional<double> n_contact_steps, n_imp_all;
};
// The value of the EDP named `edp` (one of config's kFragilityEdps, as ida_curves names them)
// of one run; none when its engine did not record it, or `edp` is not one of them.
std::optional<double> EdpValue(const IdaPoint& p, const std::string& edp);
// Every IDA run of the current designs, by design, record name and Sa.
Expected<std::vector<IdaPoint>> IdaCurves(Store& st);
// The runs of the design (gap_m, cor) under one record, by Sa; none unless the design is in
// ida_designs.
Expected<std::vector<IdaPoint>> IdaCurve(Store& st, double gap_m, double cor,
                                         const std::string& record_hash);
// The scale factor the IDA run of the design (gap_m, cor) under one record at level sa_g was
// run with (jobs.scale_factor; the values as ida_curves gives them); none without that job.
Expected<std::optional<double>> IdaScaleFactor(Store& st, double gap_m, double cor,
                                               const std::string& record_hash, double sa_g);
// IDA jobs of the design (gap_m, cor) under one record still pending or leased.
Expected<long> OpenIdaJobs(Store& st, double gap_m, double cor, const std::string& record_hash);

// One stroboscopic sample of a harmonic job (the bifurcation view).
struct BifurcationSample {
  long point = 0;  // design point
  double amplitude_ms2 = 0, frequency_hz = 0, gap_m = 0, cor = 0;
  long k = 0;  // kept period
  double disp_m = 0, vel_ms = 0;
  std::optional<long> orbit_period;  // none until the job's result is stored
  std::optional<long> n_imp_kept;
};
// By point, then k.
Expected<std::vector<BifurcationSample>> BifurcationSamples(Store& st);

// ---- status: job counts are Store::Counts() ----

// All stored results: how many, their CPU time, when the first and last arrived.
struct ResultTotals {
  long results = 0;
  double cpu_s = 0;                        // worker CPU seconds, summed
  std::optional<double> first_received_s;  // s since the epoch; none without results
  std::optional<double> last_received_s;
};
Expected<ResultTotals> Totals(Store& st);

// The results of one stage.
struct StageTotal {
  std::string stage;
  long results = 0;
  double cpu_s = 0;
  double first_received_s = 0, last_received_s = 0;  // s since the epoch
  long impacts = 0;                                  // n_imp, summed
};
// By the arrival of each stage's first result.
Expected<std::vector<StageTotal>> StageTotals(Store& st);

// The jobs of one stage by status (jobs.stage: campaign, validation, direct, ida).
struct StageCount {
  std::string stage;
  long total = 0, pending = 0, leased = 0, done = 0, failed = 0;
};
// The results that arrived for a job already stored (campaign.duplicates; 0 without a campaign).
Expected<long> DuplicateResults(Store& st);
// In the order each stage's first job was stored. Without a scan of the jobs where
// result_totals is current (store/reads.cc): its cost grows with the jobs of the stages other
// than the campaign and with the leased and failed ones.
Expected<std::vector<StageCount>> StageCounts(Store& st);

// The runs (or jobs) of one stage whose value is above a limit: how many, the largest and the
// record of the largest (none for a synthetic-free job without one).
struct Exceedance {
  std::string stage;
  long count = 0;
  double largest = 0;
  std::optional<std::string> record;
};
// Per stage (in the order each began), the results whose max_bending_stress_pa is above
// `limit_pa`; none in a database of schema version 1 (no stress recorded).
Expected<std::vector<Exceedance>> StressAbove(Store& st, double limit_pa);
// Per stage, the simulation jobs whose scale_factor is above `limit`. A campaign stage whose
// first job is not a simulation (a benchmark or bifurcation design) is not read.
Expected<std::vector<Exceedance>> ScaleAbove(Store& st, double limit);

// A worker with its throughput (the worker_throughput view).
struct WorkerStatus {
  std::string id, host;
  long threads = 0;
  std::string status;
  long jobs_done = 0;
  std::optional<double> jobs_per_s;  // none until two of its results arrived at different times
  double cpu_s = 0;
  double last_seen_s = 0;  // s since the epoch
};
// By id.
Expected<std::vector<WorkerStatus>> Workers(Store& st);

// A failed job (the failures view).
struct FailedJob {
  std::string job_id, stage;
  double gap_m = 0, cor = 0, sa_g = 0;
  std::optional<std::string> record;
  long attempts = 0;
  std::optional<std::string> error, worker;
  std::optional<double> updated_at_s;
};
// The first `limit` failures, oldest first.
Expected<std::vector<FailedJob>> Failures(Store& st, long limit);

// When the campaign row was made (s since the epoch); none without a campaign.
Expected<std::optional<double>> CampaignCreatedAt(Store& st);

// The box a stage's jobs span: the smallest and largest gap (m), COR and Sa (g).
struct DesignBox {
  double gap_lo = 0, gap_hi = 0, cor_lo = 0, cor_hi = 0, sa_lo = 0, sa_hi = 0;
};
// None when the stage has no jobs.
Expected<std::optional<DesignBox>> StageBox(Store& st, const std::string& stage);
// The largest design-point number of a stage's jobs (none without jobs), and how many distinct
// design points its jobs of one point kind have.
Expected<std::optional<long>> MaxDesignPoint(Store& st, const std::string& stage);
Expected<long> DistinctPoints(Store& st, const std::string& stage, const std::string& kind);

// ---- the demand measures (docs/demands.md) ----

// The impact demand of all stored results, for `vida status` and the report. The measures of
// schema version 2 are none when no result has them (a database of vida-engine 0.1, read-only
// or migrated): never 0 for "not measured".
struct DemandTotals {
  long results = 0;
  long n_imp = 0;                               // summed
  std::optional<long> n_imp_all;                // summed
  long measured = 0;                            // results with the measures of schema version 2
  std::optional<long> n_energy_gain;            // summed
  std::optional<double> e_gain_j;               // summed
  std::optional<double> max_bending_stress_pa;  // the largest
  std::optional<double> max_support_force_n;    // the largest
};
Expected<DemandTotals> Demands(Store& st);

// One stored result of a stage with its demand measures (results_view); the measures of
// schema version 2 are none for the results of an older engine.
struct PointDemand {
  long design_point = 0;
  std::string point_kind;
  double gap_m = 0, cor = 0, sa_g = 0;
  std::optional<std::string> record;
  long n_imp = 0;
  std::optional<long> n_imp_all, n_episodes, n_energy_gain;
  std::optional<double> max_impact_speed_ms, impulse_sum_ns, max_bending_stress_pa,
      max_support_force_n, e_gain_j;
};
// By design point, then record name.
Expected<std::vector<PointDemand>> StageDemands(Store& st, const std::string& stage);

}  // namespace vida::store
