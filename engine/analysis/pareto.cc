#include "engine/analysis/pareto.h"

#include <algorithm>
#include <limits>
#include <numeric>

#include "engine/common/check.h"

namespace vida::analysis {

std::vector<size_t> ParetoFront(const std::vector<double>& o1, const std::vector<double>& o2) {
  VIDA_CHECK(o1.size() == o2.size(), "objective vectors differ in length");
  std::vector<size_t> idx(o1.size());
  std::iota(idx.begin(), idx.end(), 0);
  // By O2 ascending, then O1 descending, then index (stable output).
  std::sort(idx.begin(), idx.end(), [&](size_t a, size_t b) {
    if (o2[a] != o2[b]) return o2[a] < o2[b];
    if (o1[a] != o1[b]) return o1[a] > o1[b];
    return a < b;
  });
  std::vector<size_t> front;
  double best = -std::numeric_limits<double>::infinity();  // best O1 among strictly smaller O2
  size_t i = 0;
  while (i < idx.size()) {
    size_t j = i;
    while (j < idx.size() && o2[idx[j]] == o2[idx[i]]) ++j;
    // In a group of equal O2 only the largest O1 survives (all copies of it), and only if it
    // beats every point of smaller O2.
    const double top = o1[idx[i]];
    if (top > best) {
      for (size_t k = i; k < j && o1[idx[k]] == top; ++k) front.push_back(idx[k]);
      best = top;
    }
    i = j;
  }
  return front;
}

double Hypervolume(const std::vector<double>& o1_max, const std::vector<double>& o2_min, double r1,
                   double r2) {
  // The non-dominated points in ascending O2 have ascending O1: the dominated region is a
  // staircase, each step (o1_i - o1_{i-1}) wide over [o2_i, r2].
  double area = 0, below = r1;
  for (const size_t i : ParetoFront(o1_max, o2_min)) {
    const double a = o1_max[i], b = o2_min[i];
    if (a <= below || b >= r2) continue;
    area += (a - below) * (r2 - b);
    below = a;
  }
  return area;
}

}  // namespace vida::analysis
