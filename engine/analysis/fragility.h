// Fragility from IDA curves (PHYSICS.md par. 8, paper Eqs. 20-23; Baker 2015 for the
// maximum-likelihood fit with censored records). docs/fragility.md states every rule below.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "engine/common/expected.h"

namespace vida::analysis {

// Centred moving average over `window` points (odd or even; shrinks at the ends).
std::vector<double> MovingAverage(const std::vector<double>& y, int window);

// The lowest IM level at which the EDP reaches `threshold`; censored (no value) when it never
// does inside the levels. REQUIRES im ascending, same length as edp.
struct Capacity {
  bool censored = false;
  double im = 0;  // the capacity, or the largest IM reached when censored
};
Capacity CapacityAt(const std::vector<double>& im, const std::vector<double>& edp,
                    double threshold);

// A fit rests on at least this many records that reach the threshold (uncensored capacities);
// with fewer there is no fit (the stage stores NULL median and beta), whatever the method.
inline constexpr int kMinObserved = 3;

struct LognormalFit {
  double median = 0;  // X_m
  double beta = 0;    // logarithmic standard deviation
  int used = 0;       // records that reached the threshold (observed capacities)
  int censored = 0;   // records that never reached it within their IM range
  // The method of moments with censored records: they cannot enter it, and the fit leans to the
  // records that reached the threshold early (median and beta biased low).
  bool biased = false;
};

enum class FitMethod { kMoments, kMle };
// "moments" | "mle"; none for another name.
std::optional<FitMethod> FitMethodFromName(const std::string& name);

// Method of moments, Eqs. (21)-(22): X_m the geometric mean, beta with M - 1, of the observed
// capacities; the censored records cannot enter it and are only counted.
Expected<LognormalFit> FitMoments(const std::vector<Capacity>& caps);

// Maximum likelihood: observed capacities contribute their lognormal density, censored records
// the probability of surviving their largest IM (Baker 2015). An error when the likelihood has
// no maximum inside beta in [1e-4, 20] (almost every record censored).
Expected<LognormalFit> FitMaximumLikelihood(const std::vector<Capacity>& caps);

// Either of the two; an error with fewer than kMinObserved observed capacities.
Expected<LognormalFit> Fit(const std::vector<Capacity>& caps, FitMethod method);

// P[EDP >= edp | IM = im] for the fit: Phi(ln(im / X_m) / beta); a step at X_m when beta = 0.
double FragilityAt(const LognormalFit& f, double im);

// Volume under a surface F(im_i, edp_j) on a rectangular grid (trapezoidal rule), Eq. (23).
// values[j][i] for edp_j, im_i.
double SurfaceVolume(const std::vector<double>& im, const std::vector<double>& edp,
                     const std::vector<std::vector<double>>& values);

// The volume under the fitted part of a surface whose cells may have no value (no fit). A grid
// cell [im_i, im_i+1] x [edp_j, edp_j+1] counts when its four corners have values, and adds its
// area times their mean (on a full grid this is SurfaceVolume exactly). coverage = the area of
// the counted cells / the area of the grid, in [0, 1]; no volume when no cell counts.
struct PartialVolume {
  std::optional<double> volume;
  double coverage = 0;
  double area = 0;  // of the counted cells (IM x EDP units)
  // volume / area: the mean probability of exceedance over the fitted cells, comparable between
  // surfaces whose coverage differs; none without a volume.
  std::optional<double> mean_probability() const {
    return volume && area > 0 ? std::optional<double>(*volume / area) : std::nullopt;
  }
};
PartialVolume FittedSurfaceVolume(const std::vector<double>& im, const std::vector<double>& edp,
                                  const std::vector<std::vector<std::optional<double>>>& values);

// The p-th percentile (p in [0, 100]) with linear interpolation between order statistics
// (Hyndman & Fan type 7, numpy's default). REQUIRES !v.empty().
double Percentile(std::vector<double> v, double p);

// Thresholds inside the range the IDA reaches, common to every design (so that their volumes
// integrate over one EDP range) and within reach of every design: maxima[d] holds each record's
// largest smoothed EDP under design d. `levels` equally spaced values from lo to hi, where
//   hi = the smaller of the `hi_pct`-th percentile of all maxima and, over the designs with at
//        least kMinObserved records, the kMinObserved-th largest of a design's maxima (so that
//        every such design has enough records reaching every threshold to fit it);
//   lo = the `lo_pct`-th percentile of all maxima, or hi / levels when that is not in (0, hi)
//        (records that never impact, or a design that reaches little).
// An error when hi is not > 0, and a kBadInput error when the maxima of all records lie within
// kSaturatedSpread of the largest: the EDP saturates (max_abs_disp at the gap).
inline constexpr double kSaturatedSpread = 0.01;
Expected<std::vector<double>> AutomaticThresholds(const std::vector<std::vector<double>>& maxima,
                                                  int levels, double lo_pct = 10,
                                                  double hi_pct = 90);

// Resampling records with replacement: `resamples` lists of n indices in [0, n), drawn from a
// 64-bit Mersenne twister seeded with `seed` (the same lists on every platform).
std::vector<std::vector<size_t>> BootstrapSamples(size_t n, int resamples, std::uint64_t seed);

// The central `level` interval (e.g. 0.95: the 2.5th to 97.5th percentile) of the values a
// statistic took over `attempted` resamples (the others gave no value). None when fewer than
// half the resamples gave one: an interval of the lucky resamples would be too narrow.
struct Interval {
  double lo = 0, hi = 0;
  int resamples = 0;  // resamples that gave a value
};
std::optional<Interval> PercentileInterval(std::vector<double> values, int attempted, double level);

// Bootstrap intervals of a fit's median and beta: the fit repeated on each resample of the
// records (resampling the capacities, censored or not).
struct FitIntervals {
  std::optional<Interval> median, beta;
};
FitIntervals BootstrapFit(const std::vector<Capacity>& caps, FitMethod method, int resamples,
                          std::uint64_t seed, double level);

// Coherent fits of one design's thresholds (docs/fragility.md, "Curves that cannot cross"):
// caps[j] holds every record's capacity at threshold j, thresholds ascending. Two lognormal
// curves with different beta cross at some IM, and P[EDP >= t | IM] > P[EDP >= t' | IM] for
// t > t' is impossible, so the thresholds of a design share one beta and their medians are
// non-decreasing in t: then no two curves cross at any IM. Thresholds with fewer than
// kMinObserved observed capacities get no fit (none) and take no part.
//  - kMle: the joint maximum likelihood under that constraint (censored records as in
//    FitMaximumLikelihood), by block coordinate descent: for a beta, the medians that maximise
//    the likelihood subject to the order (pool-adjacent-violators over the thresholds, exact for
//    the separable concave log-likelihood), then the beta that maximises it for those medians
//    (the root of its derivative in ln beta), until beta changes by less than 1e-12.
//  - kMoments: each threshold's mean log capacity, pooled where the order is violated (least
//    squares weighted by the records used), and one beta from the pooled residuals with
//    N - (medians) degrees of freedom; `biased` where records are censored.
// One fitted threshold alone gives what Fit gives, but for moments' degrees of freedom (the
// same: N - 1). An error when the joint likelihood has no maximum inside beta in [1e-4, 20].
Expected<std::vector<std::optional<LognormalFit>>> FitCoherent(
    const std::vector<std::vector<Capacity>>& caps, FitMethod method);

// Bootstrap intervals of coherent fits: every threshold refitted together on each resample of
// the records. A resample whose fit fails, or is degenerate (beta at its lower bound: all its
// capacities equal), is counted in `degenerate` and gives no value: it is not averaged in, and
// an interval never reports beta = 0.
struct CoherentIntervals {
  std::vector<FitIntervals> thresholds;  // as caps
  int degenerate = 0;
};
CoherentIntervals BootstrapCoherent(const std::vector<std::vector<Capacity>>& caps,
                                    FitMethod method, int resamples, std::uint64_t seed,
                                    double level);

}  // namespace vida::analysis
