// The Italian seismic hazard grid (NTC 2008/2018 Allegato B): at each grid node, (ag, F0, Tc*)
// for nine return periods. A site's parameters are the inverse-distance-weighted mean over the
// four nearest nodes, and between return periods they are interpolated log-log (Allegato A).
#pragma once

#include <vector>

#include "engine/common/expected.h"
#include "engine/motion/target_spectrum.h"

namespace vida::motion {

struct HazardValues {
  double ag_g = 0, f0 = 0, tc_star = 0;
};

struct HazardNode {
  double lon = 0, lat = 0;           // degrees
  std::vector<HazardValues> values;  // one per HazardGrid::return_periods
};

struct HazardGrid {
  std::vector<double> return_periods;  // years, ascending
  std::vector<HazardNode> nodes;
};

// Great-circle distance in km.
double DistanceKm(double lat1, double lon1, double lat2, double lon2);

// (ag, F0, Tc*) at a site for a return period inside the grid's range.
Expected<HazardValues> HazardAt(const HazardGrid& grid, double lat, double lon, double tr_years);

}  // namespace vida::motion
