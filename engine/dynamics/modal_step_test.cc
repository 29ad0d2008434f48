// The modal step's two paths (modal_step.h): the packet pass and the plain scalar loop give
// the same bits, per segment and over whole runs of the exact integrator with impacts,
// sustained contact, several bumpers and simultaneous strikes (measured: no bit differs, so
// the tolerance is zero).
#include "engine/dynamics/modal_step.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <ostream>
#include <random>
#include <string>
#include <vector>

#include "engine/dynamics/exact_integrator.h"
#include "engine/dynamics/mode_sets.h"
#include "engine/model/structure.h"
#include "engine/testing/test_models.h"

namespace vida::dynamics {
namespace {

std::uint64_t Bits(double x) { return std::bit_cast<std::uint64_t>(x); }

// x and y hold the same doubles to the bit (so 0.0 and -0.0 differ).
void ExpectSameBits(const ModeDoubles& x, const ModeDoubles& y, const std::string& what) {
  ASSERT_EQ(x.size(), y.size()) << what;
  for (size_t i = 0; i < x.size(); ++i)
    EXPECT_EQ(Bits(x[i]), Bits(y[i])) << what << "[" << i << "]";
}

// A state of a set's modes on the scale of a run: displacements of a few mm, velocities of a
// few cm/s, random signs (fixed seed).
struct State {
  ModeDoubles q, qd;
};
State RandomState(size_t modes, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  State s;
  for (size_t i = 0; i < modes; ++i) {
    s.q.push_back(3e-3 * u(rng));
    s.qd.push_back(5e-2 * u(rng));
  }
  return s;
}

struct SetCase {
  const char* name;
  unsigned held;  // the mode set: bit b holds bumper b (nodes 3, 5, 7)
  friend void PrintTo(const SetCase& c, std::ostream* os) { *os << c.name; }
};

class ModalStepPaths : public ::testing::TestWithParam<SetCase> {};

TEST_P(ModalStepPaths, PacketsAndScalarLoopGiveTheSameBits) {
  model::ModelSpec spec = testing::PaperModel();
  spec.bumpers = {testing::Bumper(3), testing::Bumper(5), testing::Bumper(7)};
  const model::Structure s = model::Structure::Build(spec).value();
  const std::vector<ModeSet> sets = MakeModeSets(s, BumperSet(s));
  const ModeSet& set = sets[GetParam().held];
  const size_t m = set.osc.size();
  std::mt19937_64 rng(2023);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  double worst_in = 0, worst_dam = 0, worst_no_j = 0;
  for (const double h : {0.005, 0.01, 1e-3}) {
    StepArrays step;
    step.Fill(set, h);
    for (int trial = 0; trial < 20; ++trial) {
      const State x = RandomState(m, rng);
      const double a0 = 5.0 * u(rng), slope = 200.0 * u(rng);
      const bool p0_given = trial % 2 == 1;  // a held load written by the caller
      const size_t n = sets[0].osc.size();
      SegmentArrays pk(n), sc(n), st(n), ss(n);
      if (p0_given) {
        for (size_t i = 0; i < m; ++i)
          pk.p0[i] = sc.p0[i] = st.p0[i] = ss.p0[i] = set.neg_gamma[i] * a0 - 40.0 * u(rng);
      }
      BeginSegment<ModalPath::kPackets>(set, p0_given, a0, slope, x.q.data(), x.qd.data(), pk);
      BeginSegment<ModalPath::kScalar>(set, p0_given, a0, slope, x.q.data(), x.qd.data(), sc);
      ExpectSameBits(pk.c0, sc.c0, "c0");
      ExpectSameBits(pk.c1, sc.c1, "c1");
      ExpectSameBits(pk.u0, sc.u0, "u0");
      ExpectSameBits(pk.v0, sc.v0, "v0");
      ExpectSameBits(pk.p0, sc.p0, "p0");
      ExpectSameBits(pk.p1, sc.p1, "p1");

      // The steady step: the two paths the same bits, its segment BeginSegment's.
      State xp = x, xs = x, xm = x;
      const size_t nb = set.probe.size();
      StepSums ep, es;
      SteadyStep<ModalPath::kPackets>(set, step, p0_given, h, a0, slope, x.q.data(), x.qd.data(),
                                      st, nb, xp.q.data(), xp.qd.data(), &ep);
      SteadyStep<ModalPath::kScalar>(set, step, p0_given, h, a0, slope, x.q.data(), x.qd.data(), ss,
                                     nb, xs.q.data(), xs.qd.data(), &es);
      for (const SegmentArrays* g : {&st, &ss}) {
        ExpectSameBits(g->c0, sc.c0, "steady c0");
        ExpectSameBits(g->c1, sc.c1, "steady c1");
        ExpectSameBits(g->u0, sc.u0, "steady u0");
        ExpectSameBits(g->v0, sc.v0, "steady v0");
        ExpectSameBits(g->p0, sc.p0, "steady p0");
        ExpectSameBits(g->p1, sc.p1, "steady p1");
      }
      ExpectSameBits(xp.q, xs.q, "q");
      ExpectSameBits(xp.qd, xs.qd, "qd");
      EXPECT_EQ(Bits(ep.de_in), Bits(es.de_in));
      EXPECT_EQ(Bits(ep.de_dam), Bits(es.de_dam));
      EXPECT_EQ(Bits(ep.stress_bound), Bits(es.stress_bound));
      EXPECT_EQ(Bits(ep.support_bound), Bits(es.support_bound));
      for (size_t b = 0; b < nb; ++b) {
        EXPECT_EQ(Bits(ep.end_disp[b]), Bits(es.end_disp[b])) << b;
        EXPECT_EQ(Bits(ep.b2[b]), Bits(es.b2[b])) << b;
        // What they sum: each probe's displacement at the end and its bound of |g''|.
        double g = 0, g_abs = 0, b2 = 0, stress = 0, support = 0;
        const ProbeWeights& w = set.probe[b];
        for (size_t i = 0; i < m; ++i) {
          const Index r = static_cast<Index>(i);
          g += w.w_q(r) * xp.q[i];
          g_abs += std::abs(w.w_q(r) * xp.q[i]);
          b2 += std::abs(w.w_q(r)) * set.osc[i].SecondDerivativeBound(st.u0[i], st.v0[i]);
          stress += set.stress.bound_coef(r) * std::abs(xp.q[i]);
          support += set.support.bound_coef(r) * std::abs(xp.q[i]);
        }
        EXPECT_NEAR(ep.end_disp[b], g, 1e-15 * g_abs) << b;
        EXPECT_NEAR(ep.b2[b], b2, 1e-15 * b2) << b;
        EXPECT_NEAR(ep.stress_bound, stress, 1e-15 * stress);
        EXPECT_NEAR(ep.support_bound, support, 1e-15 * support);
      }
      // Against AdvanceMode with the oscillator's T(h), mode by mode: the same state bit for
      // bit (the same expressions), the same bound of |q_h''|, and the energy terms (other
      // expressions, summed in another order) equal to rounding on the scale of the operands
      // of AdvanceMode's differences (q1 - q, h q1 - int q: it loses digits there, the steady
      // step does not).
      double in_m = 0, dam_m = 0, in_abs = 0, dam_abs = 0;
      for (size_t i = 0; i < m; ++i) {
        double de_in, de_dam;
        const Transition tr = set.osc[i].AtWithIntegrals(h);
        const double q0 = xm.q[i];
        // AdvanceModeNoJ (the advance to an event): int q from the mode's equation instead of
        // J, the same state bit for bit, the same damping term.
        double qn = xm.q[i], qdn = xm.qd[i], de_in_n, de_dam_n;
        AdvanceModeNoJ(tr, sc.u0[i], sc.v0[i], sc.c0[i], sc.c1[i], sc.p0[i], sc.p1[i], h, a0, slope,
                       set.neg_gamma[i], set.two_sigma[i], set.inv_w2[i], qn, qdn, de_in_n,
                       de_dam_n);
        AdvanceMode(tr, sc.u0[i], sc.v0[i], sc.c0[i], sc.c1[i], h, a0, slope, set.neg_gamma[i],
                    set.two_sigma[i], xm.q[i], xm.qd[i], de_in, de_dam);
        EXPECT_EQ(Bits(qn), Bits(xm.q[i]));
        EXPECT_EQ(Bits(qdn), Bits(xm.qd[i]));
        EXPECT_EQ(Bits(de_dam_n), Bits(de_dam));
        const double in_scale =
            std::abs(set.neg_gamma[i]) *
            (std::abs(a0) * (std::abs(qn) + std::abs(q0)) + std::abs(slope) * h * std::abs(qn));
        worst_no_j = std::max(worst_no_j, std::abs(de_in_n - de_in) / in_scale);
        const double int_q =
            tr.j1 * sc.u0[i] + tr.j2 * sc.v0[i] + sc.c0[i] * h + 0.5 * sc.c1[i] * h * h;
        in_m += de_in;
        dam_m += de_dam;
        in_abs += std::abs(set.neg_gamma[i]) *
                  (std::abs(a0) * (std::abs(xm.q[i]) + std::abs(q0)) +
                   std::abs(slope) * (h * std::abs(xm.q[i]) + std::abs(int_q)));
        dam_abs += std::abs(de_dam);
      }
      ExpectSameBits(xp.q, xm.q, "q (AdvanceMode)");
      ExpectSameBits(xp.qd, xm.qd, "qd (AdvanceMode)");
      worst_in = std::max(worst_in, std::abs(ep.de_in - in_m) / in_abs);
      worst_dam = std::max(worst_dam, std::abs(ep.de_dam - dam_m) / dam_abs);
    }
  }
  std::printf("steady step against AdvanceMode: de_in %.2g, de_dam %.2g of the terms' sum\n",
              worst_in, worst_dam);
  std::printf("AdvanceModeNoJ against AdvanceMode: de_in %.2g of its operands\n", worst_no_j);
  // Measured: de_in 3.4e-14 (one held), de_dam 4.2e-16.
  EXPECT_LT(worst_in, 1e-13);
  EXPECT_LT(worst_dam, 1e-14);
  // Measured 1.8e-12: on these random states (forcing up to ~20 times a low mode's elastic
  // force) the equation's terms cancel by that much more than J's closed form does; on the ten
  // golden runs E_in moved by less than 2e-14 with it (docs/performance.md, round 4).
  EXPECT_LT(worst_no_j, 1e-11);
}

// 18 modes (free span: pairs only) and 17 (one node held: the odd mode after the packets).
INSTANTIATE_TEST_SUITE_P(Sets, ModalStepPaths,
                         ::testing::Values(SetCase{"free", 0u}, SetCase{"one_held", 2u},
                                           SetCase{"two_held", 5u}),
                         [](const auto& i) { return std::string(i.param.name); });

TEST(ModalStep, AdvanceMatchesTheUndampedClosedForm) {
  // One undamped mode under constant forcing p0 from rest: q(t) = p0 / w^2 (1 - cos w t), and
  // the input energy is the mechanical energy at t (no damping).
  ModeSet set;
  const double w = 7.0, p0 = 2.0, t = 0.3;
  set.osc = {Oscillator(w, 0.0)};
  set.neg_gamma = {-1.0};
  set.inv_w2 = {set.osc[0].inv_omega2()};
  set.two_sigma = {0.0};
  set.w2 = {w * w};
  StepArrays step;
  step.Fill(set, t);
  SegmentArrays seg(1);
  const double q0 = 0, qd0 = 0;
  double q = 0, qd = 0;
  // p = -gamma a = p0 for a = -p0
  StepSums e;
  SteadyStep(set, step, false, t, -p0, 0.0, &q0, &qd0, seg, 0, &q, &qd, &e);
  const double e_in = e.de_in, e_dam = e.de_dam;
  // Measured: 0, 2.8e-17 and 1.4e-17 (q ~ 0.06 m, qd ~ 0.25 m/s, e_in ~ 0.12 J).
  EXPECT_NEAR(q, p0 / (w * w) * (1 - std::cos(w * t)), 3e-16);
  EXPECT_NEAR(qd, p0 / w * std::sin(w * t), 3e-16);
  EXPECT_NEAR(e_in, 0.5 * (qd * qd + w * w * q * q), 1.5e-16);
  EXPECT_EQ(e_dam, 0.0);
}

struct RunCase {
  const char* name;
  std::vector<int> nodes;  // bumper nodes
  double v_min;            // m/s
  const char* law;
  bool harmonic;  // 4 m/s^2 at 4 Hz for 4 s, else the 20 s synthetic record x 2
  friend void PrintTo(const RunCase& c, std::ostream* os) { *os << c.name; }
};

class ScalarReferenceRun : public ::testing::TestWithParam<RunCase> {};

TEST_P(ScalarReferenceRun, GivesTheSameResultsBitForBit) {
  const RunCase& c = GetParam();
  model::ModelSpec spec = testing::PaperModel();
  spec.bumpers.clear();
  for (const int n : c.nodes) spec.bumpers.push_back(testing::Bumper(n, c.v_min));
  const model::Structure s = model::Structure::Build(spec).value();
  const ExactIntegrator in(s);
  const motion::Record r = c.harmonic ? motion::Harmonic(4.0, 4.0, 4.0, 0.001)
                                      : motion::Scaled(testing::SyntheticRecord(20.0, 7), 2.0);
  SimulationOptions o;
  o.gap = c.nodes.size() > 1 ? 0.03 : 0.064;
  o.cor = 0.3;
  o.keep_events = true;
  o.impact_law = *MakeImpactLaw(c.law);
  std::vector<HistorySample> hp, hs;
  const SimulationResult p = in.Run(r, o, [&](const HistorySample& x) { hp.push_back(x); });
  const SimulationResult q =
      in.RunScalarReference(r, o, [&](const HistorySample& x) { hs.push_back(x); });
  ASSERT_TRUE(p.ok && q.ok) << p.message << q.message;
  EXPECT_GT(p.n_imp_all, 10);  // impacts, and below v_min held phases:
  if (c.v_min > 1e-3) {
    EXPECT_GT(p.n_contacts, 0);
  }
  ForEachOutput([&](const auto& f) {
    EXPECT_EQ(Bits(static_cast<double>(p.*f.member)), Bits(static_cast<double>(q.*f.member)))
        << f.name;
  });
  EXPECT_EQ(p.steps, q.steps);
  EXPECT_EQ(Bits(p.e_kin), Bits(q.e_kin));
  EXPECT_EQ(Bits(p.e_strain), Bits(q.e_strain));
  // Several bumpers: simultaneous strikes (ExactRun::Strike) are among the events.
  int simultaneous = 0;
  for (size_t k = 1; k < p.events.size(); ++k)
    simultaneous += p.events[k].t == p.events[k - 1].t && p.events[k].node != p.events[k - 1].node;
  if (c.nodes.size() > 1) {
    EXPECT_GT(simultaneous, 0);
  }
  ASSERT_EQ(p.events.size(), q.events.size());
  for (size_t k = 0; k < p.events.size(); ++k) {
    EXPECT_EQ(Bits(p.events[k].t), Bits(q.events[k].t)) << k;
    EXPECT_EQ(p.events[k].node, q.events[k].node) << k;
    EXPECT_EQ(Bits(p.events[k].v_after), Bits(q.events[k].v_after)) << k;
    EXPECT_EQ(Bits(p.events[k].energy_change), Bits(q.events[k].energy_change)) << k;
  }
  ASSERT_EQ(hp.size(), hs.size());
  for (size_t k = 0; k < hp.size(); ++k) {
    EXPECT_EQ(Bits(hp[k].disp), Bits(hs[k].disp)) << k;
    EXPECT_EQ(Bits(hp[k].e_in), Bits(hs[k].e_in)) << k;
    EXPECT_EQ(Bits(hp[k].e_dam), Bits(hs[k].e_dam)) << k;
  }
}

INSTANTIATE_TEST_SUITE_P(
    Cases, ScalarReferenceRun,
    ::testing::Values(RunCase{"one_bumper", {5}, 1e-4, "mass_impulse", false},
                      RunCase{"one_bumper_contacts", {5}, 5e-2, "mass_impulse", true},
                      RunCase{"symmetric_pair", {3, 7}, 1e-2, "mass_impulse", true},
                      RunCase{"three_nodal", {3, 5, 7}, 1e-2, "nodal_velocity", false}),
    [](const auto& i) { return std::string(i.param.name); });

}  // namespace
}  // namespace vida::dynamics
