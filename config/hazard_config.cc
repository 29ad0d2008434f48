#include "config/hazard_config.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "config/hazard_io.h"
#include "config/yaml_reader.h"
#include "engine/motion/target_spectrum.h"

namespace vida::config {

namespace {

std::string Absolute(const std::string& p, const std::string& base) {
  const std::filesystem::path f(p);
  return f.is_absolute() ? p : (std::filesystem::path(base) / f).lexically_normal().string();
}

void ParseSiteSoil(const MapReader& n, HazardSpec& h) {
  const std::string soil = n.String("soil", "A");
  if (soil.size() != 1 || soil.find_first_of("ABCDE") == std::string::npos)
    n.Fail("soil", "must be one of A, B, C, D, E");
  h.soil = soil[0];
  h.topography = n.Integer("topography", 1);
  if (h.topography < 1 || h.topography > 4) n.Fail("topography", "must be 1, 2, 3 or 4 (T1..T4)");
}

void ParseNtcPoints(const MapReader& n, HazardSpec& h) {
  n.EachMap("points", [&](const MapReader& p) {
    const double tr = p.Number("return_period");
    if (!(tr > 0)) p.Fail("return_period", "must be > 0 (years)");
    if (!h.return_periods.empty() && !(tr > h.return_periods.back()))
      p.Fail("return_period", "must rise from point to point");
    motion::HazardValues v;
    v.ag_g = p.Number("ag");
    v.f0 = p.Number("f0");
    v.tc_star = p.Number("tc_star");
    p.CheckRange("ag", v.ag_g, 1e-6, 5, "g");
    p.CheckRange("f0", v.f0, 1, 5, "");
    p.CheckRange("tc_star", v.tc_star, 0.01, 5, "s");
    p.Finish();
    h.return_periods.push_back(tr);
    h.values.push_back(v);
  });
  if (h.return_periods.size() < 2) n.Fail("points", "needs at least 2 return periods");
}

}  // namespace

HazardSpec ParseHazard(const MapReader& r, const std::string& base) {
  HazardSpec h;
  h.key = r.path();
  if (r.Has("curve") == r.Has("ntc")) r.Fail("", "give one of `curve:` (a CSV file) or `ntc:`");
  if (r.Has("curve")) {
    h.kind = HazardSpec::Kind::kCurve;
    h.curve = Absolute(r.String("curve"), base);
    h.period_s = r.Number("period");
    r.CheckRange("period", h.period_s, 0.01, 10, "s");
    h.damping = r.Number("damping", h.damping);
    r.CheckRange("damping", h.damping, 0.001, 0.5, "");
    r.Finish();
    return h;
  }
  const MapReader n = r.Map("ntc");
  r.Finish();
  if (n.Has("grid") == n.Has("points"))
    n.Fail("", "give one of `grid:` with `lat:` and `lon:` (the NTC grid at a site) or `points:`");
  if (n.Has("grid")) {
    h.kind = HazardSpec::Kind::kNtcGrid;
    h.grid = Absolute(n.String("grid"), base);
    h.lat = n.Number("lat");
    h.lon = n.Number("lon");
    n.CheckRange("lat", h.lat, -90, 90, "degrees");
    n.CheckRange("lon", h.lon, -180, 180, "degrees");
  } else {
    h.kind = HazardSpec::Kind::kNtcPoints;
    ParseNtcPoints(n, h);
  }
  ParseSiteSoil(n, h);
  n.Finish();
  return h;
}

Expected<analysis::HazardCurve> ReadHazardCurve(const std::string& path) {
  std::ifstream in(path);
  if (!in) return Error{path + ": cannot read the hazard curve"};
  std::vector<double> sa, rate;
  std::vector<int> lines;
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    const std::string where = path + ":" + std::to_string(n) + ": ";
    if (line.find_first_not_of(" \t\r") == std::string::npos || line[0] == '#') continue;
    std::stringstream cells(line);
    std::string a, b, extra;
    std::getline(cells, a, ',');
    std::getline(cells, b, ',');
    if (std::getline(cells, extra, ',') && extra.find_first_not_of(" \t\r") != std::string::npos)
      return Error{where + "expected two values, sa_g,annual_rate"};
    char* end_a = nullptr;
    char* end_b = nullptr;
    const double x = std::strtod(a.c_str(), &end_a), y = std::strtod(b.c_str(), &end_b);
    const bool numbers = end_a != a.c_str() && end_b != b.c_str() &&
                         std::string(end_a).find_first_not_of(" \t\r") == std::string::npos &&
                         std::string(end_b).find_first_not_of(" \t\r") == std::string::npos;
    if (!numbers) {
      if (sa.empty() && lines.empty() && n == 1) {
        lines.push_back(0);  // a header line of names
        continue;
      }
      return Error{where + "expected two numbers, sa_g,annual_rate"};
    }
    if (!std::isfinite(x) || !(x > 0)) return Error{where + "Sa must be a finite number > 0"};
    if (!std::isfinite(y) || !(y > 0))
      return Error{where + "the annual rate must be a finite number > 0"};
    if (!sa.empty() && !(x > sa.back()))
      return Error{where + "Sa must rise from line to line (" +
                   (x == sa.back() ? "repeated" : "unsorted") + ")"};
    if (!rate.empty() && !(y < rate.back()))
      return Error{where + "the annual rate must fall as Sa rises (a rate of exceedance)"};
    sa.push_back(x);
    rate.push_back(y);
  }
  auto h = analysis::HazardCurve::Make(std::move(sa), std::move(rate));
  if (!h) return Error{path + ": " + h.error()};
  return h;
}

