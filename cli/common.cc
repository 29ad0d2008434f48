#include "cli/common.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>

namespace vida::cli {

namespace {

// A CLI11 check with a plain message ("--header-lines: must be >= 0, not -3"); `strict`: > low.
CLI::Validator Above(double low, bool strict) {
  const std::string bound = (strict ? "> " : ">= ") + Num(low);
  return CLI::Validator(
      [low, strict, bound](std::string& s) -> std::string {
        double v = 0;
        if (!CLI::detail::lexical_cast(s, v)) return "not a number: " + s;
        return (strict ? v > low : v >= low) ? "" : "must be " + bound + ", not " + s;
      },
      bound);
}

}  // namespace

void RecordOptions::Add(CLI::App* app) {
  // Ranges are checked here too, so a bad value is a usage error naming the option (exit 2).
  const std::string columns = std::to_string(config::kMaxRecordColumn);
  app->add_option("--format", format, "record format: auto, peer, esm, text")
      ->capture_default_str();
  app->add_option("--record-dt", dt, "sampling interval for text records, s")
      ->check(Above(0, true));
  app->add_option("--units", units, "units of text records: g, m/s2, cm/s2, mm/s2, ft/s2");
  app->add_option("--header-lines", header_lines, "lines to skip before the data (text)")
      ->check(Above(0, false));
  app->add_option("--column", column,
                  "1-based column of the acceleration (text, 1.." + columns + "); 0 = every value")
      ->check(CLI::Range(0, config::kMaxRecordColumn));
  app->add_option("--time-column", time_column,
                  "1-based time column (1.." + columns + "); dt from it (text)")
      ->check(CLI::Range(1, config::kMaxRecordColumn));
  app->add_option("--fixed-width", fixed_width, "width of fixed-width fields (0 = whitespace)")
      ->check(Above(0, false));
}

config::RecordFormat RecordOptions::Format() const {
  config::RecordFormat f;
  auto kind = config::ParseFormatKind(format);
  if (!kind) BadInput("--format: " + kind.error());
  f.kind = *kind;
  f.dt = dt;
  f.units = units;
  f.header_lines = header_lines;
  f.column = column;
  f.time_column = time_column;
  f.fixed_width = fixed_width;
  return f;
}

std::vector<double> ParseList(const std::string& text, const std::string& what) {
  std::vector<double> out;
  std::string t = text;
  for (char& c : t)
    if (c == ',' || c == ';') c = ' ';
  std::istringstream in(t);
  std::string tok;
  while (in >> tok) {
    char* end = nullptr;
    const double v = std::strtod(tok.c_str(), &end);
    if (end == tok.c_str() || *end != '\0') BadInput(what + ": '" + tok + "' is not a number");
    if (!std::isfinite(v)) BadInput(what + ": '" + tok + "' is not a finite number");
    out.push_back(v);
  }
  return out;
}

CLI::Validator Within(double lo, double hi, const std::string& unit, bool lo_open) {
  const std::string want = (lo_open ? "must be > " + Num(lo) + " and <= " + Num(hi)
                                    : "must be in [" + Num(lo) + ", " + Num(hi) + "]") +
                           (unit.empty() ? "" : " " + unit);
  return CLI::Validator(
      [=](std::string& text) -> std::string {
        char* end = nullptr;
        const double v = std::strtod(text.c_str(), &end);
        if (end == text.c_str() || *end != '\0') return "must be a number, not '" + text + "'";
        if (!std::isfinite(v)) return "must be a finite number, not '" + text + "'";
        if (!(lo_open ? v > lo : v >= lo) || !(v <= hi)) return want + ", got " + text;
        return "";
      },
      want);
}

}  // namespace vida::cli
