// Speed of one impact simulation through the paper model (issue: "a 100 s record in
// milliseconds, not the paper's 32 s").
//
// Input: a 100 s record at dt = 0.005 s (synthetic, spectrum-compatible, fixed seed, or the
// file given as argv[1]) scaled to Sa(T1) = 1.3 g (the paper's example intensity; --sa to change),
// gap 64 mm, COR 0.49, with free decay. Baselines: the `newmark` integrator at 1e-5 s on the same
// input, and the paper's MATLAB time for a 100 s event (Table 3: 32.1 s, 3 GHz, 4 cores).
//
// With --deadline S every run has a time limit S seconds away, as a worker's jobs do (the
// integrators then read the clock every kDeadlineStride steps).
//
// Usage: bench_simulate [RECORD] [--sa G] [--repeat N] [--skip-newmark] [--deadline S]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "config/record_io.h"
#include "engine/dynamics/simulate.h"
#include "engine/model/structure.h"
#include "engine/motion/synthetic.h"

using namespace vida;

namespace {

model::ModelSpec PaperModel() {
  model::ModelSpec s;
  s.pipe = {0.2731, 0.2639, 0, 3.4977e-5, 200e9, 7800, 0, 12.0, 8};
  s.supports = {{1, 8.95e6, 0, 11440}, {9, 8.95e6, 0, 11440}};
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  std::string file;
  double sa = 1.3;
  int repeat = 21;
  bool newmark = true;
  double deadline_s = 0;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--sa") && i + 1 < argc)
      sa = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--repeat") && i + 1 < argc)
      repeat = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--skip-newmark"))
      newmark = false;
    else if (!std::strcmp(argv[i], "--deadline") && i + 1 < argc)
      deadline_s = std::atof(argv[++i]);
    else
      file = argv[i];
  }
  const model::Structure s = model::Structure::Build(PaperModel()).value();
  motion::Record rec;
  if (file.empty()) {
    motion::SyntheticOptions o;
    o.duration = 100.0;
    o.dt = 0.005;
    o.seed = 2023;
    o.strong_fraction = 0.7;
    rec = motion::GenerateSynthetic(
              motion::TargetSpectrum::Ntc({0.551, 2.339, 0.547, 'A', 1, 0.05}).value(), o)
              .record;
  } else {
    auto r = config::ReadRecord(file);
    if (!r) {
      std::fprintf(stderr, "%s\n", r.error().c_str());
      return 2;
    }
    rec = *r;
  }
  dynamics::SimulationOptions opt;
  opt.gap = 0.064;
  opt.cor = 0.49;
  dynamics::Intensity in;
  in.sa_g = sa;

  std::printf(
      "bench_simulate: paper model (18 DOFs), record %s: %.1f s at dt = %.4g s, Sa(T1) = %.2f g\n",
      file.empty() ? "synthetic seed 2023" : file.c_str(), motion::Duration(rec), rec.dt, sa);
  std::vector<double> times;
  dynamics::SimulationReport exact;
  const auto limit = [&] {
    if (deadline_s > 0)
      opt.deadline = std::chrono::steady_clock::now() +
                     std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                         std::chrono::duration<double>(deadline_s));
  };
  for (int i = 0; i < repeat; ++i) {
    limit();
    exact = dynamics::Simulate(s, rec, in, opt).value();
    times.push_back(exact.result.cpu_seconds);
  }
  std::sort(times.begin(), times.end());
  const double t_exact = times[times.size() / 2];
  const auto& e = exact.result;
  std::printf(
      "exact   : %8.2f ms (median of %d)  n_imp %ld (n_imp_all %ld)  contacts %ld  O1 %.4f  "
      "free decay %.1f s  balance %.1e\n",
      1e3 * t_exact, repeat, e.n_imp, e.n_imp_all, e.n_contacts, e.o1, e.decay_time,
      e.energy_balance_residual);
  std::printf("          target: < 50 ms -> %s\n", t_exact < 0.050 ? "met" : "NOT MET");
  if (newmark) {
    opt.integrator = dynamics::IntegratorKind::kNewmark;
    opt.newmark_dt = 1e-5;
    limit();
    const auto nm = dynamics::Simulate(s, rec, in, opt).value();
    const auto& n = nm.result;
    std::printf(
        "newmark : %8.2f s  (dt = 1e-5 s)      n_imp %ld (n_imp_all %ld)  contacts %ld  O1 %.4f  "
        "balance %.1e\n",
        n.cpu_seconds, n.n_imp, n.n_imp_all, n.n_contacts, n.o1, n.energy_balance_residual);
    std::printf("ratio newmark / exact : %8.0f x   (target >= 300 x -> %s)\n",
                n.cpu_seconds / t_exact, n.cpu_seconds / t_exact >= 300 ? "met" : "NOT MET");
  }
  std::printf("ratio paper MATLAB (32.1 s, Table 3) / exact : %8.0f x\n", 32.1 / t_exact);
  return 0;
}
