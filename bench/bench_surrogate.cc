// Speed of the surrogate stage against its targets: fitting the paper's 15-point quadratic /
// Gaussian Kriging with multi-start (< 50 ms), predicting a 41^3 (gap, COR, Sa) grid for O1
// and O2 and extracting the global and per-Sa Pareto fronts (< 1 s). One core.
#include <chrono>
#include <cmath>
#include <cstdio>

#include "engine/analysis/pareto.h"
#include "engine/design/design.h"
#include "engine/surrogate/kriging.h"

using namespace vida;
using Clock = std::chrono::steady_clock;

int main() {
  const auto pts = design::CentralComposite({0.04, 0.08}, {0.01, 0.99}, {0.6, 3.4},
                                            design::CcdVariant::kFaceCentred, 0, 1);
  Mat x(15, 3);
  Vec o1(15), o2(15);
  for (int i = 0; i < 15; ++i) {
    x.row(i) << pts[i].gap, pts[i].cor, pts[i].sa;
    // Smooth stand-ins shaped like the campaign's means (O1 falls with COR, n_imp rises).
    o1(i) = 0.02 * (1 - pts[i].cor) * std::tanh(pts[i].sa - 0.5) * (0.1 / pts[i].gap);
    o2(i) = 300 * pts[i].sa * pts[i].sa / (1.02 - pts[i].cor) * (0.05 / pts[i].gap);
  }
  surrogate::KrigingOptions opt;  // quadratic trend, Gaussian, 8 starts
  const int reps = 20;
  auto t0 = Clock::now();
  surrogate::KrigingModel m1 = surrogate::KrigingModel::Fit(x, o1, opt).value();
  for (int r = 1; r < reps; ++r) m1 = surrogate::KrigingModel::Fit(x, o1, opt).value();
  const double fit_ms = 1e3 * std::chrono::duration<double>(Clock::now() - t0).count() / reps;
  const surrogate::KrigingModel m2 = surrogate::KrigingModel::Fit(x, o2, opt).value();
  std::printf(
      "bench_surrogate: 15-point universal Kriging (quadratic trend, Gaussian, %d starts)\n",
      opt.starts);
  std::printf("  fit: %.2f ms (mean of %d)   target < 50 ms -> %s   (LOO Q2 = %.3f)\n", fit_ms,
              reps, fit_ms < 50 ? "met" : "NOT MET", m1.q2());
  const int g = 41;
  t0 = Clock::now();
  std::vector<double> p1, p2;
  p1.reserve(g * g * g);
  p2.reserve(g * g * g);
  for (int i = 0; i < g; ++i)
    for (int j = 0; j < g; ++j)
      for (int k = 0; k < g; ++k) {
        const Vec p = (Vec(3) << 0.04 + 0.04 * i / (g - 1), 0.01 + 0.98 * j / (g - 1),
                       0.6 + 2.8 * k / (g - 1))
                          .finished();
        p1.push_back(m1.Predict(p).mean);
        p2.push_back(m2.Predict(p).mean);
      }
  const auto front = analysis::ParetoFront(p1, p2);
  size_t per_sa = 0;
  for (int k = 0; k < g; ++k) {
    std::vector<double> a, b;
    for (int i = 0; i < g; ++i)
      for (int j = 0; j < g; ++j) {
        const size_t idx = (static_cast<size_t>(i) * g + j) * g + k;
        a.push_back(p1[idx]);
        b.push_back(p2[idx]);
      }
    per_sa += analysis::ParetoFront(a, b).size();
  }
  const double grid_s = std::chrono::duration<double>(Clock::now() - t0).count();
  std::printf(
      "  predict 41^3 = %d points (mean and variance, O1 and O2) + global front (%zu points) + %d "
      "per-Sa fronts (%zu points): %.3f s   target < 1 s -> %s\n",
      g * g * g, front.size(), g, per_sa, grid_s, grid_s < 1 ? "met" : "NOT MET");
  return 0;
}
