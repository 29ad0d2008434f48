// Record selection after Eq. (19): choose n_s of n_a candidates whose mean spectrum best
// matches a target in least squares over a set of periods, ||S_alpha / n_s - s0||^2.
// Exhaustive when the subsets are few; otherwise a swap local search from several greedy and
// random starts, which reports whether it proved its answer optimal (it did when it also ran
// exhaustively) and the best misfit found.
#pragma once

#include <cstdint>
#include <vector>

#include "engine/common/expected.h"

namespace vida::motion {

struct SelectionOptions {
  int count = 7;                      // n_s
  double exhaustive_limit = 2e6;      // largest number of subsets enumerated
  int restarts = 32;                  // local-search starts when not exhaustive
  std::uint64_t seed = 1;
};

struct Selection {
  std::vector<int> chosen;    // candidate indices, ascending
  double misfit = 0;          // sum over periods of (mean - target)^2, g^2
  bool exhaustive = false;    // true: the optimum over every subset
  double subsets = 0;         // C(n_a, n_s)
  long evaluated = 0;         // subsets whose misfit was computed
};

// spectra[i][k]: Sa of candidate i at period k (g); target[k] likewise.
Expected<Selection> SelectRecords(const std::vector<std::vector<double>>& spectra,
                                  const std::vector<double>& target, const SelectionOptions& o);

// The misfit of one subset (brute-force reference and reporting).
double SubsetMisfit(const std::vector<std::vector<double>>& spectra, const std::vector<double>& target,
                    const std::vector<int>& subset);

}  // namespace vida::motion
