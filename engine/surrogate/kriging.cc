#include "engine/surrogate/kriging.h"

#include <LBFGSB.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <random>

namespace vida::surrogate {

const char* Name(Trend t) {
  switch (t) {
    case Trend::kConstant:
      return "constant";
    case Trend::kLinear:
      return "linear";
    case Trend::kQuadratic:
      return "quadratic";
  }
  return "?";
}

const char* Name(Kernel k) {
  switch (k) {
    case Kernel::kGaussian:
      return "gaussian";
    case Kernel::kExponential:
      return "exponential";
    case Kernel::kMatern32:
      return "matern32";
    case Kernel::kMatern52:
      return "matern52";
  }
  return "?";
}

Expected<Trend> TrendFromName(const std::string& s) {
  for (Trend t : {Trend::kConstant, Trend::kLinear, Trend::kQuadratic})
    if (s == Name(t)) return t;
  return Error{"unknown trend '" + s + "' (constant, linear, quadratic)"};
}

Expected<Kernel> KernelFromName(const std::string& s) {
  for (Kernel k : {Kernel::kGaussian, Kernel::kExponential, Kernel::kMatern32, Kernel::kMatern52})
    if (s == Name(k)) return k;
  return Error{"unknown correlation '" + s + "' (gaussian, exponential, matern32, matern52)"};
}

Vec TrendBasis(const Vec& x, Trend trend) {
  const Index d = x.size();
  std::vector<double> f{1.0};
  if (trend != Trend::kConstant)
    for (Index i = 0; i < d; ++i) f.push_back(x(i));
  if (trend == Trend::kQuadratic)
    for (Index i = 0; i < d; ++i)
      for (Index j = i; j < d; ++j) f.push_back(x(i) * x(j));
  return Eigen::Map<Vec>(f.data(), static_cast<Index>(f.size()));
}

double Correlation(const Vec& a, const Vec& b, const Vec& theta, Kernel kernel) {
  double r = 1.0, sum = 0.0;
  for (Index k = 0; k < a.size(); ++k) {
    const double h = std::abs(a(k) - b(k)) / theta(k);
    switch (kernel) {
      case Kernel::kGaussian:
        sum += 0.5 * h * h;
        break;
      case Kernel::kExponential:
        sum += h;
        break;
      case Kernel::kMatern32: {
        const double s = std::sqrt(3.0) * h;
        r *= (1 + s) * std::exp(-s);
        break;
      }
      case Kernel::kMatern52: {
        const double s = std::sqrt(5.0) * h;
        r *= (1 + s + s * s / 3.0) * std::exp(-s);
        break;
      }
    }
  }
  return r * std::exp(-sum);
}

namespace {

// R + nugget I, plus diag(extra) when `extra` is given (the per-point nuggets noise / sigma2).
Mat CorrelationMatrix(const Mat& xs, const Vec& theta, Kernel kernel, double nugget,
                      const Vec* extra = nullptr) {
  const Index n = xs.rows();
  Mat r(n, n);
  for (Index i = 0; i < n; ++i) {
    r(i, i) = 1.0 + nugget;
    if (extra) r(i, i) += (*extra)(i);
    for (Index j = 0; j < i; ++j)
      r(i, j) = r(j, i) = Correlation(xs.row(i).transpose(), xs.row(j).transpose(), theta, kernel);
  }
  return r;
}

Mat TrendMatrix(const Mat& xs, Trend trend) {
  const Index p = TrendBasis(xs.row(0).transpose(), trend).size();
  Mat f(xs.rows(), p);
  for (Index i = 0; i < xs.rows(); ++i)
    f.row(i) = TrendBasis(xs.row(i).transpose(), trend).transpose();
  return f;
}

// The generalised least-squares fit of the trend F beta to y under the correlation matrix r:
// res^T R^-1 res of its residual and log det R; none when R or F^T R^-1 F is not positive
// definite. What both likelihoods and the concentrated process variance are made of.
struct TrendFit {
  double weighted_sse = 0, logdet = 0;
};
std::optional<TrendFit> FitTrend(const Mat& r, const Mat& f, const Vec& y) {
  Eigen::LLT<Mat> llt(r);
  if (llt.info() != Eigen::Success) return std::nullopt;
  const Mat rf = llt.solve(f);
  Eigen::LLT<Mat> fl(f.transpose() * rf);
  if (fl.info() != Eigen::Success) return std::nullopt;
  const Vec beta = fl.solve(rf.transpose() * y);
  const Vec res = y - f * beta;
  return TrendFit{res.dot(llt.solve(res)),
                  2.0 * llt.matrixL().toDenseMatrix().diagonal().array().log().sum()};
}

// The process variance the deterministic likelihood concentrates out (0 when not computable).
double ConcentratedSigma2(const Mat& xs, const Vec& y, Trend trend, Kernel kernel, const Vec& theta,
                          double nugget) {
  const auto fit =
      FitTrend(CorrelationMatrix(xs, theta, kernel, nugget + kJitter), TrendMatrix(xs, trend), y);
  return fit ? fit->weighted_sse / static_cast<double>(xs.rows()) : 0;
}

}  // namespace

double KrigingModel::NegLogLikelihood(const Mat& xs, const Vec& y, Trend trend, Kernel kernel,
                                      const Vec& theta, double nugget) {
  const Index n = xs.rows();
  const auto fit =
      FitTrend(CorrelationMatrix(xs, theta, kernel, nugget + kJitter), TrendMatrix(xs, trend), y);
  if (!fit) return std::numeric_limits<double>::infinity();
  const double sigma2 = fit->weighted_sse / n;
  if (!(sigma2 > 0)) return std::numeric_limits<double>::infinity();
  return 0.5 * (n * std::log(sigma2) + fit->logdet);
}

double KrigingModel::NoisyNegLogLikelihood(const Mat& xs, const Vec& y, Trend trend, Kernel kernel,
                                           const Vec& theta, double nugget, const Vec& noise,
                                           double sigma2) {
  if (!(sigma2 > 0)) return std::numeric_limits<double>::infinity();
  const Index n = xs.rows();
  const Vec ratio = noise / sigma2;
  const auto fit = FitTrend(CorrelationMatrix(xs, theta, kernel, nugget + kJitter, &ratio),
                            TrendMatrix(xs, trend), y);
  if (!fit) return std::numeric_limits<double>::infinity();
  // C = sigma2 Rn: log det C = n log sigma2 + log det Rn; res^T C^-1 res = res^T Rn^-1 res /
  // sigma2.
  return 0.5 * (n * std::log(sigma2) + fit->logdet + fit->weighted_sse / sigma2);
}

Expected<KrigingModel> KrigingModel::WithHyperparameters(const Mat& x, const Vec& y, Trend trend,
                                                         Kernel kernel, const Vec& theta,
                                                         double nugget, const Vec& lo,
                                                         const Vec& hi) {
  return Build(x, y, trend, kernel, theta, nugget, lo, hi, Vec(), 0.0);
}

Expected<KrigingModel> KrigingModel::WithHyperparameters(const Mat& x, const Vec& y, Trend trend,
                                                         Kernel kernel, const Vec& theta,
                                                         double nugget, const Vec& lo,
                                                         const Vec& hi, const Vec& noise,
                                                         double sigma2) {
  if (noise.size() != x.rows() || !noise.allFinite() || (noise.array() < 0).any())
    return Error{"kriging: need one finite, non-negative sampling variance per point"};
  if (!(sigma2 > 0) || !std::isfinite(sigma2))
    return Error{"kriging: the process variance of a stochastic model must be positive"};
  return Build(x, y, trend, kernel, theta, nugget, lo, hi, noise, sigma2);
}

// noise empty: the deterministic model (sigma2 estimated); else the stochastic one.
Expected<KrigingModel> KrigingModel::Build(const Mat& x, const Vec& y, Trend trend, Kernel kernel,
                                           const Vec& theta, double nugget, const Vec& lo,
                                           const Vec& hi, const Vec& noise, double sigma2) {
  KrigingModel m;
  const bool noisy = noise.size() > 0;
  m.noise_ = noise;
  m.trend_ = trend;
  m.kernel_ = kernel;
  m.x_ = x;
  m.y_ = y;
  m.lo_ = lo;
  m.hi_ = hi;
  m.theta_ = theta;
  m.nugget_ = nugget;
  const Index n = x.rows();
  m.xs_.resize(n, x.cols());
  for (Index i = 0; i < n; ++i) m.xs_.row(i) = m.Scale(x.row(i).transpose()).transpose();
  const Vec ratio = noisy ? Vec(noise / sigma2) : Vec();
  const Mat r = CorrelationMatrix(m.xs_, theta, kernel, nugget + kJitter, noisy ? &ratio : nullptr);
  m.chol_.compute(r);
  if (m.chol_.info() != Eigen::Success)
    return Error{"kriging: correlation matrix is not positive definite (repeated points?)"};
  m.f_ = TrendMatrix(m.xs_, trend);
  if (m.f_.cols() >= n)
    return Error{"kriging: " + std::to_string(n) + " points cannot fit a " + Name(trend) +
                 " trend of " + std::to_string(m.f_.cols()) + " terms"};
  m.rinv_f_ = m.chol_.solve(m.f_);
  m.fchol_.compute(m.f_.transpose() * m.rinv_f_);
  if (m.fchol_.info() != Eigen::Success)
    return Error{"kriging: the trend is not identifiable from these points"};
  m.beta_ = m.fchol_.solve(m.rinv_f_.transpose() * y);
  const Vec res = y - m.f_ * m.beta_;
  m.alpha_ = m.chol_.solve(res);
  m.sigma2_ = noisy ? sigma2 : res.dot(m.alpha_) / n;
  m.nll_ = noisy ? NoisyNegLogLikelihood(m.xs_, y, trend, kernel, theta, nugget, noise, sigma2)
                 : NegLogLikelihood(m.xs_, y, trend, kernel, theta, nugget);
  // Dubrule (1983): with Q = R^-1 - R^-1 F (F^T R^-1 F)^-1 F^T R^-1, e_i = (Q y)_i / Q_ii and
  // var(e_i) = sigma2 / Q_ii. For a
  // stochastic model R holds the per-point nuggets: e_i is the residual of y_i predicted from
  // the other points' noisy means, as a refit without point i would give it.
  const Mat rinv = m.chol_.solve(Mat::Identity(n, n));
  const Mat q = rinv - m.rinv_f_ * m.fchol_.solve(m.rinv_f_.transpose());
  const Vec qy = q * y;
  m.loo_ = qy.cwiseQuotient(q.diagonal());
  m.loo_var_ = q.diagonal().cwiseInverse() * m.sigma2_;
  return m;
}

Expected<KrigingModel> KrigingModel::Fit(const Mat& x, const Vec& y, const KrigingOptions& o) {
  return Fit(x, y, Vec::Zero(x.rows()), o);
}

Expected<KrigingModel> KrigingModel::Fit(const Mat& x, const Vec& y, const Vec& noise,
                                         const KrigingOptions& o) {
  const Index n = x.rows(), d = x.cols();
  if (noise.size() != n || !noise.allFinite() || (noise.array() < 0).any())
    return Error{"kriging: need one finite, non-negative sampling variance per point"};
  // Without noise, sigma^2 is concentrated out (today's fit, exactly); with it, log sigma^2 is
  // the last parameter of the search.
  const bool noisy = noise.maxCoeff() > 0;
  if (n < 2 || y.size() != n)
    return Error{"kriging: need at least 2 points and one output per point"};
  if (!y.allFinite() || !x.allFinite()) return Error{"kriging: inputs and outputs must be finite"};
  Vec lo = x.colwise().minCoeff().transpose(), hi = x.colwise().maxCoeff().transpose();
  for (Index k = 0; k < d; ++k)
    if (!(hi(k) > lo(k)))
      return Error{"kriging: input " + std::to_string(k) + " takes one value only"};
  Mat xs(n, d);
  for (Index i = 0; i < n; ++i)
    xs.row(i) = ((x.row(i).transpose() - lo).cwiseQuotient(hi - lo)).transpose();
  // Optimise log length scales (and log10 nugget) within bounds.
  const Index nn = d + (o.nugget ? 1 : 0);  // index of log sigma^2 when noisy
  const Index np = nn + (noisy ? 1 : 0);
  Vec lb(np), ub(np);
  lb.head(d).setConstant(std::log(o.theta_min));
  ub.head(d).setConstant(std::log(o.theta_max));
  if (o.nugget) {
    lb(d) = std::log(1e-8);
    ub(d) = std::log(1.0);
  }
  if (noisy) {
    // The process variance between 1e-8 and 1e2 times the outputs' spread plus their noise.
    const double spread = (y.array() - y.mean()).square().mean() + noise.mean();
    lb(nn) = std::log(1e-8 * spread);
    ub(nn) = std::log(1e2 * spread);
  }
  auto objective = [&](const Vec& p) {
    const Vec theta = p.head(d).array().exp();
    const double nug = o.nugget ? std::exp(p(d)) : 0.0;
    const double v =
        noisy ? NoisyNegLogLikelihood(xs, y, o.trend, o.kernel, theta, nug, noise, std::exp(p(nn)))
              : NegLogLikelihood(xs, y, o.trend, o.kernel, theta, nug);
    return std::isfinite(v) ? v : 1e300;
  };
  auto fun = [&](const Vec& p, Vec& grad) {
    const double f0 = objective(p);
    for (Index k = 0; k < np; ++k) {
      const double h = 1e-6 * std::max(1.0, std::abs(p(k)));
      Vec a = p, b = p;
      a(k) = std::min(p(k) + h, ub(k));
      b(k) = std::max(p(k) - h, lb(k));
      grad(k) = (objective(a) - objective(b)) / (a(k) - b(k));
    }
    return f0;
  };
  LBFGSpp::LBFGSBParam<double> param;
  param.max_iterations = 100;
  param.epsilon = 1e-7;
  param.max_linesearch = 40;
  LBFGSpp::LBFGSBSolver<double> solver(param);
  std::mt19937_64 rng(o.seed);
  Vec best;
  double best_f = std::numeric_limits<double>::infinity();
  for (int s = 0; s < std::max(1, o.starts); ++s) {
    Vec p(np);
    for (Index k = 0; k < np; ++k) {
      // Stratified starts per dimension (a Latin-hypercube-like spread).
      const double u = (static_cast<double>((s + k * 3) % std::max(1, o.starts)) +
                        static_cast<double>(rng() >> 11) * 0x1.0p-53) /
                       std::max(1, o.starts);
      p(k) = lb(k) + u * (ub(k) - lb(k));
    }
    if (noisy) {
      // Start sigma^2 where the deterministic fit at these length scales would put it.
      const double s2 = ConcentratedSigma2(xs, y, o.trend, o.kernel, p.head(d).array().exp(),
                                           o.nugget ? std::exp(p(d)) : 0.0);
      if (s2 > 0 && std::isfinite(s2)) p(nn) = std::clamp(std::log(s2), lb(nn), ub(nn));
    }
    double f = objective(p);
    try {
      solver.minimize(fun, p, f, lb, ub);
    } catch (const std::exception&) {
      f = objective(p);  // keep the point it reached
    }
    if (f < best_f) {
      best_f = f;
      best = p;
    }
  }
  if (!std::isfinite(best_f) || best_f >= 1e299)
    return Error{"kriging: the likelihood could not be evaluated"};
  const Vec theta = best.head(d).array().exp();
  const double nug = o.nugget ? std::exp(best(d)) : 0.0;
  if (noisy) return Build(x, y, o.trend, o.kernel, theta, nug, lo, hi, noise, std::exp(best(nn)));
  return WithHyperparameters(x, y, o.trend, o.kernel, theta, nug, lo, hi);
}

Vec KrigingModel::Scale(const Vec& x) const { return (x - lo_).cwiseQuotient(hi_ - lo_); }

Prediction KrigingModel::Predict(const Vec& x) const {
  const Vec xs = Scale(x);
  const Index n = xs_.rows();
  Vec r(n);
  for (Index i = 0; i < n; ++i) r(i) = Correlation(xs, xs_.row(i).transpose(), theta_, kernel_);
  const Vec f = TrendBasis(xs, trend_);
  Prediction p;
  p.mean = f.dot(beta_) + r.dot(alpha_);
  const Vec rinv_r = chol_.solve(r);
  const Vec u = rinv_f_.transpose() * r - f;  // F^T R^-1 r - f
  const double v = 1.0 - r.dot(rinv_r) + u.dot(fchol_.solve(u));
  p.variance = sigma2_ * std::max(0.0, v);
  return p;
}

std::vector<Prediction> KrigingModel::PredictMany(const Mat& xs) const {
  std::vector<Prediction> out;
  out.reserve(static_cast<size_t>(xs.rows()));
  for (Index i = 0; i < xs.rows(); ++i) out.push_back(Predict(xs.row(i).transpose()));
  return out;
}

double KrigingModel::loo_mse() const {
  return loo_.squaredNorm() / static_cast<double>(loo_.size());
}

double KrigingModel::q2() const {
  const double mean = y_.mean();
  const double var = (y_.array() - mean).square().sum();
  return var > 0 ? 1.0 - loo_.squaredNorm() / var : 0.0;
}

}  // namespace vida::surrogate
