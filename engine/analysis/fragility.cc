#include "engine/analysis/fragility.h"

#include <LBFGSB.h>

#include <algorithm>
#include <cmath>

#include "engine/common/check.h"
#include "engine/common/eigen.h"

namespace vida::analysis {

namespace {
double Phi(double z) { return 0.5 * std::erfc(-z / std::sqrt(2.0)); }
}  // namespace

std::vector<double> MovingAverage(const std::vector<double>& y, int window) {
  VIDA_CHECK(window >= 1, "window must be >= 1");
  const int n = static_cast<int>(y.size());
  const int left = (window - 1) / 2, right = window / 2;
  std::vector<double> out(y.size());
  for (int i = 0; i < n; ++i) {
    const int a = std::max(0, i - left), b = std::min(n - 1, i + right);
    double s = 0;
    for (int k = a; k <= b; ++k) s += y[static_cast<size_t>(k)];
    out[static_cast<size_t>(i)] = s / (b - a + 1);
  }
  return out;
}

Capacity CapacityAt(const std::vector<double>& im, const std::vector<double>& edp,
                    double threshold) {
  VIDA_CHECK(im.size() == edp.size(), "IM and EDP differ in length");
  for (size_t i = 0; i < im.size(); ++i)
    if (edp[i] >= threshold) return {false, im[i]};
  return {true, im.empty() ? 0.0 : im.back()};
}

Expected<LognormalFit> FitMoments(const std::vector<Capacity>& caps) {
  LognormalFit f;
  double s = 0;
  std::vector<double> logs;
  for (const Capacity& c : caps) {
    if (c.censored) {
      ++f.censored;
      continue;
    }
    if (!(c.im > 0)) return Error{"fragility: capacities must be > 0"};
    logs.push_back(std::log(c.im));
    s += logs.back();
  }
  f.used = static_cast<int>(logs.size());
  if (f.used < 2) return Error{"fragility: fewer than 2 records reach the threshold"};
  const double mu = s / f.used;
  double ss = 0;
  for (double l : logs) ss += (l - mu) * (l - mu);
  f.median = std::exp(mu);
  f.beta = std::sqrt(ss / (f.used - 1));
  return f;
}

Expected<LognormalFit> FitMaximumLikelihood(const std::vector<Capacity>& caps) {
  auto start = FitMoments(caps);
  if (!start) return start;
  std::vector<double> x, cens;
  for (const Capacity& c : caps) (c.censored ? cens : x).push_back(std::log(c.im));
  // Parameters: (ln X_m, ln beta).
  auto nll = [&](const Vec& p) {
    const double mu = p(0), beta = std::exp(p(1));
    double v = 0;
    for (double l : x) {
      const double z = (l - mu) / beta;
      v += 0.5 * z * z + std::log(beta);
    }
    for (double l : cens) v -= std::log(std::max(1e-300, 1.0 - Phi((l - mu) / beta)));
    return v;
  };
  auto fun = [&](const Vec& p, Vec& g) {
    const double f0 = nll(p);
    for (int k = 0; k < 2; ++k) {
      Vec a = p, b = p;
      a(k) += 1e-7;
      b(k) -= 1e-7;
      g(k) = (nll(a) - nll(b)) / 2e-7;
    }
    return f0;
  };
  Vec p(2), lb(2), ub(2);
  p << std::log(start->median), std::log(std::max(start->beta, 1e-3));
  lb << p(0) - 20, std::log(1e-4);
  ub << p(0) + 20, std::log(20.0);
  LBFGSpp::LBFGSBParam<double> param;
  param.epsilon = 1e-9;
  param.max_iterations = 200;
  LBFGSpp::LBFGSBSolver<double> solver(param);
  double fx = nll(p);
  try {
    solver.minimize(fun, p, fx, lb, ub);
  } catch (const std::exception&) {
  }
  LognormalFit f = *start;
  f.median = std::exp(p(0));
  f.beta = std::exp(p(1));
  f.used = static_cast<int>(x.size() + cens.size());
  return f;
}

double FragilityAt(const LognormalFit& f, double im) {
  if (!(im > 0)) return 0.0;
  // All capacities equal (beta = 0, common on a coarse IM grid): a step at the median.
  if (!(f.beta > 0)) return im >= f.median ? 1.0 : 0.0;
  return Phi(std::log(im / f.median) / f.beta);
}

double SurfaceVolume(const std::vector<double>& im, const std::vector<double>& edp,
                     const std::vector<std::vector<double>>& v) {
  VIDA_CHECK(v.size() == edp.size(), "surface rows must match the EDP grid");
  auto trapz = [](const std::vector<double>& x, const std::vector<double>& y) {
    double s = 0;
    for (size_t i = 0; i + 1 < x.size(); ++i) s += 0.5 * (y[i] + y[i + 1]) * (x[i + 1] - x[i]);
    return s;
  };
  std::vector<double> rows;
  for (const auto& r : v) {
    VIDA_CHECK(r.size() == im.size(), "surface columns must match the IM grid");
    rows.push_back(trapz(im, r));
  }
  return trapz(edp, rows);
}

}  // namespace vida::analysis
