// Fragility from IDA curves (PHYSICS.md par. 8, paper Eqs. 20-23; Baker 2015 for the
// maximum-likelihood fit with censored records).
#pragma once

#include <vector>

#include "engine/common/expected.h"

namespace vida::analysis {

// Centred moving average over `window` points (odd or even; shrinks at the ends).
std::vector<double> MovingAverage(const std::vector<double>& y, int window);

// The lowest IM level at which the EDP reaches `threshold`; censored (no value) when it never
// does inside the levels. REQUIRES im ascending, same length as edp.
struct Capacity {
  bool censored = false;
  double im = 0;  // the capacity, or the largest IM reached when censored
};
Capacity CapacityAt(const std::vector<double>& im, const std::vector<double>& edp,
                    double threshold);

struct LognormalFit {
  double median = 0;  // X_m
  double beta = 0;    // logarithmic standard deviation
  int used = 0;       // records that informed the fit
  int censored = 0;   // records that never reached the threshold
};

// Method of moments, Eqs. (21)-(22): X_m the geometric mean, beta with M - 1. Censored records
// cannot enter it; they are counted. Needs at least 2 uncensored capacities.
Expected<LognormalFit> FitMoments(const std::vector<Capacity>& caps);

// Maximum likelihood: uncensored records contribute the density of their capacity,
// censored ones the probability of surviving their largest IM (Baker 2015).
Expected<LognormalFit> FitMaximumLikelihood(const std::vector<Capacity>& caps);

// P[EDP >= edp | IM = im] for the fit: Phi(ln(im / X_m) / beta); a step at X_m when beta = 0.
double FragilityAt(const LognormalFit& f, double im);

// Volume under a surface F(im_i, edp_j) on a rectangular grid (trapezoidal rule), Eq. (23).
// values[j][i] for edp_j, im_i.
double SurfaceVolume(const std::vector<double>& im, const std::vector<double>& edp,
                     const std::vector<std::vector<double>>& values);

}  // namespace vida::analysis
