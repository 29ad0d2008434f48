#include "engine/dynamics/exact_integrator.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <complex>
#include <numbers>
#include <thread>
#include <unsupported/Eigen/MatrixFunctions>

#include "engine/dynamics/simulate.h"
#include "engine/model/structure.h"
#include "engine/motion/spectrum.h"
#include "engine/testing/test_models.h"

namespace vida::dynamics {
namespace {

model::Structure Paper() { return model::Structure::Build(testing::PaperModel()).value(); }

SimulationOptions NoBumper() {
  SimulationOptions o;
  o.gap = 1e3;
  o.free_decay = false;
  return o;
}

std::vector<HistorySample> RunWithHistory(const Integrator& in, const motion::Record& r,
                                          const SimulationOptions& o,
                                          SimulationResult* out = nullptr) {
  std::vector<HistorySample> h;
  SimulationResult res = in.Run(r, o, [&](const HistorySample& s) { h.push_back(s); });
  if (out) *out = res;
  return h;
}

TEST(ExactIntegrator, WithoutBumperMatchesModalClosedFormForAStepLoad) {
  const model::Structure s = Paper();
  motion::Record r;
  r.dt = 0.005;
  r.accel.assign(601, 2.0);  // constant ground acceleration (exactly piecewise linear)
  const ExactIntegrator in(s);
  const auto h = RunWithHistory(in, r, NoBumper());
  ASSERT_EQ(h.size(), r.accel.size());  // one sample per record step: the loop below runs
  const model::Modes& m = s.modes();
  const Index g = s.bumper_dof();
  for (size_t k = 0; k < h.size(); k += 37) {
    const double t = h[k].t;
    double x = 0;
    for (Index i = 0; i < m.omega.size(); ++i) {
      // z' = A z + b with z = [q, qd], b = [0, -Gamma a]: z(t) = (e^{At} - I) A^-1 b.
      Eigen::Matrix2d a;
      a << 0, 1, -m.omega(i) * m.omega(i), -2 * m.zeta(i) * m.omega(i);
      const Eigen::Vector2d b(0, -m.participation(i) * 2.0);
      const Eigen::Vector2d z = ((a * t).exp() - Eigen::Matrix2d::Identity()) * a.inverse() * b;
      x += m.phi(g, i) * z(0);
    }
    EXPECT_NEAR(h[k].disp, x, 1e-11 * std::abs(x) + 1e-15) << "t=" << t;  // measured 6.5e-13 |x|
  }
}

TEST(ExactIntegrator, HarmonicSteadyStateMatchesPhysicalFrequencyResponse) {
  const model::Structure s = Paper();
  const double f = 3.0, a = 1.0, w = 2 * std::numbers::pi * f;
  const motion::Record r = motion::Harmonic(a, f, 40.0, 1.0 / (f * 400));
  const ExactIntegrator in(s);
  const auto h = RunWithHistory(in, r, NoBumper());
  // (K - W^2 M + i W C) X = -M r A, solved on the physical matrices (no modes involved).
  using CMat = Eigen::MatrixXcd;
  const CMat dyn = s.stiffness().cast<std::complex<double>>() -
                   (w * w) * s.mass().cast<std::complex<double>>() +
                   std::complex<double>(0, w) * s.damping().cast<std::complex<double>>();
  const Eigen::VectorXcd rhs = (-(s.mass() * s.influence()) * a).cast<std::complex<double>>();
  const double amp = std::abs(dyn.partialPivLu().solve(rhs)(s.bumper_dof()));
  double peak = 0;
  for (const auto& x : h)
    if (x.t > 30) peak = std::max(peak, std::abs(x.disp));
  EXPECT_NEAR(peak / amp, 1.0, 2e-4);  // measured 2.1e-5: the peak between samples (400 per cycle)
}

TEST(ExactIntegrator, CorOneWithoutDampingLosesNoEnergy) {
  model::ModelSpec spec = testing::PaperModel();
  spec.damping.kind = model::DampingSpec::Kind::kCoefficients;
  spec.damping.alpha = spec.damping.beta = 0;
  const model::Structure s = model::Structure::Build(spec).value();
  const motion::Record r = testing::SyntheticRecord(10.0, 2);
  SimulationOptions o;
  o.gap = 0.02;
  o.cor = 1.0;
  o.free_decay = false;
  const auto rep = Simulate(s, r, Intensity{1.0, 1, {}}, o);
  ASSERT_TRUE(rep) << rep.error();
  const SimulationResult& res = rep->result;
  ASSERT_TRUE(res.ok) << res.message;
  EXPECT_GT(res.n_imp, 20);
  EXPECT_EQ(res.e_dam, 0.0);
  EXPECT_LT(std::abs(res.e_imp), 2e-14 * res.e_in);                // measured 1.8e-15
  EXPECT_NEAR((res.e_kin + res.e_strain) / res.e_in, 1.0, 4e-13);  // measured 4.0e-14
}

class EnergyBalance : public ::testing::TestWithParam<std::tuple<double, double>> {};

TEST_P(EnergyBalance, ClosesToRoundOff) {
  const auto [gap, cor] = GetParam();
  const model::Structure s = Paper();
  const motion::Record r = testing::SyntheticRecord(20.0, 9);
  SimulationOptions o;
  o.gap = gap;
  o.cor = cor;
  const auto rep = Simulate(s, r, Intensity{2.0, 1, {}}, o);
  ASSERT_TRUE(rep) << rep.error();
  const SimulationResult& res = rep->result;
  ASSERT_TRUE(res.ok) << res.message;
  EXPECT_GT(res.n_imp + res.n_contacts, 0);
  EXPECT_LT(std::abs(res.energy_balance_residual), 1e-13);  // measured <= 6.8e-15
  // At rest all input has been dissipated, Eq. (16), but for the mechanical energy left when
  // the free decay stops (below rest_fraction of e_in: measured 1 - e_tot/e_in = 9.9e-7).
  EXPECT_GE(1 - res.e_tot / res.e_in, -1e-13);
  EXPECT_LE(1 - res.e_tot / res.e_in, o.rest_fraction + 1e-13);
  EXPECT_GT(res.e_imp, 0);
  EXPECT_LE(res.max_abs_disp, gap * (1 + 2e-12));  // measured overshoot 2.2e-13
}

INSTANTIATE_TEST_SUITE_P(DesignPoints, EnergyBalance,
                         ::testing::Values(std::make_tuple(0.04, 0.01),
                                           std::make_tuple(0.064, 0.49),
                                           std::make_tuple(0.08, 0.99),
                                           std::make_tuple(0.05, 0.0)));

class Restitution : public ::testing::TestWithParam<double> {};

TEST_P(Restitution, MeasuredEqualsGiven) {
  const double cor = GetParam();
  const model::Structure s = Paper();
  const motion::Record r = testing::SyntheticRecord(10.0, 5);
  SimulationOptions o;
  o.gap = 0.05;
  o.cor = cor;
  o.keep_events = true;
  const auto rep = Simulate(s, r, Intensity{2.0, 1, {}}, o);
  ASSERT_TRUE(rep);
  const SimulationResult& res = rep->result;
  ASSERT_TRUE(res.ok) << res.message;
  // e_g^T M^-1 e_g: the node's flexibility to an impulse.
  Vec e = Vec::Zero(s.dofs());
  e(s.bumper_dof()) = 1;
  const double w = e.dot(s.mass().ldlt().solve(e));
  long impacts = 0, counted = 0;
  double loss = 0;
  for (const ImpactEvent& ev : res.events) {
    if (ev.kind == ImpactEvent::Kind::kImpact) {
      ++impacts;
      if (std::abs(ev.v_before) >= s.spec().bumpers[0].count_speed) ++counted;
      EXPECT_NEAR(-ev.v_after / ev.v_before, cor,
                  7e-11);  // measured <= 7.4e-12 (26,588 impacts at COR 1)
      EXPECT_GE(std::abs(ev.v_before), s.spec().bumpers[0].v_min);
      loss += 0.5 * (1 - cor * cor) * ev.v_before * ev.v_before / w;
    } else if (ev.kind == ImpactEvent::Kind::kContact) {
      EXPECT_NEAR(ev.v_after, 0.0, 4e-15);  // measured <= 4.3e-16 m/s
      loss += 0.5 * ev.v_before * ev.v_before / w;
    }
  }
  EXPECT_EQ(impacts, res.n_imp_all);
  EXPECT_EQ(counted, res.n_imp);  // the rebounds approaching at count_speed or faster
  EXPECT_GT(res.n_imp, 5);
  if (cor == 0.0) {
    EXPECT_GT(res.n_contacts, 0);  // a plastic impact leaves the node held
  }
  // Eq. (15) summed over the impacts equals the closed-form loss per impact.
  EXPECT_NEAR(res.e_imp, loss, 1e-14 * (loss + res.e_in));  // measured <= 9.7e-16
}

INSTANTIATE_TEST_SUITE_P(Cors, Restitution, ::testing::Values(0.0, 0.25, 0.5, 0.75, 1.0));

// Resamples a piecewise-linear record at dt / k: the same ground motion, finer samples.
motion::Record Refined(const motion::Record& r, int k) {
  motion::Record f = r;
  f.dt = r.dt / k;
  f.accel.clear();
  for (size_t i = 0; i + 1 < r.accel.size(); ++i)
    for (int j = 0; j < k; ++j)
      f.accel.push_back(r.accel[i] + (r.accel[i + 1] - r.accel[i]) * j / k);
  f.accel.push_back(r.accel.back());
  return f;
}

TEST(ExactIntegrator, ImpactCountDoesNotDependOnTheRecordStep) {
  const model::Structure s = Paper();
  const motion::Record r = testing::SyntheticRecord(8.0, 3);
  const double scale =
      1.3 * motion::kStandardGravity / motion::PseudoSpectralAcceleration(r, s.t1());
  SimulationOptions o;
  o.gap = 0.064;
  o.cor = 0.49;
  o.free_decay = false;
  const ExactIntegrator in(s);
  const SimulationResult a = in.Run(motion::Scaled(r, scale), o, {});
  const SimulationResult b = in.Run(motion::Scaled(Refined(r, 4), scale), o, {});
  ASSERT_GT(a.n_imp, 5);
  EXPECT_EQ(a.n_imp, b.n_imp);
  EXPECT_EQ(a.n_contacts, b.n_contacts);
  EXPECT_NEAR(a.e_imp / b.e_imp, 1.0, 1.5e-11);  // measured 1.5e-12
}

TEST(ExactIntegrator, GrazingInsideOneRecordStepIsNotMissed) {
  const model::Structure s = Paper();
  // A coarse record step: the node's excursion peaks between samples.
  motion::Record r = motion::Harmonic(1.0, 4.3, 3.0, 0.02);
  const ExactIntegrator in(s);
  SimulationOptions free = NoBumper();
  double coarse = 0, fine = 0;
  for (const auto& x : RunWithHistory(in, r, free)) coarse = std::max(coarse, std::abs(x.disp));
  for (const auto& x : RunWithHistory(in, Refined(r, 200), free))
    fine = std::max(fine, std::abs(x.disp));
  ASSERT_GT(fine, coarse * (1 + 1e-4));  // the true peak lies between the coarse samples
  SimulationOptions o = free;
  o.gap = 0.5 * (coarse + fine);  // both ends of every coarse step stay inside the gap
  o.cor = 0.5;
  o.keep_events = true;
  const SimulationResult a = in.Run(r, o, {});
  const SimulationResult b = in.Run(Refined(r, 200), o, {});
  ASSERT_FALSE(a.events.empty());
  ASSERT_FALSE(b.events.empty());
  EXPECT_NEAR(a.events.front().t, b.events.front().t, 2e-11);  // measured 1.8e-12 s
  EXPECT_EQ(a.n_imp + a.n_contacts, b.n_imp + b.n_contacts);
}

TEST(ExactIntegrator, ConcurrentRunsGiveTheSameResults) {
  const model::Structure s = Paper();
  const ExactIntegrator in(s);
  const motion::Record r = motion::Scaled(testing::SyntheticRecord(10.0, 8), 1.5);
  SimulationOptions o;
  o.gap = 0.05;
  o.cor = 0.3;
  const SimulationResult serial = in.Run(r, o, {});
  std::vector<SimulationResult> par(4);
  std::vector<std::thread> threads;
  for (int i = 0; i < 4; ++i) threads.emplace_back([&, i] { par[i] = in.Run(r, o, {}); });
  for (auto& t : threads) t.join();
  for (const auto& p : par) {
    EXPECT_EQ(p.n_imp, serial.n_imp);
    EXPECT_EQ(p.e_imp, serial.e_imp);
    EXPECT_EQ(p.e_in, serial.e_in);
  }
}

TEST(ExactIntegrator, OneGrazingImpactIsCountedOnceWithTheGivenRestitution) {
  const testing::SingleImpactCase c = testing::SingleImpact();
  const model::Structure s = model::Structure::Build(c.spec).value();
  for (double cor : {0.1, 0.25, 0.5}) {  // (at 0.8 the rebound comes back fast enough to count)
    SimulationOptions o;
    o.gap = c.gap;
    o.cor = cor;
    o.free_decay = false;
    o.keep_events = true;
    const SimulationResult res = ExactIntegrator(s).Run(c.record, o, {});
    ASSERT_TRUE(res.ok) << res.message;
    EXPECT_EQ(res.n_imp, 1) << "COR " << cor;
    EXPECT_EQ(res.n_contacts, 1) << "COR " << cor;
    ASSERT_FALSE(res.events.empty());
    const ImpactEvent& ev = res.events.front();
    ASSERT_EQ(ev.kind, ImpactEvent::Kind::kImpact);
    EXPECT_EQ(ev.side, 1);
    EXPECT_NEAR(ev.v_before, 0.2229, 1e-4);
    // Measured |v_after + COR v_before| <= 1.1e-16 m/s (round-off).
    EXPECT_NEAR(ev.v_after, -cor * ev.v_before, 1e-15) << "COR " << cor;
  }
}

TEST(ExactIntegrator, NodalVelocityLawIsAvailableAndItsEnergyIsAccounted) {
  const model::Structure s = Paper();
  const motion::Record r = testing::SyntheticRecord(10.0, 4);
  SimulationOptions o;
  o.gap = 0.05;
  o.cor = 0.5;
  o.impact_law = *MakeImpactLaw("nodal_velocity");
  o.keep_events = true;
  const auto rep = Simulate(s, r, Intensity{2.0, 1, {}}, o);
  ASSERT_TRUE(rep);
  ASSERT_TRUE(rep->result.ok);
  EXPECT_GT(rep->result.n_imp, 0);
  for (const auto& ev : rep->result.events) {
    if (ev.kind == ImpactEvent::Kind::kImpact) {
      EXPECT_NEAR(-ev.v_after / ev.v_before, 0.5, 4e-11);  // measured <= 3.7e-12
    }
  }
  EXPECT_LT(std::abs(rep->result.energy_balance_residual), 2e-13);  // measured 1.4e-14
}

// A run whose deadline has already passed does no step at all and says why, with either
// integrator; the check sits outside the per-step path (every kDeadlineStride steps).
TEST(Deadline, PassedDeadlineStopsBothIntegratorsAtOnce) {
  const model::Structure s = Paper();
  const motion::Record r = motion::Harmonic(2.0, 4.0, 10.0, 0.005);
  const FakeClock clock;
  SimulationOptions o;
  o.gap = 0.02;
  o.clock = &clock;
  o.deadline = clock.Monotonic() - 1;
  for (IntegratorKind kind : {IntegratorKind::kExact, IntegratorKind::kNewmark}) {
    const SimulationResult res = MakeIntegrator(s, kind)->Run(r, o);
    EXPECT_FALSE(res.ok) << Name(kind);
    EXPECT_TRUE(res.timed_out) << Name(kind);
    EXPECT_EQ(res.steps, 0) << Name(kind);
    EXPECT_NE(res.message.find("deadline at t = 0"), std::string::npos) << res.message;
  }
}

// A clock that moves 1 s at every reading: a run reads it once at its start and once every
// kDeadlineStride steps, so a deadline falls at a known step whatever the machine's speed.
class TickingClock final : public Clock {
 public:
  double Monotonic() const override { return now_++; }
  double Wall() const override { return 1.7e9 + now_; }

