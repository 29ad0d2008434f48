// Clock: the one seam through which the distributed layer reads the time (STYLE.md, habit 6), so
// that leases, liveness and back-off can be tested with a FakeClock instead of real sleeps.
//
// Two readings: Monotonic() for intervals and deadlines (never jumps, arbitrary origin) and
// Wall() for times stored or shown (seconds since the Unix epoch, may jump). Std only, so that
// every layer may use it.
#pragma once

#include <chrono>

namespace vida {

// Thread-safe when the implementation is; SystemClock is.
class Clock {
 public:
  virtual ~Clock() = default;
  virtual double Monotonic() const = 0;  // s, steady
  virtual double Wall() const = 0;       // s since the epoch
};

// The machine's clocks (std::chrono::steady_clock and system_clock). Stateless.
class SystemClock final : public Clock {
 public:
  double Monotonic() const override {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch())
        .count();
  }
  double Wall() const override {
    return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch())
        .count();
  }
  // One shared instance for callers given no clock: it has no state, so sharing is safe.
  static const SystemClock& Default() {
    static const SystemClock clock;
    return clock;
  }
};

// A clock that moves only when told: both readings advance together. Not thread-safe.
class FakeClock final : public Clock {
 public:
  explicit FakeClock(double monotonic = 1000.0, double wall = 1.7e9)
      : monotonic_(monotonic), wall_(wall) {}
  double Monotonic() const override { return monotonic_; }
  double Wall() const override { return wall_; }
  void Advance(double s) {
    monotonic_ += s;
    wall_ += s;
  }

 private:
  double monotonic_, wall_;
};

}  // namespace vida
