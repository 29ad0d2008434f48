#include "engine/dynamics/newmark_integrator.h"

#include <cmath>

#include <gtest/gtest.h>

#include "engine/dynamics/exact_integrator.h"
#include "engine/dynamics/simulate.h"
#include "engine/model/structure.h"
#include "engine/testing/test_models.h"

namespace vida::dynamics {
namespace {

model::Structure Paper() { return model::Structure::Build(testing::PaperModel()).value(); }

double FinalDisplacement(const Integrator& in, const motion::Record& r, const SimulationOptions& o) {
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
    EXPECT_NEAR(order, 2.0, 0.15) << "between dt index " << i << " and " << i + 1;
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
  EXPECT_LT(std::abs(rep->result.energy_balance_residual), 1e-3);
}

class ShortImpactCase : public ::testing::TestWithParam<std::tuple<double, double>> {};

TEST_P(ShortImpactCase, AgreesWithExactOnImpactCountAndEnergy) {
  // A short resonant burst, then free decay: rebounds whose flights the 1e-5 s step resolves
  // (v_min = 1 cm/s ends each chatter sequence before flights get shorter than a few steps).
  const auto [gap, cor] = GetParam();
  model::ModelSpec spec = testing::PaperModel();
  spec.bumper.v_min = 0.01;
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
  EXPECT_LE(std::abs(nm.n_imp - ex.n_imp), 0.01 * ex.n_imp);
  EXPECT_EQ(nm.n_contacts, ex.n_contacts);
  EXPECT_NEAR(nm.e_imp / ex.e_imp, 1.0, 0.01);
  EXPECT_NEAR(nm.e_in / ex.e_in, 1.0, 0.01);
}

INSTANTIATE_TEST_SUITE_P(DesignPoints, ShortImpactCase,
                         ::testing::Values(std::make_tuple(0.02, 0.3), std::make_tuple(0.02, 0.6),
                                           std::make_tuple(0.015, 0.3), std::make_tuple(0.03, 0.3),
                                           std::make_tuple(0.03, 0.6)));

}  // namespace
}  // namespace vida::dynamics
