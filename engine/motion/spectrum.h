// Elastic response spectra by the exact piecewise-linear recurrence of Nigam & Jennings
// (1969, BSSA 59(2)): the SDOF oscillator is integrated exactly between samples, and the
// peak is taken over the samples.
#pragma once

#include <vector>

namespace vida::motion {

struct Record;

inline constexpr double kSpectrumDamping = 0.05;

// Pseudo-spectral acceleration w^2 max|u| (m/s^2) of the record at `period` (s) for damping
// ratio `zeta`. Period 0 gives the peak ground acceleration.
double PseudoSpectralAcceleration(const Record& record, double period,
                                  double zeta = kSpectrumDamping);

// The same for a list of periods.
std::vector<double> ResponseSpectrum(const Record& record, const std::vector<double>& periods,
                                     double zeta = kSpectrumDamping);

// Factor that brings the record's Sa(period) to `target_sa_ms2`.
// REQUIRES: the record's Sa(period) > 0.
double ScaleFactorTo(const Record& record, double period, double target_sa_ms2,
                     double zeta = kSpectrumDamping);

}  // namespace vida::motion
