// Stochastic Kriging (Ankenman, Nelson & Staum 2010) in KrigingModel: the noise-free case is
// the deterministic fit, the closed-form leave-one-out of the noisy model equals a refit, and on
// a known function with known heteroscedastic noise the stochastic mean is closer to the
// function than the interpolating one.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "engine/surrogate/kriging.h"
#include "engine/surrogate/transform.h"
#include "engine/testing/test_models.h"

namespace vida::surrogate {
namespace {

TEST(StochasticKriging, ZeroNoiseIsTheDeterministicFitExactly) {
  const Mat x = testing::PaperCcdInputs();
  Vec y(x.rows());
  for (Index i = 0; i < x.rows(); ++i) y(i) = testing::SmoothResponse(x.row(i).transpose());
  for (bool nugget : {false, true}) {
    KrigingOptions o;
    o.nugget = nugget;
    auto plain = KrigingModel::Fit(x, y, o);
    auto zero = KrigingModel::Fit(x, y, Vec::Zero(x.rows()), o);
    ASSERT_TRUE(plain && zero);
    EXPECT_FALSE(zero->stochastic());
    for (Index k = 0; k < 3; ++k)
      EXPECT_NEAR(zero->theta()(k), plain->theta()(k), 1e-12 * plain->theta()(k));
    EXPECT_NEAR(zero->sigma2(), plain->sigma2(), 1e-12 * plain->sigma2());
    EXPECT_NEAR(zero->nugget(), plain->nugget(), 1e-12 * (1 + plain->nugget()));
    EXPECT_NEAR(zero->q2(), plain->q2(), 1e-12);
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> u(0, 1);
    for (int t = 0; t < 40; ++t) {
      const Vec p =
          (Vec(3) << 0.04 + 0.04 * u(rng), 0.01 + 0.98 * u(rng), 0.6 + 2.8 * u(rng)).finished();
      const Prediction a = plain->Predict(p), b = zero->Predict(p);
      EXPECT_NEAR(b.mean, a.mean, 1e-12 * (1 + std::abs(a.mean)));
      EXPECT_NEAR(b.variance, a.variance, 1e-12 * (1 + a.variance));
    }
  }
}

TEST(StochasticKriging, VanishingNoiseConvergesToTheDeterministicFit) {
  // The noisy likelihood (sigma^2 searched, not concentrated out) with noise 1e-12 of the
  // outputs' variance reaches the deterministic optimum: the same likelihood (the full one is
  // the concentrated one + n/2) and sigma^2. The likelihood is flat along the gap's length
  // scale, so the two searches stop at different theta (0.024 and 0.032) of nearly equal
  // likelihood. Measured: likelihoods 3.3e-4 apart, sigma^2 6e-5 (log), means 8.6e-3 (0.7 % of
  // the outputs' spread).
  const Mat x = testing::PaperCcdInputs();
  Vec y(x.rows());
  for (Index i = 0; i < x.rows(); ++i) y(i) = testing::SmoothResponse(x.row(i).transpose());
  const double spread = std::sqrt((y.array() - y.mean()).square().mean());
  auto plain = KrigingModel::Fit(x, y, {});
  auto tiny = KrigingModel::Fit(x, y, Vec::Constant(x.rows(), 1e-12 * spread * spread), {});
  ASSERT_TRUE(plain && tiny);
  EXPECT_TRUE(tiny->stochastic());
  EXPECT_NEAR(tiny->neg_log_likelihood(), plain->neg_log_likelihood() + x.rows() / 2.0, 3e-3);
  EXPECT_NEAR(std::log(tiny->sigma2() / plain->sigma2()), 0, 6e-4);
  std::mt19937_64 rng(8);
  std::uniform_real_distribution<double> u(0, 1);
  for (int t = 0; t < 40; ++t) {
    const Vec p =
        (Vec(3) << 0.04 + 0.04 * u(rng), 0.01 + 0.98 * u(rng), 0.6 + 2.8 * u(rng)).finished();
    EXPECT_NEAR(tiny->Predict(p).mean, plain->Predict(p).mean, 0.07 * spread);
  }
}

// Heteroscedastic test data: per point `records` draws of f(x) + N(0, sd(x)^2), summarised as
// the mean and the sampling variance of the mean (sample variance / records).
struct Noisy {
  Mat x;
  Vec mean, noise;
};

double Truth(const Vec& x) { return std::sin(3 * x(0)) + std::cos(2 * x(1)) * x(0); }
double NoiseSd(const Vec& x) { return 0.02 + 0.4 * x(0) * x(1); }

Noisy MakeNoisy(std::uint64_t seed, int records) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0, 1);
  Noisy d;
  const int side = 6;
  d.x.resize(side * side, 2);
  std::vector<std::vector<double>> per_point;
  for (int i = 0; i < side; ++i)
    for (int j = 0; j < side; ++j) {
      const Index r = i * side + j;
      d.x.row(r) << i / (side - 1.0), j / (side - 1.0);
      std::vector<double> ys;
      for (int k = 0; k < records; ++k)
        ys.push_back(Truth(d.x.row(r).transpose()) + NoiseSd(d.x.row(r).transpose()) * g(rng));
      per_point.push_back(ys);
    }
  auto v = TransformedPointValues(per_point, Transform::kNone);
  EXPECT_TRUE(v) << v.error();
  d.mean = v->mean;
  d.noise = v->noise;
  return d;
}

