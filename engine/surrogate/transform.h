// Surrogates that stay physical (docs/surrogate.md): an output is modelled in a transformed
// space z = g(y) and predicted back through g^-1, so a count is never predicted negative and a
// ratio in [0, 1] (optionally) stays inside it.
//
//   none   z = y                      back: y = z
//   log1p  z = log(1 + y), y >= 0     back: y = expm1(max(z, 0))   (counts; z < 0 is the count 0)
//   log    z = log(y), y > 0          back: y = exp(z)
//   logit  z = log(c / (1 - c)), c = clamp(y, kLogitClamp, 1 - kLogitClamp), y in [0, 1]
//                                     back: y = 1 / (1 + exp(-z))
//
// A design point's value is the mean over its records of the *transformed* per-record values,
// with their sample variance over the number of records as its sampling variance (the noise of
// stochastic Kriging). The prediction back in the output's units is the MEDIAN of g^-1(Z) for
// the Kriging predictive Z ~ N(mu, s2), i.e. g^-1(mu) (g is monotone), and its variance is the
// lognormal formula (exp(s2) - 1) exp(2 mu + s2) for log and log1p (the variance of exp(Z)),
// the delta method (y (1 - y))^2 s2 for logit. Because g^-1 is monotone, the Pareto front of the
// back-transformed predictions is the front of the latent ones.
//
// Thread-safety: pure functions; a fitted TransformedModel is immutable.
#pragma once

#include <string>
#include <vector>

#include "engine/common/eigen.h"
#include "engine/common/expected.h"
#include "engine/surrogate/kriging.h"

namespace vida::surrogate {

enum class Transform { kNone, kLog1p, kLog, kLogit };
const char* Name(Transform t);
Expected<Transform> TransformFromName(const std::string& s);

// logit clamps its argument into [kLogitClamp, 1 - kLogitClamp] (a ratio of exactly 0 or 1 has no
// logit): z in [-9.21, 9.21].
inline constexpr double kLogitClamp = 1e-4;

// g(y); an error naming the value when y is outside the transform's domain.
Expected<double> Forward(Transform t, double y);
// g^-1(z) (log1p: expm1(max(z, 0))).
double Inverse(Transform t, double z);
// The prediction in the output's units of a latent prediction: the median g^-1(mu) and the
// variance described above.
Prediction BackTransform(Transform t, const Prediction& latent);

// The transformed design-point values of per-record outputs: mean and sample variance of g(y)
// over each point's records, and the sampling variance of the mean (variance / records). A
// point of one record has no sample variance: it takes the mean record-to-record variance of
// the points that have one (`pooled` counts them); when no point has two records every
// sampling variance is none (`noise` empty).
struct PointValues {
  Vec mean;         // mean of g(y) per point
  Vec noise;        // sampling variance of that mean; empty: not known anywhere
  Vec record_var;   // sample variance of g(y) per point (when noise is known)
  long pooled = 0;  // points of one record given the pooled variance
};
Expected<PointValues> TransformedPointValues(const std::vector<std::vector<double>>& per_point,
                                             Transform t);

// A Kriging model of g(y) with its transform: Predict() answers in the output's units.
class TransformedModel {
 public:
  TransformedModel(KrigingModel latent, Transform t) : latent_(std::move(latent)), t_(t) {}
  Prediction Predict(const Vec& x) const { return BackTransform(t_, latent_.Predict(x)); }
  std::vector<Prediction> PredictMany(const Mat& xs) const;
  const KrigingModel& latent() const { return latent_; }
  Transform transform() const { return t_; }
  const Vec& lower() const { return latent_.lower(); }
  const Vec& upper() const { return latent_.upper(); }
  // Q^2 of the leave-one-out predictions in the latent space (the fit's own).
  double q2() const { return latent_.q2(); }
  // Q^2 in the output's units: the back-transformed leave-one-out predictions g^-1(z_i - e_i)
  // against the back-transformed point values g^-1(z_i).
  double q2_original() const;
  // Each design point predicted from the others, in the output's units: its value g^-1(z_i),
  // the median g^-1(z_i - e_i) and the 95 % interval g^-1(z_i - e_i -/+ 1.96 sqrt(var e_i)).
  struct LooPoint {
    double value = 0, predicted = 0, lower = 0, upper = 0;
  };
  std::vector<LooPoint> LeaveOneOut() const;

 private:
  KrigingModel latent_;
  Transform t_;
};

}  // namespace vida::surrogate
