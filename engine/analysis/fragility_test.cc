#include "engine/analysis/fragility.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

namespace vida::analysis {
namespace {

double Phi(double z) { return 0.5 * std::erfc(-z / std::sqrt(2.0)); }

std::vector<Capacity> Draw(double median, double beta, int n, unsigned seed, double im_max) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0, 1);
  std::vector<Capacity> caps;
  for (int i = 0; i < n; ++i) {
    const double c = median * std::exp(beta * g(rng));
    caps.push_back(c > im_max ? Capacity{true, im_max} : Capacity{false, c});
  }
  return caps;
}

TEST(Fragility, MomentsAndLikelihoodRecoverTheLognormal) {
  const auto caps = Draw(1.8, 0.45, 4000, 3, 1e9);
  auto m = FitMoments(caps);
  ASSERT_TRUE(m) << m.error();
  EXPECT_NEAR(m->median / 1.8, 1.0, 0.03);
  EXPECT_NEAR(m->beta / 0.45, 1.0, 0.04);
  auto l = FitMaximumLikelihood(caps);
  ASSERT_TRUE(l) << l.error();
  EXPECT_NEAR(l->median / 1.8, 1.0, 0.03);
  EXPECT_NEAR(l->beta / 0.45, 1.0, 0.04);
}

TEST(Fragility, CensoredRecordsAreHandledByTheLikelihood) {
  // A third of the records never reach the threshold within IM <= 2.2.
  const auto caps = Draw(1.8, 0.5, 4000, 9, 2.2);
  int censored = 0;
  for (const auto& c : caps) censored += c.censored;
  ASSERT_GT(censored, 800);
  auto mom = FitMoments(caps);
  ASSERT_TRUE(mom);
  EXPECT_EQ(mom->censored, censored);  // counted, not silently dropped
  EXPECT_LT(mom->median, 1.8 * 0.9);   // moments of the survivors alone are biased low
  auto mle = FitMaximumLikelihood(caps);
  ASSERT_TRUE(mle);
  EXPECT_NEAR(mle->median / 1.8, 1.0, 0.04);
  EXPECT_NEAR(mle->beta / 0.5, 1.0, 0.06);
  // used: the observed capacities; the censored ones inform the likelihood and are counted.
  EXPECT_EQ(mle->censored, censored);
  EXPECT_EQ(mle->used, 4000 - censored);
}

TEST(Fragility, LikelihoodRecoversKnownParametersUnderHeavyCensoring) {
  // About half the records censored, at record-specific IMs (each record's IDA stops at its own
  // largest Sa, as with hunt-and-fill): 20 sets of 400 records, true X_m 1.5 g, beta 0.4.
  // Measured: the mean over the sets of ln(fit / true) is 0.0020 for X_m and 0.0054 for beta
  // (each set within 0.056 and 0.149); the moments of the survivors give -0.26 for X_m. The
  // tolerances are 10x the measured means.
  double log_median = 0, log_beta = 0, log_moments = 0;
  for (unsigned seed = 1; seed <= 20; ++seed) {
    std::mt19937_64 rng(seed);
    std::normal_distribution<double> g(0, 1);
    std::vector<Capacity> caps;
    int censored = 0;
    for (int i = 0; i < 400; ++i) {
      const double c = 1.5 * std::exp(0.4 * g(rng));
      const double top = 1.5 * std::exp(0.3 * g(rng));  // the record's largest Sa
      caps.push_back(c > top ? Capacity{true, top} : Capacity{false, c});
      censored += c > top;
    }
    ASSERT_GT(censored, 150);
    auto f = FitMaximumLikelihood(caps);
    ASSERT_TRUE(f) << f.error();
    EXPECT_EQ(f->censored, censored);
    auto m = FitMoments(caps);
    ASSERT_TRUE(m);
    log_median += std::log(f->median / 1.5) / 20;
    log_beta += std::log(f->beta / 0.4) / 20;
    log_moments += std::log(m->median / 1.5) / 20;
  }
  EXPECT_NEAR(log_median, 0.0, 0.02);
  EXPECT_NEAR(log_beta, 0.0, 0.054);
  EXPECT_LT(log_moments, -0.2);
}

