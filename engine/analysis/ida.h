// Hunt-and-fill tracing of an IDA curve (Vamvatsikos & Cornell 2002, "Incremental dynamic
// analysis", EESD 31(3)): step the intensity up with growing steps until the EDP reaches the
// target (the hunt), then bisect the bracket of the first exceedance, then fill the largest
// intensity gaps below it - all within a budget of runs per record.
#pragma once

#include <optional>
#include <utility>
#include <vector>

namespace vida::analysis {

struct HuntFill {
  int budget = 12;           // runs per record
  double start = 0.25;       // first intensity (g)
  double step = 0.5;         // first increment (g)
  double growth = 0.25;      // the increment grows by this much at each hunting step (g)
  double target = 1e300;     // EDP whose exceedance ends the hunt
  double resolution = 1e-3;  // gaps below this (g) are not split
};

// The next intensity to run for one record, given the runs so far as (intensity, EDP) pairs
// in any order; empty when the budget is used or nothing is left to refine.
std::optional<double> NextIntensity(std::vector<std::pair<double, double>> runs, const HuntFill& p);

}  // namespace vida::analysis
