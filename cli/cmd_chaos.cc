// vida bifurcation: stroboscopic samples of the bumper node under harmonic excitation, swept
// over frequency or amplitude, from a campaign database (the `bifurcation` view) or computed
// here; CSV, JSON and an SVG diagram.
// vida lyapunov: the largest Lyapunov exponent of one harmonic trajectory, by the variational
// equations with saltation matrices and by twin trajectories, with their convergence.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <thread>

#include "cli/commands.h"
#include "cli/common.h"
#include "config/model_config.h"
#include "engine/chaos/chaos.h"
#include "engine/dynamics/impact_law.h"
#include "engine/model/structure.h"
#include "store/reads.h"
#include "store/store.h"

namespace vida::cli {

namespace {

// One column of a bifurcation diagram.
struct DiagramPoint {
  double amplitude = 0, frequency = 0;
  int period = 0;
  long n_imp = 0;
  std::vector<double> disp, vel;
};

struct Diagram {
  bool sweep_frequency = true;
  double gap = 0, cor = 0;
  std::vector<DiagramPoint> points;
  double Parameter(const DiagramPoint& p) const {
    return sweep_frequency ? p.frequency : p.amplitude;
  }
  const char* ParameterName() const { return sweep_frequency ? "frequency_hz" : "amplitude_ms2"; }
};

struct ExcitationOptions {
  std::string model;
  double gap = 0, cor = -1;
  std::string amplitude, frequency;  // a value, or FROM:TO when swept
  int samples_per_period = 256;
  std::string impact_law = std::string(dynamics::DefaultImpactLaw().name());
  void Add(CLI::App* c) {
    c->add_option("MODEL", model, "YAML file with a model: section")->required();
    c->add_option("--gap", gap, "bumper gap, m")->required()->check(Positive(10, "m"));
    c->add_option("--cor", cor, "coefficient of restitution")->required()->check(Within(0, 1));
    c->add_option("--amplitude", amplitude, "ground acceleration amplitude, m/s^2")->required();
    c->add_option("--frequency", frequency, "excitation frequency, Hz")->required();
    c->add_option("--samples-per-period", samples_per_period,
                  "linear pieces of the sine per period")
        ->capture_default_str()
        ->check(Within(8, 65536));
    c->add_option("--impact-law", impact_law, "one of " + dynamics::ImpactLawList())
        ->capture_default_str();
  }
};

// "4.0" -> {4.0}; "3.5:5.5" -> {3.5, 5.5}.
std::vector<double> ValueOrRange(const std::string& text, const std::string& what) {
  const size_t colon = text.find(':');
  if (colon == std::string::npos) return ParseList(text, what);
  const std::vector<double> a = ParseList(text.substr(0, colon), what),
                            b = ParseList(text.substr(colon + 1), what);
  if (a.size() != 1 || b.size() != 1) BadInput(what + ": expected FROM:TO");
  return {a[0], b[0]};
}

struct Loaded {
  std::unique_ptr<model::Structure> structure;
  std::unique_ptr<dynamics::ExactIntegrator> integrator;
  dynamics::SimulationOptions options;
};

Loaded Load(const ExcitationOptions& e) {
  auto spec = config::LoadModelConfig(e.model);
  if (!spec) BadInput(spec.error());
  auto s = model::Structure::Build(*spec);
  if (!s) BadInput(e.model + ": " + s.error());
  Loaded l;
  l.structure = std::make_unique<model::Structure>(std::move(s).value());
  l.integrator = std::make_unique<dynamics::ExactIntegrator>(*l.structure);
  l.options.gap = e.gap;
  l.options.cor = e.cor;
  l.options.free_decay = false;
  auto law = dynamics::MakeImpactLaw(e.impact_law);
  if (!law) BadInput("--impact-law: " + law.error());
  l.options.impact_law = *law;
  if (!(e.gap > 0)) BadInput("--gap: must be > 0 (m)");
  if (!(e.cor >= 0 && e.cor <= 1)) BadInput("--cor: must be in [0, 1]");
  return l;
}

// ---- output ----

void WriteCsv(const Diagram& d, const std::string& path) {
  std::ofstream out(path);
  if (!out) BadInput(path + ": cannot be opened for writing");
  out.precision(10);
  out << "point,amplitude_ms2,frequency_hz,k,disp_m,vel_ms,orbit_period,n_imp_kept\n";
  for (size_t i = 0; i < d.points.size(); ++i) {
    const DiagramPoint& p = d.points[i];
    for (size_t k = 0; k < p.disp.size(); ++k)
      out << i << ',' << p.amplitude << ',' << p.frequency << ',' << k << ',' << p.disp[k] << ','
          << p.vel[k] << ',' << p.period << ',' << p.n_imp << '\n';
  }
}

nlohmann::json ToJson(const Diagram& d) {
  nlohmann::json pts = nlohmann::json::array();
  for (const DiagramPoint& p : d.points)
    pts.push_back({{"amplitude_ms2", p.amplitude},
                   {"frequency_hz", p.frequency},
                   {"orbit_period", p.period},
                   {"n_imp_kept", p.n_imp},
                   {"disp_m", p.disp},
                   {"vel_ms", p.vel}});
  return {{"sweep", d.sweep_frequency ? "frequency" : "amplitude"},
          {"gap_m", d.gap},
          {"cor", d.cor},
          {"points", pts}};
}

// Round tick steps: 1, 2 or 5 times a power of ten, about `n` ticks over [lo, hi].
double TickStep(double lo, double hi, int n) {
  const double raw = (hi - lo) / n;
  const double p = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0})
    if (m * p >= raw) return m * p;
  return 10 * p;
}

