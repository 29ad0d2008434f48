// Universal Kriging (UQLab's "Kriging" with a polynomial trend): y(x) = f(x)^T beta + Z(x),
// Z a zero-mean Gaussian process with variance sigma^2 and an anisotropic separable
// correlation. Inputs are scaled to [0, 1] by the training bounds. Hyperparameters (length
// scales, optional nugget) by maximum of the concentrated likelihood, multi-start L-BFGS-B
// (LBFGSpp). Prediction mean and variance include the trend term; closed-form leave-one-out
// errors after Dubrule (1983) and Q^2.
//
// Stochastic Kriging (Ankenman, Nelson & Staum 2010): when each output is a sample mean, it
// carries a known sampling variance V_i (its record-to-record variance over its number of
// records). The covariance of the outputs is then sigma^2 R + diag(V): the fit adds V_i / sigma^2
// to the diagonal of R as a per-point nugget, and sigma^2, no longer concentrated out of the
// likelihood, is one more hyperparameter of the maximum-likelihood search. The mean smooths the
// noise instead of interpolating it; the variance is the mean-square error of the noise-free
// response. With every V_i = 0 the fit is the deterministic one above, exactly.
//
// Thread-safety: a fitted model is immutable; Predict() may be called from several threads.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "engine/common/eigen.h"
#include "engine/common/expected.h"

namespace vida::surrogate {

enum class Trend { kConstant, kLinear, kQuadratic };
enum class Kernel { kGaussian, kExponential, kMatern32, kMatern52 };
const char* Name(Trend t);
const char* Name(Kernel k);
Expected<Trend> TrendFromName(const std::string& s);
Expected<Kernel> KernelFromName(const std::string& s);

struct KrigingOptions {
  Trend trend = Trend::kQuadratic;
  Kernel kernel = Kernel::kGaussian;
  bool nugget = false;      // estimate a nugget (noise-to-signal variance ratio)
  int starts = 8;           // multi-start points of the likelihood optimisation
  std::uint64_t seed = 1;   // for the start points
  double theta_min = 1e-2;  // bounds of the length scales, in scaled [0, 1] units
  double theta_max = 1e1;
};

struct Prediction {
  double mean = 0;
  double variance = 0;
};

class KrigingModel {
 public:
  // Fits by maximum likelihood. X: n x d inputs, y: n outputs. Needs n > number of trend
  // terms and distinct rows.
  static Expected<KrigingModel> Fit(const Mat& x, const Vec& y, const KrigingOptions& options);
  // Stochastic Kriging: `noise` (n, each >= 0, finite) is the sampling variance of each output,
  // in the outputs' units squared. All zero: the same fit as Fit(x, y, options).
  static Expected<KrigingModel> Fit(const Mat& x, const Vec& y, const Vec& noise,
                                    const KrigingOptions& options);
  // Builds the model with given hyperparameters (length scales in scaled units).
  static Expected<KrigingModel> WithHyperparameters(const Mat& x, const Vec& y, Trend trend,
                                                    Kernel kernel, const Vec& theta, double nugget,
                                                    const Vec& lo, const Vec& hi);
  // The same for a stochastic model: its per-point sampling variances and process variance
  // sigma2 (not re-estimated: with noise it is a hyperparameter).
  static Expected<KrigingModel> WithHyperparameters(const Mat& x, const Vec& y, Trend trend,
                                                    Kernel kernel, const Vec& theta, double nugget,
                                                    const Vec& lo, const Vec& hi, const Vec& noise,
                                                    double sigma2);

  Prediction Predict(const Vec& x) const;
  std::vector<Prediction> PredictMany(const Mat& xs) const;  // one row per point

  Trend trend() const { return trend_; }
  Kernel kernel() const { return kernel_; }
  const Vec& theta() const { return theta_; }  // length scales, scaled units
  double nugget() const { return nugget_; }
  // The per-point sampling variances of a stochastic model; empty for a deterministic one.
  const Vec& noise() const { return noise_; }
  bool stochastic() const { return noise_.size() > 0; }
  double sigma2() const { return sigma2_; }
  const Vec& beta() const { return beta_; }
  const Vec& lower() const { return lo_; }
  const Vec& upper() const { return hi_; }
  const Mat& inputs() const { return x_; }  // raw, as given
  const Vec& outputs() const { return y_; }
  double neg_log_likelihood() const { return nll_; }
  // Leave-one-out residuals y_i - yhat_{-i} (Dubrule 1983), their mean square and Q^2.
  const Vec& loo_residuals() const { return loo_; }
  // The variance of each residual, sigma2 / Q_ii: of y_i about its prediction from the others
  // (it holds the point's own sampling variance for a stochastic model).
  const Vec& loo_variances() const { return loo_var_; }
  double loo_mse() const;
  double q2() const;

  // Concentrated negative log-likelihood for hyperparameters (exposed for tests).
  static double NegLogLikelihood(const Mat& xs_scaled, const Vec& y, Trend trend, Kernel kernel,
                                 const Vec& theta, double nugget);
  // Negative log-likelihood of a stochastic model (up to a constant): covariance
  // sigma2 (R + nugget I) + diag(noise), beta by generalised least squares.
  static double NoisyNegLogLikelihood(const Mat& xs_scaled, const Vec& y, Trend trend,
                                      Kernel kernel, const Vec& theta, double nugget,
                                      const Vec& noise, double sigma2);

 private:
  Vec Scale(const Vec& x) const;
  Trend trend_ = Trend::kQuadratic;
  Kernel kernel_ = Kernel::kGaussian;
  static Expected<KrigingModel> Build(const Mat& x, const Vec& y, Trend trend, Kernel kernel,
                                      const Vec& theta, double nugget, const Vec& lo, const Vec& hi,
                                      const Vec& noise, double sigma2);
  Vec lo_, hi_, theta_, beta_, alpha_, loo_, loo_var_, noise_;
  Mat x_, xs_, f_;
  Vec y_;
  double nugget_ = 0, sigma2_ = 0, nll_ = 0;
  Eigen::LLT<Mat> chol_;   // of R (+ nugget + noise / sigma2)
  Eigen::LLT<Mat> fchol_;  // of F^T R^-1 F
  Mat rinv_f_;             // R^-1 F
};

// Trend basis f(x) for scaled x (constant, + linear, + all second-order terms).
Vec TrendBasis(const Vec& x, Trend trend);
// A tiny jitter added to R's diagonal keeps it positive definite in floating point when no
// nugget is fitted.
inline constexpr double kJitter = 1e-10;
// Correlation of two scaled points.
double Correlation(const Vec& a, const Vec& b, const Vec& theta, Kernel kernel);

}  // namespace vida::surrogate
