#include "engine/motion/target_spectrum.h"

#include <algorithm>
#include <cmath>

namespace vida::motion {

Expected<TargetSpectrum> TargetSpectrum::FromTable(std::vector<double> t, std::vector<double> sa) {
  if (t.empty() || t.size() != sa.size())
    return Error{"target spectrum: need as many periods as values, at least one"};
  for (size_t i = 0; i < t.size(); ++i) {
    if (!(t[i] > 0) || !(sa[i] > 0)) return Error{"target spectrum: periods and Sa must be > 0"};
    if (i > 0 && !(t[i] > t[i - 1])) return Error{"target spectrum: periods must ascend"};
  }
  TargetSpectrum ts;
  ts.label_ = "table";
  ts.t_ = std::move(t);
  ts.sa_ = std::move(sa);
  return ts;
}

Expected<TargetSpectrum> TargetSpectrum::Ntc(const NtcParameters& p) {
  if (!(p.ag_g > 0)) return Error{"ntc.ag: must be > 0"};
  if (!(p.f0 > 0)) return Error{"ntc.f0: must be > 0"};
  if (!(p.tc_star > 0)) return Error{"ntc.tc_star: must be > 0"};
  const double fa = p.f0 * p.ag_g;
  double ss = 1, cc = 1;
  switch (p.soil) {
    case 'A':
      break;
    case 'B':
      ss = std::clamp(1.40 - 0.40 * fa, 1.00, 1.20);
      cc = 1.10 * std::pow(p.tc_star, -0.20);
      break;
    case 'C':
      ss = std::clamp(1.70 - 0.60 * fa, 1.00, 1.50);
      cc = 1.05 * std::pow(p.tc_star, -0.33);
      break;
    case 'D':
      ss = std::clamp(2.40 - 1.50 * fa, 0.90, 1.80);
      cc = 1.25 * std::pow(p.tc_star, -0.50);
      break;
    case 'E':
      ss = std::clamp(2.00 - 1.10 * fa, 1.00, 1.60);
      cc = 1.15 * std::pow(p.tc_star, -0.40);
      break;
    default:
      return Error{std::string("ntc.soil: unknown category '") + p.soil + "' (A-E)"};
  }
  double st = 1.0;
  switch (p.topography) {
    case 1:
      st = 1.0;
      break;
    case 2:
      st = 1.2;
      break;
    case 3:
      st = 1.2;
      break;
    case 4:
      st = 1.4;
      break;
    default:
      return Error{"ntc.topography: must be 1..4 (T1-T4)"};
  }
  TargetSpectrum ts;
  ts.table_ = false;
  ts.label_ = "NTC 2018";
  ts.s_ = ss * st;
  ts.eta_ = std::max(std::sqrt(10.0 / (5.0 + 100.0 * p.damping)), 0.55);
  ts.ag_ = p.ag_g;
  ts.f0_ = p.f0;
  ts.tc_ = cc * p.tc_star;
  ts.tb_ = ts.tc_ / 3.0;
  ts.td_ = 4.0 * p.ag_g + 1.6;
  return ts;
}

double TargetSpectrum::SaG(double t) const {
  if (table_) {
    if (t <= t_.front()) return sa_.front();
    if (t >= t_.back()) return sa_.back();
    const auto it = std::upper_bound(t_.begin(), t_.end(), t);
    const size_t i = static_cast<size_t>(it - t_.begin());
    const double x = (std::log(t) - std::log(t_[i - 1])) / (std::log(t_[i]) - std::log(t_[i - 1]));
    return std::exp(std::log(sa_[i - 1]) + x * (std::log(sa_[i]) - std::log(sa_[i - 1])));
  }
  const double plateau = ag_ * s_ * eta_ * f0_;
  if (t < tb_) return ag_ * s_ * eta_ * f0_ * (t / tb_ + (1.0 - t / tb_) / (eta_ * f0_));
  if (t < tc_) return plateau;
  if (t < td_) return plateau * tc_ / t;
  return plateau * tc_ * td_ / (t * t);
}

}  // namespace vida::motion
