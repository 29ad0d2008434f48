// Record selection after Eq. (19): choose n_s of n_a candidates whose mean spectrum best
// matches a target in least squares over a set of periods, ||S_alpha / n_s - s0||^2, and, as
// an option, whose mean + sigma spectrum matches a second target: + w ||mean + sd - s1||^2
// (sd the sample standard deviation of the chosen spectra, n_s - 1 in the denominator).
//
// Scale factors (optional): each record's spectrum is multiplied by the factor that fits it
// alone to the target in least squares, clipped to [scale_min, scale_max]. The factor of a
// record does not depend on which others are chosen, so exhaustive search stays exact.
//
// Exhaustive when the subsets are few; otherwise a swap local search from several greedy and
// random starts. How close the search came to optimal: a lower bound on every subset's misfit
// from the convex relaxation 0 <= w_i <= 1, sum w = n_s of the mean term (Frank-Wolfe duality
// gap, so the bound is rigorous; the sigma term is >= 0 and only loosens it).
#pragma once

#include <cstdint>
#include <vector>

#include "engine/common/expected.h"

namespace vida::motion {

struct SelectionOptions {
  int count = 7;                  // n_s
  double exhaustive_limit = 2e6;  // largest number of subsets enumerated
  int restarts = 32;              // local-search starts when not exhaustive
  std::uint64_t seed = 1;
  std::vector<double> plus_sigma_target;  // s1 at the same periods; empty: mean only
  double sigma_weight = 1.0;              // w
  bool scale = false;                     // per-record scale factors
  double scale_min = 0.5, scale_max = 2.0;
};

struct Selection {
  std::vector<int> chosen;    // candidate indices, ascending
  std::vector<double> scale;  // the factor of each chosen record (1 without scaling)
  double misfit = 0;          // mean_misfit + w sigma_misfit, g^2
  double mean_misfit = 0;     // sum over periods of (mean - target)^2, g^2
  double sigma_misfit = 0;    // sum over periods of (mean + sd - s1)^2, g^2 (0 when not asked)
  bool exhaustive = false;    // true: the optimum over every subset
  double subsets = 0;         // C(n_a, n_s)
  long evaluated = 0;         // subsets whose misfit was computed
  double lower_bound = 0;     // no subset has a smaller misfit (= misfit when exhaustive)
  double optimality_gap = 0;  // (misfit - lower_bound) / misfit: 0 proves it optimal
  int starts_at_best = 0;     // local-search starts that ended at the best misfit
};

// spectra[i][k]: Sa of candidate i at period k (g); target[k] likewise.
Expected<Selection> SelectRecords(const std::vector<std::vector<double>>& spectra,
                                  const std::vector<double>& target, const SelectionOptions& o);

// The mean-spectrum misfit of one subset (brute-force reference and reporting).
double SubsetMisfit(const std::vector<std::vector<double>>& spectra,
                    const std::vector<double>& target, const std::vector<int>& subset);

// The misfit of one subset under the options (sigma term, scale factors).
double SubsetMisfit(const std::vector<std::vector<double>>& spectra,
                    const std::vector<double>& target, const std::vector<int>& subset,
                    const SelectionOptions& o);

// The scale factor that fits one spectrum to the target, clipped to [lo, hi].
double FitScale(const std::vector<double>& spectrum, const std::vector<double>& target, double lo,
                double hi);

}  // namespace vida::motion
