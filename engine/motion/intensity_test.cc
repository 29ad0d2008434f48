#include "engine/motion/intensity.h"

#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>

#include "engine/motion/record.h"
#include "engine/motion/spectrum.h"
#include "engine/testing/test_models.h"

namespace vida::motion {
namespace {

// A harmonic ground acceleration sin(2 pi t) m/s^2 ramped in smoothly over 60 s: its Sa(T) is
// the steady-state amplitude w^2 / |w^2 - W^2 + 2 i z w W| (spectrum_test.cc checks this).
Record RampedHarmonic() {
  Record r = Harmonic(1.0, 1.0, 120.0, 0.001);
  for (size_t k = 0; k < r.accel.size(); ++k) {
    const double x = std::min(1.0, static_cast<double>(k) * r.dt / 60.0);
    r.accel[k] *= 0.5 * (1 - std::cos(std::numbers::pi * x));
  }
  return r;
}

double SteadySa(double period) {
  const double w = 2 * std::numbers::pi / period, big_w = 2 * std::numbers::pi;
  return w * w / std::abs(std::complex<double>(w * w - big_w * big_w, 2 * 0.05 * w * big_w));
}

TEST(Intensity, LogSpacedPeriodsHaveAConstantRatioAndExactEnds) {
  const std::vector<double> t = LogSpacedPeriods(0.046, 0.69, 10);
  ASSERT_EQ(t.size(), 10u);
  EXPECT_EQ(t.front(), 0.046);
  EXPECT_EQ(t.back(), 0.69);
  const double ratio = std::pow(0.69 / 0.046, 1.0 / 9);
  for (size_t i = 1; i < t.size(); ++i) EXPECT_NEAR(t[i] / t[i - 1], ratio, 1e-13);
}

TEST(Intensity, SaAvgIsTheGeometricMeanOfTheSpectrum) {
  // Against the product form of the geometric mean (Sa_1 ... Sa_n)^(1/n), by hand.
  const Record r = testing::SyntheticRecord(10.0, 4);
  const std::vector<double> periods = {0.1, 0.2, 0.4, 0.8};
  double product = 1;
  for (double t : periods) product *= PseudoSpectralAcceleration(r, t);
  const double by_hand = std::pow(product, 0.25);
  EXPECT_NEAR(AverageSpectralAcceleration(r, periods) / by_hand, 1.0, 1e-13);
  EXPECT_NEAR(IntensityOf(r, {Measure::kSaAvg, periods}) * kStandardGravity / by_hand, 1.0, 1e-13);
  // And against the closed-form spectrum of a steady harmonic input at five periods (measured:
  // the mean within 8.7e-5 of it).
  const Record h = RampedHarmonic();
  const std::vector<double> p = LogSpacedPeriods(0.3, 1.5, 5);
  double closed = 1;
  for (double t : p) closed *= SteadySa(t);
  closed = std::pow(closed, 1.0 / 5);
  EXPECT_NEAR(AverageSpectralAcceleration(h, p) / closed, 1.0, 1e-3);
}

TEST(Intensity, SaMeasuresAreSaAtTheirPeriod) {
  const Record r = testing::SyntheticRecord(10.0, 5);
  EXPECT_EQ(IntensityOf(r, {Measure::kSaT1, {0.23}}),
            PseudoSpectralAcceleration(r, 0.23) / kStandardGravity);
  EXPECT_EQ(IntensityOf(r, {Measure::kSa, {0.5}}),
            PseudoSpectralAcceleration(r, 0.5) / kStandardGravity);
  EXPECT_EQ(IntensityOf(r, {Measure::kPga, {}}), PeakAbs(r.accel) / kStandardGravity);
}

TEST(Intensity, PgvOfAHalfSinePulseIsTheClosedForm) {
  // a = A sin(pi t / Td) on [0, Td]: v = A Td / pi (1 - cos(pi t / Td)), PGV = 2 A Td / pi,
  // reached at Td and kept after the pulse (no baseline correction).
  for (double td : {0.1, 0.5, 2.0}) {
    const double amplitude = 3.0, dt = td / 1000;
    Record r;
    r.dt = dt;
    for (int k = 0; k <= 1000; ++k)
      r.accel.push_back(amplitude * std::sin(std::numbers::pi * k / 1000.0));
    for (int k = 0; k < 500; ++k) r.accel.push_back(0.0);
    // The sampled sine integrated exactly: relative error (pi / 1000)^2 / 12 = 8.2e-7 (measured).
    EXPECT_NEAR(PeakGroundVelocity(r) / (2 * amplitude * td / std::numbers::pi), 1.0, 1e-5)
        << "Td = " << td;
    EXPECT_NEAR(IntensityOf(r, {Measure::kPgv, {}}), PeakGroundVelocity(r), 0);
  }
  // A full sine a = A sin(2 pi t / Td) has its PGV A Td / pi at mid-pulse and ends at rest
  // (measured: within 3.3e-6).
  Record full;
  full.dt = 0.001;
  for (int k = 0; k <= 1000; ++k)
    full.accel.push_back(-2.0 * std::sin(2 * std::numbers::pi * k / 1000.0));
  EXPECT_NEAR(PeakGroundVelocity(full) / (2.0 * 1.0 / std::numbers::pi), 1.0, 3e-5);
}

TEST(Intensity, PgvFindsThePeakInsideAStep) {
  // a = 1 then -1 one second later: v rises to 1/4 at t = 0.5 s and returns to 0 at 1 s.
  Record r;
  r.dt = 1.0;
  r.accel = {1.0, -1.0};
  EXPECT_DOUBLE_EQ(PeakGroundVelocity(r), 0.25);
}

TEST(Intensity, ScalingToALevelGivesThatLevel) {
  const Record r = testing::SyntheticRecord(10.0, 6);
  const std::vector<IntensityMeasure> measures = {
      {Measure::kPga, {}},
      {Measure::kPgv, {}},
      {Measure::kSaAvg, LogSpacedPeriods(0.05, 0.7, 10)},
      {Measure::kSa, {0.4}}};
  for (const IntensityMeasure& im : measures) {
    for (double level : {0.15, 0.8, 2.5}) {
      const double f = level / IntensityOf(r, im);
      EXPECT_NEAR(IntensityOf(Scaled(r, f), im) / level, 1.0, 1e-13) << MeasureName(im.measure);
    }
  }
}

TEST(Intensity, NamesUnitsAndLabels) {
  for (Measure m : {Measure::kSaT1, Measure::kSa, Measure::kSaAvg, Measure::kPga, Measure::kPgv}) {
    Measure back{};
    ASSERT_TRUE(MeasureFromName(MeasureName(m), &back));
    EXPECT_EQ(back, m);
  }
  Measure none{};
  EXPECT_FALSE(MeasureFromName("sa_avgg", &none));
  EXPECT_STREQ(MeasureUnit(Measure::kPgv), "m/s");
  EXPECT_STREQ(MeasureUnit(Measure::kPga), "g");
  EXPECT_EQ(MeasureLabel({Measure::kSaAvg, {0.046, 0.69}}), "Sa_avg(0.046-0.69 s)");
  EXPECT_EQ(MeasureLabel({Measure::kSa, {0.5}}), "Sa(0.5 s)");
  EXPECT_EQ(MeasureLabel({Measure::kSaT1, {0.23}}), "Sa(T1)");
}

}  // namespace
}  // namespace vida::motion
