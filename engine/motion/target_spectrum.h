// Target (design) spectra: a user table interpolated log-log, or the Italian NTC 2018
// elastic horizontal spectrum (par. 3.2.3.2.1) from (ag, F0, Tc*), soil and topography.
#pragma once

#include <string>
#include <vector>

#include "engine/common/expected.h"

namespace vida::motion {

struct NtcParameters {
  double ag_g = 0.0;      // peak ground acceleration on rock, g
  double f0 = 2.5;        // spectral amplification factor
  double tc_star = 0.5;   // s
  char soil = 'A';        // A, B, C, D, E
  int topography = 1;     // T1..T4
  double damping = 0.05;  // ratio
};

class TargetSpectrum {
 public:
  // REQUIRES: periods ascending, > 0, same length as sa_g, at least one point.
  static Expected<TargetSpectrum> FromTable(std::vector<double> periods, std::vector<double> sa_g);
  static Expected<TargetSpectrum> Ntc(const NtcParameters& p);

  // Spectral acceleration in g at period t (s). Tables are interpolated log-log and held
  // constant beyond their ends.
  double SaG(double t) const;
  const std::string& label() const { return label_; }

 private:
  std::string label_;
  bool table_ = true;
  std::vector<double> t_, sa_;
  // NTC corner values
  double s_ = 1, eta_ = 1, ag_ = 0, f0_ = 0, tb_ = 0, tc_ = 0, td_ = 0;
};

}  // namespace vida::motion
