// The demand measures (demands.h): counts that converge as v_min falls, one impact in closed
// form, the static bending stress and support force, the energy an impact law adds, episodes.
#include "engine/dynamics/demands.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "engine/dynamics/exact_integrator.h"
#include "engine/dynamics/newmark_integrator.h"
#include "engine/dynamics/simulate.h"
#include "engine/model/structure.h"
#include "engine/testing/naive_flip.h"
#include "engine/testing/test_models.h"

namespace vida::dynamics {
namespace {

// The chattering case: the rack model under 4 m/s^2 at 4 Hz for 4 s, gap 64 mm,
// COR 0.2 (chatter sequences end in held phases at every cycle).
SimulationResult Chatter(double v_min, IntegratorKind kind = IntegratorKind::kExact,
                         double newmark_dt = 0, double cor = 0.2, double count_speed = 1e-3) {
  model::ModelSpec spec = testing::PaperModel();
  spec.bumpers[0].v_min = v_min;
  spec.bumpers[0].count_speed = count_speed;
  const model::Structure s = model::Structure::Build(spec).value();
  SimulationOptions o;
  o.integrator = kind;
  if (newmark_dt > 0) o.newmark_dt = newmark_dt;
  o.gap = 0.064;
  o.cor = cor;
  const SimulationResult r =
      MakeIntegrator(s, kind)->Run(motion::Harmonic(4.0, 4.0, 4.0, 0.001), o);
  EXPECT_TRUE(r.ok) << r.message;
  return r;
}

TEST(Counts, NImpDoesNotMoveWithVMinWhileNImpAllGrows) {
  // Measured: n_imp 155 at v_min 1e-6, 1e-5 and 1e-4 (count_speed 1e-3); n_imp_all 315, 257,
  // 207.
  const SimulationResult a = Chatter(1e-6), b = Chatter(1e-5), c = Chatter(1e-4);
  EXPECT_EQ(a.n_imp, b.n_imp);
  EXPECT_EQ(b.n_imp, c.n_imp);
  EXPECT_GT(a.n_imp_all, b.n_imp_all);
  EXPECT_GT(b.n_imp_all, c.n_imp_all);
  EXPECT_GT(c.n_imp_all, c.n_imp);
  EXPECT_GT(c.n_imp, 50);
  // The energy does not depend on where the chatter is cut either.
  EXPECT_NEAR(a.e_imp / c.e_imp, 1.0, 1e-6);
}

// A fixed step cannot follow a chatter sequence to its end: after a rebound of a few mm/s the
// mass-impulse law's kick to the high modes brings the node back within ~1 us. Measured at the
// paper's COR 0.49 (count_speed 1e-3): n_imp exact 278, Newmark 274 at dt 1e-5 s and 278 at
// 2.5e-6 s, where n_imp_all is 397, 371, 394. At COR 0.2 the sequences fall faster: with
// count_speed 3e-3, 130 / 129 / 131 (n_imp_all 207 / 155 / 191); docs/demands.md has the table.
TEST(Counts, ExactAndNewmarkAgreeOnNImpWhereTheyDisagreeOnNImpAll) {
  struct Case {
    double cor, count_speed, dt, tolerance;
  };
  for (const Case c : {Case{0.49, 1e-3, 1e-5, 0.02}, Case{0.49, 1e-3, 2.5e-6, 0.01},
                       Case{0.2, 3e-3, 1e-5, 0.01}, Case{0.2, 3e-3, 2.5e-6, 0.01}}) {
    SCOPED_TRACE(::testing::Message() << "COR " << c.cor << ", dt " << c.dt);
    const SimulationResult ex = Chatter(1e-4, IntegratorKind::kExact, 0, c.cor, c.count_speed);
    const SimulationResult nm = Chatter(1e-4, IntegratorKind::kNewmark, c.dt, c.cor, c.count_speed);
    EXPECT_LE(std::abs(nm.n_imp - ex.n_imp), c.tolerance * ex.n_imp);
    if (c.dt == 1e-5) {
      EXPECT_GT(std::abs(nm.n_imp_all - ex.n_imp_all), 0.05 * ex.n_imp_all);
    }
  }
}

// The free, undamped span released in its first mode with the bumper node moving towards the
// bumper: x_g(t) = phi_g (v / w) sin(w t) reaches the gap at speed sqrt((phi_g v)^2 - (w gap)^2),
// and the mass-impulse rebound takes J = (1 + e) m* v_in, m* = 1 / (e_g^T M^-1 e_g). The rebound
// rings the higher modes, which bring the node back 0.67 ms later (measured); the run stops
// 0.3 ms after the impact.
TEST(Demands, OneImpactInClosedForm) {
  model::ModelSpec spec = testing::PaperModel();
  spec.damping.kind = model::DampingSpec::Kind::kCoefficients;
  spec.damping.alpha = spec.damping.beta = 0;
  const model::Structure s = model::Structure::Build(spec).value();
  const ExactIntegrator integrator(s);
  SimulationOptions o;
  o.gap = 0.01;
  o.cor = 0.6;
  o.keep_events = true;
  const Index g = s.bumper_dof();
  const double w = s.modes().omega(0), phi = s.modes().phi(g, 0);
  const double v0 = 0.5 / phi;  // the node starts at 0.5 m/s
  const Index n = s.modes().omega.size();
  Vec q = Vec::Zero(n), qd = Vec::Zero(n);
  qd(0) = v0;
  ExactTrajectory tr(integrator, o);
  tr.SetState(q, qd);
  const double t_hit = std::asin(o.gap * w / (phi * v0)) / w;
  const double h = 1e-4;
  while (tr.time() < t_hit + 3e-4) ASSERT_TRUE(tr.Step(h, 0.0, 0.0));
  const SimulationResult& r = tr.totals();
  EXPECT_EQ(r.n_imp, 1);
  EXPECT_EQ(r.n_imp_all, 1);
  EXPECT_EQ(r.n_contacts, 0);
  EXPECT_EQ(r.n_episodes, 1);
  const double v_in = std::sqrt(phi * v0 * phi * v0 - w * o.gap * w * o.gap);
  // Measured: 9.6e-14 relative (speed and impulse: the located instant of the impact).
  EXPECT_NEAR(r.max_impact_speed / v_in, 1.0, 1e-12);
  Vec e = Vec::Zero(s.dofs());
  e(g) = 1;
  const double m_eff = 1.0 / e.dot(s.mass().ldlt().solve(e));
  EXPECT_NEAR(r.impulse_sum / ((1 + o.cor) * m_eff * v_in), 1.0, 1e-12);
  EXPECT_EQ(r.n_energy_gain, 0);
  EXPECT_EQ(r.e_gain, 0.0);
}

// The curvature of a Hermite element is linear, so its end values carry the fixed-end moment of
// the element's own load: under a uniform load q the FE moment at midspan is q L^2 / 8 (the span
// on two supports is statically determinate) plus q le^2 / 12.
double StaticMidspanStress(const model::Structure& s, double accel) {
  const double q = s.mass_per_length() * accel, span = s.spec().pipe.span;
  const double le = span / s.spec().pipe.elements;
  return (q * span * span / 8 + q * le * le / 12) * (s.spec().pipe.outer_diameter / 2) /
         s.section_inertia();
}

TEST(Demands, StaticUniformLoadGivesTheBeamMomentAndTheReactions) {
  const model::Structure s = model::Structure::Build(testing::PaperModel()).value();
  const double a = 3.0;  // m/s^2
  const Vec u = s.stiffness().ldlt().solve(s.mass() * s.influence() * a);
  const Vec stress = s.bending_stress() * u;
  EXPECT_NEAR(stress.cwiseAbs().maxCoeff() / StaticMidspanStress(s, a), 1.0, 1e-9);
  // Each spring carries half the span's and its own rack mass's inertia load.
  const Vec force = s.support_force() * u;
  ASSERT_EQ(force.size(), 2);
  const double half = (s.mass_per_length() * s.spec().pipe.span / 2 + 11440) * a;
  EXPECT_NEAR(force(0) / half, 1.0, 1e-9);
  EXPECT_NEAR(force(1) / half, 1.0, 1e-9);
}

// The same through the integrators: a uniform ground acceleration ramped smoothly over 80 T1 and
// held, with heavy damping and no impact, is met quasi-statically.
TEST(Demands, QuasiStaticRampThroughTheIntegrators) {
  model::ModelSpec spec = testing::PaperModel();
  spec.damping.ratio = 0.7;
  const model::Structure s = model::Structure::Build(spec).value();
  const double a = 3.0, dt = 0.002, ramp = 80 * s.t1();
  motion::Record r;
  r.name = "ramp";
  r.dt = dt;
  for (double t = 0; t < ramp + 10 * s.t1(); t += dt)
    r.accel.push_back(-a * (t < ramp ? 0.5 - 0.5 * std::cos(std::numbers::pi * t / ramp) : 1.0));
  SimulationOptions o;
  o.gap = 1.0;  // never reached
  o.free_decay = false;
  const double half = (s.mass_per_length() * spec.pipe.span / 2 + 11440) * a;
  for (const IntegratorKind kind : {IntegratorKind::kExact, IntegratorKind::kNewmark}) {
    o.integrator = kind;
    o.newmark_dt = dt / 4;
    const SimulationResult res = MakeIntegrator(s, kind)->Run(r, o);
    ASSERT_TRUE(res.ok) << res.message;
    SCOPED_TRACE(Name(kind));
    EXPECT_EQ(res.n_imp, 0);
    // Measured: 8.1e-6 and 4.2e-6 above the static values, in both integrators (the ramp's
    // dynamic part, which falls as the square of its length: 1.3e-4 over 20 T1).
    EXPECT_NEAR(res.max_bending_stress / StaticMidspanStress(s, a), 1.0, 1e-4);
    EXPECT_NEAR(res.max_support_force / half, 1.0, 1e-4);
  }
}

TEST(Demands, MassImpulseNeverAddsEnergyAndNodalVelocityDoes) {
  const model::Structure s = model::Structure::Build(testing::PaperModel()).value();
  const motion::Record r = motion::Scaled(testing::SyntheticRecord(20.0, 7, 0.005), 3.0);
  SimulationOptions o;
  o.gap = 0.04;
  o.cor = 0.99;
  const SimulationResult mass = MakeIntegrator(s, IntegratorKind::kExact)->Run(r, o);
  o.impact_law = *MakeImpactLaw("nodal_velocity");
  const SimulationResult nodal = MakeIntegrator(s, IntegratorKind::kExact)->Run(r, o);
  ASSERT_TRUE(mass.ok && nodal.ok);
  ASSERT_GT(mass.n_imp, 20);
  EXPECT_EQ(mass.n_energy_gain, 0);
  EXPECT_EQ(mass.e_gain, 0.0);
  EXPECT_GT(nodal.n_energy_gain, 0);
  EXPECT_GT(nodal.e_gain, 0.0);
  EXPECT_LE(nodal.n_energy_gain, nodal.n_imp_all + nodal.n_contacts);
}

// Episodes on the chattering case: one per strike and its chatter; every counted rebound
// its own with a gap of 1 ns; all of them one with a gap longer than the run.
TEST(Demands, EpisodesFollowTheirGap) {
  auto run = [](std::optional<double> gap) {
    model::ModelSpec spec = testing::PaperModel();
    spec.bumpers[0].episode_gap = gap;
    const model::Structure s = model::Structure::Build(spec).value();
    SimulationOptions o;
    o.gap = 0.064;
    o.cor = 0.2;
    return MakeIntegrator(s, IntegratorKind::kExact)
        ->Run(motion::Harmonic(4.0, 4.0, 4.0, 0.001), o);
  };
  const SimulationResult deflt = run({}), tiny = run(1e-9), huge = run(1e4);
  EXPECT_EQ(tiny.n_episodes, tiny.n_imp);
  EXPECT_EQ(huge.n_episodes, 1);
  // 4 Hz for 4 s: the node strikes each side once per cycle, and each strike with its chatter
  // is one episode. Measured: 35 (with the free decay).
  EXPECT_GE(deflt.n_episodes, 32);
  EXPECT_LE(deflt.n_episodes, 36);
  EXPECT_EQ(deflt.n_imp, tiny.n_imp);
}

// The episode rule on its own: touches and releases in time order.
TEST(DemandTracker, EpisodeRule) {
  const model::Structure s = model::Structure::Build(testing::PaperModel()).value();
  BumperSet set(s);
  set.episode_gap[0] = 1.0;
  set.count_speed[0] = 0.1;
  SimulationResult r;
  r.bumpers = set.Tallies();
  DemandTracker d(set, &r);
  d.Touch(0, 0.0, 0.5, 1, -1, 10, true);    // counted: episode 1
  d.Touch(0, 0.5, 0.2, 1, -1, 10, true);    // within the gap: same episode
  d.Touch(0, 0.6, 0.01, 1, -1, 10, false);  // a slow entry: held
  d.Release(0, 3.0);                        // off from t = 3
  d.Touch(0, 3.5, 0.3, 1, -1, 10, true);    // 0.5 s after the release: same episode
  d.Touch(0, 5.0, 0.05, 1, -1, 10, true);   // slow, 1.5 s after: closes episode 1, no new one
  d.Touch(0, 5.5, 0.4, 1, -1, 10, true);    // counted, 0.5 s after a touch, none open: episode 2
  d.Touch(0, 9.0, 0.4, 2, +1, 10, true);    // counted, 3.5 s after: episode 3; it gains energy
  EXPECT_EQ(r.n_episodes, 3);
  EXPECT_EQ(r.n_imp, 5);
  EXPECT_EQ(r.n_imp_all, 6);
  EXPECT_EQ(r.n_contacts, 1);
  EXPECT_EQ(r.max_impact_speed, 0.5);
  EXPECT_EQ(r.impulse_sum, 8.0);
  EXPECT_EQ(r.n_energy_gain, 1);
  EXPECT_EQ(r.e_gain, 1.0);
  EXPECT_EQ(r.bumpers[0].n_episodes, 3);
}

// n_contact_steps on its own: step k of count_dt is (k-1) dt < t <= k dt, each counted once.
TEST(DemandTracker, ContactStepsCountEachStepTouchedOnce) {
  model::ModelSpec spec = testing::PaperModel();
  spec.bumpers = {testing::Bumper(5), testing::Bumper(9)};
  const model::Structure s = model::Structure::Build(spec).value();
  BumperSet set(s);
  const double u = 1.0 / 1024;  // bumper 0's step, exact in binary (so is 20 u)
  set.count_dt = {u, 8 * u};
  SimulationResult r;
  r.bumpers = set.Tallies();
  DemandTracker d(set, &r);
  d.Touch(0, 10.5 * u, 0.5, 1, -1, 10, true);    // step 11
  d.Touch(0, 10.7 * u, 0.4, 1, -1, 10, true);    // step 11 again: not counted twice
  d.Touch(0, 20 * u, 0.01, 1, -1, 10, false);    // held from t = 20 u exactly: step 20 ...
  d.Release(0, 25.1 * u);                        // ... to step 26: 7 steps
  d.Touch(0, 25.2 * u, 0.3, 1, -1, 10, true);    // step 26 again
  d.Touch(1, 15.4 * u, 0.01, 1, -1, 10, false);  // the other bumper (step 8 u): held in step 2 ...
  d.Touch(0, 512 * u, 0.01, 1, -1, 10, false);   // held from step 512 ...
  d.Finish(512.41 * u);                          // ... to the end, in step 513: 2 steps
  EXPECT_EQ(r.bumpers[0].n_contact_steps, 1 + 7 + 2);
  EXPECT_EQ(r.bumpers[1].n_contact_steps, 64);  // ... to the end (64.05 of its steps): 2 .. 65
  EXPECT_EQ(r.n_contact_steps, 74);
}

// The paper's chattering case with the nodal-velocity law (a fixed-step code's flip), without
// the free decay: the exact run, and the naive fixed-step code at the same step.
SimulationResult NodalChatter(double count_dt) {
  model::ModelSpec spec = testing::PaperModel();
  spec.bumpers[0].count_dt = count_dt;
  const model::Structure s = model::Structure::Build(spec).value();
  SimulationOptions o;
  o.gap = 0.064;
  o.cor = 0.2;
  o.impact_law = MakeImpactLaw("nodal_velocity").value();
  o.free_decay = false;
  const SimulationResult r =
      MakeIntegrator(s, IntegratorKind::kExact)->Run(motion::Harmonic(4.0, 4.0, 4.0, 0.001), o);
  EXPECT_TRUE(r.ok) << r.message;
  return r;
}

// Every held phase adds its length / dt and at most 2 partly covered steps, every rebound at
// most 1: the count lies within those bounds at every step, so it scales as 1 / count_dt.
TEST(ContactSteps, ScaleAsOneOverTheStep) {
  for (double dt : {1e-3, 1e-4, 1e-5, 1e-6}) {
    const SimulationResult r = NodalChatter(dt);
    ASSERT_GT(r.n_contacts, 10) << "the case has no held phases";
    const double held = r.contact_time / dt;
    EXPECT_GE(static_cast<double>(r.n_contact_steps), std::floor(held)) << "dt " << dt;
    EXPECT_LE(static_cast<double>(r.n_contact_steps), held + r.n_imp_all + 2 * r.n_contacts)
        << "dt " << dt;
    EXPECT_EQ(r.bumpers[0].n_contact_steps, r.n_contact_steps);
  }
}

// The naive fixed-step code (engine/testing/naive_flip.h) flips at every step where the node
// is at or beyond its gap and moving out; computed from the exact contact phases, the count
// agrees with it. Measured: 3392 / 3254 at dt 1e-4 s and 33271 / 31940 at 1e-5 s (+4.2 % both:
// the naive code flips only while moving out, and its node sinks past the gap, so it leaves a
// held phase a little earlier).
TEST(ContactSteps, AgreeWithANaiveFixedStepCodeOnAHarmonicCase) {
  model::ModelSpec spec = testing::PaperModel();
  const model::Structure s = model::Structure::Build(spec).value();
  for (double dt : {1e-4, 1e-5}) {
    const SimulationResult r = NodalChatter(dt);
    const testing::NaiveFlips naive =
        testing::NaiveFlipCount(s, motion::Harmonic(4.0, 4.0, 4.0, 0.001), 0.064, 0.2, dt);
    ASSERT_GT(naive.flips, 0);
    EXPECT_NEAR(static_cast<double>(r.n_contact_steps) / static_cast<double>(naive.flips), 1.0,
                0.06)
        << "dt " << dt << ": exact " << r.n_contact_steps << " (contact " << r.contact_time
        << " s, n_imp_all " << r.n_imp_all << "), naive " << naive.flips << " (beyond "
        << naive.beyond_time << " s)";
  }
}

// The bound that skips the product never skips a larger value.
TEST(LinearPeak, BoundNeverHidesAPeak) {
  std::mt19937 gen(3);
  std::normal_distribution<double> n01;
  const Index dofs = 7, modes = 5;
  Mat a(4, dofs), psi(dofs - 1, modes);
  for (Index i = 0; i < a.size(); ++i) a.data()[i] = n01(gen);
  for (Index i = 0; i < psi.size(); ++i) psi.data()[i] = n01(gen);
  std::vector<Index> moving = {0, 1, 2, 4, 5, 6};  // DOF 3 held
  const LinearPeak p(a, psi, moving, {3});
  for (int trial = 0; trial < 200; ++trial) {
    Vec q(modes);
    for (Index i = 0; i < modes; ++i) q(i) = n01(gen);
    const std::vector<double> x = {n01(gen)};
    Vec u = Vec::Zero(dofs);
    for (size_t j = 0; j < moving.size(); ++j) u(moving[j]) = psi.row(static_cast<Index>(j)).dot(q);
    u(3) = x[0];
    const double truth = (a * u).cwiseAbs().maxCoeff();
    const double floor = std::abs(n01(gen)) * truth * 1.5;
    EXPECT_NEAR(p.Max(q, 1u, x, floor), std::max(floor, truth), 1e-12 * truth);
  }
}

}  // namespace
}  // namespace vida::dynamics
