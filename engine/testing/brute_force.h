// Brute-force references for the tests: classical RK4 with many sub-steps.
#pragma once

#include "engine/motion/record.h"

namespace vida::testing {

// 5 %-style pseudo-spectral acceleration w^2 max|u| (peak over the samples) by RK4 with
// `sub` sub-steps per record step on the same piecewise-linear input.
double BruteForcePsa(const motion::Record& record, double period, double zeta, int sub);

}  // namespace vida::testing
