// vida dispersion CONFIG: propagation constants of the periodic pipe on rigid (PPR_r) and rack
// (PPR_f) supports, undamped and damped, with the band edges.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>

#include "cli/commands.h"
#include "cli/common.h"
#include "config/model_config.h"
#include "engine/model/structure.h"
#include "engine/waves/dispersion.h"
#include "engine/waves/frf.h"

namespace vida::cli {

namespace {

struct DispersionOptions {
  std::string config, csv, damping = "internal", zetas = "0,0.01,0.05";
  double f_max = 100, df = 0.02;
  bool json = false;
};

// The periodic cell of a model: its pipe, and all of its supports' springs and masses as the
// rack of the repetitive unit.
waves::PipeCell CellOf(const std::string& path) {
  auto spec = config::LoadModelConfig(path);
  if (!spec) BadInput(spec.error());
  auto s = model::Structure::Build(*spec);
  if (!s) BadInput(path + ": " + s.error());
  return waves::CellOf(*spec, *s);
}

struct FrfCmd {
  std::string config, csv;
  int spans = 40, elements = 8;
  bool rack = false, json = false;
  double zeta = 0.01, f_max = 100, df = 0.05;
};

void FrfCommand(const FrfCmd& o) {
  const waves::PipeCell c = CellOf(o.config);
  if (o.spans < 1 || o.elements < 1) BadInput("--spans and --elements must be >= 1");
  if (!(o.f_max > 0) || !(o.df > 0) || o.df > o.f_max)
    BadInput("--fmax and --df must be > 0, df <= fmax");
  if (o.f_max / o.df > 1e6) BadInput("--df: at most 10^6 frequencies up to --fmax");
  if (!(o.zeta >= 0 && o.zeta < 1)) BadInput("--zeta: must be in [0, 1)");
  if (o.rack && !(c.k_support > 0 && c.m_support > 0))
    BadInput(o.config + ": --rack needs supports with stiffness and mass");
  std::vector<double> f;
  for (double x = o.df; x <= o.f_max + 1e-12; x += o.df) f.push_back(x);
  waves::FrfOptions fo;
  fo.spans = o.spans;
  fo.elements_per_span = o.elements;
  fo.rigid = !o.rack;
  fo.zeta = o.zeta;
  const std::vector<double> db = waves::Frf(c, f, fo);
  if (!o.csv.empty()) {
    std::ofstream out(o.csv);
    if (!out) BadInput(o.csv + ": cannot be opened for writing");
    out << "f_hz,frf_db\n";
    for (size_t i = 0; i < f.size(); ++i) out << f[i] << ',' << db[i] << '\n';
  }
  if (o.json) {
    std::cout << nlohmann::json({{"f_hz", f},
                                 {"frf_db", db},
                                 {"spans", o.spans},
                                 {"supports", o.rack ? "rack" : "rigid"}})
                     .dump()
              << "\n";
    return;
  }
  double lo = 1e300, hi = -1e300;
  for (double v : db) lo = std::min(lo, v), hi = std::max(hi, v);
  std::printf(
      "%d-span FRF (%s supports, zeta %.3g): %zu frequencies to %.1f Hz, %.1f to %.1f dB%s%s\n",
      o.spans, o.rack ? "rack" : "rigid", o.zeta, f.size(), o.f_max, lo, hi,
      o.csv.empty() ? "" : "; written to ", o.csv.c_str());
}

void Dispersion(const DispersionOptions& o) {
  const waves::PipeCell c = CellOf(o.config);
  if (!(o.f_max > 0) || !(o.df > 0) || o.df > o.f_max)
    BadInput("--fmax and --df must be > 0, df <= fmax");
  if (o.f_max / o.df > 1e6) BadInput("--df: at most 10^6 frequencies up to --fmax");
  waves::Damping kind;
  if (o.damping == "internal")
    kind = waves::Damping::kInternal;
  else if (o.damping == "external")
    kind = waves::Damping::kExternal;
  else
    BadInput("--damping: must be internal or external");
  const std::vector<double> zetas = ParseList(o.zetas, "--zeta");
  for (double z : zetas)
    if (!(z >= 0 && z < 1)) BadInput("--zeta: ratios must be in [0, 1)");
  const auto rigid = waves::RigidBandEdges(c, o.f_max, o.df);
  std::vector<double> flexible;
  if (c.k_support > 0 && c.m_support > 0) flexible = waves::FlexibleBandEdges(c, o.f_max, o.df);
  if (!o.csv.empty()) {
    std::ofstream out(o.csv);
    if (!out) BadInput(o.csv + ": cannot be opened for writing");
    out << "f_hz";
    for (double z : zetas)
      out << ",zeta" << z << "_ppr_r_re,zeta" << z << "_ppr_r_im,zeta" << z << "_ppr_f1_re,zeta"
          << z << "_ppr_f1_im,zeta" << z << "_ppr_f2_re,zeta" << z << "_ppr_f2_im";
    out << "\n";
    out.precision(10);
    for (double f = o.df; f <= o.f_max + 1e-12; f += o.df) {
      out << f;
      for (double z : zetas) {
        const auto d = z > 0 ? kind : waves::Damping::kNone;
        const auto r = waves::RigidMu(c, f, d, z);
        const auto [m1, m2] = waves::FlexibleMu(c, f, d, z);
        out << ',' << r.real() << ',' << r.imag() << ',' << m1.real() << ',' << m1.imag() << ','
            << m2.real() << ',' << m2.imag();
      }
      out << "\n";
    }
  }
  const double f_rack = c.m_support > 0 ? std::sqrt(c.k_support / c.m_support) / (2 * M_PI) : 0;
  if (o.json) {
    nlohmann::json j = {{"ppr_r", {{"band_edges_hz", rigid}}},
                        {"ppr_f", {{"band_edges_hz", flexible}, {"rack_frequency_hz", f_rack}}},
                        {"pinned_frequency_hz", waves::PinnedOmega(c) / (2 * M_PI)}};
    std::cout << j.dump(2) << "\n";
    return;
  }
  auto show = [](const char* name, const std::vector<double>& e) {
    std::printf("%s bandgaps (Hz): [0.00-%.2f]", name, e.empty() ? 0.0 : e[0]);
    for (size_t i = 1; i + 1 < e.size(); i += 2) std::printf(" [%.2f-%.2f]", e[i], e[i + 1]);
    if (e.size() % 2 == 0 && !e.empty()) std::printf(" [%.2f-...]", e.back());
    std::printf("\n");
  };
  std::printf(
      "span %.2f m, EJ %.4g N m2, rho A %.4g kg/m; rack k_v %.4g N/m, m_pr %.4g kg (%.3f Hz)\n",
      c.span, c.ej, c.rho_a, c.k_support, c.m_support, f_rack);
  show("PPR_r", rigid);
  if (!flexible.empty()) show("PPR_f", flexible);
  if (!o.csv.empty())
    std::printf("mu(f) for zeta = %s (%s damping) written to %s\n", o.zetas.c_str(),
                o.damping.c_str(), o.csv.c_str());
}

}  // namespace

void AddWavesCommands(CLI::App& app, int& exit_code) {
  CLI::App* fr = app.add_subcommand(
      "frf", "FRF (Eq. 9) of a finite periodic pipe: rotation out / rotation in, dB");
  auto fo = std::make_shared<FrfCmd>();
  fr->add_option("CONFIG", fo->config, "YAML file with a model: section")->required();
  fr->add_option("--spans", fo->spans, "spans")->capture_default_str()->check(Within(1, 10000));
  fr->add_option("--elements", fo->elements, "elements per span")
      ->capture_default_str()
      ->check(Within(1, 500));
  fr->add_flag("--rack", fo->rack, "rack supports (spring + mass) instead of rigid ones");
  fr->add_option("--zeta", fo->zeta, "internal damping ratio")
      ->capture_default_str()
      ->check(Within(0, 0.999));
  fr->add_option("--fmax", fo->f_max, "highest frequency, Hz")
      ->capture_default_str()
      ->check(Positive(10000, "Hz"));
  fr->add_option("--df", fo->df, "frequency step, Hz")
      ->capture_default_str()
      ->check(Positive(10000, "Hz"));
  fr->add_option("--csv", fo->csv, "write f, FRF");
  fr->add_flag("--json", fo->json, "print JSON");
  fr->callback([fo, &exit_code] {
    FrfCommand(*fo);
    exit_code = kOk;
  });

  CLI::App* d = app.add_subcommand("dispersion",
                                   "dispersion and band gaps of the periodically supported pipe");
  auto o = std::make_shared<DispersionOptions>();
  d->add_option("CONFIG", o->config, "YAML file with a model: section")->required();
  d->add_option("--fmax", o->f_max, "highest frequency, Hz")
      ->capture_default_str()
      ->check(Positive(10000, "Hz"));
  d->add_option("--df", o->df, "frequency step, Hz")
      ->capture_default_str()
      ->check(Positive(10000, "Hz"));
  d->add_option("--zeta", o->zetas, "damping ratios (comma-separated)")->capture_default_str();
  d->add_option("--damping", o->damping, "internal (Eqs. 3, 6) or external (Eqs. 4, 7)")
      ->capture_default_str();
  d->add_option("--csv", o->csv, "write mu(f) for every zeta");
  d->add_flag("--json", o->json, "print JSON");
  d->callback([o, &exit_code] {
    Dispersion(*o);
    exit_code = kOk;
  });
}

}  // namespace vida::cli
