// The tables the analysis stages write and `vida report` reads (the headers of stages/ say which
// stage writes which), as structs. Each Replace* rewrites its whole table inside the store's
// open transaction (committed by Store::Flush), so a stage re-run alone leaves no stale rows;
// each read returns every row in a stated order, or the error.
//
// Not thread-safe: a Store belongs to one thread. Units as in docs/schema.md.
#pragma once

#include <array>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "store/store.h"

namespace vida::store {

// A fitted Kriging model of one output (surrogate_models), enough to rebuild it.
struct SurrogateModelRow {
  std::string output;  // o1 | o2
  std::string trend, kernel;
  std::vector<double> theta;
  double nugget = 0, sigma2 = 0;
  std::vector<double> beta;
  std::vector<double> lower, upper;         // the input box
  std::vector<std::vector<double>> inputs;  // one (gap, COR, Sa) per design point
  std::vector<double> outputs;
  double neg_log_likelihood = 0, loo_mse = 0, q2 = 0;  // LOO MSE and Q^2 in the model's space
  long points = 0;
  // docs/surrogate.md. The space the model is fitted in (outputs, LOO and sigma2 are in it): a
  // row of an older vida, stored before transforms, reads as "none".
  std::string transform = "none";         // none | log1p | log | logit
  std::string back_transform = "median";  // what a prediction back in the output's units is
  // Stochastic Kriging: each point's sampling variance (model units squared); none for a
  // deterministic model.
  std::optional<std::vector<double>> noise;
  // Q^2 of the back-transformed LOO predictions in the output's own units; none for a row of an
  // older vida.
  std::optional<double> q2_original;
  // The demand measure modelled: o1 for O1; for O2 the count stages.surrogate.o2 names
  // (n_imp for a row of an older vida).
  std::string measure;
};
Status ReplaceSurrogateModels(Store& st, const std::vector<SurrogateModelRow>& models);
// The model of `output`, or none when the surrogate stage has not stored one.
Expected<std::optional<SurrogateModelRow>> SurrogateModel(Store& st, const std::string& output);

// A surrogate prediction on the Pareto stage's grid.
// o1, o2 in the outputs' units (a count for o2: never negative with a log1p or log transform),
// the back-transformed predictions of surrogate_models; o1_var, o2_var their variances.
struct ParetoGridRow {
  double gap_m = 0, cor = 0, sa_g = 0;
  double o1 = 0, o2 = 0, o1_var = 0, o2_var = 0;
};
Status ReplaceParetoGrid(Store& st, const std::vector<ParetoGridRow>& rows);
// By Sa, gap, COR.
Expected<std::vector<ParetoGridRow>> ParetoGrid(Store& st);

enum class FrontKind { kGlobal, kSa };  // over the whole grid | at one Sa level

struct ParetoFrontRow {
  FrontKind front = FrontKind::kGlobal;
  std::optional<double> sa_level;  // g; kSa fronts only
  long rank = 0;                   // along the front, by O1
  double gap_m = 0, cor = 0, sa_g = 0, o1 = 0, o2 = 0;
};
Status ReplaceParetoFronts(Store& st, const std::vector<ParetoFrontRow>& rows);
// The global front first, then the per-Sa fronts by level; each by rank.
Expected<std::vector<ParetoFrontRow>> ParetoFronts(Store& st);

// The front of the record means of a simulated grid (stages.pareto.source: simulations | both):
// the rows of direct_front, as the surrogate's fronts with the records each mean holds.
struct DirectFrontRow : ParetoFrontRow {
  long records = 0;
};
Status ReplaceDirectFront(Store& st, const std::vector<DirectFrontRow>& rows);
// As ParetoFronts orders them.
Expected<std::vector<DirectFrontRow>> DirectFront(Store& st);

// The surrogate's front checked against the simulated one at one Sa level (none: the global
// fronts), on the same grid of designs: the surrogate's front is the grid points whose
// predictions are non-dominated, scored by their simulated means.
struct FrontCheckRow {
  std::optional<double> sa_level;
  long designs = 0;         // grid points simulated
  long direct_size = 0;     // designs on the simulated front
  long surrogate_size = 0;  // designs on the surrogate's front
  long found = 0;           // simulated-front designs the surrogate's front holds too
  double hv_direct = 0, hv_surrogate = 0;  // hypervolumes of the simulated means (O1 x n_imp)
  // (gap m, COR, Sa g) of each simulated-front design it misses.
  std::vector<std::array<double, 3>> missed;
};
Status ReplaceFrontChecks(Store& st, const std::vector<FrontCheckRow>& rows);
// The global check first, then by Sa level.
Expected<std::vector<FrontCheckRow>> FrontChecks(Store& st);

// The surrogate checked against new simulations (stages/validation.h): per output, the
// out-of-sample Q^2 (none when the simulated values do not vary), the RMSE and the share of
// points inside the 95 % prediction interval, in the model's space (its transform) and back in
// the output's units; and each point, in the output's units.
struct ValidationRow {
  std::string output;  // o1 | o2
  std::string transform;
  long points = 0, records = 0;
  std::optional<double> q2, q2_original;
  double rmse = 0, rmse_original = 0, coverage = 0;
  std::optional<std::string> warning;  // Q^2 < 0.5 or coverage < 80 %
};
struct ValidationPointRow {
  std::string output;
  double gap_m = 0, cor = 0, sa_g = 0;
  long records = 0;
  double simulated = 0, predicted = 0, lower = 0, upper = 0;  // the median and its 95 % interval
};
Status ReplaceValidation(Store& st, const std::vector<ValidationRow>& rows,
                         const std::vector<ValidationPointRow>& points);
// By output.
Expected<std::vector<ValidationRow>> Validation(Store& st);
// By output, then Sa, gap, COR.
Expected<std::vector<ValidationPointRow>> ValidationPoints(Store& st);
// The surrogate stage's leave-one-out check (surrogate_loo_points): each design point's value
// (its records' transformed mean, back in the output's units) against its prediction from the
// other points and that prediction's 95 % interval. By output, then Sa, gap, COR.
Status ReplaceLooPoints(Store& st, const std::vector<ValidationPointRow>& points);
Expected<std::vector<ValidationPointRow>> LooPoints(Store& st);

// One round of adaptive refinement (stages/refinement.h), appended as it is planned.
struct RefinementRow {
  long round = 0;
  long added = 0;            // design points added this round (0 when it stopped)
  long total = 0;            // refinement points so far
  std::optional<double> q2;  // the Q^2 the round was judged by (the smaller of the two outputs')
  std::string q2_source;     // "validation" | "leave-one-out"
  std::optional<std::string> stop;  // why refinement stopped here; none while it goes on
};
Status AddRefinementRound(Store& st, const RefinementRow& row);
// By round.
Expected<std::vector<RefinementRow>> RefinementRounds(Store& st);

// A design the IDA stage runs.
struct IdaDesignRow {
  long design = 0;
  double gap_m = 0, cor = 0;
  std::string source;  // "config" | "pareto front" | "also" (stages.ida.also)
};
Status ReplaceIdaDesigns(Store& st, const std::vector<IdaDesignRow>& rows);
// By design.
Expected<std::vector<IdaDesignRow>> IdaDesigns(Store& st);

// A lognormal fragility fit of one design at one EDP threshold (docs/fragility.md).
struct FragilityRow {
  long design = 0;
  double threshold = 0;
  std::string method;               // moments | mle
  std::optional<double> median_sa;  // g; none: fewer than 3 records reach the threshold
  std::optional<double> beta;
  long used = 0, censored = 0;  // records that reached the threshold / never did
  // Bootstrap interval of each parameter (resampling the records); none without a fit, with
  // `bootstrap: 0`, when fewer than half the resamples fit, or in a database of an older vida.
  std::optional<double> median_lo, median_hi, beta_lo, beta_hi;
  // The method of moments with censored records (biased low); none in an older database.
  std::optional<bool> biased;
  // Resamples whose fit failed or was degenerate (beta 0), left out of the intervals.
  std::optional<long> degenerate;
};
Status ReplaceFragilityFits(Store& st, const std::vector<FragilityRow>& rows);
// By design, threshold.
Expected<std::vector<FragilityRow>> FragilityFits(Store& st);

struct FragilitySurfaceRow {
  long design = 0;
  double threshold = 0, sa_g = 0;
  // P[EDP >= threshold | Sa] of the fit; none (NULL) where the threshold has no fit.
  std::optional<double> p;
  // The empirical exceedance fraction: of the records whose IDA reaches this Sa or whose
  // capacity lies below it, the share whose capacity is <= Sa. None where no record is known.
  std::optional<double> observed;
};
Status ReplaceFragilitySurface(Store& st, const std::vector<FragilitySurfaceRow>& rows);
// By design, threshold, Sa.
Expected<std::vector<FragilitySurfaceRow>> FragilitySurface(Store& st);

// A design's fragility volume (Eq. 23) with what it rests on; the chosen one has the least.
struct DesignChoiceRow {
  long design = 0;
  double gap_m = 0, cor = 0;
  // Over the surface's fitted cells only; none when no cell is fitted.
  std::optional<double> fitted_volume;
  bool chosen = false;
  std::optional<double> coverage;  // fitted share of the surface; none: an older database
  std::optional<double> volume_lo, volume_hi;  // bootstrap interval (resampling records)
  long resamples = 0;                          // resamples that gave a volume
  // This candidate's interval and the chosen one's overlap (on the chosen row: it overlaps
  // another's); none without intervals.
  std::optional<bool> overlaps;
  // The share of the resamples that compare the designs (every design with a volume on all the
  // records has one in the resample) in which this design's volume is the smallest; none
  // without such resamples, and for a design without a volume.
  std::optional<double> smallest_share;
  // Whether a design is chosen at all: 'chosen' on the chosen row, 'none' on every row when no
  // design may be (`reason` says why); none in an older database.
  std::optional<std::string> decision, reason;
  std::optional<std::string> choose_by;  // risk | volume: what the designs were ranked by
  std::optional<double> annual_rate;     // by risk: the design's summed annual rate, 1/year
  // The volume's mean probability of exceedance over its fitted area (analysis::PartialVolume),
  // and the Sa range the volume integrates over (fragility.sa_range, or the IDA's levels).
  std::optional<double> mean_probability, sa_lo, sa_hi;
};
Status ReplaceDesignChoice(Store& st, const std::vector<DesignChoiceRow>& rows);
// By design.
Expected<std::vector<DesignChoiceRow>> DesignChoices(Store& st);

// The site's hazard curve (Sa in g at the campaign's period, annual rate of exceedance).
struct HazardPoint {
  double sa_g = 0, annual_rate = 0;
};
Status ReplaceHazardCurve(Store& st, const std::vector<HazardPoint>& points,
                          const std::string& source);
// By Sa; empty when the campaign has no hazard (or the database predates it).
Expected<std::vector<HazardPoint>> HazardCurvePoints(Store& st);

// The annual rate of exceeding a design's threshold at the site (engine/analysis/risk.h); none
// where the threshold has no fit; intervals from the fit's bootstrap.
struct RiskRow {
  long design = 0;
  double threshold = 0;
  std::optional<double> annual_rate, rate_lo, rate_hi;
  std::optional<double> return_period_years, p_50_years, p_50_lo, p_50_hi;
};
Status ReplaceRisk(Store& st, const std::vector<RiskRow>& rows);
// By design, threshold; empty in a database without the table.
Expected<std::vector<RiskRow>> RiskRows(Store& st);

}  // namespace vida::store