double GridRmse(const KrigingModel& m) {
  double ss = 0;
  int count = 0;
  for (int i = 0; i <= 40; ++i)
    for (int j = 0; j <= 40; ++j) {
      const Vec p = (Vec(2) << i / 40.0, j / 40.0).finished();
      const double e = m.Predict(p).mean - Truth(p);
      ss += e * e;
      ++count;
    }
  return std::sqrt(ss / count);
}

TEST(StochasticKriging, FollowsAKnownFunctionCloserThanInterpolatingTheNoise) {
  // Measured over these 6 seeds: mean plain RMSE 0.0904, stochastic 0.0279 (ratio 0.31; each
  // seed 0.26..0.70, seed 3's interpolant overshoots to 0.286). Asserted: the mean ratio below
  // 0.93 (a tenth of the measured margin 0.69) and no seed worse than plain.
  KrigingOptions o;
  o.trend = Trend::kConstant;
  double plain_sum = 0, sk_sum = 0;
  for (std::uint64_t seed = 1; seed <= 6; ++seed) {
    const Noisy d = MakeNoisy(seed, 8);
    auto plain = KrigingModel::Fit(d.x, d.mean, o);
    auto sk = KrigingModel::Fit(d.x, d.mean, d.noise, o);
    ASSERT_TRUE(plain && sk);
    EXPECT_TRUE(sk->stochastic());
    const double a = GridRmse(*plain), b = GridRmse(*sk);
    std::printf("seed %d: plain RMSE %.4f, stochastic %.4f\n", static_cast<int>(seed), a, b);
    EXPECT_LT(b, a) << "seed " << seed;
    plain_sum += a;
    sk_sum += b;
  }
  std::printf("mean: plain %.4f, stochastic %.4f, ratio %.3f\n", plain_sum / 6, sk_sum / 6,
              sk_sum / plain_sum);
  EXPECT_LT(sk_sum / plain_sum, 0.93);
}

