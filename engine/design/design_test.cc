#include "engine/design/design.h"

#include <gtest/gtest.h>

#include <cmath>
#include <set>

namespace vida::design {
namespace {

TEST(Ccd, FaceCentredPaperDesignHasFifteenPointsOnTheBounds) {
  const auto pts =
      CentralComposite({0.04, 0.08}, {0.01, 0.99}, {0.6, 3.4}, CcdVariant::kFaceCentred, 0, 1);
  ASSERT_EQ(pts.size(), 15u);
  std::set<std::tuple<double, double, double>> unique;
  for (const Point& p : pts) {
    EXPECT_GE(p.gap, 0.04 - 1e-15);
    EXPECT_LE(p.gap, 0.08 + 1e-15);
    EXPECT_GE(p.cor, 0.01 - 1e-15);
    EXPECT_LE(p.cor, 0.99 + 1e-15);
    unique.insert({p.gap, p.cor, p.sa});
  }
  EXPECT_EQ(unique.size(), 15u);
  EXPECT_EQ(pts[14].kind, "center");
  EXPECT_NEAR(pts[14].gap, 0.06, 1e-15);
  EXPECT_NEAR(pts[14].sa, 2.0, 1e-15);
  // Axial points sit at the centre of each face.
  EXPECT_NEAR(pts[8].gap, 0.04, 1e-15);
  EXPECT_NEAR(pts[8].cor, 0.5, 1e-15);
}

TEST(Ccd, CircumscribedAndInscribedUseRotatableAlpha) {
  const double alpha = RotatableAlpha(3);
  EXPECT_NEAR(alpha, 1.6817928305, 1e-9);
  const auto c = CentralComposite({0, 2}, {0, 2}, {0, 2}, CcdVariant::kCircumscribed, 0, 2);
  ASSERT_EQ(c.size(), 16u);
  EXPECT_NEAR(c[8].gap, 1 - alpha, 1e-12);  // beyond the lower bound
  EXPECT_NEAR(c[0].gap, 0.0, 1e-12);        // factorial on the bound
  const auto i = CentralComposite({0, 2}, {0, 2}, {0, 2}, CcdVariant::kInscribed, 0, 1);
  EXPECT_NEAR(i[8].gap, 0.0, 1e-12);            // axial on the bound
  EXPECT_NEAR(i[0].gap, 1 - 1 / alpha, 1e-12);  // factorial inside
}

TEST(DecimalLevel, GeneratedLevelsBecomeTheirDecimalAndWrittenDigitsStay) {
  // The paper CCD's lower gap as the arithmetic gives it.
  const double gap_lo = 0.5 * (0.04 + 0.08) - 0.5 * (0.08 - 0.04);
  ASSERT_NE(gap_lo, 0.04);
  EXPECT_EQ(DecimalLevel(gap_lo), 0.04);
  EXPECT_EQ(DecimalLevel(0.1 + 0.2), 0.3);
  EXPECT_EQ(DecimalLevel(0.1 + (3.0 - 0.1) * 3 / 29), 0.4);
  // A level without a short decimal keeps every digit (12 would move it by 1e-12).
  const double eleventh = 0.25 + (4.0 - 0.25) * 7 / 11;
  EXPECT_EQ(DecimalLevel(eleventh), eleventh);
  for (double written : {0.04, 3.4, 0.0412345678901234, 1e-300, 0.0, -2.5})
    EXPECT_EQ(DecimalLevel(written), written) << written;
}

TEST(Grid, CartesianProduct) {
  const auto g = Grid({1, 2}, {0.1, 0.2, 0.3}, {5});
  ASSERT_EQ(g.size(), 6u);
  EXPECT_EQ(g[4].gap, 2);
  EXPECT_EQ(g[4].cor, 0.2);
}

}  // namespace
}  // namespace vida::design

namespace vida::design {
namespace {

TEST(MaximinLatinHypercube, OnePointPerStratumInTheBoxAndDeterministic) {
  const Bounds gap{0.04, 0.08}, cor{0.01, 0.99}, sa{0.6, 3.4};
  const auto a = MaximinLatinHypercube(gap, cor, sa, 30, 1);
  ASSERT_EQ(a.size(), 30u);
  // Each factor: exactly one point in each of the 30 equal strata.
  auto strata = [&](auto value, const Bounds& b) {
    std::vector<int> count(30, 0);
    for (const Point& p : a) {
      const double t = (value(p) - b.lo) / (b.hi - b.lo);
      EXPECT_GE(t, 0.0);
      EXPECT_LT(t, 1.0);
      ++count[static_cast<size_t>(std::floor(t * 30))];
    }
    return count;
  };
  const std::vector<int> ones(30, 1);
  EXPECT_EQ(strata([](const Point& p) { return p.gap; }, gap), ones);
  EXPECT_EQ(strata([](const Point& p) { return p.cor; }, cor), ones);
  EXPECT_EQ(strata([](const Point& p) { return p.sa; }, sa), ones);
  EXPECT_EQ(a[0].kind, "lhs");
  // The same seed gives the same design; another seed another one.
  const auto b = MaximinLatinHypercube(gap, cor, sa, 30, 1);
  const auto c = MaximinLatinHypercube(gap, cor, sa, 30, 2);
  for (size_t i = 0; i < a.size(); ++i) EXPECT_EQ(a[i].gap, b[i].gap);
  EXPECT_NE(a[0].gap, c[0].gap);
}

TEST(MaximinLatinHypercube, SpreadsThePointsMoreThanOneRandomHypercube) {
  const Bounds u{0, 1};
  auto min_distance = [](const std::vector<Point>& p) {
    double d = 1e9;
    for (size_t i = 0; i < p.size(); ++i)
      for (size_t j = i + 1; j < p.size(); ++j)
        d = std::min(d, std::hypot(p[i].gap - p[j].gap, p[i].cor - p[j].cor, p[i].sa - p[j].sa));
    return d;
  };
  // The best of 200 hypercubes is never worse than the first of them alone (the same draws),
  // and over 20 seeds clearly better.
  double best = 0, first = 0;
  for (unsigned seed = 1; seed <= 20; ++seed) {
    const double a = min_distance(MaximinLatinHypercube(u, u, u, 30, seed));
    const double b = min_distance(MaximinLatinHypercube(u, u, u, 30, seed, 1));
    EXPECT_GE(a, b) << seed;
    best += a;
    first += b;
  }
  EXPECT_GT(best, 1.5 * first);
}

}  // namespace
}  // namespace vida::design
