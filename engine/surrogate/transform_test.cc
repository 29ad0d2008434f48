// The output transforms of engine/surrogate/transform.h: domains, back-transform (median and
// variance against sampling), per-point values (the mean of the transformed values, not the
// transform of the mean), and a count surrogate that never predicts a negative count.
#include "engine/surrogate/transform.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

namespace vida::surrogate {
namespace {

TEST(Transform, RoundTripsAndDomains) {
  for (Transform t : {Transform::kNone, Transform::kLog1p, Transform::kLog, Transform::kLogit}) {
    EXPECT_EQ(*TransformFromName(Name(t)), t);
    for (double y : {0.3, 0.5, 0.9}) EXPECT_NEAR(Inverse(t, *Forward(t, y)), y, 1e-14) << Name(t);
  }
  EXPECT_FALSE(TransformFromName("sqrt"));
  EXPECT_NEAR(Inverse(Transform::kLog1p, *Forward(Transform::kLog1p, 1e4)), 1e4, 1e-9);
  EXPECT_EQ(*Forward(Transform::kLog1p, 0), 0);
  EXPECT_FALSE(Forward(Transform::kLog1p, -1));
  EXPECT_FALSE(Forward(Transform::kLog, 0));
  EXPECT_NE(Forward(Transform::kLog, 0).error().find("log1p"), std::string::npos);
  EXPECT_FALSE(Forward(Transform::kLogit, 1.5));
  EXPECT_FALSE(Forward(Transform::kNone, std::nan("")));
  // The logit clamp: 0 and 1 map to the logits of 1e-4 and 1 - 1e-4.
  EXPECT_NEAR(*Forward(Transform::kLogit, 0), std::log(kLogitClamp / (1 - kLogitClamp)), 1e-12);
  EXPECT_NEAR(*Forward(Transform::kLogit, 1), -std::log(kLogitClamp / (1 - kLogitClamp)), 1e-12);
  // A latent count below 0 is the count 0, never a negative one.
  EXPECT_EQ(Inverse(Transform::kLog1p, -3.0), 0.0);
  EXPECT_EQ(BackTransform(Transform::kLog1p, {-0.5, 0.2}).mean, 0.0);
}

TEST(Transform, BackTransformIsTheMedianWithTheSampledVariance) {
  std::mt19937_64 rng(9);
  for (Transform t : {Transform::kLog1p, Transform::kLog, Transform::kLogit}) {
    const Prediction latent{1.2, 0.09};
    const Prediction back = BackTransform(t, latent);
    std::normal_distribution<double> g(latent.mean, std::sqrt(latent.variance));
    const int n = 200000;
    std::vector<double> ys;
    double sum = 0, ss = 0;
    for (int i = 0; i < n; ++i) {
      const double y = Inverse(t, g(rng));
      ys.push_back(y);
      sum += y;
      ss += y * y;
    }
    std::nth_element(ys.begin(), ys.begin() + n / 2, ys.end());
    EXPECT_NEAR(back.mean, ys[n / 2], 2e-3 * back.mean) << Name(t);
    const double var = ss / n - (sum / n) * (sum / n);
    // log, log1p: exact (lognormal); logit: the delta method, within 5 % at s2 = 0.09.
    EXPECT_NEAR(back.variance, var, (t == Transform::kLogit ? 0.05 : 0.02) * var) << Name(t);
  }
}

TEST(Transform, PointValuesAreMeansOfTheTransformedRecords) {
  auto v = TransformedPointValues({{0, 99}, {9, 9, 9}, {4}}, Transform::kLog1p);
  ASSERT_TRUE(v) << v.error();
  EXPECT_NEAR(v->mean(0), std::log(100.0) / 2, 1e-14);  // not log1p(49.5)
  EXPECT_NEAR(v->mean(1), std::log(10.0), 1e-14);
  const double var0 = 2 * std::pow(std::log(100.0) / 2, 2);  // sample variance, n - 1 = 1
  EXPECT_NEAR(v->record_var(0), var0, 1e-12);
  EXPECT_NEAR(v->noise(0), var0 / 2, 1e-12);
  EXPECT_EQ(v->noise(1), 0);
  // One record: the pooled record-to-record variance of the others, over one record.
  EXPECT_EQ(v->pooled, 1);
  EXPECT_NEAR(v->noise(2), var0 / 2, 1e-12);
  auto single = TransformedPointValues({{1}, {2}}, Transform::kNone);
  ASSERT_TRUE(single);
  EXPECT_EQ(single->noise.size(), 0);  // not known anywhere: none, not 0
  auto bad = TransformedPointValues({{1, 2}, {3, -1}}, Transform::kLog1p);
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().find("design point 1"), std::string::npos);
}

TEST(Transform, CountSurrogateRecoversAKnownCountSurfaceAndIsNeverNegative) {
  // Counts spanning 0..~2e4 on a 7x7 grid: per record expm1(f(x) + eps), eps ~ N(0, sd(x)^2);
  // the median count is expm1(f(x)).
  auto f = [](double a, double b) { return 10 * a * a * (0.3 + 0.7 * b); };
  auto sd = [](double a, double b) { return 0.05 + 0.5 * a * b; };
  std::mt19937_64 rng(21);
  std::normal_distribution<double> g(0, 1);
  const int side = 7, records = 10;
  Mat x(side * side, 2);
  std::vector<std::vector<double>> counts;
  Vec raw_mean(side * side);
  for (int i = 0; i < side; ++i)
    for (int j = 0; j < side; ++j) {
      const Index r = i * side + j;
      const double a = i / (side - 1.0), b = j / (side - 1.0);
      x.row(r) << a, b;
      std::vector<double> ys;
      for (int k = 0; k < records; ++k)
        ys.push_back(std::round(std::expm1(f(a, b) + sd(a, b) * g(rng))));
      raw_mean(r) = 0;
      for (double y : ys) raw_mean(r) += y / records;
      counts.push_back(ys);
    }
  auto v = TransformedPointValues(counts, Transform::kLog1p);
  ASSERT_TRUE(v) << v.error();
  KrigingOptions o;
  o.trend = Trend::kQuadratic;
  auto latent = KrigingModel::Fit(x, v->mean, v->noise, o);
  auto raw = KrigingModel::Fit(x, raw_mean, o);
  ASSERT_TRUE(latent && raw);
  const TransformedModel m(*latent, Transform::kLog1p);
  int negative_raw = 0;
  double err_log = 0;
  for (int i = 0; i <= 30; ++i)
    for (int j = 0; j <= 30; ++j) {
      const Vec p = (Vec(2) << i / 30.0, j / 30.0).finished();
      const Prediction q = m.Predict(p);
      ASSERT_GE(q.mean, 0);
      ASSERT_GE(q.variance, 0);
      negative_raw += raw->Predict(p).mean < 0;
      err_log = std::max(err_log, std::abs(std::log1p(q.mean) - f(p(0), p(1))));
    }
  std::printf(
      "raw-mean Kriging: %d of 961 predictions negative; log1p max |error| %.3f, Q2 %.4f, Q2 in "
      "counts %.4f\n",
      negative_raw, err_log, m.q2(), m.q2_original());
  // Measured: 560 of 961 raw predictions negative; max |log error| 0.333 (a factor 1.4 on the
  // count), Q2 0.998, in counts 0.981.
  EXPECT_GT(negative_raw, 0);  // the data is one that breaks an untransformed fit
  EXPECT_LT(err_log, 3.0);
  EXPECT_GT(m.q2(), 0.98);
  EXPECT_GT(m.q2_original(), 0.8);
}

}  // namespace
}  // namespace vida::surrogate