// The diagram as an SVG scatter plot: the swept parameter across, the node's stroboscopic
// displacement up, periodic columns dark and the others red; the gap as dashed lines.
void WriteSvg(const Diagram& d, const std::string& path) {
  std::ofstream out(path);
  if (!out) BadInput(path + ": cannot be opened for writing");
  const double w = 900, h = 520, ml = 80, mr = 20, mt = 40, mb = 60;
  double x0 = 1e300, x1 = -1e300, y0 = -d.gap * 1e3, y1 = d.gap * 1e3;
  for (const DiagramPoint& p : d.points) {
    x0 = std::min(x0, d.Parameter(p));
    x1 = std::max(x1, d.Parameter(p));
    for (double v : p.disp) {
      y0 = std::min(y0, v * 1e3);
      y1 = std::max(y1, v * 1e3);
    }
  }
  if (!(x1 > x0)) {
    x0 -= 0.5;
    x1 += 0.5;
  }
  const double pad = 0.05 * (y1 - y0);
  y0 -= pad;
  y1 += pad;
  auto X = [&](double x) { return ml + (x - x0) / (x1 - x0) * (w - ml - mr); };
  auto Y = [&](double y) { return h - mb - (y - y0) / (y1 - y0) * (h - mt - mb); };
  char buf[1024];
  out << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << w << "\" height=\"" << h
      << "\" font-family=\"sans-serif\" font-size=\"12\">\n<rect width=\"100%\" height=\"100%\" "
         "fill=\"white\"/>\n";
  std::snprintf(
      buf, sizeof buf,
      "<text x=\"%g\" y=\"22\" font-size=\"15\">Bifurcation diagram: gap %.4g m, COR %.3g</text>\n",
      ml, d.gap, d.cor);
  out << buf;
  const double sx = TickStep(x0, x1, 8), sy = TickStep(y0, y1, 8);
  for (double t = std::ceil(x0 / sx) * sx; t <= x1 + 1e-9 * sx; t += sx) {
    std::snprintf(buf, sizeof buf,
                  "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"#ddd\"/>"
                  "<text x=\"%.1f\" y=\"%.1f\" text-anchor=\"middle\">%g</text>\n",
                  X(t), Y(y0), X(t), Y(y1), X(t), h - mb + 18, t);
    out << buf;
  }
  for (double t = std::ceil(y0 / sy) * sy; t <= y1 + 1e-9 * sy; t += sy) {
    std::snprintf(buf, sizeof buf,
                  "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"#ddd\"/>"
                  "<text x=\"%.1f\" y=\"%.1f\" text-anchor=\"end\">%g</text>\n",
                  X(x0), Y(t), X(x1), Y(t), ml - 6, Y(t) + 4, t);
    out << buf;
  }
  for (double g : {d.gap * 1e3, -d.gap * 1e3}) {
    std::snprintf(buf, sizeof buf,
                  "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"#888\" "
                  "stroke-dasharray=\"6 4\"/>\n",
                  X(x0), Y(g), X(x1), Y(g));
    out << buf;
  }
  for (const DiagramPoint& p : d.points) {
    const char* colour = p.period > 0 ? "#1f3b73" : "#c0392b";
    for (double v : p.disp) {
      std::snprintf(buf, sizeof buf, "<circle cx=\"%.1f\" cy=\"%.1f\" r=\"1.2\" fill=\"%s\"/>\n",
                    X(d.Parameter(p)), Y(v * 1e3), colour);
      out << buf;
    }
  }
  std::snprintf(
      buf, sizeof buf,
      "<rect x=\"%g\" y=\"%g\" width=\"%g\" height=\"%g\" fill=\"none\" stroke=\"black\"/>\n"
      "<text x=\"%g\" y=\"%g\" text-anchor=\"middle\">%s</text>\n"
      "<text transform=\"translate(18 %g) rotate(-90)\" text-anchor=\"middle\">"
      "stroboscopic displacement of the bumper node, mm</text>\n",
      ml, mt, w - ml - mr, h - mt - mb, (ml + w - mr) / 2, h - 16,
      d.sweep_frequency ? "excitation frequency, Hz" : "excitation amplitude, m/s^2",
      (mt + h - mb) / 2);
  out << buf;
  std::snprintf(buf, sizeof buf,
                "<text x=\"%g\" y=\"%g\" fill=\"#1f3b73\">periodic</text><text x=\"%g\" y=\"%g\" "
                "fill=\"#c0392b\">not periodic</text>\n</svg>\n",
                w - mr - 170, mt - 8, w - mr - 100, mt - 8);
  out << buf;
}

