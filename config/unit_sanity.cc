#include "config/unit_sanity.h"

#include <cstdio>
#include <vector>

#include "config/record_io.h"
#include "engine/common/format.h"

namespace vida::config {

namespace {

constexpr double kStandardG = 9.80665;  // m/s^2

}  // namespace

std::optional<std::string> GapWarning(double gap_m) {
  if (!(gap_m > kWarnGapM)) return std::nullopt;
  return "a gap of " + Num(gap_m, 4) + " m is above " + Num(kWarnGapM, 4) +
         " m: gaps are in metres; if " + Num(gap_m, 4) + " is centimetres write " +
         Num(gap_m / 100.0, 4) + ", if millimetres " + Num(gap_m / 1000.0, 4) + " (cm or mm vs m)";
}

std::optional<std::string> SaWarning(double level, motion::Measure measure) {
  if (measure == motion::Measure::kPgv || !(level > kWarnSaG)) return std::nullopt;
  const std::string name = measure == motion::Measure::kPga     ? "PGA"
                           : measure == motion::Measure::kSaAvg ? "Sa_avg"
                                                                : "Sa";
  return name + " " + Num(level, 4) + " g is above " + Num(kWarnSaG, 4) + " g: " + name +
         " is in g; if " + Num(level, 4) + " is m/s2, write " + Num(level / 9.80665, 4) +
         " (g vs m/s2)";
}

std::optional<std::string> PgaWarning(double pga_g, const std::optional<std::string>& declared) {
  if (!(pga_g > kWarnPgaG)) return std::nullopt;
  const std::string m =
      "PGA " + Num(pga_g, 4) + " g in " +
      (declared ? "units: " + *declared : "the units its header or format declares") +
      " is above " + Num(kWarnPgaG, 4) + " g";
  std::optional<double> declared_si;
  if (declared) {
    const Expected<double> si = UnitToSi(*declared);
    declared_si = si ? *si : kStandardG;
  }
  if (!declared_si)
    return m +
           ": the values are probably in a smaller unit than declared (m/s2 or cm/s2 read "
           "as g?): give units: explicitly";
  // The units from the largest down: the first one smaller than the declared unit that brings
  // the PGA under the threshold is the likely mistake.
  for (const char* u : {"g", "m/s2", "cm/s2", "mm/s2"}) {
    const double si = UnitToSi(u).value();
    if (!(si < *declared_si * 0.999)) continue;
    const double pga = pga_g * si / *declared_si;
    if (pga <= kWarnPgaG)
      return m + ": if the file is in " + u + " (not " + *declared + "), its PGA is " +
             Num(pga, 4) + " g: set units: " + u + " (" + *declared + " vs " + u + ")";
  }
  return m + ": check the file's units";
}

}  // namespace vida::config
