#include "config/unit_sanity.h"

#include <cstdio>
#include <vector>

#include "config/record_io.h"

namespace vida::config {

namespace {

std::string G4(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.4g", v);
  return b;
}

constexpr double kStandardG = 9.80665;  // m/s^2

}  // namespace

std::optional<std::string> GapWarning(double gap_m) {
  if (!(gap_m > kWarnGapM)) return std::nullopt;
  return "a gap of " + G4(gap_m) + " m is above " + G4(kWarnGapM) + " m: gaps are in metres; if " +
         G4(gap_m) + " is centimetres write " + G4(gap_m / 100.0) + ", if millimetres " +
         G4(gap_m / 1000.0) + " (cm or mm vs m)";
}

std::optional<std::string> SaWarning(double sa_g) {
  if (!(sa_g > kWarnSaG)) return std::nullopt;
  return "Sa " + G4(sa_g) + " g is above " + G4(kWarnSaG) + " g: Sa is in g; if " + G4(sa_g) +
         " is m/s2, write " + G4(sa_g / 9.80665) + " (g vs m/s2)";
}

std::optional<std::string> PgaWarning(double pga_g, const std::optional<std::string>& declared) {
  if (!(pga_g > kWarnPgaG)) return std::nullopt;
  const std::string m =
      "PGA " + G4(pga_g) + " g in " +
      (declared ? "units: " + *declared : "the units its header or format declares") +
      " is above " + G4(kWarnPgaG) + " g";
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
      return m + ": if the file is in " + u + " (not " + *declared + "), its PGA is " + G4(pga) +
             " g: set units: " + u + " (" + *declared + " vs " + u + ")";
  }
  return m + ": check the file's units";
}

}  // namespace vida::config