TEST(Fragility, TooFewObservedCapacitiesIsNoFit) {
  // Two records reach the threshold, ten never do: no curve, whatever the method.
  std::vector<Capacity> caps{{false, 1.0}, {false, 1.4}};
  for (int i = 0; i < 10; ++i) caps.push_back({true, 3.0});
  EXPECT_FALSE(FitMoments(caps));
  EXPECT_FALSE(FitMaximumLikelihood(caps));
  EXPECT_FALSE(Fit(caps, FitMethod::kMle));
  caps.push_back({false, 1.2});  // the third makes a fit
  EXPECT_TRUE(Fit(caps, FitMethod::kMoments));
  auto f = Fit(caps, FitMethod::kMle);
  ASSERT_TRUE(f) << f.error();
  EXPECT_EQ(f->used, 3);
  EXPECT_EQ(f->censored, 10);
  EXPECT_GT(f->median, 3.0);  // ten of thirteen survive 3 g: the median lies beyond it
  EXPECT_EQ(FitMethodFromName("mle"), FitMethod::kMle);
  EXPECT_EQ(FitMethodFromName("moments"), FitMethod::kMoments);
  EXPECT_FALSE(FitMethodFromName("mom"));
}

TEST(Fragility, BootstrapIntervalsContainTheTrueParameters) {
  // 100 synthetic capacity sets of 150 records (true X_m 1.8 g, beta 0.45; records censored
  // at 3 g, about 13 %), each with a 95 % bootstrap interval from 200 resamples: the true
  // median and the true beta must each lie inside in at least 90 of the 100.
  int median_in = 0, beta_in = 0;
  for (unsigned rep = 0; rep < 100; ++rep) {
    const auto caps = Draw(1.8, 0.45, 150, 1000 + rep, 3.0);
    const FitIntervals iv = BootstrapFit(caps, FitMethod::kMle, 200, rep + 1, 0.95);
    ASSERT_TRUE(iv.median && iv.beta) << "repetition " << rep;
    EXPECT_EQ(iv.median->resamples, 200);
    EXPECT_LT(iv.median->lo, iv.median->hi);
    median_in += iv.median->lo <= 1.8 && 1.8 <= iv.median->hi;
    beta_in += iv.beta->lo <= 0.45 && 0.45 <= iv.beta->hi;
  }
  EXPECT_GE(median_in, 90);
  EXPECT_GE(beta_in, 90);
  EXPECT_LE(median_in, 100);
}

TEST(Fragility, BootstrapSamplesAreSeededAndInRange) {
  const auto a = BootstrapSamples(12, 50, 7), b = BootstrapSamples(12, 50, 7);
  const auto c = BootstrapSamples(12, 50, 8);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
  ASSERT_EQ(a.size(), 50u);
  std::vector<int> seen(12, 0);
  for (const auto& s : a) {
    ASSERT_EQ(s.size(), 12u);
    for (size_t k : s) {
      ASSERT_LT(k, 12u);
      ++seen[k];
    }
  }
  for (int n : seen) EXPECT_GT(n, 0);  // 600 draws reach every record
  // Too few resamples with a value: no interval.
  EXPECT_FALSE(PercentileInterval({1, 2, 3}, 10, 0.95));
  auto iv = PercentileInterval({1, 2, 3, 4, 5}, 10, 0.5);
  ASSERT_TRUE(iv);
  EXPECT_DOUBLE_EQ(iv->lo, 2.0);
  EXPECT_DOUBLE_EQ(iv->hi, 4.0);
  EXPECT_EQ(iv->resamples, 5);
}

