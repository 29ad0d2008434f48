#include "engine/model/structure.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "engine/testing/test_models.h"

namespace vida::model {
namespace {

TEST(Structure, PinnedPinnedFirstFrequencyMatchesBeamTheory) {
  auto s = Structure::Build(testing::PinnedModel(1e13));
  ASSERT_TRUE(s) << s.error();
  const double ei = 200e9 * 3.4977e-5;
  const double mu = 7800 * std::numbers::pi / 4 * (0.2731 * 0.2731 - 0.2639 * 0.2639);
  const double f1 = std::numbers::pi / (2 * 12.0 * 12.0) * std::sqrt(ei / mu);
  EXPECT_NEAR(f1, 5.244, 0.001);
  const double f = s->modes().omega(0) / (2 * std::numbers::pi);
  EXPECT_NEAR(f / f1, 1.0, 2e-4);  // measured 1.6e-5 (8 cubic elements)
  // Second and third pinned-pinned modes are 4x and 9x the first (the 8-element mesh is
  // measured 9.7e-4 and 1.1e-2 stiff: the discretisation error grows with the mode).
  EXPECT_NEAR(s->modes().omega(1) / s->modes().omega(0), 4.0, 4e-3);
  EXPECT_NEAR(s->modes().omega(2) / s->modes().omega(0), 9.0, 2e-2);
}

TEST(Structure, CantileverTipDeflectionIsExact) {
  ModelSpec spec = testing::SpringsOnlyModel();
  spec.supports = {{1, 0, 0, 0, true, true}};  // clamped at node 1, free at node 9
  spec.bumpers[0].node = 9;
  auto s = Structure::Build(spec);
  ASSERT_TRUE(s) << s.error();
  const double p = 1000.0, l = 12.0, ei = 200e9 * 3.4977e-5;
  Vec f = Vec::Zero(s->dofs());
  f(s->TranslationDof(9)) = p;
  const Vec x = s->stiffness().ldlt().solve(f);
  EXPECT_NEAR(x(s->TranslationDof(9)) / (p * l * l * l / (3 * ei)), 1.0, 1e-12);
  EXPECT_NEAR(x(s->RotationDof(9)) / (p * l * l / (2 * ei)), 1.0, 1e-12);
  // Deflection at mid-length, also exact at nodes: P x^2 (3L - x) / (6 EI).
  const double xm = 6.0;
  EXPECT_NEAR(x(s->TranslationDof(5)) / (p * xm * xm * (3 * l - xm) / (6 * ei)), 1.0, 1e-12);
}

TEST(Structure, ModesAreMassOrthonormalAndParticipationSumsToTotalMass) {
  for (const ModelSpec& spec : {testing::PaperModel(), testing::SpringsOnlyModel()}) {
    auto s = Structure::Build(spec);
    ASSERT_TRUE(s) << s.error();
    const Mat& phi = s->modes().phi;
    const Mat id = phi.transpose() * s->mass() * phi;
    EXPECT_LT((id - Mat::Identity(id.rows(), id.cols())).cwiseAbs().maxCoeff(),
              2e-14);  // measured 2e-15
    const Mat kk = phi.transpose() * s->stiffness() * phi;
    const Mat w2 = s->modes().omega.cwiseAbs2().asDiagonal();
    EXPECT_LT((kk - w2).cwiseAbs().maxCoeff() / w2.maxCoeff(), 5e-15);  // measured 5.2e-16
    // Sum of effective masses = r^T M r (total translating mass).
    const double total = s->influence().dot(s->mass() * s->influence());
    EXPECT_NEAR(s->modes().effective_mass.sum() / total, 1.0, 2e-15);  // measured 2.2e-16
  }
}

TEST(Structure, PaperModelPeriodAndRackFrequency) {
  auto s = Structure::Build(testing::PaperModel());
  ASSERT_TRUE(s) << s.error();
  EXPECT_NEAR(s->t1(), 0.23, 0.005);
  auto springs = Structure::Build(testing::SpringsOnlyModel());
  ASSERT_TRUE(springs);
  EXPECT_NEAR(springs->t1(), 0.19, 0.01);
  // Total mass: pipe + two half rack units.
  const double total = s->influence().dot(s->mass() * s->influence());
  const double mu =
      7800 * std::numbers::pi / 4 * (0.2731 * 0.2731 - 0.2639 * 0.2639);  // 30.266 kg/m
  EXPECT_NEAR(total / (mu * 12 + 2 * 11440), 1.0, 1e-14);
}

TEST(Structure, RayleighMatchesRatioAtTheTwoModes) {
  auto s = Structure::Build(testing::PaperModel());
  ASSERT_TRUE(s);
  EXPECT_NEAR(s->modes().zeta(0), 0.02, 1e-12);
  EXPECT_NEAR(s->modes().zeta(2), 0.02, 1e-12);
  EXPECT_LT(s->modes().zeta(1), 0.02);  // between the two matching points
  ModelSpec spec = testing::PaperModel();
  spec.damping.kind = DampingSpec::Kind::kFrequencies;
  spec.damping.frequency_a_hz = 2.0;
  spec.damping.frequency_b_hz = 20.0;
  auto f = Structure::Build(spec);
  ASSERT_TRUE(f);
  const double wa = 2 * std::numbers::pi * 2.0;
  EXPECT_NEAR(f->rayleigh().alpha / (2 * wa) + f->rayleigh().beta * wa / 2, 0.02, 1e-12);
}

TEST(Structure, BumperDofsFollowTheList) {
  ModelSpec spec = testing::PaperModel();
  spec.bumpers = {testing::Bumper(7, 1e-4), testing::Bumper(3, 1e-4)};
  const Structure s = Structure::Build(spec).value();
  ASSERT_EQ(s.bumper_dofs().size(), 2u);
  EXPECT_EQ(s.bumper_dofs()[0], s.TranslationDof(7));
  EXPECT_EQ(s.bumper_dofs()[1], s.TranslationDof(3));
  EXPECT_EQ(s.bumper_dof(), s.TranslationDof(7));
}

TEST(Structure, InvalidSpecsAreErrorsNamingTheKey) {
  ModelSpec spec = testing::PaperModel();
  spec.bumpers[0].node = 12;
  auto s = Structure::Build(spec);
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().find("bumpers[0].node"), std::string::npos);
  spec = testing::PaperModel();
  spec.bumpers = {testing::Bumper(3, 1e-4), testing::Bumper(7, 1e-4), testing::Bumper(3, 1e-4)};
  s = Structure::Build(spec);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error(), "bumpers[2].node: 3 has a bumper already (bumpers[0])");
  spec.bumpers.assign(kMaxBumpers + 1, BumperSpec{});
  for (int i = 0; i <= kMaxBumpers; ++i) spec.bumpers[i].node = i + 2;
  s = Structure::Build(spec);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error(), "bumpers: at most 6 bumpers (got 7)");
  spec.bumpers.clear();
  EXPECT_FALSE(Structure::Build(spec));
  spec.bumpers = {testing::Bumper(3, 1e-4, -0.1)};
  s = Structure::Build(spec);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error(), "bumpers[0].gap: must be > 0");
  spec = testing::PaperModel();
  spec.supports.clear();
  s = Structure::Build(spec);
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().find("rigid-body"), std::string::npos);
  spec = testing::PaperModel();
  spec.pipe.span = -1;
  s = Structure::Build(spec);
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().find("pipe.span"), std::string::npos);
}

}  // namespace
}  // namespace vida::model
