#include "engine/analysis/risk.h"

#include <cmath>

namespace vida::analysis {

namespace {

double Phi(double z) { return 0.5 * std::erfc(-z / std::sqrt(2.0)); }

// P[lo < Z < hi] for a standard normal Z, without cancellation in either tail.
double GaussMass(double lo, double hi) {
  if (lo > 0) return Phi(-lo) - Phi(-hi);
  return Phi(hi) - Phi(lo);
}

std::string Point(size_t i) { return "point " + std::to_string(i + 1); }

}  // namespace

Expected<HazardCurve> HazardCurve::Make(std::vector<double> sa_g, std::vector<double> annual_rate) {
  if (sa_g.size() != annual_rate.size())
    return Error{"hazard curve: " + std::to_string(sa_g.size()) + " Sa values but " +
                 std::to_string(annual_rate.size()) + " rates"};
  if (sa_g.size() < 2) return Error{"hazard curve: needs at least 2 points"};
  for (size_t i = 0; i < sa_g.size(); ++i) {
    if (!std::isfinite(sa_g[i]) || !(sa_g[i] > 0))
      return Error{"hazard curve: " + Point(i) + ": Sa must be a finite number > 0"};
    if (!std::isfinite(annual_rate[i]) || !(annual_rate[i] > 0))
      return Error{"hazard curve: " + Point(i) + ": the annual rate must be a finite number > 0"};
    if (i == 0) continue;
    if (!(sa_g[i] > sa_g[i - 1]))
      return Error{"hazard curve: " + Point(i) + ": Sa must rise from point to point (" +
                   (sa_g[i] == sa_g[i - 1] ? "repeated" : "unsorted") + ")"};
    if (!(annual_rate[i] < annual_rate[i - 1]))
      return Error{"hazard curve: " + Point(i) +
                   ": the annual rate must fall as Sa rises (a rate of exceedance)"};
  }
  HazardCurve h;
  h.sa_ = std::move(sa_g);
  h.rate_ = std::move(annual_rate);
  return h;
}

double HazardCurve::RateAt(double sa_g) const {
  if (!(sa_g > 0)) return HUGE_VAL;
  const double u = std::log(sa_g);
  size_t i = 0;
  while (i + 2 < sa_.size() && sa_g > sa_[i + 1]) ++i;  // segment [i, i+1], the ends extended
  const double u0 = std::log(sa_[i]), u1 = std::log(sa_[i + 1]);
  const double l0 = std::log(rate_[i]), l1 = std::log(rate_[i + 1]);
  return std::exp(l0 + (l1 - l0) * (u - u0) / (u1 - u0));
}

double ExceedanceRate(const HazardCurve& h, double median, double beta) {
  if (!(beta > 0)) return h.RateAt(median);
  const double mu = std::log(median);
  const std::vector<double>& x = h.sa();
  const std::vector<double>& r = h.rate();
  double total = 0;
  // Segment i spans u in [ln x_i, ln x_i+1] (the first from -inf, the last to +inf), where
  // ln lambda = a + b u; E[exp(a + b U) 1{u1 < U < u2}] for U ~ N(mu, beta^2) is
  // exp(a + b mu + b^2 beta^2 / 2) [Phi((u2 - m) / beta) - Phi((u1 - m) / beta)], m = mu + b
  // beta^2.
  for (size_t i = 0; i + 1 < x.size(); ++i) {
    const double u0 = std::log(x[i]), u1 = std::log(x[i + 1]);
    const double b = (std::log(r[i + 1]) - std::log(r[i])) / (u1 - u0);
    const double a = std::log(r[i]) - b * u0;
    const double lo = i == 0 ? -HUGE_VAL : u0;
    const double hi = i + 2 == x.size() ? HUGE_VAL : u1;
    const double m = mu + b * beta * beta;
    const double mass = GaussMass((lo - m) / beta, (hi - m) / beta);
    if (mass > 0) total += std::exp(a + b * mu + 0.5 * b * b * beta * beta) * mass;
  }
  return total;
}

double ProbabilityInYears(double annual_rate, double years) {
  return -std::expm1(-years * annual_rate);
}

}  // namespace vida::analysis
