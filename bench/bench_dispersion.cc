// Speed of the dispersion analysis against its target: mu(f) for PPR_r and both roots of PPR_f
// over 10,000 frequencies for 7 damping values (undamped, then 3 internal and 3 external
// ratios) in under a second on one core.
#include <chrono>
#include <cstdio>

#include "engine/testing/test_models.h"
#include "engine/waves/dispersion.h"

using namespace vida;
using Clock = std::chrono::steady_clock;

int main() {
  const waves::PipeCell cell = testing::PaperCell();
  const int n = 10000;
  struct Case {
    waves::Damping d;
    double zeta;
  } cases[] = {{waves::Damping::kNone, 0},        {waves::Damping::kInternal, 0.01},
               {waves::Damping::kInternal, 0.05}, {waves::Damping::kInternal, 0.1},
               {waves::Damping::kExternal, 0.01}, {waves::Damping::kExternal, 0.05},
               {waves::Damping::kExternal, 0.1}};
  double checksum = 0;
  const auto t0 = Clock::now();
  for (const Case& c : cases) {
    for (int i = 1; i <= n; ++i) {
      const double f = 100.0 * i / n;
      const waves::Complex r = waves::RigidMu(cell, f, c.d, c.zeta);
      const auto [m1, m2] = waves::FlexibleMu(cell, f, c.d, c.zeta);
      checksum += r.real() + m1.real() + m2.real();
    }
  }
  const double s = std::chrono::duration<double>(Clock::now() - t0).count();
  const auto t1 = Clock::now();
  const auto edges_r = waves::RigidBandEdges(cell, 100.0, 0.01);
  const auto edges_f = waves::FlexibleBandEdges(cell, 100.0, 0.01);
  const double se = std::chrono::duration<double>(Clock::now() - t1).count();
  std::printf("bench_dispersion: PPR_r and PPR_f (both roots), %d frequencies x 7 damping values\n",
              n);
  std::printf("  mu(f): %.3f s   target < 1 s -> %s   (ratio to target %.3f; checksum %.6g)\n", s,
              s < 1 ? "met" : "NOT MET", s / 1.0, checksum);
  std::printf("  band edges to 100 Hz (scan 0.01 Hz + bisection): %.3f s, %zu + %zu edges\n", se,
              edges_r.size(), edges_f.size());
  return 0;
}
