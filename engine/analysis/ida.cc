#include "engine/analysis/ida.h"

#include <algorithm>

namespace vida::analysis {

std::optional<double> NextIntensity(std::vector<std::pair<double, double>> runs,
                                    const HuntFill& p) {
  if (static_cast<int>(runs.size()) >= p.budget) return std::nullopt;
  if (runs.empty()) return p.start;
  std::sort(runs.begin(), runs.end());
  size_t first = runs.size();  // first run whose EDP reaches the target
  for (size_t i = 0; i < runs.size(); ++i)
    if (runs[i].second >= p.target) {
      first = i;
      break;
    }
  if (first == runs.size()) {
    // Hunt: the k-th step is step + (k - 1) growth.
    const double last = runs.back().first;
    const int k = static_cast<int>(runs.size());
    return last + p.step + (k - 1) * p.growth;
  }
  // Fill below the first exceedance: bisect the widest gap (the bracket of the exceedance
  // first, when it is the widest; it usually is, the hunt's last step being its longest).
  double best_gap = 0, at = 0;
  for (size_t i = 1; i < first; ++i) {
    const double gap = runs[i].first - runs[i - 1].first;
    if (gap > best_gap) {
      best_gap = gap;
      at = 0.5 * (runs[i].first + runs[i - 1].first);
    }
  }
  if (first > 0 && runs[first].first - runs[first - 1].first >= best_gap) {
    best_gap = runs[first].first - runs[first - 1].first;
    at = 0.5 * (runs[first].first + runs[first - 1].first);
  }
  if (first == 0) {  // exceeded at the very first run: trace below it
    best_gap = runs[0].first;
    at = 0.5 * runs[0].first;
  }
  if (best_gap < p.resolution) return std::nullopt;
  return at;
}

}  // namespace vida::analysis
