#include "engine/motion/intensity.h"

#include <cmath>
#include <cstdio>

#include "engine/common/check.h"
#include "engine/common/format.h"
#include "engine/motion/record.h"
#include "engine/motion/spectrum.h"

namespace vida::motion {

namespace {

constexpr struct {
  Measure measure;
  const char* name;
  const char* unit;
} kMeasures[] = {
    {Measure::kSaT1, "sa_t1", "g"}, {Measure::kSa, "sa", "g"},     {Measure::kSaAvg, "sa_avg", "g"},
    {Measure::kPga, "pga", "g"},    {Measure::kPgv, "pgv", "m/s"},
};

}  // namespace

const char* MeasureName(Measure m) {
  for (const auto& k : kMeasures)
    if (k.measure == m) return k.name;
  VIDA_CHECK(false, "unknown intensity measure");
  return "";
}

bool MeasureFromName(const std::string& name, Measure* m) {
  for (const auto& k : kMeasures) {
    if (name == k.name) {
      *m = k.measure;
      return true;
    }
  }
  return false;
}

const char* MeasureUnit(Measure m) {
  for (const auto& k : kMeasures)
    if (k.measure == m) return k.unit;
  VIDA_CHECK(false, "unknown intensity measure");
  return "";
}

std::string MeasureLabel(const IntensityMeasure& im) {
  switch (im.measure) {
    case Measure::kSaT1:
      return "Sa(T1)";
    case Measure::kSa:
      return "Sa(" + Num(im.periods.at(0), 3) + " s)";
    case Measure::kSaAvg:
      return "Sa_avg(" + Num(im.periods.front(), 3) + "-" + Num(im.periods.back(), 3) + " s)";
    case Measure::kPga:
      return "PGA";
    case Measure::kPgv:
      return "PGV";
  }
  return "";
}

std::vector<double> LogSpacedPeriods(double from, double to, int count) {
  VIDA_CHECK(from > 0 && to > from && count >= 2,
             "log-spaced periods need 0 < from < to, count >= 2");
  std::vector<double> t(static_cast<size_t>(count));
  const double step = std::log(to / from) / (count - 1);
  for (int i = 0; i < count; ++i) t[static_cast<size_t>(i)] = from * std::exp(step * i);
  t.back() = to;
  return t;
}

double AverageSpectralAcceleration(const Record& rec, const std::vector<double>& periods) {
  VIDA_CHECK(!periods.empty(), "Sa_avg needs at least one period");
  double log_sum = 0;
  for (double t : periods) {
    VIDA_CHECK(t > 0, "Sa_avg periods must be > 0");
    const double sa = PseudoSpectralAcceleration(rec, t);
    if (!(sa > 0)) return 0.0;
    log_sum += std::log(sa);
  }
  return std::exp(log_sum / static_cast<double>(periods.size()));
}

double PeakGroundVelocity(const Record& rec) {
  VIDA_CHECK(rec.dt > 0, "PGV needs dt > 0");
  const std::vector<double>& a = rec.accel;
  double v = 0.0, peak = 0.0;
  for (size_t k = 0; k + 1 < a.size(); ++k) {
    const double a0 = a[k], a1 = a[k + 1];
    // v(s dt) = v + dt (a0 s + (a1 - a0) s^2 / 2) over the step, s in [0, 1]: an extremum
    // inside it where a changes sign, at s = a0 / (a0 - a1).
    if ((a0 > 0 && a1 < 0) || (a0 < 0 && a1 > 0)) {
      const double s = a0 / (a0 - a1);
      peak = std::max(peak, std::abs(v + rec.dt * (a0 * s + 0.5 * (a1 - a0) * s * s)));
    }
    v += 0.5 * rec.dt * (a0 + a1);
    peak = std::max(peak, std::abs(v));
  }
  return peak;
}

double IntensityOf(const Record& rec, const IntensityMeasure& im) {
  switch (im.measure) {
    case Measure::kSaT1:
    case Measure::kSa:
      VIDA_CHECK(im.periods.size() == 1, "Sa needs one period");
      return PseudoSpectralAcceleration(rec, im.periods[0]) / kStandardGravity;
    case Measure::kSaAvg:
      return AverageSpectralAcceleration(rec, im.periods) / kStandardGravity;
    case Measure::kPga:
      return PgaG(rec);
    case Measure::kPgv:
      return PeakGroundVelocity(rec);
  }
  return 0.0;
}

}  // namespace vida::motion