TEST(Fragility, PercentilesAndAutomaticThresholds) {
  EXPECT_DOUBLE_EQ(Percentile({3, 1, 2, 4}, 50), 2.5);
  EXPECT_DOUBLE_EQ(Percentile({3, 1, 2, 4}, 0), 1.0);
  EXPECT_DOUBLE_EQ(Percentile({3, 1, 2, 4}, 100), 4.0);
  EXPECT_DOUBLE_EQ(Percentile({10, 20, 30, 40, 50, 60, 70, 80, 90, 100, 110}, 10), 20.0);
  // One design, maxima 10..110: the 10th percentile is 20, the 90th 100, the third largest 90
  // (the highest threshold 3 records reach): from 20 to 90.
  std::vector<double> maxima;
  for (int k = 1; k <= 11; ++k) maxima.push_back(10.0 * k);
  auto t = AutomaticThresholds({maxima}, 5);
  ASSERT_TRUE(t) << t.error();
  EXPECT_EQ(*t, (std::vector<double>{20, 37.5, 55, 72.5, 90}));
  // Every threshold is reached by at least kMinObserved records of every design.
  const std::vector<double> weak{1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11};
  auto both = AutomaticThresholds({maxima, weak}, 4);
  ASSERT_TRUE(both) << both.error();
  EXPECT_DOUBLE_EQ(both->back(), 9.0);  // the weak design's third largest
  for (const auto& m : {maxima, weak})
    EXPECT_GE(std::count_if(m.begin(), m.end(), [&](double v) { return v >= both->back(); }),
              kMinObserved);
  // The 10th percentile of the pooled maxima, 3.1, is below 9: kept.
  EXPECT_DOUBLE_EQ(both->front(), Percentile({1,  2,  3,  4,  5,  6,  7,  8,  9,  10,  11,
                                              10, 20, 30, 40, 50, 60, 70, 80, 90, 100, 110},
                                             10));
  // Records that never impact: the levels start one step above 0.
  auto z = AutomaticThresholds({{0, 0, 0, 0, 0, 0, 40, 50, 60, 80, 100}}, 4);
  ASSERT_TRUE(z) << z.error();
  EXPECT_DOUBLE_EQ(z->back(), 60.0);
  EXPECT_DOUBLE_EQ(z->front(), 15.0);
  // A design with fewer than kMinObserved records does not bound the range.
  auto few = AutomaticThresholds({maxima, {0.5, 0.5}}, 5);
  ASSERT_TRUE(few);
  EXPECT_DOUBLE_EQ(few->back(), 90.0);
  EXPECT_FALSE(AutomaticThresholds({{0, 0, 0}}, 10));
  EXPECT_FALSE(AutomaticThresholds({{}}, 10));
}

TEST(Fragility, FittedVolumeCountsOnlyCellsWithValues) {
  const std::vector<double> im{0, 1, 2, 4}, edp{10, 20, 40};
  std::vector<std::vector<double>> full{
      {0.1, 0.2, 0.4, 0.8}, {0.0, 0.1, 0.2, 0.5}, {0.0, 0.0, 0.1, 0.3}};
  std::vector<std::vector<std::optional<double>>> v;
  for (const auto& r : full) v.emplace_back(r.begin(), r.end());
  const PartialVolume all = FittedSurfaceVolume(im, edp, v);
  ASSERT_TRUE(all.volume);
  EXPECT_NEAR(*all.volume, SurfaceVolume(im, edp, full), 1e-12);
  EXPECT_DOUBLE_EQ(all.coverage, 1.0);
  // The top threshold has no fit: only the band [10, 20] counts, a third of the EDP range.
  v[2].assign(4, std::nullopt);
  const PartialVolume part = FittedSurfaceVolume(im, edp, v);
  ASSERT_TRUE(part.volume);
  EXPECT_NEAR(*part.volume, SurfaceVolume(im, {10, 20}, {full[0], full[1]}), 1e-12);
  EXPECT_NEAR(part.coverage, 1.0 / 3.0, 1e-12);
  EXPECT_DOUBLE_EQ(part.area, 4.0 * 10.0);
  EXPECT_NEAR(*part.mean_probability(), *part.volume / 40.0, 1e-15);
  // One row fitted: no cell has four corners, so there is no volume (not 0).
  v[1].assign(4, std::nullopt);
  const PartialVolume none = FittedSurfaceVolume(im, edp, v);
  EXPECT_FALSE(none.volume);
  EXPECT_DOUBLE_EQ(none.coverage, 0.0);
  EXPECT_FALSE(none.mean_probability());
}

