// Risk: how often a damage state is exceeded at a site -- a fragility curve convolved with the
// site's hazard curve (PEER PBEE; Cornell et al. 2002), the quantity an owner decides on, where
// the paper's volume (Eq. 23) weighs every Sa alike.
//
//   lambda_t = integral P[EDP >= t | Sa = x] |d lambda_Sa(x)|  =  E_X[ lambda_Sa(X) ],
//
// the second form (integration by parts) the expectation of the hazard over the lognormal
// capacity X ~ LN(ln X_m, beta). The hazard curve is log-log linear between its points and, by
// the stated rule beyond them, continues the power law of its first and last segments; on each
// segment lambda = exp(a + b u) with u = ln x, so the expectation has a closed form per segment
// (the Gaussian integral of an exponential), and the risk is exact: no quadrature error.
// A power-law hazard k0 x^-k gives lambda_t = k0 X_m^-k exp(k^2 beta^2 / 2) (the test's check).
//
// Pure functions; thread-safe.
#pragma once

#include <string>
#include <vector>

#include "engine/common/expected.h"

namespace vida::analysis {

// Annual rate of exceedance of the intensity measure (Sa in g at the campaign's period and
// damping): the usual output of a PSHA. Points by Sa ascending, rates strictly falling.
class HazardCurve {
 public:
  // Refuses (naming the point, counted from 1) rates that do not fall as Sa rises, values <= 0
  // or not finite, Sa unsorted or repeated, and fewer than 2 points.
  static Expected<HazardCurve> Make(std::vector<double> sa_g, std::vector<double> annual_rate);

  // lambda(Sa): log-log interpolation, the end segments' power laws beyond the points.
  double RateAt(double sa_g) const;
  const std::vector<double>& sa() const { return sa_; }
  const std::vector<double>& rate() const { return rate_; }

 private:
  std::vector<double> sa_, rate_;
};

// lambda_t for a lognormal fragility (median X_m in g, beta >= 0; beta = 0: a step at X_m).
// REQUIRES median > 0.
double ExceedanceRate(const HazardCurve& h, double median, double beta);

// The return period (years) and the probability of at least one exceedance in `years` years
// (Poisson): 1 - exp(-years lambda).
inline double ReturnPeriod(double annual_rate) { return 1.0 / annual_rate; }
double ProbabilityInYears(double annual_rate, double years);

}  // namespace vida::analysis
