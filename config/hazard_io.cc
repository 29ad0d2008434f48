#include "config/hazard_io.h"

#include <cmath>
#include <fstream>
#include <regex>
#include <sstream>

namespace vida::config {

Expected<motion::HazardGrid> ReadHazardGrid(const std::string& path) {
  std::ifstream in(path);
  if (!in) return Error{path + ": cannot be opened (no such file?)"};
  motion::HazardGrid g;
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    if (line[0] == '%' || line[0] == '#') {
      static const std::regex kTr(R"(TR\s*=\s*(\d+))");
      for (std::sregex_iterator it(line.begin(), line.end(), kTr), end; it != end; ++it)
        g.return_periods.push_back(std::stod((*it)[1]));
      continue;
    }
    if (g.return_periods.empty())
      return Error{path + ":" + std::to_string(n) + ": data before the 'TR=' header line"};
    std::istringstream ss(line);
    motion::HazardNode node;
    if (!(ss >> node.lon >> node.lat))
      return Error{path + ":" + std::to_string(n) + ": expected lon lat"};
    for (size_t k = 0; k < g.return_periods.size(); ++k) {
      motion::HazardValues v;
      if (!(ss >> v.ag_g >> v.f0 >> v.tc_star))
        return Error{path + ":" + std::to_string(n) + ": expected " +
                     std::to_string(3 * g.return_periods.size()) + " values after lon lat"};
      v.ag_g /= 10.0;  // the table gives ag in tenths of g
      if (!(v.ag_g > 0 && v.f0 > 0 && v.tc_star > 0) || !std::isfinite(v.ag_g + v.f0 + v.tc_star))
        return Error{path + ":" + std::to_string(n) + ": values must be positive"};
      node.values.push_back(v);
    }
    g.nodes.push_back(std::move(node));
  }
  if (g.nodes.empty()) return Error{path + ": no grid nodes"};
  for (size_t k = 1; k < g.return_periods.size(); ++k)
    if (!(g.return_periods[k] > g.return_periods[k - 1]))
      return Error{path + ": return periods must ascend"};
  return g;
}

}  // namespace vida::config
