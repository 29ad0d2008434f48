// The exact integrator's results frozen before its speed-up (docs/performance.md): the bench case
// (bench/bench_simulate.cc: 100 s synthetic record, Sa(T1) = 1.3 g and 2 g), and shared real
// records with other gaps, CORs, impact laws, v_min and bumper sets. Counts must be identical
// and every energy, peak, time and demand equal to 1e-9 relative, 1e-12 absolute near zero
// (issue 27's gate, the reference's own accuracy: docs/performance.md).
//
// The goldens were printed (%a) by this test at commit 2763712 (main before the speed-up) and
// re-recorded for issue 27: in its round 3 (transitions at trial times from tables, equal to the
// closed forms to a few units in the last place; at most 3.9e-10 relative from 2763712's) and
// its round 4 (Newton's start in event location, other forms of the energy terms): the values
// differ from round 3's by at most 1.7e-10 and from 2763712's by at most 2.3e-10 relative
// (impulse sum, irpinia), counts identical (docs/performance.md lists them).
// Run it with VIDA_PRINT_GOLDEN=1 to print the current values in the same form.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "config/record_io.h"
#include "engine/dynamics/simulate.h"
#include "engine/model/structure.h"
#include "engine/motion/synthetic.h"
#include "engine/testing/test_models.h"
#include "tests/shared_data.h"

