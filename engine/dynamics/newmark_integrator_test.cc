#include "engine/dynamics/newmark_integrator.h"

#include <gtest/gtest.h>

#include <cmath>

#include "engine/dynamics/exact_integrator.h"
#include "engine/dynamics/simulate.h"
#include "engine/model/structure.h"
#include "engine/testing/test_models.h"

namespace vida::dynamics {
namespace {

model::Structure Paper() { return model::Structure::Build(testing::PaperModel()).value(); }

double FinalDisplacement(const Integrator& in, const motion::Record& r,
                         const SimulationOptions& o) {
  double last = 0;
  in.Run(r, o, [&](const HistorySample& s) { last = s.disp; });
  return last;
}

TEST(NewmarkIntegrator, ConvergesToExactWithOrderTwo) {
  const model::Structure s = Paper();
  const motion::Record r = motion::Harmonic(2.0, 2.0, 1.0, 0.005);
  SimulationOptions o;
  o.gap = 1e3;
  o.free_decay = false;
  const double exact = FinalDisplacement(ExactIntegrator(s), r, o);
  const NewmarkIntegrator nm(s);
  std::vector<double> err;
  for (double dt : {1e-3, 5e-4, 2.5e-4, 1.25e-4}) {
    o.newmark_dt = dt;
    err.push_back(std::abs(FinalDisplacement(nm, r, o) - exact));
  }
  for (size_t i = 0; i + 1 < err.size(); ++i) {
    const double order = std::log2(err[i] / err[i + 1]);
    EXPECT_NEAR(order, 2.0, 2e-3) << "between dt index " << i << " and "
                                  << i + 1;  // measured <= 2e-4
  }
}

TEST(NewmarkIntegrator, EnergyBalanceAtTheReferenceStep) {
  const model::Structure s = Paper();
  const motion::Record r = testing::SyntheticRecord(6.0, 9);
  SimulationOptions o;
  o.gap = 0.05;
  o.cor = 0.5;
  o.integrator = IntegratorKind::kNewmark;
  o.newmark_dt = 1e-5;
  const auto rep = Simulate(s, r, Intensity{2.0, 1, {}}, o);
  ASSERT_TRUE(rep);
  ASSERT_TRUE(rep->result.ok) << rep->result.message;
  EXPECT_GT(rep->result.n_imp, 0);
  // Trapezoidal e_in and e_dam are the average-acceleration scheme's own energy: it balances
  // to round-off (measured 3.8e-12; a rectangle-rule e_in leaves ~2e-5).
  EXPECT_LT(std::abs(rep->result.energy_balance_residual), 4e-11);
}

class ShortImpactCase : public ::testing::TestWithParam<std::tuple<double, double>> {};

TEST_P(ShortImpactCase, AgreesWithExactOnImpactCountAndEnergy) {
  // A short resonant burst, then free decay: rebounds whose flights the 1e-5 s step resolves
  // (v_min = 1 cm/s ends each chatter sequence before flights get shorter than a few steps).
  const auto [gap, cor] = GetParam();
  model::ModelSpec spec = testing::PaperModel();
  spec.bumpers[0].v_min = 0.01;
  spec.bumpers[0].count_speed = 0.01;
  const model::Structure s = model::Structure::Build(spec).value();
  const motion::Record r = motion::Harmonic(3.0, 4.2, 1.2, 0.001);
  SimulationOptions o;
  o.gap = gap;
  o.cor = cor;
  const SimulationResult ex = ExactIntegrator(s).Run(r, o, {});
  o.newmark_dt = 1e-5;
  const SimulationResult nm = NewmarkIntegrator(s).Run(r, o, {});
  ASSERT_TRUE(ex.ok && nm.ok) << ex.message << nm.message;
  ASSERT_GE(ex.n_imp, 50);
  // Measured over the five points: |n_imp difference| <= 1 (a late rebound of a chatter
  // sequence, whose flight the step barely resolves), e_imp within 1.4e-4, e_in within 3.8e-6,
  // Newmark's energy balance within 7.8e-9. (An exact count is checked by
  // OneGrazingImpactIsCountedOnceAsByTheExactIntegrator.)
  EXPECT_LE(std::abs(nm.n_imp - ex.n_imp), 1);
  EXPECT_EQ(nm.n_contacts, ex.n_contacts);
  EXPECT_NEAR(nm.e_imp / ex.e_imp, 1.0, 1.5e-3);
  EXPECT_NEAR(nm.e_in / ex.e_in, 1.0, 4e-5);
  EXPECT_LT(std::abs(nm.energy_balance_residual), 8e-8);
}

SimulationResult RunSingleImpact(IntegratorKind kind, double cor) {
  const testing::SingleImpactCase c = testing::SingleImpact();
  const model::Structure s = model::Structure::Build(c.spec).value();
  SimulationOptions o;
  o.gap = c.gap;
  o.cor = cor;
  o.free_decay = false;
  o.keep_events = true;
  o.newmark_dt = 1e-5;
  return MakeIntegrator(s, kind)->Run(c.record, o, {});
}

TEST(NewmarkIntegrator, OneGrazingImpactIsCountedOnceAsByTheExactIntegrator) {
  const double cor = 0.25;
  const SimulationResult ex = RunSingleImpact(IntegratorKind::kExact, cor);
  const SimulationResult nm = RunSingleImpact(IntegratorKind::kNewmark, cor);
  ASSERT_TRUE(ex.ok && nm.ok) << ex.message << nm.message;
  EXPECT_EQ(nm.n_imp, 1);
  EXPECT_EQ(nm.n_contacts, 1);
  ASSERT_FALSE(nm.events.empty());
  const ImpactEvent& a = ex.events.front();
  const ImpactEvent& b = nm.events.front();
  ASSERT_EQ(b.kind, ImpactEvent::Kind::kImpact);
  EXPECT_EQ(b.side, a.side);
  // The 1e-5 s step locates the impact to 6e-9 s and its speed to 6.1e-7 (relative), measured.
  EXPECT_NEAR(b.t, a.t, 6e-8);
  EXPECT_NEAR(b.v_before / a.v_before, 1.0, 6e-6);
  EXPECT_NEAR(b.v_after, -cor * b.v_before, 1e-15);  // measured 1.4e-17 m/s
  EXPECT_NEAR(nm.e_in / ex.e_in, 1.0, 2e-7);         // measured 1.7e-8
}

class NewmarkRestitution : public ::testing::TestWithParam<double> {};

TEST_P(NewmarkRestitution, MeasuredEqualsGiven) {
  const double cor = GetParam();
  const SimulationResult nm = RunSingleImpact(IntegratorKind::kNewmark, cor);
  ASSERT_TRUE(nm.ok) << nm.message;
  const model::Structure s = model::Structure::Build(testing::SingleImpact().spec).value();
  // e_g^T M^-1 e_g: the node's flexibility to an impulse.
  Vec e = Vec::Zero(s.dofs());
  e(s.bumper_dof()) = 1;
  const double w = e.dot(s.mass().ldlt().solve(e));
  long impacts = 0;
  double loss = 0;
  for (const ImpactEvent& ev : nm.events) {
    if (ev.kind == ImpactEvent::Kind::kImpact) {
      ++impacts;
      EXPECT_NEAR(-ev.v_after / ev.v_before, cor, 1e-15);  // measured <= 1.1e-16
      loss += 0.5 * (1 - cor * cor) * ev.v_before * ev.v_before / w;
    } else if (ev.kind == ImpactEvent::Kind::kContact) {
      loss += 0.5 * ev.v_before * ev.v_before / w;
    }
  }
  EXPECT_GE(impacts, 1);
  EXPECT_EQ(impacts, nm.n_imp);
  // Eq. (15) summed over the events equals the closed-form loss of each (measured <= 7.2e-14).
  EXPECT_NEAR(nm.e_imp / loss, 1.0, 7e-13);
}

INSTANTIATE_TEST_SUITE_P(Cors, NewmarkRestitution, ::testing::Values(0.0, 0.25, 0.5, 0.75, 1.0));

INSTANTIATE_TEST_SUITE_P(DesignPoints, ShortImpactCase,
                         ::testing::Values(std::make_tuple(0.02, 0.3), std::make_tuple(0.02, 0.6),
                                           std::make_tuple(0.015, 0.3), std::make_tuple(0.03, 0.3),
                                           std::make_tuple(0.03, 0.6)));

}  // namespace
}  // namespace vida::dynamics
