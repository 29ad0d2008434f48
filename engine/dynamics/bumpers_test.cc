// Bumpers as a list: one-bumper results unchanged bit for bit, two symmetric bumpers that see
// the same, tallies that add up to the totals.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "engine/dynamics/exact_integrator.h"
#include "engine/dynamics/simulate.h"
#include "engine/model/structure.h"
#include "engine/testing/test_models.h"

namespace vida::dynamics {
namespace {

// Results of the code before bumpers became a list (commit e7ae504, recorded with %a): the
// paper span, gap 0.064 m, COR 0.5, Newmark dt 5e-5 s, free decay on; "synthetic" is
// SyntheticRecord(6 s, seed 7) x 2, "harmonic" 4 m/s^2 at 4 Hz for 4 s sampled at 1 ms. That
// code counted every rebound above v_min as n_imp: n_imp_all today.
struct Golden {
  const char* record;
  const char* integrator;
  const char* law;
  long n_imp_all, n_contacts;
  double contact_time, e_in, e_dam, e_imp, e_kin, e_strain, max_abs_disp;
  long steps;
  friend void PrintTo(const Golden& g, std::ostream* os) {
    *os << g.record << "/" << g.integrator << "/" << g.law;
  }
};
constexpr Golden kGolden[] = {
    {"synthetic", "exact", "mass_impulse", 149, 13, 0x1.31e3db577766bp-3, 0x1.59096807ef9fap+14,
     0x1.54e4a4578d3ddp+14, 0x1.092b4fe83606fp+8, 0x1.4b0c1f2757c9ap-6, 0x1.bfff9cd88d59p-10,
     0x1.0624dd2f1aabap-4, 3012},
    {"synthetic", "exact", "nodal_velocity", 145, 12, 0x1.12623137265bap-3, 0x1.58e83c2244159p+14,
     0x1.4bf67a93c4067p+14, 0x1.9e355fc0d0e3p+9, 0x1.05a46d079d9b2p-6, 0x1.8d8caeab58c54p-8,
     0x1.0624dd2f1ab24p-4, 3010},
    {"synthetic", "newmark", "mass_impulse", 93, 13, 0x1.31cf187529f74p-3, 0x1.59093041ad59dp+14,
     0x1.54e2d1d187921p+14, 0x1.09924f3c09e5dp+8, 0x1.4b078ba65758ep-6, 0x1.c023174c0b012p-10,
     0x1.0624ecb3d4597p-4, 301200},
    {"synthetic", "newmark", "nodal_velocity", 129, 12, 0x1.124c99ad9fb8dp-3, 0x1.58e802d9c17dep+14,
     0x1.4bf5cbf6ac281p+14, 0x1.9e440aaad6588p+9, 0x1.059e2acec4d9p-6, 0x1.8d9970f771b25p-8,
     0x1.0624df8c2a913p-4, 301000},
    {"harmonic", "exact", "mass_impulse", 403, 37, 0x1.75a4daf99f706p-2, 0x1.3e8c77aa040e6p+15,
     0x1.3bb2292331322p+15, 0x1.6d1cd8318a284p+8, 0x1.41af3081dfa02p-5, 0x1.76f9990bc22ep-10,
     0x1.0624dd2f1aa7cp-4, 14902},
    {"harmonic", "exact", "nodal_velocity", 371, 32, 0x1.3c78b1d9c0bp-2, 0x1.40089c417b802p+15,
     0x1.36761d454e5b1p+15, 0x1.324d41a32723dp+10, 0x1.269a4026a330ep-5, 0x1.42b7fbf94cfp-8,
     0x1.0624dd2f1aae3p-4, 14896},
    {"harmonic", "newmark", "mass_impulse", 266, 37, 0x1.757d13b348065p-2, 0x1.3e8cb05bfa9fp+15,
     0x1.3bb14b3990a4ap+15, 0x1.6da884e269166p+8, 0x1.477c9638ccb67p-5, 0x1.e46ffed8b90aap-12,
     0x1.0624ea70bea24p-4, 298100},
    {"harmonic", "newmark", "nodal_velocity", 328, 32, 0x1.3c50f1438eed3p-2, 0x1.40094db5bbac1p+15,
     0x1.36761f7c0547cp+15, 0x1.3263281a6d75ap+10, 0x1.2111ca32dd55fp-5, 0x1.74193f615e638p-8,
     0x1.0624df47cd5cfp-4, 297900},
};

class OneBumper : public ::testing::TestWithParam<Golden> {};

TEST_P(OneBumper, ResultsAreUnchangedBitForBit) {
  const Golden& g = GetParam();
  const model::Structure s = model::Structure::Build(testing::PaperModel()).value();
  const motion::Record r = std::string(g.record) == "synthetic"
                               ? motion::Scaled(testing::SyntheticRecord(6.0, 7, 0.005), 2.0)
                               : motion::Harmonic(4.0, 4.0, 4.0, 0.001);
  SimulationOptions o;
  o.integrator =
      std::string(g.integrator) == "exact" ? IntegratorKind::kExact : IntegratorKind::kNewmark;
  o.impact_law = *MakeImpactLaw(g.law);
  o.newmark_dt = 5e-5;
  o.gap = 0.064;
  o.cor = 0.5;
  const SimulationResult res = MakeIntegrator(s, o.integrator)->Run(r, o, {});
  ASSERT_TRUE(res.ok) << res.message;
  EXPECT_EQ(res.n_imp_all, g.n_imp_all);
  EXPECT_LE(res.n_imp, res.n_imp_all);
  EXPECT_EQ(res.n_contacts, g.n_contacts);
  EXPECT_EQ(res.steps, g.steps);
  EXPECT_EQ(res.contact_time, g.contact_time);
  EXPECT_EQ(res.e_in, g.e_in);
  // The exact integrator's energy integrals at an arbitrary time
  // come from At()'s factors by identities (Oscillator::WithIntegrals) instead of five more libm
  // calls; the motion is the same bit for bit, E_dam equal to 1e-12 relative (measured 1e-16).
  EXPECT_NEAR(res.e_dam, g.e_dam, 1e-12 * std::abs(g.e_dam));
  EXPECT_EQ(res.e_imp, g.e_imp);
  EXPECT_EQ(res.e_kin, g.e_kin);
  EXPECT_EQ(res.e_strain, g.e_strain);
  EXPECT_EQ(res.max_abs_disp, g.max_abs_disp);
  // The one tally is the totals.
  ASSERT_EQ(res.bumpers.size(), 1u);
  EXPECT_EQ(res.bumpers[0].node, 5);
  EXPECT_EQ(res.bumpers[0].n_imp, res.n_imp);
  EXPECT_EQ(res.bumpers[0].n_imp_all, res.n_imp_all);
  EXPECT_EQ(res.bumpers[0].n_episodes, res.n_episodes);
  EXPECT_EQ(res.bumpers[0].n_contacts, res.n_contacts);
  EXPECT_EQ(res.bumpers[0].e_imp, res.e_imp);
  EXPECT_EQ(res.bumpers[0].contact_time, res.contact_time);
  EXPECT_EQ(res.bumpers[0].max_abs_disp, res.max_abs_disp);
}

INSTANTIATE_TEST_SUITE_P(PaperSpan, OneBumper, ::testing::ValuesIn(kGolden), [](const auto& i) {
  return std::string(i.param.record) + "_" + i.param.integrator + "_" + i.param.law;
});

// The paper span (symmetric: 8 elements, equal supports at nodes 1 and 9) with bumpers at the
// mirror nodes 3 and 7, under a uniform harmonic ground acceleration (a symmetric load).
model::Structure SymmetricPair() {
  model::ModelSpec spec = testing::PaperModel();
  spec.bumpers = {testing::Bumper(3, 1e-4), testing::Bumper(7, 1e-4)};
  return model::Structure::Build(spec).value();
}

struct PairCase {
  IntegratorKind integrator;
  const char* law;
  friend void PrintTo(const PairCase& c, std::ostream* os) {
    *os << Name(c.integrator) << "/" << c.law;
  }
};

class SymmetricPairOfBumpers : public ::testing::TestWithParam<PairCase> {};

TEST_P(SymmetricPairOfBumpers, SeeTheSameAndTheBalanceCloses) {
  const PairCase& c = GetParam();
  const model::Structure s = SymmetricPair();
  SimulationOptions o;
  o.integrator = c.integrator;
  o.impact_law = *MakeImpactLaw(c.law);
  o.gap = 0.04;
  o.cor = 0.5;
  const motion::Record r = motion::Harmonic(3.0, 4.0, 3.0, 0.001);
  const SimulationResult res = MakeIntegrator(s, o.integrator)->Run(r, o, {});
  ASSERT_TRUE(res.ok) << res.message;
  ASSERT_EQ(res.bumpers.size(), 2u);
  const BumperTally& a = res.bumpers[0];
  const BumperTally& b = res.bumpers[1];
  EXPECT_EQ(a.node, 3);
  EXPECT_EQ(b.node, 7);
  // Both bumpers work: chatter ending in sustained contact, several times.
  EXPECT_GT(a.n_imp, 100);
  EXPECT_GT(a.n_contacts, 10);
  EXPECT_EQ(a.n_imp, b.n_imp);
  EXPECT_EQ(a.n_contacts, b.n_contacts);
  // Measured, relative: exact e_imp 1.1e-12, contact time 3.9e-12, peak 3e-14; Newmark
  // 2.2e-10, 0, 9e-11.
  const bool exact = c.integrator == IntegratorKind::kExact;
  const double rel = exact ? 4e-11 : 3e-9;
  EXPECT_NEAR(a.e_imp, b.e_imp, rel * a.e_imp);
  EXPECT_NEAR(a.contact_time, b.contact_time, rel * a.contact_time);
  EXPECT_NEAR(a.max_abs_disp, b.max_abs_disp, rel * a.max_abs_disp);
  // The totals are the sums (and the maximum).
  EXPECT_EQ(res.n_imp, a.n_imp + b.n_imp);
  EXPECT_EQ(res.n_contacts, a.n_contacts + b.n_contacts);
  EXPECT_NEAR(res.e_imp, a.e_imp + b.e_imp, 1e-12 * res.e_imp);
  EXPECT_NEAR(res.contact_time, a.contact_time + b.contact_time, 1e-12 * res.contact_time);
  EXPECT_EQ(res.max_abs_disp, std::max(a.max_abs_disp, b.max_abs_disp));
  // Energy balance (Eq. 16): measured 1.3e-13 (exact) and 1.4e-9 (Newmark at 1e-5 s).
  EXPECT_LT(std::abs(res.energy_balance_residual), exact ? 1e-12 : 2e-8);
}

INSTANTIATE_TEST_SUITE_P(BothIntegrators, SymmetricPairOfBumpers,
                         ::testing::Values(PairCase{IntegratorKind::kExact, "mass_impulse"},
                                           PairCase{IntegratorKind::kExact, "nodal_velocity"},
                                           PairCase{IntegratorKind::kNewmark, "mass_impulse"},
                                           PairCase{IntegratorKind::kNewmark, "nodal_velocity"}),
                         [](const auto& i) {
                           return std::string(Name(i.param.integrator)) + "_" + i.param.law;
                         });

TEST(Bumpers, ABumperOutOfReachChangesNothing) {
  // A second bumper whose own gap is never reached: every event is the first bumper's, in
  // the same mode sets as without it, so the results are the same to the bit.
  model::ModelSpec spec = testing::PaperModel();
  const model::Structure one = model::Structure::Build(spec).value();
  spec.bumpers.push_back(testing::Bumper(3, 1e-4, 10.0));
  const model::Structure two = model::Structure::Build(spec).value();
  const motion::Record r = motion::Scaled(testing::SyntheticRecord(6.0, 7, 0.005), 2.0);
  SimulationOptions o;
  o.keep_events = true;
  const SimulationResult a = ExactIntegrator(one).Run(r, o, {});
  const SimulationResult b = ExactIntegrator(two).Run(r, o, {});
  ASSERT_TRUE(a.ok && b.ok);
  EXPECT_GT(a.n_imp, 50);
  EXPECT_EQ(b.n_imp, a.n_imp);
  EXPECT_EQ(b.n_contacts, a.n_contacts);
  EXPECT_EQ(b.e_imp, a.e_imp);
  EXPECT_EQ(b.e_in, a.e_in);
  ASSERT_EQ(b.bumpers.size(), 2u);
  EXPECT_EQ(b.bumpers[1].n_imp, 0);
  EXPECT_EQ(b.bumpers[1].n_contacts, 0);
  EXPECT_EQ(b.bumpers[0].n_imp, a.n_imp);
  for (const ImpactEvent& ev : b.events) EXPECT_EQ(ev.node, 5);
}

TEST(Bumpers, OwnCorOverridesTheDesignsAtThatBumperOnly) {
  // Node 3 with its own COR 1 and node 7 with the design's 0.5: restitution measured at each
  // node's impacts is its own.
  model::ModelSpec spec = testing::PaperModel();
  spec.bumpers = {testing::Bumper(3, 1e-2, std::nullopt, 1.0), testing::Bumper(7, 1e-2)};
  const model::Structure s = model::Structure::Build(spec).value();
  SimulationOptions o;
  o.gap = 0.04;
  o.cor = 0.5;
  o.keep_events = true;
  o.impact_law = *MakeImpactLaw("nodal_velocity");  // each node's own velocity flips
  const SimulationResult res =
      ExactIntegrator(s).Run(motion::Harmonic(3.0, 4.0, 1.0, 0.001), o, {});
  ASSERT_TRUE(res.ok);
  long n3 = 0, n7 = 0;
  for (const ImpactEvent& ev : res.events) {
    if (ev.kind != ImpactEvent::Kind::kImpact) continue;
    const double e = -ev.v_after / ev.v_before;
    EXPECT_NEAR(e, ev.node == 3 ? 1.0 : 0.5, 1e-9) << "node " << ev.node << " t " << ev.t;
    ++(ev.node == 3 ? n3 : n7);
  }
  EXPECT_GT(n3, 0);
  EXPECT_GT(n7, 0);
}

}  // namespace
}  // namespace vida::dynamics