namespace vida::dynamics {
namespace {

// bench/bench_simulate.cc's record (its model is testing::PaperModel()).
motion::Record BenchRecord() {
  motion::SyntheticOptions o;
  o.duration = 100.0;
  o.dt = 0.005;
  o.seed = 2023;
  o.strong_fraction = 0.7;
  return motion::GenerateSynthetic(
             motion::TargetSpectrum::Ntc({0.551, 2.339, 0.547, 'A', 1, 0.05}).value(), o)
      .record;
}

struct Case {
  const char* name;
  const char* record;  // "bench" or a file of ../shared/records
  double sa_g, gap, cor;
  const char* law;
  std::vector<int> nodes;  // bumper nodes
  double v_min;
};

struct Golden {
  long n_imp, n_imp_all, n_episodes, n_contacts, steps;
  double e_in, e_dam, e_imp, e_kin, e_strain, contact_time, max_abs_disp, decay_time,
      max_impact_speed, impulse_sum, max_bending_stress, max_support_force;
};

const std::vector<Case>& Cases() {
  static const std::vector<Case> c = {
      {"bench_sa1_3", "bench", 1.3, 0.064, 0.49, "mass_impulse", {5}, 1e-4},
      {"bench_sa2", "bench", 2.0, 0.064, 0.49, "mass_impulse", {5}, 1e-4},
      {"loma_cls000",
       "Loma_Prieta_1989/RSN753_LOMAP_CLS000.AT2",
       1.5,
       0.05,
       0.7,
       "mass_impulse",
       {5},
       1e-4},
      {"rinaldi228", "Northridge_1994/Rinaldi228.AT2", 2.5, 0.04, 0.3, "mass_impulse", {5}, 1e-4},
      {"landers_nodal",
       "Landers_1992/RSN879_LANDERS_LCN260.AT2",
       1.0,
       0.064,
       0.49,
       "nodal_velocity",
       {5},
       1e-4},
      {"elcentro_plastic",
       "Imperial_Valley_1940/elCentro.AT2",
       2.0,
       0.06,
       0.0,
       "mass_impulse",
       {5},
       1e-4},
      {"irpinia",
       "Irpinia_1980/RSN288_ITALY_A-BRZ000.AT2",
       1.5,
       0.05,
       0.9,
       "mass_impulse",
       {5},
       1e-4},
      {"scs052_vmin",
       "Northridge_1994/RSN1084_NORTHR_SCS052.AT2",
       2.0,
       0.05,
       0.5,
       "mass_impulse",
       {5},
       0.05},
      {"friuli_pair",
       "Friuli_1976/RSN125_FRIULI.A_A-TMZ000.AT2",
       1.5,
       0.04,
       0.5,
       "mass_impulse",
       {3, 7},
       1e-4},
      {"e06_three",
       "Imperial_Valley_1979/RSN181_IMPVALL.H_H-E06140.AT2",
       1.8,
       0.05,
       0.6,
       "mass_impulse",
       {3, 5, 7},
       1e-3},
  };
  return c;
}

// Recorded from commit 2763712, in Cases() order.
const std::vector<Golden>& Goldens() {
  static const std::vector<Golden> g = {
#include "tests/exact_golden_values.inc"
  };
  return g;
}

SimulationResult RunCase(const Case& c) {
  model::ModelSpec spec = testing::PaperModel();
  spec.bumpers.clear();
  for (const int n : c.nodes) spec.bumpers.push_back(testing::Bumper(n, c.v_min));
  const model::Structure s = model::Structure::Build(spec).value();
  motion::Record rec;
  if (std::string(c.record) == "bench") {
    rec = BenchRecord();
  } else {
    auto r = config::ReadRecord(std::string(VIDA_SHARED_DIR) + "/records/" + c.record);
    EXPECT_TRUE(static_cast<bool>(r)) << c.record << ": " << r.error();
    if (!r) return {};
    rec = *r;
  }
  SimulationOptions o;
  o.gap = c.gap;
  o.cor = c.cor;
  o.impact_law = *MakeImpactLaw(c.law);
  Intensity in;
  in.sa_g = c.sa_g;
  return Simulate(s, rec, in, o).value().result;
}

void Print(const Case& c, const SimulationResult& r) {
  std::printf(
      "    // %s\n    {%ld, %ld, %ld, %ld, %ld, %a, %a, %a, %a, %a, %a, %a, %a, %a, %a, %a, %a},\n",
      c.name, r.n_imp, r.n_imp_all, r.n_episodes, r.n_contacts, r.steps, r.e_in, r.e_dam, r.e_imp,
      r.e_kin, r.e_strain, r.contact_time, r.max_abs_disp, r.decay_time, r.max_impact_speed,
      r.impulse_sum, r.max_bending_stress, r.max_support_force);
}

class ExactGolden : public ::testing::TestWithParam<size_t> {};

// Equal to 1e-9 of `scale` (the value itself, or E_in for the end state's energies), or to
// 1e-12 absolute near zero.
#define VIDA_EXPECT_REL(actual, expected, scale) \
  EXPECT_NEAR(actual, expected, std::max(1e-9 * std::abs(scale), 1e-12)) << #actual

TEST_P(ExactGolden, CountsIdenticalValuesTo1e9) {
  const Case& c = Cases()[GetParam()];
  if (std::string(c.record) != "bench")
    VIDA_REQUIRE_SHARED(std::string(VIDA_SHARED_DIR) + "/records/" + c.record);
  const SimulationResult r = RunCase(c);
  ASSERT_TRUE(r.ok) << r.message;
  if (std::getenv("VIDA_PRINT_GOLDEN")) Print(c, r);
  ASSERT_EQ(Goldens().size(), Cases().size());
  const Golden& g = Goldens()[GetParam()];
  EXPECT_EQ(r.n_imp, g.n_imp);
  EXPECT_EQ(r.n_imp_all, g.n_imp_all);
  EXPECT_EQ(r.n_episodes, g.n_episodes);
  EXPECT_EQ(r.n_contacts, g.n_contacts);
  EXPECT_EQ(r.steps, g.steps);
  VIDA_EXPECT_REL(r.e_in, g.e_in, g.e_in);
  VIDA_EXPECT_REL(r.e_dam, g.e_dam, g.e_dam);
  VIDA_EXPECT_REL(r.e_imp, g.e_imp, g.e_imp);
  // At rest after the free decay the end state's energies are ~1e-6 of E_in: compared on
  // the scale of E_in.
  VIDA_EXPECT_REL(r.e_kin, g.e_kin, g.e_in);
  VIDA_EXPECT_REL(r.e_strain, g.e_strain, g.e_in);
  VIDA_EXPECT_REL(r.contact_time, g.contact_time, g.contact_time);
  VIDA_EXPECT_REL(r.max_abs_disp, g.max_abs_disp, g.max_abs_disp);
  VIDA_EXPECT_REL(r.decay_time, g.decay_time, g.decay_time);
  VIDA_EXPECT_REL(r.max_impact_speed, g.max_impact_speed, g.max_impact_speed);
  VIDA_EXPECT_REL(r.impulse_sum, g.impulse_sum, g.impulse_sum);
  VIDA_EXPECT_REL(r.max_bending_stress, g.max_bending_stress, g.max_bending_stress);
  VIDA_EXPECT_REL(r.max_support_force, g.max_support_force, g.max_support_force);
}

INSTANTIATE_TEST_SUITE_P(FrozenBeforeTheSpeedUp, ExactGolden,
                         ::testing::Range<size_t>(0, Cases().size()),
                         [](const auto& i) { return std::string(Cases()[i.param].name); });

}  // namespace
}  // namespace vida::dynamics
