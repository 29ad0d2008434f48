// A ground-motion record: uniformly sampled ground acceleration, in m/s^2.
// Between samples the acceleration is linear; after the last sample it is zero.
#pragma once

#include <string>
#include <vector>

namespace vida::motion {

inline constexpr double kStandardGravity = 9.80665;  // m/s^2, converts g <-> SI

struct Record {
  std::string name;           // file name or generator label
  std::string description;    // free text from the header (event, station, component)
  double dt = 0.0;            // s
  std::vector<double> accel;  // m/s^2
};

inline double Duration(const Record& r) {
  return r.accel.empty() ? 0.0 : (static_cast<double>(r.accel.size()) - 1.0) * r.dt;
}

double PeakAbs(const std::vector<double>& v);
inline double PgaG(const Record& r) { return PeakAbs(r.accel) / kStandardGravity; }

// The record with every sample multiplied by `factor`.
Record Scaled(const Record& r, double factor);

// A harmonic ground acceleration A sin(2 pi f t) sampled every dt for `duration` seconds.
Record Harmonic(double amplitude_ms2, double frequency_hz, double duration_s, double dt);

}  // namespace vida::motion
