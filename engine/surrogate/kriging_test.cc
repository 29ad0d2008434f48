#include "engine/surrogate/kriging.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "engine/testing/test_models.h"

namespace vida::surrogate {
namespace {

TEST(Kriging, InterpolatesWithoutNuggetAndVarianceVanishesThere) {
  const Mat x = testing::PaperCcdInputs();
  Vec y(x.rows());
  for (Index i = 0; i < x.rows(); ++i) y(i) = testing::SmoothResponse(x.row(i).transpose());
  for (Kernel k : {Kernel::kGaussian, Kernel::kExponential, Kernel::kMatern32, Kernel::kMatern52}) {
    KrigingOptions o;
    o.kernel = k;
    auto m = KrigingModel::Fit(x, y, o);
    ASSERT_TRUE(m) << m.error();
    for (Index i = 0; i < x.rows(); ++i) {
      const Prediction p = m->Predict(x.row(i).transpose());
      EXPECT_NEAR(p.mean, y(i), 1e-6 * (1 + std::abs(y(i)))) << Name(k);
      EXPECT_LT(p.variance, 1e-6 * m->sigma2() + 1e-14) << Name(k);
    }
    // Away from the data the variance is positive.
    EXPECT_GT(m->Predict((Vec(3) << 0.05, 0.3, 1.1).finished()).variance, 1e-6 * m->sigma2())
        << Name(k);
  }
}

TEST(Kriging, ClosedFormLeaveOneOutEqualsRefitting) {
  const Mat x = testing::PaperCcdInputs();
  Vec y(x.rows());
  for (Index i = 0; i < x.rows(); ++i) y(i) = testing::SmoothResponse(x.row(i).transpose());
  auto m = KrigingModel::Fit(x, y, {});
  ASSERT_TRUE(m) << m.error();
  for (Index i = 0; i < x.rows(); ++i) {
    Mat xr(x.rows() - 1, 3);
    Vec yr(x.rows() - 1);
    for (Index j = 0, k = 0; j < x.rows(); ++j)
      if (j != i) {
        xr.row(k) = x.row(j);
        yr(k++) = y(j);
      }
    auto mi = KrigingModel::WithHyperparameters(xr, yr, m->trend(), m->kernel(), m->theta(),
                                                m->nugget(), m->lower(), m->upper());
    ASSERT_TRUE(mi) << mi.error();
    const double brute = y(i) - mi->Predict(x.row(i).transpose()).mean;
    EXPECT_NEAR(m->loo_residuals()(i), brute, 1e-6 * (1 + std::abs(brute))) << "point " << i;
  }
  EXPECT_LE(m->q2(), 1.0);
}

TEST(Kriging, QuadraticTrendReproducesAQuadraticExactly) {
  const Mat x = testing::PaperCcdInputs();
  auto q = [](const Vec& v) {
    return 1.5 - 20 * v(0) + 3 * v(1) * v(1) + 0.4 * v(2) + 50 * v(0) * v(1) - 0.7 * v(1) * v(2) +
           v(2) * v(2);
  };
  Vec y(x.rows());
  for (Index i = 0; i < x.rows(); ++i) y(i) = q(x.row(i).transpose());
  auto m = KrigingModel::Fit(x, y, {});
  ASSERT_TRUE(m) << m.error();
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(0, 1);
  for (int t = 0; t < 50; ++t) {
    const Vec p =
        (Vec(3) << 0.04 + 0.04 * u(rng), 0.01 + 0.98 * u(rng), 0.6 + 2.8 * u(rng)).finished();
    EXPECT_NEAR(m->Predict(p).mean, q(p), 1e-7 * (1 + std::abs(q(p))));
  }
}

TEST(Kriging, MaximumLikelihoodRecoversLengthScales) {
  // Data drawn from a zero-mean GP with known anisotropic Gaussian correlation; four
  // independent draws: each estimate within the spread such samples give, their mean close.
  const Vec theta_true = (Vec(2) << 0.12, 0.3).finished();
  double sum_log[2] = {0, 0};
  for (unsigned seed : {11u, 12u, 13u, 14u}) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(0, 1);
    std::normal_distribution<double> g(0, 1);
    const Index n = 100;
    Mat x(n, 2);
    for (Index i = 0; i < n; ++i) x.row(i) << u(rng), u(rng);
    x.row(0) << 0, 0;  // pin the corners so the scaling to [0, 1] is the identity
    x.row(1) << 1, 1;
    Mat r(n, n);
    for (Index i = 0; i < n; ++i)
      for (Index j = 0; j < n; ++j)
        r(i, j) =
            Correlation(x.row(i).transpose(), x.row(j).transpose(), theta_true, Kernel::kGaussian) +
            (i == j ? 1e-8 : 0);
    Vec z(n);
    for (Index i = 0; i < n; ++i) z(i) = g(rng);
    const Mat lower = Eigen::LLT<Mat>(r).matrixL();
    const Vec y = 2.0 * (lower * z);
    KrigingOptions o;
    o.trend = Trend::kConstant;
    o.starts = 6;
    auto m = KrigingModel::Fit(x, y, o);
    ASSERT_TRUE(m) << m.error();
    for (int k = 0; k < 2; ++k) {
      const double lr = std::log(m->theta()(k) / theta_true(k));
      EXPECT_LT(std::abs(lr), 0.4) << "seed " << seed << " dim " << k;
      sum_log[k] += lr / 4;
    }
    EXPECT_LT(m->neg_log_likelihood(),
              KrigingModel::NegLogLikelihood(x, y, o.trend, o.kernel,
                                             (Vec(2) << 0.3, 0.12).finished(), 0));
  }
  EXPECT_LT(std::abs(sum_log[0]), 0.15);
  EXPECT_LT(std::abs(sum_log[1]), 0.15);
}

// What a nugget does: the fit estimates the noise (sigma 0.05 here) instead of interpolating it,
// so it does not pass through the noisy points, keeps a predictive variance at them, and lies
// closer to the noise-free curve than the data do. Measured (seed 5, deterministic): nugget
// 8.6e-4, max error 0.045, RMS residual 0.033, least variance at a point 1.5e-4; the same fit
// with the nugget left out of the prediction's correlation matrix errs by 0.054.
TEST(Kriging, NuggetSmoothsNoisyData) {
  std::mt19937_64 rng(5);
  std::normal_distribution<double> g(0, 0.05);
  Mat x(40, 1);
  Vec y(40);
  for (Index i = 0; i < 40; ++i) {
    x(i, 0) = i / 39.0;
    y(i) = std::sin(6 * x(i, 0)) + g(rng);
  }
  KrigingOptions o;
  o.trend = Trend::kConstant;
  o.nugget = true;
  auto m = KrigingModel::Fit(x, y, o);
  ASSERT_TRUE(m) << m.error();
  EXPECT_GT(m->nugget(), 1e-4);
  double err = 0, residual2 = 0, smallest_variance = 1e300;
  for (Index i = 0; i < 40; ++i) {
    const Prediction p = m->Predict(x.row(i).transpose());
    err = std::max(err, std::abs(p.mean - std::sin(6 * x(i, 0))));
    residual2 += (p.mean - y(i)) * (p.mean - y(i));
    smallest_variance = std::min(smallest_variance, p.variance);
  }
  const double rms_residual = std::sqrt(residual2 / 40);
  // Not an interpolation: the residuals at the data are of the noise's size (sigma 0.05).
  EXPECT_GT(rms_residual, 0.02);
  EXPECT_LT(rms_residual, 0.08);
  // Uncertain at the data points too (an interpolating fit has variance 0 there).
  EXPECT_GT(smallest_variance, 1e-5);
  EXPECT_LT(err, 0.05);
}

TEST(Kriging, RejectsTooFewPointsForTheTrend) {
  Mat x(5, 3);
  x << 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 1, 1, 1;
  EXPECT_FALSE(KrigingModel::Fit(x, Vec::Ones(5), {}));
}

}  // namespace
}  // namespace vida::surrogate