Expected<analysis::HazardCurve> SiteHazard(const HazardSpec& h, double period_s, double damping) {
  if (h.kind == HazardSpec::Kind::kCurve) {
    // The curve is of one IM: Sa at its period and damping; another is not the campaign's.
    if (std::abs(h.period_s - period_s) > 0.01 * period_s)
      return Error{h.key + ".period: the curve is for Sa(" + std::to_string(h.period_s) +
                   " s) but the campaign's intensity is at " + std::to_string(period_s) +
                   " s (a hazard curve holds for one period: compute it at the campaign's)"};
    if (std::abs(h.damping - damping) > 1e-9)
      return Error{h.key + ".damping: the curve is for " + std::to_string(h.damping) +
                   " damping, the campaign's Sa for " + std::to_string(damping)};
    return ReadHazardCurve(h.curve);
  }
  std::vector<double> trs = h.return_periods;
  std::vector<motion::HazardValues> values = h.values;
  if (h.kind == HazardSpec::Kind::kNtcGrid) {
    auto grid = ReadHazardGrid(h.grid);
    if (!grid) return Error{h.key + ".ntc.grid: " + grid.error()};
    trs = grid->return_periods;
    values.clear();
    for (double tr : trs) {
      auto v = motion::HazardAt(*grid, h.lat, h.lon, tr);
      if (!v) return Error{h.key + ".ntc (lat, lon): " + v.error()};
      values.push_back(*v);
    }
  }
  std::vector<double> sa, rate;
  for (size_t i = 0; i < trs.size(); ++i) {  // return periods rising: rates falling
    motion::NtcParameters p{values[i].ag_g, values[i].f0, values[i].tc_star,
                            h.soil,         h.topography, damping};
    auto ts = motion::TargetSpectrum::Ntc(p);
    if (!ts) return Error{h.key + ".ntc: " + ts.error()};
    sa.push_back(ts->SaG(period_s));
    rate.push_back(1.0 / trs[i]);
  }
  auto curve = analysis::HazardCurve::Make(std::move(sa), std::move(rate));
  if (!curve)
    return Error{h.key + ".ntc: the site's Sa(" + std::to_string(period_s) +
                 " s) does not rise with the return period: " + curve.error()};
  return curve;
}

}  // namespace vida::config
