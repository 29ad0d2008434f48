#include "engine/motion/hazard.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace vida::motion {

double DistanceKm(double lat1, double lon1, double lat2, double lon2) {
  const double r = 6371.0, d = std::numbers::pi / 180.0;
  const double dlat = (lat2 - lat1) * d, dlon = (lon2 - lon1) * d;
  const double a =
      std::sin(dlat / 2) * std::sin(dlat / 2) +
      std::cos(lat1 * d) * std::cos(lat2 * d) * std::sin(dlon / 2) * std::sin(dlon / 2);
  return 2 * r * std::asin(std::min(1.0, std::sqrt(a)));
}

Expected<HazardValues> HazardAt(const HazardGrid& g, double lat, double lon, double tr) {
  if (g.nodes.size() < 4) return Error{"hazard grid: fewer than 4 nodes"};
  const auto& trs = g.return_periods;
  if (!(tr >= trs.front() && tr <= trs.back()))
    return Error{"return period " + std::to_string(tr) + " years is outside the grid's " +
                 std::to_string(trs.front()) + "-" + std::to_string(trs.back())};
  // The four nearest nodes.
  std::vector<std::pair<double, size_t>> near;
  near.reserve(g.nodes.size());
  for (size_t i = 0; i < g.nodes.size(); ++i)
    near.emplace_back(DistanceKm(lat, lon, g.nodes[i].lat, g.nodes[i].lon), i);
  std::partial_sort(near.begin(), near.begin() + 4, near.end());
  if (near[0].first > 20.0)
    return Error{"the site is " + std::to_string(near[0].first) +
                 " km from the nearest grid node (outside the grid)"};
  // Bracketing return periods.
  size_t k = 0;
  while (k + 2 < trs.size() && trs[k + 1] < tr) ++k;
  const double x = std::log(tr / trs[k]) / std::log(trs[k + 1] / trs[k]);
  auto at_node = [&](const HazardNode& n) {
    const HazardValues& a = n.values[k];
    const HazardValues& b = n.values[k + 1];
    auto li = [&](double p, double q) { return std::exp(std::log(p) + x * std::log(q / p)); };
    return HazardValues{li(a.ag_g, b.ag_g), li(a.f0, b.f0), li(a.tc_star, b.tc_star)};
  };
  if (near[0].first < 1e-9) return at_node(g.nodes[near[0].second]);
  HazardValues v;
  double wsum = 0;
  for (int i = 0; i < 4; ++i) {
    const double w = 1.0 / near[i].first;
    const HazardValues h = at_node(g.nodes[near[i].second]);
    v.ag_g += w * h.ag_g;
    v.f0 += w * h.f0;
    v.tc_star += w * h.tc_star;
    wsum += w;
  }
  v.ag_g /= wsum;
  v.f0 /= wsum;
  v.tc_star /= wsum;
  return v;
}

}  // namespace vida::motion
