#include "engine/design/design.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <random>

namespace vida::design {

double DecimalLevel(double v) {
  if (!std::isfinite(v) || v == 0) return v;
  char text[32];
  std::snprintf(text, sizeof text, "%.12g", v);
  const double d = std::strtod(text, nullptr);
  return std::abs(d - v) <= 1e-14 * std::abs(v) ? d : v;
}

double RotatableAlpha(int factors) { return std::pow(std::pow(2.0, factors), 0.25); }

std::vector<Point> CentralComposite(const Bounds& gap, const Bounds& cor, const Bounds& sa,
                                    CcdVariant variant, double alpha, int center_points) {
  if (alpha <= 0) alpha = variant == CcdVariant::kFaceCentred ? 1.0 : RotatableAlpha(3);
  // Coded levels: factorial at +-f, axial at +-a, mapped so that +-1 are the bounds.
  double f = 1.0, a = alpha;
  if (variant == CcdVariant::kFaceCentred) a = 1.0;
  if (variant == CcdVariant::kInscribed) {
    f = 1.0 / alpha;
    a = 1.0;
  }
  auto map = [](const Bounds& b, double x) {
    return 0.5 * (b.lo + b.hi) + 0.5 * (b.hi - b.lo) * x;
  };
  std::vector<Point> pts;
  for (int i = 0; i < 8; ++i) {
    const double x = (i & 4) ? f : -f, y = (i & 2) ? f : -f, z = (i & 1) ? f : -f;
    pts.push_back({map(gap, x), map(cor, y), map(sa, z), "factorial"});
  }
  for (int axis = 0; axis < 3; ++axis) {
    for (double s : {-a, a}) {
      double c[3] = {0, 0, 0};
      c[axis] = s;
      pts.push_back({map(gap, c[0]), map(cor, c[1]), map(sa, c[2]), "axial"});
    }
  }
  for (int i = 0; i < center_points; ++i)
    pts.push_back({map(gap, 0), map(cor, 0), map(sa, 0), "center"});
  return pts;
}

std::vector<Point> Grid(const std::vector<double>& gap, const std::vector<double>& cor,
                        const std::vector<double>& sa) {
  std::vector<Point> pts;
  for (double g : gap)
    for (double c : cor)
      for (double s : sa) pts.push_back({g, c, s, "grid"});
  return pts;
}

std::vector<Point> MaximinLatinHypercube(const Bounds& gap, const Bounds& cor, const Bounds& sa,
                                         int n, unsigned seed, int candidates) {
  std::mt19937 gen(seed);
  auto uniform = [&gen] { return (static_cast<double>(gen()) + 0.5) / 4294967296.0; };
  auto below = [&gen](int k) {  // uniform in 0..k-1 (k <= 2^16: the bias is below 2^-16)
    return static_cast<int>(gen() % static_cast<unsigned>(k));
  };
  std::vector<std::array<double, 3>> best;
  double best_d = -1;
  for (int c = 0; c < std::max(1, candidates); ++c) {
    std::vector<std::array<double, 3>> u(static_cast<size_t>(n));
    for (int f = 0; f < 3; ++f) {
      std::vector<int> strata(static_cast<size_t>(n));
      for (int i = 0; i < n; ++i) strata[static_cast<size_t>(i)] = i;
      for (int i = n - 1; i > 0; --i)
        std::swap(strata[static_cast<size_t>(i)], strata[static_cast<size_t>(below(i + 1))]);
      for (int i = 0; i < n; ++i)
        u[static_cast<size_t>(i)][static_cast<size_t>(f)] =
            (strata[static_cast<size_t>(i)] + uniform()) / n;
    }
    double d = std::numeric_limits<double>::infinity();
    for (size_t i = 0; i < u.size(); ++i)
      for (size_t j = i + 1; j < u.size(); ++j) {
        double s2 = 0;
        for (int f = 0; f < 3; ++f) s2 += (u[i][f] - u[j][f]) * (u[i][f] - u[j][f]);
        d = std::min(d, s2);
      }
    if (d > best_d) {
      best_d = d;
      best = std::move(u);
    }
  }
  std::vector<Point> out;
  auto at = [](const Bounds& b, double t) { return b.lo + (b.hi - b.lo) * t; };
  for (const auto& p : best) out.push_back({at(gap, p[0]), at(cor, p[1]), at(sa, p[2]), "lhs"});
  return out;
}

}  // namespace vida::design