TEST(StochasticKriging, DoesNotInterpolateTheNoiseAndRebuildsExactly) {
  const Noisy d = MakeNoisy(3, 8);
  KrigingOptions o;
  o.trend = Trend::kConstant;
  auto m = KrigingModel::Fit(d.x, d.mean, d.noise, o);
  ASSERT_TRUE(m) << m.error();
  double moved = 0;
  for (Index i = 0; i < d.x.rows(); ++i) {
    const Prediction p = m->Predict(d.x.row(i).transpose());
    moved = std::max(moved, std::abs(p.mean - d.mean(i)) / std::sqrt(d.noise(i)));
    EXPECT_GT(p.variance, 0) << "point " << i;  // the noise-free response is not known there
  }
  EXPECT_GT(moved, 0.3);  // some mean is smoothed by a good part of its standard error
  auto r = KrigingModel::WithHyperparameters(d.x, d.mean, m->trend(), m->kernel(), m->theta(),
                                             m->nugget(), m->lower(), m->upper(), m->noise(),
                                             m->sigma2());
  ASSERT_TRUE(r) << r.error();
  const Vec p = (Vec(2) << 0.37, 0.81).finished();
  EXPECT_EQ(r->Predict(p).mean, m->Predict(p).mean);
  EXPECT_EQ(r->Predict(p).variance, m->Predict(p).variance);
  EXPECT_EQ(r->q2(), m->q2());
  EXPECT_EQ(r->neg_log_likelihood(), m->neg_log_likelihood());
}

TEST(StochasticKriging, ClosedFormLeaveOneOutEqualsRefittingWithTheNoise) {
  const Noisy d = MakeNoisy(4, 6);
  KrigingOptions o;
  o.trend = Trend::kLinear;
  auto m = KrigingModel::Fit(d.x, d.mean, d.noise, o);
  ASSERT_TRUE(m) << m.error();
  const Index n = d.x.rows();
  for (Index i = 0; i < n; ++i) {
    Mat xr(n - 1, 2);
    Vec yr(n - 1), vr(n - 1);
    for (Index j = 0, k = 0; j < n; ++j)
      if (j != i) {
        xr.row(k) = d.x.row(j);
        vr(k) = d.noise(j);
        yr(k++) = d.mean(j);
      }
    auto mi =
        KrigingModel::WithHyperparameters(xr, yr, m->trend(), m->kernel(), m->theta(), m->nugget(),
                                          m->lower(), m->upper(), vr, m->sigma2());
    ASSERT_TRUE(mi) << mi.error();
    const double brute = d.mean(i) - mi->Predict(d.x.row(i).transpose()).mean;
    EXPECT_NEAR(m->loo_residuals()(i), brute, 1e-8 * (1 + std::abs(brute))) << "point " << i;
    // The residual's variance: the refit's prediction variance plus what the point's own mean
    // carries, its sampling variance and the nugget's share of sigma2.
    const double var = mi->Predict(d.x.row(i).transpose()).variance + d.noise(i) +
                       m->sigma2() * (m->nugget() + kJitter);
    EXPECT_NEAR(m->loo_variances()(i), var, 1e-8 * var) << "point " << i;
  }
}

TEST(StochasticKriging, LikelihoodOptimumBeatsNeighbouringProcessVariances) {
  const Noisy d = MakeNoisy(5, 8);
  KrigingOptions o;
  o.trend = Trend::kConstant;
  auto m = KrigingModel::Fit(d.x, d.mean, d.noise, o);
  ASSERT_TRUE(m) << m.error();
  Mat xs = d.x;  // already in [0, 1]
  for (double f : {0.5, 2.0})
    EXPECT_LT(m->neg_log_likelihood(),
              KrigingModel::NoisyNegLogLikelihood(xs, d.mean, m->trend(), m->kernel(), m->theta(),
                                                  0, d.noise, f * m->sigma2()));
}

TEST(StochasticKriging, RejectsBadNoise) {
  const Noisy d = MakeNoisy(1, 4);
  Vec bad = d.noise;
  bad(2) = -1e-3;
  EXPECT_FALSE(KrigingModel::Fit(d.x, d.mean, bad, {}));
  bad(2) = std::nan("");
  EXPECT_FALSE(KrigingModel::Fit(d.x, d.mean, bad, {}));
  EXPECT_FALSE(KrigingModel::Fit(d.x, d.mean, Vec::Zero(3), {}));
}

}  // namespace
}  // namespace vida::surrogate