TEST(Fragility, SurfaceVolumeMatchesClosedForm) {
  // F(im) = Phi(ln(im / X) / b), the same for every EDP in [0, E]:
  // int_0^A F dim = A Phi(zA) - X e^{b^2/2} Phi(zA - b), zA = ln(A / X) / b.
  const double x = 1.3, b = 0.4, a = 6.0, e = 3000.0;
  const int n = 4001;
  std::vector<double> im(n), edp{0.0, e};
  std::vector<double> row(n);
  for (int i = 0; i < n; ++i) {
    im[i] = a * i / (n - 1);
    row[i] = FragilityAt({x, b, 1, 0}, im[i]);
  }
  const double za = std::log(a / x) / b;
  const double exact = e * (a * Phi(za) - x * std::exp(b * b / 2) * Phi(za - b));
  const double v = SurfaceVolume(im, edp, {row, row});
  EXPECT_NEAR(v / exact, 1.0, 1e-6);
}

TEST(Fragility, SmoothingAndCapacities) {
  EXPECT_EQ(MovingAverage({1, 2, 3, 4, 5}, 3), (std::vector<double>{1.5, 2, 3, 4, 4.5}));
  EXPECT_EQ(MovingAverage({1, 2, 3}, 1), (std::vector<double>{1, 2, 3}));
  const std::vector<double> im{0.5, 1.0, 1.5, 2.0}, edp{0, 10, 5, 40};
  EXPECT_EQ(CapacityAt(im, edp, 8).im, 1.0);
  EXPECT_FALSE(CapacityAt(im, edp, 8).censored);
  EXPECT_TRUE(CapacityAt(im, edp, 100).censored);
  EXPECT_FALSE(FitMoments({{false, 1.0}, {true, 2.0}}));
  EXPECT_FALSE(FitMoments({{false, 1.0}, {false, 1.1}, {true, 2.0}}));
}

// An EDP that saturates (max_abs_disp stops at the gap, 0.05 m): every record's largest value is
// the gap, to 0.1 %: automatic thresholds are refused as bad input, not "10 levels from 0.05 to
// 0.05" that fit nothing.
TEST(Fragility, AutomaticThresholdsRefuseASaturatingEdp) {
  const std::vector<std::vector<double>> maxima = {{0.05, 0.04998, 0.05}, {0.04996, 0.05, 0.05}};
  auto t = AutomaticThresholds(maxima, 10);
  ASSERT_FALSE(t);
  EXPECT_EQ(t.code(), ErrorCode::kBadInput);
  EXPECT_NE(t.error().find("the EDP saturates"), std::string::npos) << t.error();
  // 2 % apart: thresholds between them.
  EXPECT_TRUE(AutomaticThresholds({{0.049, 0.05, 0.0495}, {0.05, 0.0492, 0.05}}, 10));
}

// ---- coherent fits: the curves of one design never cross ----

// Capacities of 8 records at three thresholds of one design (g; 0: censored at the IDA's top,
// 3 g), as on configs/paper.yaml's design 0: each record's capacity rises with the threshold,
// and the records that still reach the higher thresholds are the early ones, so the observed
// capacities of a higher threshold can sit below those of a lower one. Independent fits of
// such thresholds cross.
std::vector<std::vector<Capacity>> HeavilyCensored() {
  const std::vector<std::vector<double>> c = {
      {0.9, 1.7, 2.05, 2.6, 2.9, 0, 0, 0},
      {1.0, 1.9, 2.1, 0, 0, 0, 0, 0},
      {1.2, 2.2, 2.4, 0, 0, 0, 0, 0},
  };
  std::vector<std::vector<Capacity>> caps;
  for (const auto& row : c) {
    caps.emplace_back();
    for (double v : row) caps.back().push_back(v > 0 ? Capacity{false, v} : Capacity{true, 3.0});
  }
  return caps;
}

