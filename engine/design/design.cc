#include "engine/design/design.h"

#include <cmath>

namespace vida::design {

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

}  // namespace vida::design