// ---- vida bifurcation ----

struct BifurcationCmd {
  ExcitationOptions e;
  std::string db, csv, svg;
  int points = 50, transient = 100, keep = 100, threads = 0;
  bool json = false;
};

Diagram FromDatabase(const std::string& path) {
  auto st = store::Store::OpenReadOnly(path);
  if (!st) BadInput(st.error());
  auto rows = store::BifurcationSamples(**st);
  if (!rows) BadInput(rows.error());
  if (rows->empty())
    BadInput(path +
             ": holds no stroboscopic samples (not a bifurcation campaign, or none done yet)");
  Diagram d;
  std::map<long, DiagramPoint> by_point;
  for (const store::BifurcationSample& r : *rows) {
    DiagramPoint& p = by_point[r.point];
    p.amplitude = r.amplitude_ms2;
    p.frequency = r.frequency_hz;
    d.gap = r.gap_m;
    d.cor = r.cor;
    p.disp.push_back(r.disp_m);
    p.vel.push_back(r.vel_ms);
    // A point whose result is not stored yet shows as not periodic, without impacts.
    p.period = static_cast<int>(r.orbit_period.value_or(0));
    p.n_imp = r.n_imp_kept.value_or(0);
  }
  for (auto& [i, p] : by_point) d.points.push_back(std::move(p));
  // The swept parameter is the one that varies.
  bool freq_varies = false;
  for (const DiagramPoint& p : d.points)
    freq_varies = freq_varies || p.frequency != d.points[0].frequency;
  d.sweep_frequency = freq_varies || d.points.size() == 1;
  return d;
}

Diagram Compute(const BifurcationCmd& o) {
  const Loaded l = Load(o.e);
  const std::vector<double> a = ValueOrRange(o.e.amplitude, "--amplitude"),
                            f = ValueOrRange(o.e.frequency, "--frequency");
  if (a.size() + f.size() != 3)
    BadInput("sweep one of --amplitude and --frequency (FROM:TO), give the other as a value");
  if (o.points < 1) BadInput("--points: must be >= 1");
  if (o.transient < 0 || o.keep < 1) BadInput("--transient must be >= 0 and --keep >= 1");
  Diagram d;
  d.sweep_frequency = f.size() == 2;
  d.gap = o.e.gap;
  d.cor = o.e.cor;
  const std::vector<double>& range = d.sweep_frequency ? f : a;
  std::vector<chaos::Harmonic> pts;
  for (int i = 0; i < o.points; ++i) {
    const double x =
        o.points > 1 ? range[0] + (range[1] - range[0]) * i / (o.points - 1) : range[0];
    chaos::Harmonic h{d.sweep_frequency ? a[0] : x, d.sweep_frequency ? x : f[0],
                      o.e.samples_per_period};
    if (auto v = chaos::Validate(h); !v) BadInput("--" + v.error());
    pts.push_back(h);
  }
  const int threads = o.threads > 0
                          ? o.threads
                          : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  const std::vector<chaos::PoincareResult> res =
      chaos::Sweep(*l.integrator, l.options, pts, {o.transient, o.keep}, threads);
  for (size_t i = 0; i < pts.size(); ++i) {
    if (!res[i].ok) {
      std::fprintf(stderr, "vida bifurcation: point %zu (%g m/s^2, %g Hz): %s\n", i,
                   pts[i].amplitude, pts[i].frequency, res[i].message.c_str());
      continue;
    }
    d.points.push_back(
        {pts[i].amplitude, pts[i].frequency, res[i].period, res[i].n_imp, res[i].disp, res[i].vel});
  }
  return d;
}

