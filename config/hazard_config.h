// The site's seismic hazard of a campaign (`hazard:`; docs/risk.md): an annual-rate curve of the
// intensity measure, from a PSHA's CSV file or from the Italian NTC hazard (its grid at a site,
// or (ag, F0, Tc*) given per return period). The fragility stage convolves the fragility curves
// with it (engine/analysis/risk.h).
//
//   hazard: {curve: site.csv, period: 0.23, damping: 0.05}     # sa_g,annual_rate per line
//   hazard: {ntc: {lat: 37.17, lon: 15.19, grid: AllegatoB.txt, soil: A, topography: 1}}
//   hazard: {ntc: {points: [{return_period: 475, ag: 0.2, f0: 2.4, tc_star: 0.3}, ...], soil: A}}
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "engine/analysis/risk.h"
#include "engine/common/expected.h"
#include "engine/motion/hazard.h"

namespace vida::config {

class MapReader;

struct HazardSpec {
  enum class Kind { kCurve, kNtcGrid, kNtcPoints };
  Kind kind = Kind::kCurve;
  std::string key = "hazard";  // its key path, for errors
  // kCurve: the file (absolute, or relative to the config) and the IM it was computed for.
  std::string curve;
  double period_s = 0;    // the spectral period of the curve's Sa
  double damping = 0.05;  // its damping ratio
  // kNtcGrid: the site on the grid file; kNtcPoints: (ag, F0, Tc*) per return period.
  double lat = 0, lon = 0;
  std::string grid;
  std::vector<double> return_periods;        // years, kNtcPoints
  std::vector<motion::HazardValues> values;  // one per return period, kNtcPoints
  char soil = 'A';
  int topography = 1;
};

// Reads `hazard:` (throws ConfigError naming the key; paths made absolute against `base`).
HazardSpec ParseHazard(const MapReader& h, const std::string& base);

// The annual rate of Sa(period_s) in g at the site: the CSV's points (refused naming the file
// and line: not two numbers, values <= 0 or not finite, Sa unsorted or repeated, rates that do
// not fall, a period or damping other than the campaign's), or, from the NTC hazard, Sa(period_s)
// of the NTC elastic spectrum (damping `damping`) at each return period, rate 1 / TR.
Expected<analysis::HazardCurve> SiteHazard(const HazardSpec& h, double period_s, double damping);

// A curve file's points: "sa_g,annual_rate" lines (a header line of names and '#' comments
// skipped); errors name the file and line.
Expected<analysis::HazardCurve> ReadHazardCurve(const std::string& path);

}  // namespace vida::config
