// Synthetic, spectrum-compatible accelerograms: a stationary Gaussian process (sum of
// sinusoids with random phases) under a Saragoni-Hart-like envelope, with its Fourier
// amplitudes corrected iteratively until its 5 %-damped spectrum matches a target
// (Gasparini & Vanmarcke 1976, SIMQKE). Reproducible: the same seed gives the same record
// on every platform (phases come from std::mt19937_64, whose output the standard fixes).
#pragma once

#include <cstdint>
#include <string>

#include "engine/motion/record.h"
#include "engine/motion/target_spectrum.h"

namespace vida::motion {

struct SyntheticOptions {
  double duration = 40.0;  // s
  double dt = 0.005;       // s
  std::uint64_t seed = 1;
  double rise_fraction = 0.10;    // envelope ramps up over this fraction of the duration
  double strong_fraction = 0.50;  // then holds for this fraction, then decays exponentially
  double end_level = 0.05;        // envelope value at the end of the record
  double f_min_hz = 0.1, f_max_hz = 25.0;
  int components = 400;              // sinusoids
  int iterations = 12;               // spectral-matching passes
  double t_min = 0.05, t_max = 4.0;  // period range matched, s
};

struct SyntheticResult {
  Record record;
  double max_misfit = 0.0;   // max |Sa/Sa_target - 1| over the matched periods
  double mean_misfit = 0.0;  // mean of the same
};

SyntheticResult GenerateSynthetic(const TargetSpectrum& target, const SyntheticOptions& options);

// The name GenerateSynthetic gives the record of `seed` ("synthetic-7").
std::string SyntheticName(std::uint64_t seed);

}  // namespace vida::motion