void Bifurcation(const BifurcationCmd& o, int& exit_code) {
  const bool from_db = !o.db.empty();
  if (from_db == !o.e.model.empty()) BadInput("give either --db FILE or MODEL with the excitation");
  const Diagram d = from_db ? FromDatabase(o.db) : Compute(o);
  if (!o.csv.empty()) WriteCsv(d, o.csv);
  if (!o.svg.empty()) WriteSvg(d, o.svg);
  if (o.json) {
    std::cout << ToJson(d).dump(2) << "\n";
  } else {
    int periodic = 0;
    for (const DiagramPoint& p : d.points) periodic += p.period > 0;
    std::printf("%zu points (%s sweep), gap %g m, COR %g: %d periodic, %zu not\n", d.points.size(),
                d.sweep_frequency ? "frequency" : "amplitude", d.gap, d.cor, periodic,
                d.points.size() - periodic);
    std::printf("%14s %8s %10s %12s %12s\n", d.ParameterName(), "period", "n_imp", "disp_min_m",
                "disp_max_m");
    for (const DiagramPoint& p : d.points) {
      const auto [lo, hi] = std::minmax_element(p.disp.begin(), p.disp.end());
      std::printf("%14.6g %8s %10ld %12.6g %12.6g\n", d.Parameter(p),
                  p.period > 0 ? std::to_string(p.period).c_str() : "-", p.n_imp, *lo, *hi);
    }
  }
  exit_code = d.points.empty() ? kRunFailed : kOk;
}

// ---- vida lyapunov ----

struct LyapunovCmd {
  ExcitationOptions e;
  std::string history;
  chaos::LyapunovOptions lo;
  bool json = false;
};

void Lyapunov(const LyapunovCmd& o, int& exit_code) {
  const Loaded l = Load(o.e);
  const std::vector<double> a = ParseList(o.e.amplitude, "--amplitude"),
                            f = ParseList(o.e.frequency, "--frequency");
  if (a.size() != 1 || f.size() != 1) BadInput("--amplitude and --frequency: one value each");
  const chaos::Harmonic h{a[0], f[0], o.e.samples_per_period};
  if (auto v = chaos::Validate(h); !v) BadInput("--" + v.error());
  if (o.lo.transient_periods < 0 || o.lo.periods < 1)
    BadInput("--transient must be >= 0 and --periods >= 1");
  if (!(o.lo.twin_distance > 0 && o.lo.twin_distance < 1e-2))
    BadInput("--twin-distance: must be in (0, 0.01)");
  const chaos::LyapunovResult r = chaos::LargestLyapunov(*l.integrator, l.options, h, o.lo);
  if (!r.ok) {
    std::cerr << "vida lyapunov: " << r.message << "\n";
    exit_code = kRunFailed;
    return;
  }
  if (!o.history.empty()) {
    std::ofstream out(o.history);
    if (!out) BadInput(o.history + ": cannot be opened for writing");
    out.precision(10);
    out << "t_s,lle_variational,lle_twin\n";
    for (size_t k = 0; k < r.time.size(); ++k)
      out << r.time[k] << ',' << r.variational[k] << ',' << r.twin[k] << '\n';
  }
  // Convergence: the running estimates' range over the last 10 % of the measurement.
  auto spread = [&](const std::vector<double>& v) {
    double lo = 1e300, hi = -1e300;
    for (size_t k = v.size() - std::max<size_t>(1, v.size() / 10); k < v.size(); ++k) {
      if (!std::isfinite(v[k])) continue;
      lo = std::min(lo, v[k]);
      hi = std::max(hi, v[k]);
    }
    return hi >= lo ? hi - lo : 0.0;
  };
  const double measured = r.time.empty() ? 0 : r.time.back();
  if (o.json) {
    nlohmann::json j = {{"lle_variational", r.lle_variational},
                        {"lle_twin", r.lle_twin},
                        {"n_imp", r.n_imp},
                        {"measured_s", measured},
                        {"periods", o.lo.periods},
                        {"transient_periods", o.lo.transient_periods},
                        {"spread_variational", spread(r.variational)},
                        {"spread_twin", spread(r.twin)},
                        {"twin_postponed", r.postponed},
                        {"amplitude_ms2", h.amplitude},
                        {"frequency_hz", h.frequency},
                        {"gap_m", l.options.gap},
                        {"cor", l.options.cor}};
    std::cout << j.dump(2) << "\n";
  } else {
    std::printf(
        "largest Lyapunov exponent over %g s (%d periods after %d of transient), %ld impacts\n",
        measured, o.lo.periods, o.lo.transient_periods, r.n_imp);
    std::printf("  variational (saltation): %+.6g 1/s   (last 10 %%: range %.2g)\n",
                r.lle_variational, spread(r.variational));
    std::printf("  twin trajectories:       %+.6g 1/s   (last 10 %%: range %.2g)\n", r.lle_twin,
                spread(r.twin));
    std::printf("  %s\n", r.lle_variational > 0 ? "positive: nearby trajectories diverge (chaos)"
                                                : "non-positive: nearby trajectories converge");
  }
  exit_code = kOk;
}

}  // namespace

