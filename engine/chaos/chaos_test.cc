#include "engine/chaos/chaos.h"

#include <gtest/gtest.h>

#include <cmath>

#include "engine/model/structure.h"
#include "engine/testing/test_models.h"

namespace vida::chaos {
namespace {

// The paper's span with a 20 mm gap and COR 0.6 under a 1 m/s^2 sine: period 1 with impacts
// at 4.05 Hz, chaotic at 4.00 Hz (found by a sweep; see configs/bifurcation.yaml).
constexpr double kGap = 0.02, kCor = 0.6, kAmp = 1.0;
constexpr double kPeriodicHz = 4.05, kChaoticHz = 4.00;

class ChaosTest : public ::testing::Test {
 protected:
  void SetUp() override {
    auto s = model::Structure::Build(testing::PaperModel());
    ASSERT_TRUE(s.ok());
    structure_ = std::make_unique<model::Structure>(std::move(s).value());
    integrator_ = std::make_unique<dynamics::ExactIntegrator>(*structure_);
    options_.gap = kGap;
    options_.cor = kCor;
  }
  std::unique_ptr<model::Structure> structure_;
  std::unique_ptr<dynamics::ExactIntegrator> integrator_;
  dynamics::SimulationOptions options_;

  LyapunovResult Lyapunov(const Harmonic& h, int transient, int periods) const {
    LyapunovOptions lo;
    lo.transient_periods = transient;
    lo.periods = periods;
    return LargestLyapunov(*integrator_, options_, h, lo);
  }
};

TEST_F(ChaosTest, WithoutImpactsTheExponentIsTheFirstModesDecayRate) {
  options_.gap = 1.0;  // never reached
  const double w1 = structure_->modes().omega(0);
  const model::Rayleigh& ray = structure_->rayleigh();
  const double zeta_w = ray.alpha / 2 + ray.beta * w1 * w1 / 2;  // zeta_1 omega_1
  ASSERT_NEAR(zeta_w / w1, 0.02, 1e-9);
  const LyapunovResult r = Lyapunov({0.5, 4.0, 128}, 50, 300);
  ASSERT_TRUE(r.ok) << r.message;
  EXPECT_EQ(r.n_imp, 0);
  EXPECT_NEAR(r.lle_variational, -zeta_w, 0.02 * zeta_w);
  EXPECT_NEAR(r.lle_twin, -zeta_w, 0.02 * zeta_w);
  ASSERT_EQ(r.time.size(), 300u);
  EXPECT_EQ(r.variational.back(), r.lle_variational);
}

TEST_F(ChaosTest, PeriodOneImpactingOrbitCollapsesAndHasANegativeExponent) {
  const Harmonic h{kAmp, kPeriodicHz, 256};
  const PoincareResult p = Stroboscopic(*integrator_, options_, h, {200, 40});
  ASSERT_TRUE(p.ok) << p.message;
  EXPECT_GT(p.n_imp, 40);  // several impacts every period
  EXPECT_EQ(p.period, 1);
  double spread = 0, scale = 0;
  for (size_t k = 0; k < p.disp.size(); ++k) {
    spread = std::max(spread, std::abs(p.disp[k] - p.disp[0]));
    scale = std::max(scale, std::abs(p.disp[k]));
  }
  EXPECT_LT(spread, 1e-6 * scale);
  const LyapunovResult r = Lyapunov(h, 200, 400);
  ASSERT_TRUE(r.ok) << r.message;
  EXPECT_GT(r.n_imp, 400);
  EXPECT_LT(r.lle_variational, 0);
  EXPECT_LT(r.lle_twin, 0);
}

TEST_F(ChaosTest, ChaoticCaseBothMethodsPositiveAndAgree) {
  const Harmonic h{kAmp, kChaoticHz, 256};
  const PoincareResult p = Stroboscopic(*integrator_, options_, h, {200, 60});
  ASSERT_TRUE(p.ok) << p.message;
  EXPECT_EQ(p.period, 0);  // no period up to 30 forcing periods
  const LyapunovResult r = Lyapunov(h, 200, 800);
  ASSERT_TRUE(r.ok) << r.message;
  EXPECT_GT(r.lle_variational, 0.5);
  EXPECT_GT(r.lle_twin, 0.5);
  EXPECT_NEAR(r.lle_twin, r.lle_variational, 0.10 * r.lle_variational);
  // Convergence: the running estimate settles (the last quarter within 10 % of the end).
  for (size_t k = 3 * r.variational.size() / 4; k < r.variational.size(); ++k)
    EXPECT_NEAR(r.variational[k], r.lle_variational, 0.1 * r.lle_variational) << k;
}

// The tangent carried through impacts, entries into sustained contact and separations
// (saltation matrices) is the derivative of the flow: compare it over one forcing period that
// holds all three events, from a state on the chaotic attractor, with a central difference of
// two perturbed trajectories.
TEST_F(ChaosTest, TangentMatchesFiniteDifferenceOfTheFlowThroughEvents) {
  const Harmonic h{kAmp, kChaoticHz, 256};
  const HarmonicDriver drive(h);
  dynamics::ExactTrajectory ref(*integrator_, options_);
  for (int p = 0; p < 150; ++p) ASSERT_TRUE(drive.Period(ref));
  int tested = 0;
  for (int p = 0; p < 100 && tested < 3; ++p) {
    ASSERT_TRUE(drive.Period(ref));
    if (ref.in_contact()) continue;
    Vec q0, qd0;
    ref.GetState(&q0, &qd0);
    const Index n = q0.size();
    // A direction that moves the bumper node (the events act on it).
    Vec dir = Vec::Zero(2 * n);
    dir(0) = 1e-3 * q0.norm() + 1e-9;
    dir(n) = 1e-3 * qd0.norm() + 1e-9;
    dir(2) = 0.5 * dir(0);
    dynamics::ExactTrajectory lin(*integrator_, options_);
    lin.SetState(q0, qd0);
    lin.SetTangent(dir);
    ASSERT_TRUE(drive.Period(lin));
    const long impacts = lin.totals().n_imp, contacts = lin.totals().n_contacts;
    if (impacts == 0 || contacts == 0) continue;  // not every event kind in this period
    const Vec tangent = lin.Tangent().col(0);
    const double eps = 1e-5;
    Vec plus(2 * n), minus(2 * n);
    bool same_events = true;
    for (int s : {1, -1}) {
      dynamics::ExactTrajectory t(*integrator_, options_);
      t.SetState(q0 + s * eps * dir.head(n), qd0 + s * eps * dir.tail(n));
      ASSERT_TRUE(drive.Period(t));
      same_events = same_events && t.totals().n_imp == impacts &&
                    t.totals().n_contacts == contacts && t.in_contact() == lin.in_contact();
      Vec q, qd;
      t.GetState(&q, &qd);
      (s > 0 ? plus : minus) << q, qd;
    }
    if (!same_events) continue;  // a perturbation crossed v_min or grazed: not differentiable
    const Vec fd = (plus - minus) / (2 * eps);
    EXPECT_LT((fd - tangent).norm(), 2e-6 * tangent.norm())
        << "period " << p << ": fd " << fd.head(3).transpose() << ", tangent "
        << tangent.head(3).transpose();
    ++tested;
  }
  EXPECT_EQ(tested, 3) << "too few periods with impacts and contacts";
}

// Between impacts the span is linear, so scaling the gap, the excitation, v_min and count_speed
// together scales the whole motion: the stroboscopic samples scale exactly, and so do the counts.
TEST_F(ChaosTest, ScalingGapAndAmplitudeTogetherScalesTheSamples) {
  model::ModelSpec spec = testing::PaperModel();
  spec.bumpers[0].v_min *= 2;
  spec.bumpers[0].count_speed *= 2;
  auto s2 = model::Structure::Build(spec);
  ASSERT_TRUE(s2.ok());
  dynamics::ExactIntegrator in2(*s2);
  dynamics::SimulationOptions o2 = options_;
  o2.gap *= 2;
  const PoincareResult a = Stroboscopic(*integrator_, options_, {kAmp, kPeriodicHz, 256}, {30, 10});
  const PoincareResult b = Stroboscopic(in2, o2, {2 * kAmp, kPeriodicHz, 256}, {30, 10});
  ASSERT_TRUE(a.ok && b.ok);
  EXPECT_EQ(a.totals.n_imp, b.totals.n_imp);
  EXPECT_EQ(a.totals.n_imp_all, b.totals.n_imp_all);
  for (size_t k = 0; k < a.disp.size(); ++k) {
    EXPECT_NEAR(b.disp[k], 2 * a.disp[k], 1e-9 * kGap) << k;
    EXPECT_NEAR(b.vel[k], 2 * a.vel[k], 1e-8) << k;
  }
}

TEST(Stroboscopic, LinearResponseIsPeriodOne) {
  auto s = model::Structure::Build(testing::PaperModel());
  ASSERT_TRUE(s.ok());
  dynamics::ExactIntegrator in(*s);
  dynamics::SimulationOptions o;
  o.gap = 1.0;  // never reached
  const PoincareResult r = Stroboscopic(in, o, {0.5, 4.0, 128}, {300, 20});
  ASSERT_TRUE(r.ok);
  EXPECT_EQ(r.n_imp, 0);
  EXPECT_EQ(r.period, 1);
}

TEST(OrbitPeriod, FindsThePeriodOfASequence) {
  const std::vector<double> d{1, 2, 3, 1, 2, 3, 1, 2, 3}, v{0, 1, 0, 0, 1, 0, 0, 1, 0};
  EXPECT_EQ(OrbitPeriod(d, v, 1e-9, 1e-9, 4), 3);
  EXPECT_EQ(OrbitPeriod(d, v, 1e-9, 1e-9, 2), 0);
  const std::vector<double> z(5, 0.0);
  EXPECT_EQ(OrbitPeriod(z, z, 0, 0, 2), 1);
  EXPECT_EQ(OrbitPeriod({1, 1.1, 1.2, 1.3}, {0, 0, 0, 0}, 1e-3, 1e-3, 2), 0);
  EXPECT_EQ(OrbitPeriod({1, 1.1, 1.2, 1.3}, {0, 0, 0, 0}, 0.11, 1e-3, 2), 1);
}

TEST(Harmonic, RejectsBadExcitation) {
  EXPECT_FALSE(Validate(Harmonic{1.0, 0.0, 256}).ok());
  EXPECT_FALSE(Validate(Harmonic{-1.0, 4.0, 256}).ok());
  EXPECT_FALSE(Validate(Harmonic{1.0, 4.0, 4}).ok());
  EXPECT_TRUE(Validate(Harmonic{1.0, 4.0, 8}).ok());
}

TEST_F(ChaosTest, PassedDeadlineStopsTheStroboscopicRunAtOnce) {
  const FakeClock clock;
  dynamics::SimulationOptions o = options_;
  o.clock = &clock;
  o.deadline = clock.Monotonic() - 1;
  const PoincareResult p = Stroboscopic(*integrator_, o, {kAmp, kPeriodicHz, 256}, {30, 10});
  EXPECT_FALSE(p.ok);
  EXPECT_TRUE(p.totals.timed_out);
  EXPECT_TRUE(p.disp.empty());
  EXPECT_NE(p.message.find("deadline in forcing period 0"), std::string::npos) << p.message;
}

}  // namespace
}  // namespace vida::chaos
