// Non-dominated sets for the paper's two objectives: maximise O1 (dissipated share), minimise
// O2 (impact count). A point is dominated when another is at least as good in both and
// strictly better in one; equal points do not dominate each other, so ties stay together.
#pragma once

#include <cstddef>
#include <vector>

namespace vida::analysis {

// Indices of the non-dominated points, in ascending order of O2 (then input order).
// O(n log n). REQUIRES o1.size() == o2.size().
std::vector<size_t> ParetoFront(const std::vector<double>& o1_max,
                                const std::vector<double>& o2_min);

// The area the points dominate up to the reference point (r1, r2), r1 <= every o1 and r2 >= every
// o2: the hypervolume indicator of the set for max O1, min O2 (Zitzler & Thiele 1999). Points
// beyond the reference add nothing; dominated points add nothing.
double Hypervolume(const std::vector<double>& o1_max, const std::vector<double>& o2_min, double r1,
                   double r2);

// True when point a dominates point b.
inline bool Dominates(double a1, double a2, double b1, double b2) {
  return a1 >= b1 && a2 <= b2 && (a1 > b1 || a2 < b2);
}

}  // namespace vida::analysis