void AddChaosCommands(CLI::App& app, int& exit_code) {
  auto bo = std::make_shared<BifurcationCmd>();
  CLI::App* b = app.add_subcommand(
      "bifurcation", "bifurcation diagram under harmonic excitation (stroboscopic samples)");
  b->add_option("MODEL", bo->e.model, "YAML file with a model: section (omit with --db)");
  b->add_option("--db", bo->db, "read the diagram of a bifurcation campaign database");
  b->add_option("--gap", bo->e.gap, "bumper gap, m")->check(Positive(10, "m"));
  b->add_option("--cor", bo->e.cor, "coefficient of restitution")->check(Within(0, 1));
  b->add_option("--amplitude", bo->e.amplitude,
                "ground acceleration amplitude, m/s^2 (FROM:TO to sweep it)");
  b->add_option("--frequency", bo->e.frequency, "excitation frequency, Hz (FROM:TO to sweep it)");
  b->add_option("--samples-per-period", bo->e.samples_per_period,
                "linear pieces of the sine per period")
      ->capture_default_str()
      ->check(Within(8, 65536));
  b->add_option("--points", bo->points, "swept values")
      ->capture_default_str()
      ->check(Within(1, 1000000));
  b->add_option("--transient", bo->transient, "forcing periods discarded")
      ->capture_default_str()
      ->check(Within(0, 1000000));
  b->add_option("--keep", bo->keep, "forcing periods sampled")
      ->capture_default_str()
      ->check(Within(1, 100000));
  b->add_option("--threads", bo->threads, "threads (0: all cores)")
      ->capture_default_str()
      ->check(Within(0, 4096));
  b->add_option("--csv", bo->csv, "write the samples as CSV");
  b->add_option("--svg", bo->svg, "write the diagram as an SVG plot");
  b->add_flag("--json", bo->json, "print JSON");
  b->callback([bo, &exit_code] { Bifurcation(*bo, exit_code); });

  auto lo = std::make_shared<LyapunovCmd>();
  CLI::App* l = app.add_subcommand(
      "lyapunov", "largest Lyapunov exponent of a harmonic trajectory (two methods)");
  lo->e.Add(l);
  l->add_option("--transient", lo->lo.transient_periods, "forcing periods before measuring")
      ->capture_default_str()
      ->check(Within(0, 1000000));
  l->add_option("--periods", lo->lo.periods, "forcing periods measured")
      ->capture_default_str()
      ->check(Within(1, 1000000));
  l->add_option("--twin-distance", lo->lo.twin_distance,
                "twin offset, relative to the state's energy norm")
      ->capture_default_str()
      ->check(Positive(1e-2));
  l->add_option("--seed", lo->lo.seed, "seed of the initial directions")->capture_default_str();
  l->add_option("--history", lo->history, "write the running estimates as CSV");
  l->add_flag("--json", lo->json, "print JSON {lle_variational, lle_twin, n_imp, ...} (1/s)");
  l->callback([lo, &exit_code] { Lyapunov(*lo, exit_code); });
}

}  // namespace vida::cli
