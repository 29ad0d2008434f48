// Unit sanity: the values a campaign or `vida simulate` accepts (they are in range) but that are
// most likely a unit mistake, each with the mistake it suggests. Warnings, never errors: a study
// may mean them. The thresholds catch the three unit mistakes new users make.
#pragma once

#include <optional>
#include <string>

#include "engine/motion/intensity.h"

namespace vida::config {

inline constexpr double kWarnGapM = 0.5;  // m: a bumper gap above it is probably millimetres
inline constexpr double kWarnSaG = 5.0;   // g: an Sa above it is probably m/s^2
inline constexpr double kWarnPgaG = 3.0;  // g: a record's PGA above it is probably a unit slip

// What is suspicious about a gap of `gap_m` metres, or nothing ("a gap of 64 m is above 0.5 m:
// gaps are in metres; if 64 is millimetres, write 0.064").
std::optional<std::string> GapWarning(double gap_m);
// The same for an intensity level of `level` in the measure's unit: g for Sa(T1), Sa(T), Sa_avg
// and PGA (g vs m/s^2); nothing for PGV (m/s).
std::optional<std::string> SaWarning(double level, motion::Measure measure);
// The same for a record whose PGA in its declared units is `pga_g` g; `declared` names those
// units when the config gave them (else the file's header or format did). The suggestion is the
// nearest smaller unit that brings the PGA under 3 g (g -> m/s2 -> cm/s2 -> mm/s2).
std::optional<std::string> PgaWarning(double pga_g, const std::optional<std::string>& declared);

}  // namespace vida::config
