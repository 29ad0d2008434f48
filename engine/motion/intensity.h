// Intensity measures (IMs) of a ground-motion record, as IDA practice uses them: Sa at the
// structure's first period, Sa at a chosen period, the average spectral acceleration Sa_avg
// (the geometric mean of Sa over a period range: Baker & Cornell 2006, Earthq. Eng. Struct.
// Dyn. 35(9); Eads, Miranda & Lignos 2015, Earthq. Eng. Struct. Dyn. 44(12)), the peak ground
// acceleration and the peak ground velocity. docs/intensity.md gives the definitions.
//
// A record scaled by a factor f has f times each of these measures (all are linear in the
// acceleration), so the factor that brings a record to a level is level / IM(record).
// Pure functions; thread-safe.
#pragma once

#include <string>
#include <vector>

namespace vida::motion {

struct Record;

enum class Measure {
  kSaT1,   // Sa(T1), g: 5 %-damped pseudo-spectral acceleration at the model's first period
  kSa,     // Sa(T), g: the same at a given period T
  kSaAvg,  // Sa_avg, g: geometric mean of Sa over a list of periods
  kPga,    // PGA, g: max |a_g(t)|
  kPgv,    // PGV, m/s: max |v_g(t)|, v_g the integral of the record (no baseline correction)
};

// A measure with its periods, resolved (T1 known): sa_t1 and sa hold one period, sa_avg its
// `count` periods, pga and pgv none.
struct IntensityMeasure {
  Measure measure = Measure::kSaT1;
  std::vector<double> periods;  // s
};

// "sa_t1", "sa", "sa_avg", "pga", "pgv": the YAML's and the database's spelling.
const char* MeasureName(Measure m);
// The measure of a name; false when the name is none of them.
bool MeasureFromName(const std::string& name, Measure* m);
// "g" for the spectral measures and PGA, "m/s" for PGV.
const char* MeasureUnit(Measure m);
// A label for axes and tables: "Sa(T1)", "Sa(0.5 s)", "Sa_avg(0.046-0.69 s)", "PGA", "PGV".
std::string MeasureLabel(const IntensityMeasure& im);

// `count` periods from `from` to `to` (s), evenly spaced in log T, both ends included.
// REQUIRES: 0 < from < to, count >= 2.
std::vector<double> LogSpacedPeriods(double from, double to, int count);

// The geometric mean of the record's 5 %-damped Sa over `periods`, in m/s^2; 0 when Sa is 0
// at one of them (a record without energy there cannot be scaled to a level).
// REQUIRES: periods non-empty, each > 0.
double AverageSpectralAcceleration(const Record& record, const std::vector<double>& periods);

// Peak ground velocity (m/s) of the record as given: the ground acceleration, linear between
// samples (record.h), is integrated exactly from rest, v(0) = 0, and the peak of |v| is taken
// over each step, including an extremum inside a step where a(t) changes sign. No baseline
// correction: a record with a residual velocity keeps it (processed records, such as the PEER
// NGA ones, are baseline-corrected by their provider).
double PeakGroundVelocity(const Record& record);

// The record's intensity in the measure's unit (MeasureUnit): g or m/s.
// REQUIRES: the measure's periods as IntensityMeasure says.
double IntensityOf(const Record& record, const IntensityMeasure& im);

}  // namespace vida::motion
