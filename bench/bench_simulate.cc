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
// The exact integrator's time is printed beside the stored baseline's (bench/baseline/
// bench_simulate.txt, or --baseline FILE: the previous commit's numbers with the machine and
// commit named, one line per case), with the ratio; docs/performance.md says how to measure on
// a shared machine (alternate binaries, minimum of >= 5 runs, callgrind instruction counts).
//
// Usage: bench_simulate [RECORD] [--sa G] [--repeat N] [--skip-newmark] [--deadline S]
//                       [--baseline FILE]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "config/record_io.h"
#include "engine/dynamics/simulate.h"
#include "engine/model/structure.h"
#include "engine/motion/synthetic.h"
#include "engine/testing/test_models.h"

using namespace vida;

namespace {

// The paper's span (engine/testing) with the model's default bumper.
model::ModelSpec PaperModel() {
  model::ModelSpec s = testing::PaperModel();
  s.bumpers = model::ModelSpec{}.bumpers;
  return s;
}

// One case of the stored baseline: "case RECORD SA MEDIAN_MS N_IMP N_IMP_ALL INSTRUCTIONS"
// (INSTRUCTIONS: callgrind's count for one simulation, or n/a).
struct BaselineCase {
  std::string record;
  double sa = 0, median_ms = 0;
  long n_imp = 0, n_imp_all = 0;
  std::string instructions;
};
struct Baseline {
  std::string commit, machine;
  std::vector<BaselineCase> cases;
};

// Reads the baseline file: "# ..." comments, "commit C", "machine M...", "case ..." lines.
// An unreadable file or a malformed line is an error naming the file and line.
bool ReadBaseline(const std::string& path, Baseline* out, std::string* error) {
  std::ifstream in(path);
  if (!in) {
    *error = path + ": cannot open the baseline file";
    return false;
  }
  std::string line;
  for (int no = 1; std::getline(in, line); ++no) {
    std::istringstream ls(line);
    std::string key;
    if (!(ls >> key) || key[0] == '#') continue;
    const std::string where = path + ":" + std::to_string(no) + ": ";
    if (key == "commit") {
      ls >> out->commit;
    } else if (key == "machine") {
      std::getline(ls >> std::ws, out->machine);
    } else if (key == "case") {
      BaselineCase c;
      std::string rest;
      if (!(ls >> c.record >> c.sa >> c.median_ms >> c.n_imp >> c.n_imp_all >> c.instructions) ||
          (ls >> rest) || !(c.median_ms > 0)) {
        *error = where +
                 "expected \"case RECORD SA MEDIAN_MS N_IMP N_IMP_ALL INSTRUCTIONS\" with "
                 "MEDIAN_MS > 0, got \"" +
                 line + "\"";
        return false;
      }
      out->cases.push_back(c);
    } else {
      *error = where + "unknown key \"" + key + "\" (commit, machine, case)";
      return false;
    }
  }
  if (out->commit.empty()) {
    *error = path + ": no \"commit\" line";
    return false;
  }
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  std::string file;
  double sa = 1.3;
  int repeat = 21;
  bool newmark = true;
  double deadline_s = 0;
  std::string baseline_file = VIDA_BENCH_BASELINE;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--sa") && i + 1 < argc)
      sa = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--repeat") && i + 1 < argc)
      repeat = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--skip-newmark"))
      newmark = false;
    else if (!std::strcmp(argv[i], "--deadline") && i + 1 < argc)
      deadline_s = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--baseline") && i + 1 < argc)
      baseline_file = argv[++i];
    else
      file = argv[i];
  }
  Baseline baseline;
  std::string baseline_error;
  const bool have_baseline = ReadBaseline(baseline_file, &baseline, &baseline_error);
  if (!have_baseline && baseline_file != VIDA_BENCH_BASELINE) {  // asked for: must be readable
    std::fprintf(stderr, "%s\n", baseline_error.c_str());
    return 2;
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
    if (deadline_s > 0) opt.deadline = opt.clock->Monotonic() + deadline_s;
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
  std::printf("          min %.3f ms  median %.3f ms  target: < 50 ms -> %s\n", 1e3 * times.front(),
              1e3 * t_exact, t_exact < 0.050 ? "met" : "NOT MET");
  // Side by side with the stored baseline of the same case (record and Sa).
  const std::string record_name = file.empty() ? "synthetic-2023" : file;
  const BaselineCase* base = nullptr;
  if (have_baseline)
    for (const BaselineCase& c : baseline.cases)
      if (c.record == record_name && std::abs(c.sa - sa) < 1e-9) base = &c;
  if (base) {
    std::printf(
        "baseline: %8.2f ms (median)  n_imp %ld (n_imp_all %ld)  instructions %s  (commit %s, "
        "%s)\n",
        base->median_ms, base->n_imp, base->n_imp_all, base->instructions.c_str(),
        baseline.commit.c_str(), baseline.machine.c_str());
    std::printf("ratio baseline / exact : %8.2f x (medians)  counts %s\n",
                base->median_ms / (1e3 * t_exact),
                base->n_imp == e.n_imp && base->n_imp_all == e.n_imp_all ? "identical" : "DIFFER");
  } else {
    std::printf("baseline: %s\n",
                have_baseline ? "no stored case for this record and Sa" : baseline_error.c_str());
  }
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
