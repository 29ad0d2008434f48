#include "engine/motion/selection.h"

#include <algorithm>
#include <cmath>
#include <random>

namespace vida::motion {

double SubsetMisfit(const std::vector<std::vector<double>>& s, const std::vector<double>& t,
                    const std::vector<int>& subset) {
  double m = 0;
  for (size_t k = 0; k < t.size(); ++k) {
    double mean = 0;
    for (int i : subset) mean += s[static_cast<size_t>(i)][k];
    mean /= static_cast<double>(subset.size());
    m += (mean - t[k]) * (mean - t[k]);
  }
  return m;
}

namespace {

double Binomial(int n, int k) {
  double r = 1;
  for (int i = 1; i <= k; ++i) r = r * (n - k + i) / i;
  return r;
}

// Swap local search: replace one chosen record by one left out while that lowers the misfit.
void Improve(const std::vector<std::vector<double>>& s, const std::vector<double>& t, std::vector<int>& cur,
             double& fit, long& evaluated) {
  const int n = static_cast<int>(s.size());
  bool better = true;
  while (better) {
    better = false;
    for (size_t a = 0; a < cur.size() && !better; ++a) {
      for (int b = 0; b < n && !better; ++b) {
        if (std::find(cur.begin(), cur.end(), b) != cur.end()) continue;
        std::vector<int> trial = cur;
        trial[a] = b;
        const double f = SubsetMisfit(s, t, trial);
        ++evaluated;
        if (f < fit - 1e-15 * (1 + fit)) {
          cur = trial;
          fit = f;
          better = true;
        }
      }
    }
  }
}

}  // namespace

Expected<Selection> SelectRecords(const std::vector<std::vector<double>>& s, const std::vector<double>& t,
                                  const SelectionOptions& o) {
  const int n = static_cast<int>(s.size());
  if (o.count < 1 || o.count > n) return Error{"select: count must be in 1.." + std::to_string(n)};
  for (const auto& row : s)
    if (row.size() != t.size()) return Error{"select: every spectrum needs a value at every period"};
  Selection out;
  out.subsets = Binomial(n, o.count);
  out.misfit = INFINITY;
  if (out.subsets <= o.exhaustive_limit) {
    // Enumerate every subset in lexicographic order.
    std::vector<int> c(o.count);
    for (int i = 0; i < o.count; ++i) c[i] = i;
    while (true) {
      const double f = SubsetMisfit(s, t, c);
      ++out.evaluated;
      if (f < out.misfit) {
        out.misfit = f;
        out.chosen = c;
      }
      int i = o.count - 1;
      while (i >= 0 && c[i] == n - o.count + i) --i;
      if (i < 0) break;
      ++c[i];
      for (int j = i + 1; j < o.count; ++j) c[j] = c[j - 1] + 1;
    }
    out.exhaustive = true;
    return out;
  }
  std::mt19937_64 rng(o.seed);
  for (int r = 0; r < std::max(1, o.restarts); ++r) {
    std::vector<int> cur;
    if (r == 0) {  // greedy: add the record that lowers the partial misfit most
      while (static_cast<int>(cur.size()) < o.count) {
        int best = -1;
        double bf = INFINITY;
        for (int b = 0; b < n; ++b) {
          if (std::find(cur.begin(), cur.end(), b) != cur.end()) continue;
          std::vector<int> trial = cur;
          trial.push_back(b);
          const double f = SubsetMisfit(s, t, trial);
          ++out.evaluated;
          if (f < bf) {
            bf = f;
            best = b;
          }
        }
        cur.push_back(best);
      }
    } else {
      std::vector<int> all(n);
      for (int i = 0; i < n; ++i) all[i] = i;
      std::shuffle(all.begin(), all.end(), rng);
      cur.assign(all.begin(), all.begin() + o.count);
    }
    double fit = SubsetMisfit(s, t, cur);
    Improve(s, t, cur, fit, out.evaluated);
    if (fit < out.misfit) {
      out.misfit = fit;
      out.chosen = cur;
    }
  }
  std::sort(out.chosen.begin(), out.chosen.end());
  return out;
}

}  // namespace vida::motion