// The largest P[EDP >= t_hi | sa] - P[EDP >= t_lo | sa] over t_lo < t_hi and sa in (0, 20] g: a
// positive value is a crossing.
double WorstCrossing(const std::vector<std::optional<LognormalFit>>& fits) {
  double worst = -1;
  for (size_t a = 0; a < fits.size(); ++a)
    for (size_t b = a + 1; b < fits.size(); ++b) {
      if (!fits[a] || !fits[b]) continue;
      for (double sa = 0.01; sa <= 20; sa *= 1.01)
        worst = std::max(worst, FragilityAt(*fits[b], sa) - FragilityAt(*fits[a], sa));
    }
  return worst;
}

TEST(Fragility, CoherentFitsNeverCrossWhereIndependentOnesDo) {
  const std::vector<double> thresholds = {500, 600, 700};
  const auto caps = HeavilyCensored();
  for (FitMethod method : {FitMethod::kMle, FitMethod::kMoments}) {
    std::vector<std::optional<LognormalFit>> independent;
    for (const auto& c : caps) {
      auto f = Fit(c, method);
      independent.push_back(f ? std::optional<LognormalFit>(*f) : std::nullopt);
    }
    ASSERT_GT(WorstCrossing(independent), 0.05) << "the independent fits must cross here";
    auto coherent = FitCoherent(caps, method);
    ASSERT_TRUE(coherent) << coherent.error();
    ASSERT_EQ(coherent->size(), thresholds.size());
    int fitted = 0;
    for (size_t j = 0; j < caps.size(); ++j) {
      EXPECT_EQ((*coherent)[j].has_value(), independent[j].has_value()) << thresholds[j];
      if (!(*coherent)[j]) continue;
      ++fitted;
      EXPECT_EQ((*coherent)[j]->used, independent[j]->used);
      EXPECT_EQ((*coherent)[j]->biased,
                method == FitMethod::kMoments && independent[j]->censored > 0);
    }
    EXPECT_EQ(fitted, 3);
    EXPECT_LE(WorstCrossing(*coherent), 0.0) << (method == FitMethod::kMle ? "mle" : "moments");
  }
}

// No censoring and medians already in order: the joint likelihood's maximum is the closed
// form, each median the geometric mean of its capacities and beta^2 the pooled mean square.
TEST(Fragility, CoherentLikelihoodIsTheClosedFormWithoutCensoring) {
  std::vector<std::vector<Capacity>> caps;
  double ss = 0;
  long n = 0;
  std::vector<double> means;
  for (int j = 0; j < 3; ++j) {
    caps.push_back(Draw(0.8 * (j + 1), 0.35, 15, 11 + j, 1e9));
    double m = 0;
    for (const Capacity& c : caps.back()) m += std::log(c.im) / 15;
    for (const Capacity& c : caps.back()) ss += (std::log(c.im) - m) * (std::log(c.im) - m);
    n += 15;
    means.push_back(m);
  }
  auto fits = FitCoherent(caps, FitMethod::kMle);
  ASSERT_TRUE(fits) << fits.error();
  for (int j = 0; j < 3; ++j) {
    ASSERT_TRUE((*fits)[j]);
    EXPECT_NEAR(std::log((*fits)[j]->median), means[j], 1e-9);
    EXPECT_NEAR((*fits)[j]->beta, std::sqrt(ss / n), 1e-9);
  }
}