 private:
  mutable double now_ = 0;
};

// A deadline that falls in the free decay stops the decay there, at the check that first sees
// it. Undamped, the tail never comes to rest, so it can only end at max_free_decay (1e9 s: 2e11
// steps, hours) or at the deadline. Readings: 0 at the start, 1 at the record's only check (100
// steps), then 2, 3, 4, 5 at decay steps 0, 256, 512, 768; the deadline of 5 stops the decay
// after 768 steps of 5 ms. The same for Newmark on the same steps.
TEST(Deadline, StopsTheFreeDecay) {
  model::ModelSpec spec = testing::PaperModel();
  spec.damping.ratio = 0;
  const model::Structure s = model::Structure::Build(spec).value();
  const motion::Record r = motion::Harmonic(2.0, 4.0, 0.5, 0.005);
  SimulationOptions o;
  o.gap = 1e3;
  o.max_free_decay = 1e9;
  const TickingClock clock;
  o.clock = &clock;
  o.deadline = 5;
  for (IntegratorKind kind : {IntegratorKind::kExact, IntegratorKind::kNewmark}) {
    o.newmark_dt = r.dt;  // the same steps for both
    const SimulationResult res = MakeIntegrator(s, kind)->Run(r, o);
    EXPECT_TRUE(res.timed_out) << Name(kind);
    EXPECT_FALSE(res.ok) << Name(kind);
    EXPECT_NE(res.message.find("in the free decay"), std::string::npos) << res.message;
    EXPECT_NEAR(res.decay_time, 768 * r.dt, 1e-9) << Name(kind);
    o.deadline += 7;  // the next run reads on: 6 was this run's cpu_seconds
  }
}

}  // namespace
}  // namespace vida::dynamics
