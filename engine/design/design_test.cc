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

TEST(Grid, CartesianProduct) {
  const auto g = Grid({1, 2}, {0.1, 0.2, 0.3}, {5});
  ASSERT_EQ(g.size(), 6u);
  EXPECT_EQ(g[4].gap, 2);
  EXPECT_EQ(g[4].cor, 0.2);
}

}  // namespace
}  // namespace vida::design
