#include "engine/surrogate/transform.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace vida::surrogate {

const char* Name(Transform t) {
  switch (t) {
    case Transform::kNone:
      return "none";
    case Transform::kLog1p:
      return "log1p";
    case Transform::kLog:
      return "log";
    case Transform::kLogit:
      return "logit";
  }
  return "?";
}

Expected<Transform> TransformFromName(const std::string& s) {
  for (Transform t : {Transform::kNone, Transform::kLog1p, Transform::kLog, Transform::kLogit})
    if (s == Name(t)) return t;
  return Error{"unknown transform '" + s + "' (none, log1p, log, logit)"};
}

namespace {

Error OutOfDomain(Transform t, double y, const char* domain) {
  char b[160];
  std::snprintf(b, sizeof b, "transform %s needs values %s, got %.17g", Name(t), domain, y);
  return Error{b};
}

}  // namespace

Expected<double> Forward(Transform t, double y) {
  if (!std::isfinite(y)) return OutOfDomain(t, y, "that are finite");
  switch (t) {
    case Transform::kNone:
      return y;
    case Transform::kLog1p:
      if (!(y >= 0)) return OutOfDomain(t, y, ">= 0");
      return std::log1p(y);
    case Transform::kLog:
      if (!(y > 0)) return OutOfDomain(t, y, "> 0 (use log1p for counts that can be 0)");
      return std::log(y);
    case Transform::kLogit: {
      if (!(y >= 0 && y <= 1)) return OutOfDomain(t, y, "in [0, 1]");
      const double c = std::clamp(y, kLogitClamp, 1 - kLogitClamp);
      return std::log(c / (1 - c));
    }
  }
  return y;
}

double Inverse(Transform t, double z) {
  switch (t) {
    case Transform::kNone:
      return z;
    case Transform::kLog1p:
      return std::expm1(std::max(z, 0.0));
    case Transform::kLog:
      return std::exp(z);
    case Transform::kLogit:
      return 1 / (1 + std::exp(-z));
  }
  return z;
}

Prediction BackTransform(Transform t, const Prediction& p) {
  Prediction out;
  out.mean = Inverse(t, p.mean);
  const double s2 = std::max(0.0, p.variance);
  switch (t) {
    case Transform::kNone:
      out.variance = s2;
      break;
    case Transform::kLog1p:
    case Transform::kLog:
      out.variance = std::expm1(s2) * std::exp(2 * p.mean + s2);
      break;
    case Transform::kLogit:
      out.variance = std::pow(out.mean * (1 - out.mean), 2) * s2;
      break;
  }
  return out;
}

Expected<PointValues> TransformedPointValues(const std::vector<std::vector<double>>& per_point,
                                             Transform t) {
  const Index n = static_cast<Index>(per_point.size());
  PointValues v;
  v.mean.resize(n);
  Vec var = Vec::Constant(n, -1.0);  // -1: not known (one record)
  double var_sum = 0;
  long known = 0;
  for (Index i = 0; i < n; ++i) {
    const std::vector<double>& ys = per_point[static_cast<size_t>(i)];
    if (ys.empty()) return Error{"design point " + std::to_string(i) + " has no results"};
    std::vector<double> z;
    for (double y : ys) {
      auto g = Forward(t, y);
      if (!g) return Error{"design point " + std::to_string(i) + ": " + g.error()};
      z.push_back(*g);
    }
    double mean = 0;
    for (double a : z) mean += a;
    mean /= static_cast<double>(z.size());
    v.mean(i) = mean;
    if (z.size() >= 2) {
      double ss = 0;
      for (double a : z) ss += (a - mean) * (a - mean);
      var(i) = ss / static_cast<double>(z.size() - 1);
      var_sum += var(i);
      ++known;
    }
  }
  if (known == 0) return v;
  const double pooled = var_sum / static_cast<double>(known);
  v.record_var.resize(n);
  v.noise.resize(n);
  for (Index i = 0; i < n; ++i) {
    if (var(i) < 0) {
      var(i) = pooled;
      ++v.pooled;
    }
    v.record_var(i) = var(i);
    v.noise(i) = var(i) / static_cast<double>(per_point[static_cast<size_t>(i)].size());
  }
  return v;
}

std::vector<Prediction> TransformedModel::PredictMany(const Mat& xs) const {
  std::vector<Prediction> out;
  out.reserve(static_cast<size_t>(xs.rows()));
  for (Index i = 0; i < xs.rows(); ++i) out.push_back(Predict(xs.row(i).transpose()));
  return out;
}

std::vector<TransformedModel::LooPoint> TransformedModel::LeaveOneOut() const {
  const Vec& z = latent_.outputs();
  const Vec& e = latent_.loo_residuals();
  const Vec& v = latent_.loo_variances();
  std::vector<LooPoint> out;
  for (Index i = 0; i < z.size(); ++i) {
    const double mu = z(i) - e(i), half = 1.96 * std::sqrt(std::max(v(i), 0.0));
    out.push_back(
        {Inverse(t_, z(i)), Inverse(t_, mu), Inverse(t_, mu - half), Inverse(t_, mu + half)});
  }
  return out;
}

double TransformedModel::q2_original() const {
  const std::vector<LooPoint> p = LeaveOneOut();
  double mean = 0;
  for (const LooPoint& a : p) mean += a.value;
  mean /= static_cast<double>(p.size());
  double var = 0, ss = 0;
  for (const LooPoint& a : p) {
    var += (a.value - mean) * (a.value - mean);
    ss += (a.value - a.predicted) * (a.value - a.predicted);
  }
  return var > 0 ? 1.0 - ss / var : 0.0;
}

}  // namespace vida::surrogate