// One threshold alone: the coherent fit is the independent one.
TEST(Fragility, OneThresholdCoherentIsTheIndependentFit) {
  const auto caps = Draw(1.2, 0.4, 20, 7, 1.6);  // heavy censoring
  for (FitMethod method : {FitMethod::kMle, FitMethod::kMoments}) {
    auto one = Fit(caps, method);
    auto joint = FitCoherent({caps}, method);
    ASSERT_TRUE(one && joint && (*joint)[0]);
    EXPECT_NEAR((*joint)[0]->median / one->median, 1.0, 1e-7);
    EXPECT_NEAR((*joint)[0]->beta / one->beta, 1.0, 1e-7);
  }
}

// Medians out of order (a higher threshold whose observed records happen to be early ones) are
// pooled: equal, between the two.
TEST(Fragility, MomentsPoolMediansOutOfOrder) {
  std::vector<Capacity> lo, hi;
  for (double c : {1.0, 1.2, 1.4, 1.6}) lo.push_back({false, c});
  for (double c : {0.9, 1.1, 1.3}) hi.push_back({false, c});
  hi.push_back({true, 3.0});
  auto fits = FitCoherent({lo, hi}, FitMethod::kMoments);
  ASSERT_TRUE(fits);
  const double m_lo = (std::log(1.0) + std::log(1.2) + std::log(1.4) + std::log(1.6)) / 4;
  const double m_hi = (std::log(0.9) + std::log(1.1) + std::log(1.3)) / 3;
  const double pooled = (4 * m_lo + 3 * m_hi) / 7;
  EXPECT_NEAR(std::log((*fits)[0]->median), pooled, 1e-12);
  EXPECT_NEAR(std::log((*fits)[1]->median), pooled, 1e-12);
  EXPECT_FALSE((*fits)[0]->biased);
  EXPECT_TRUE((*fits)[1]->biased);
}

// The likelihood's medians out of order (capacities that are not nested, as a moving average
// can make them) are pooled too: equal, at the median of the two thresholds' data together.
TEST(Fragility, LikelihoodPoolsMediansOutOfOrder) {
  std::vector<Capacity> lo, hi;
  for (double c : {1.0, 1.3, 1.6, 2.0}) lo.push_back({false, c});
  for (double c : {0.8, 1.0, 1.2}) hi.push_back({false, c});
  hi.push_back({true, 2.5});
  auto fits = FitCoherent({lo, hi}, FitMethod::kMle);
  ASSERT_TRUE(fits) << fits.error();
  ASSERT_TRUE((*fits)[0] && (*fits)[1]);
  EXPECT_NEAR((*fits)[0]->median, (*fits)[1]->median, 1e-12);
  // The pooled median is the one-threshold MLE of all eight capacities with their censoring
  // (whose L-BFGS stops at 2e-8: measured).
  std::vector<Capacity> all = lo;
  all.insert(all.end(), hi.begin(), hi.end());
  auto pooled = FitMaximumLikelihood(all);
  ASSERT_TRUE(pooled);
  EXPECT_NEAR((*fits)[0]->median / pooled->median, 1.0, 2e-7);
  EXPECT_NEAR((*fits)[0]->beta / pooled->beta, 1.0, 2e-7);
  EXPECT_LE(WorstCrossing(*fits), 0.0);
}

// A degenerate resample (every drawn capacity equal: beta 0) is counted, not averaged in: no
// interval reports beta = 0.
TEST(Fragility, DegenerateResamplesAreCountedNotAveraged) {
  std::vector<Capacity> caps = {
      {false, 1.0}, {false, 1.0}, {false, 1.0}, {false, 1.0}, {false, 1.5}};
  const CoherentIntervals iv = BootstrapCoherent({caps}, FitMethod::kMoments, 400, 9, 0.95);
  EXPECT_GT(iv.degenerate, 0);
  ASSERT_TRUE(iv.thresholds[0].beta);
  EXPECT_GT(iv.thresholds[0].beta->lo, 0.0);
  EXPECT_EQ(iv.thresholds[0].beta->resamples + iv.degenerate, 400);
}

}  // namespace
}  // namespace vida::analysis
