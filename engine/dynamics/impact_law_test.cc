#include "engine/dynamics/impact_law.h"

#include <gtest/gtest.h>

#include <cmath>

#include "engine/dynamics/simulate.h"
#include "engine/model/structure.h"
#include "engine/testing/test_models.h"

namespace vida::dynamics {
namespace {

// A velocity state of the paper span with every DOF moving (deterministic, no symmetry).
Vec SomeVelocities(Index n) {
  Vec v(n);
  for (Index i = 0; i < n; ++i) v(i) = std::sin(1.7 * static_cast<double>(i) + 0.3);
  return v;
}

class MassImpulse : public ::testing::TestWithParam<double> {};

TEST_P(MassImpulse, LossIsHalfOneMinusESquaredTimesEffectiveMassTimesVSquared) {
  const double e = GetParam();
  const model::Structure s = model::Structure::Build(testing::PaperModel()).value();
  const Mat& m = s.mass();
  const MassImpulseLaw law;
  for (const Index g : {s.bumper_dof(), s.TranslationDof(3), s.TranslationDof(2)}) {
    const Vec v = SomeVelocities(m.rows());
    // The jump itself, applied here: the struck node leaves at -e times its incoming velocity.
    const Vec d = law.Direction(m, g);
    const Vec after = v + d * (-(1.0 + e) * v(g) / d(g));
    EXPECT_NEAR(after(g), -e * v(g), 1e-14 * std::abs(v(g)));
    const double de = 0.5 * after.dot(m * after) - 0.5 * v.dot(m * v);
    Vec eg = Vec::Zero(m.rows());
    eg(g) = 1.0;
    const double m_star = 1.0 / eg.dot(m.ldlt().solve(eg));
    const double closed = -0.5 * (1.0 - e * e) * m_star * v(g) * v(g);
    // The difference of the two kinetic energies loses digits to cancellation: measured
    // agreement 1.2e-12 J on a kinetic energy of ~1e4 J (~1e-16 of it).
    const double tol = 1e-15 * v.dot(m * v);
    EXPECT_LE(de, tol);
    EXPECT_NEAR(de, closed, tol) << "g=" << g << " e=" << e;
    EXPECT_NEAR(law.EnergyChange(m, g, v, e), closed, tol);
    EXPECT_LE(law.EnergyChange(m, g, v, e), 0.0);
  }
}

INSTANTIATE_TEST_SUITE_P(Cors, MassImpulse, ::testing::Values(0.0, 0.25, 0.5, 0.75, 1.0));

TEST(NodalVelocity, FlipsOnlyTheNodeAndCanAddEnergy) {
  const model::Structure s = model::Structure::Build(testing::PaperModel()).value();
  const Mat& m = s.mass();
  const NodalVelocityLaw law;
  const Index g = s.bumper_dof();
  // The node moves up while its neighbours' translations move down: through the positive
  // consistent-mass coupling M_gj, flipping only the node's velocity adds kinetic energy.
  Vec v = Vec::Zero(m.rows());
  v(g) = 1.0;
  v(s.TranslationDof(4)) = -1.0;
  v(s.TranslationDof(6)) = -1.0;
  for (const double e : {0.5, 1.0}) {
    const Vec d = law.Direction(m, g);
    EXPECT_EQ((d.array() != 0).count(), 1);
    const double de = law.EnergyChange(m, g, v, e);
    double coupling = 0;
    for (Index j = 0; j < m.rows(); ++j)
      if (j != g) coupling += m(g, j) * v(j);
    const double formula = -0.5 * (1 - e * e) * m(g, g) * v(g) * v(g) - (1 + e) * v(g) * coupling;
    EXPECT_GT(de, 0.0) << "e=" << e;
    EXPECT_NEAR(de, formula, 1e-12 * std::abs(formula));
  }
}

TEST(NodalVelocity, GainsEnergyInARunAndTheEventsShowIt) {
  // The paper span under a synthetic record at COR 0.9: some nodal-velocity impacts add
  // energy (measured: 119 of 615, up to 0.027 J), each event's energy change is visible;
  // the mass-impulse law never gains.
  const model::Structure s = model::Structure::Build(testing::PaperModel()).value();
  const motion::Record r = motion::Scaled(testing::SyntheticRecord(6.0, 7, 0.005), 2.0);
  for (const char* name : {"nodal_velocity", "mass_impulse"}) {
    SimulationOptions o;
    o.cor = 0.9;
    o.impact_law = *MakeImpactLaw(name);
    o.keep_events = true;
    const SimulationResult res = MakeIntegrator(s, IntegratorKind::kExact)->Run(r, o, {});
    ASSERT_TRUE(res.ok);
    long gains = 0;
    double sum = 0;
    for (const ImpactEvent& ev : res.events) {
      EXPECT_EQ(ev.node, 5);
      if (ev.kind == ImpactEvent::Kind::kSeparation) continue;
      sum += ev.energy_change;
      if (ev.energy_change > 1e-9 * res.e_in) ++gains;
    }
    // The events' changes are the impacts' whole share of the balance.
    EXPECT_NEAR(-sum, res.e_imp, 1e-9 * res.e_in) << name;
    if (std::string(name) == "nodal_velocity") {
      EXPECT_GT(gains, 0);
    } else {
      EXPECT_EQ(gains, 0);
    }
  }
}

TEST(ImpactLawRegistry, FindsEachLawByNameAndSuggestsOnAMiss) {
  for (const std::string& name : ImpactLawNames()) {
    const auto law = MakeImpactLaw(name);
    ASSERT_TRUE(law) << name;
    EXPECT_EQ((*law)->name(), name);
  }
  EXPECT_EQ(ImpactLawList(), "mass_impulse, nodal_velocity");
  EXPECT_EQ(&DefaultImpactLaw(), *MakeImpactLaw("mass_impulse"));
  const auto miss = MakeImpactLaw("mass_impuls");
  ASSERT_FALSE(miss);
  EXPECT_EQ(miss.error(),
            "unknown impact law 'mass_impuls' (did you mean mass_impulse?); one of mass_impulse, "
            "nodal_velocity");
  const auto far = MakeImpactLaw("hertz");
  ASSERT_FALSE(far);
  EXPECT_EQ(far.error().find("did you mean"), std::string::npos);
}

}  // namespace
}  // namespace vida::dynamics
