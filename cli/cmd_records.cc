// vida records inspect FILE... ; vida records generate
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>

#include "cli/commands.h"
#include "cli/common.h"
#include "config/hazard_config.h"
#include "config/hazard_io.h"
#include "config/model_config.h"
#include "config/record_io.h"
#include "engine/analysis/risk.h"
#include "engine/model/structure.h"
#include "engine/motion/selection.h"
#include "engine/motion/spectrum.h"
#include "engine/motion/synthetic.h"

namespace vida::cli {

namespace {

struct InspectOptions {
  std::vector<std::string> files;
  bool json = false;
  std::string periods = "0.2,0.5,1.0";
  std::string model;
  RecordOptions rec;
};

void Inspect(const InspectOptions& o) {
  std::vector<double> periods = ParseList(o.periods, "--periods");
  for (double t : periods)
    if (!(t >= 0)) BadInput("--periods: periods must be >= 0 s");
  if (!o.model.empty()) {
    auto spec = config::LoadModelConfig(o.model);
    if (!spec) BadInput(spec.error());
    auto s = model::Structure::Build(*spec);
    if (!s) BadInput(o.model + ": " + s.error());
    periods.insert(periods.begin(), s->t1());
  }
  const config::RecordFormat fmt = o.rec.Format();
  nlohmann::json out = nlohmann::json::array();
  if (!o.json) {
    std::printf("%-40s %9s %8s %10s %8s", "file", "dt (s)", "npts", "dur (s)", "PGA (g)");
    for (double t : periods) std::printf("  Sa(%.3g)", t);
    std::printf("\n");
  }
  for (const std::string& f : o.files) {
    auto r = config::ReadRecord(f, fmt);
    if (!r) BadInput(r.error());
    const std::vector<double> sa = motion::ResponseSpectrum(*r, periods);
    if (o.json) {
      nlohmann::json sa_g = nlohmann::json::object();
      for (size_t i = 0; i < periods.size(); ++i)
        sa_g[Num(periods[i])] = sa[i] / motion::kStandardGravity;
      out.push_back({{"file", f},
                     {"dt", r->dt},
                     {"npts", r->accel.size()},
                     {"duration_s", motion::Duration(*r)},
                     {"pga_g", motion::PgaG(*r)},
                     {"sa_g", sa_g},
                     {"description", r->description}});
    } else {
      std::string name = f.size() > 40 ? "..." + f.substr(f.size() - 37) : f;
      std::printf("%-40s %9.5g %8zu %10.3f %8.4f", name.c_str(), r->dt, r->accel.size(),
                  motion::Duration(*r), motion::PgaG(*r));
      for (double v : sa) std::printf("  %7.4f", v / motion::kStandardGravity);
      std::printf("\n");
    }
  }
  if (o.json)
    std::cout << out.dump(2) << "\n";
  else if (!periods.empty())
    std::printf("(Sa in g, 5 %% damping%s)\n",
                o.model.empty() ? "" : "; first column at T1 of the model");
}

struct GenerateOptions {
  std::string out = "records";
  int count = 3;
  unsigned long seed = 1;
  double duration = 40;
  double dt = 0.005;
  double ag = 0.551, f0 = 2.339, tc = 0.547;
  char soil = 'A';
  int topography = 1;
  std::string target_table;
  std::string prefix = "synthetic";
  bool json = false;
};

motion::TargetSpectrum Target(const GenerateOptions& o) {
  if (!o.target_table.empty()) {
    std::vector<double> t, sa;
    std::ifstream in(o.target_table);
    if (!in) BadInput(o.target_table + ": cannot be opened");
    std::string line;
    int n = 0;
    while (std::getline(in, line)) {
      ++n;
      if (line.empty() || line[0] == '#' || line[0] == '%') continue;
      const auto v = ParseList(line, o.target_table + ":" + std::to_string(n));
      if (v.empty()) continue;
      if (v.size() < 2) BadInput(o.target_table + ":" + std::to_string(n) + ": expected 'T Sa'");
      t.push_back(v[0]);
      sa.push_back(v[1]);
    }
    auto ts = motion::TargetSpectrum::FromTable(t, sa);
    if (!ts) BadInput(o.target_table + ": " + ts.error());
    return *ts;
  }
  auto ts = motion::TargetSpectrum::Ntc({o.ag, o.f0, o.tc, o.soil, o.topography, 0.05});
  if (!ts) BadInput(ts.error());
  return *ts;
}

struct SpectrumOptions {
  std::vector<std::string> files;
  GenerateOptions target;  // the target-spectrum options of `generate`
  std::string site, hazard;
  double tr = 2475;
  std::string periods;  // default: 50 log-spaced periods 0.02-4 s
  std::string csv;
  bool json = false;
  RecordOptions rec;
};

// The target options with ag, F0, Tc* taken from the hazard grid when a site is given.
GenerateOptions Resolve(const SpectrumOptions& o) {
  GenerateOptions t = o.target;
  if (!o.site.empty()) {
    const std::vector<double> ll = ParseList(o.site, "--site");
    if (ll.size() != 2) BadInput("--site: expected LAT,LON in degrees");
    if (o.hazard.empty()) BadInput("--site needs --hazard FILE (the NTC grid, Allegato B)");
    auto grid = config::ReadHazardGrid(o.hazard);
    if (!grid) BadInput(grid.error());
    auto v = motion::HazardAt(*grid, ll[0], ll[1], o.tr);
    if (!v) BadInput("--site/--tr: " + v.error());
    t.ag = v->ag_g;
    t.f0 = v->f0;
    t.tc = v->tc_star;
  }
  return t;
}

void AddTargetOptions(CLI::App* app, SpectrumOptions& so) {
  app->add_option("--ag", so.target.ag, "NTC target: ag on rock, g")->capture_default_str();
  app->add_option("--f0", so.target.f0, "NTC target: F0")->capture_default_str();
  app->add_option("--tc", so.target.tc, "NTC target: Tc*, s")->capture_default_str();
  app->add_option("--soil", so.target.soil, "NTC target: soil category A-E")->capture_default_str();
  app->add_option("--topography", so.target.topography, "NTC target: topography 1-4")
      ->capture_default_str();
  app->add_option("--target-table", so.target.target_table, "target spectrum file: lines 'T Sa_g'");
  app->add_option("--site", so.site, "LAT,LON: take ag, F0, Tc* from the hazard grid");
  app->add_option("--tr", so.tr, "return period, years (with --site)")->capture_default_str();
  app->add_option("--hazard", so.hazard, "the NTC hazard grid file (Allegato B)");
  so.rec.Add(app);
}

struct SelectOptions {
  SpectrumOptions base;
  int count = 7;
  double t_min = 0.1, t_max = 2.0;
  int nperiods = 30;
  std::string write;
  std::optional<double> plus_sigma;  // mean + sd target = this x target
  double sigma_weight = 1.0;
  bool scale = false;
  double scale_min = 0.5, scale_max = 2.0;
  double exhaustive_limit = 2e6;
  int restarts = 32;
};

void Select(const SelectOptions& o) {
  const GenerateOptions t = Resolve(o.base);
  const motion::TargetSpectrum target = Target(t);
  if (!(o.t_min > 0 && o.t_max > o.t_min) || o.nperiods < 2)
    BadInput("--tmin, --tmax, --nperiods: need 0 < tmin < tmax, 2+ periods");
  std::vector<double> periods, tgt;
  for (int i = 0; i < o.nperiods; ++i) {
    periods.push_back(o.t_min *
                      std::pow(o.t_max / o.t_min, static_cast<double>(i) / (o.nperiods - 1)));
    tgt.push_back(target.SaG(periods.back()));
  }
  std::vector<std::vector<double>> sa;
  for (const std::string& f : o.base.files) {
    auto r = config::ReadRecord(f, o.base.rec.Format());
    if (!r) BadInput(r.error());
    std::vector<double> v = motion::ResponseSpectrum(*r, periods);
    for (double& x : v) x /= motion::kStandardGravity;
    sa.push_back(std::move(v));
  }
  motion::SelectionOptions so;
  so.count = o.count;
  so.exhaustive_limit = o.exhaustive_limit;
  so.restarts = o.restarts;
  if (o.plus_sigma) {
    if (!(*o.plus_sigma > 0)) BadInput("--plus-sigma: must be > 0 (a factor on the target)");
    for (double v : tgt) so.plus_sigma_target.push_back(*o.plus_sigma * v);
    so.sigma_weight = o.sigma_weight;
    if (!(o.sigma_weight >= 0)) BadInput("--sigma-weight: must be >= 0");
  }
  so.scale = o.scale;
  so.scale_min = o.scale_min;
  so.scale_max = o.scale_max;
  if (o.scale && !(o.scale_min > 0 && o.scale_max >= o.scale_min))
    BadInput("--scale-min, --scale-max: need 0 < min <= max");
  auto sel = motion::SelectRecords(sa, tgt, so);
  if (!sel) BadInput(sel.error());
  const double rms = std::sqrt(sel->mean_misfit / periods.size());
  if (o.base.json) {
    nlohmann::json chosen = nlohmann::json::array();
    for (size_t j = 0; j < sel->chosen.size(); ++j)
      chosen.push_back(
          {{"file", o.base.files[static_cast<size_t>(sel->chosen[j])]}, {"scale", sel->scale[j]}});
    nlohmann::json files = nlohmann::json::array();
    for (int i : sel->chosen) files.push_back(o.base.files[static_cast<size_t>(i)]);
    std::cout << nlohmann::json({{"chosen", files},
                                 {"records", chosen},
                                 {"misfit_g2", sel->misfit},
                                 {"mean_misfit_g2", sel->mean_misfit},
                                 {"sigma_misfit_g2", sel->sigma_misfit},
                                 {"rms_g", rms},
                                 {"exhaustive", sel->exhaustive},
                                 {"subsets", sel->subsets},
                                 {"evaluated", sel->evaluated},
                                 {"lower_bound_g2", sel->lower_bound},
                                 {"optimality_gap", sel->optimality_gap},
                                 {"starts_at_best", sel->starts_at_best}})
                     .dump(2)
              << "\n";
  } else {
    std::printf(
        "chose %d of %zu records (%s, %ld of %.0f subsets evaluated); misfit %.4g g^2 over %d "
        "periods "
        "%.3g-%.3g s (mean rms %.4f g)\n",
        o.count, o.base.files.size(),
        sel->exhaustive ? "exhaustive: the optimum"
                        : "swap search from greedy and random starts: best found",
        sel->evaluated, sel->subsets, sel->misfit, o.nperiods, o.t_min, o.t_max, rms);
    if (o.plus_sigma)
      std::printf(
          "  mean term %.4g g^2, mean + sd term %.4g g^2 (weight %g, target %g x spectrum)\n",
          sel->mean_misfit, sel->sigma_misfit, o.sigma_weight, *o.plus_sigma);
    if (!sel->exhaustive)
      std::printf(
          "  optimality: every subset has misfit >= %.4g g^2 (convex relaxation%s), so this one is "
          "at most "
          "%.1f %% above the optimum; %d of %d starts reached it\n",
          sel->lower_bound, o.plus_sigma ? " of the mean term" : "",
          sel->lower_bound > 0 ? 100 * (sel->misfit / sel->lower_bound - 1) : INFINITY,
          sel->starts_at_best, o.restarts);
    for (size_t j = 0; j < sel->chosen.size(); ++j) {
      const std::string& f = o.base.files[static_cast<size_t>(sel->chosen[j])];
      if (o.scale)
        std::printf("  %-60s x %.4f\n", f.c_str(), sel->scale[j]);
      else
        std::printf("  %s\n", f.c_str());
    }
  }
  if (!o.write.empty()) {
    std::ofstream out(o.write);
    if (!out) BadInput(o.write + ": cannot be opened for writing");
    out << "# written by vida records select: paste under a campaign's `records:`\nfiles:\n";
    for (size_t j = 0; j < sel->chosen.size(); ++j) {
      const std::string path =
          std::filesystem::absolute(o.base.files[static_cast<size_t>(sel->chosen[j])]).string();
      if (o.scale)
        out << "  - {path: " << path << ", scale: " << Num(sel->scale[j], 10) << "}\n";
      else
        out << "  - " << path << "\n";
    }
  }
}

struct HazardOptions {
  std::string curve, site, grid, points, csv;
  std::optional<double> period;
  double damping = 0.05;
  std::string soil = "A";
  int topography = 1;
  bool json = false;
};

// `vida records hazard`: the site's annual rates of exceeding Sa(T), from a PSHA curve file or
// the NTC hazard at a site (the same reading as a campaign's `hazard:`, config/hazard_config.h).
void Hazard(const HazardOptions& o) {
  if (!o.period) BadInput("--period: the spectral period T of Sa(T), s (the campaign's T1)");
  config::HazardSpec h;
  h.key = "--curve/--site";
  h.soil = o.soil.size() == 1 ? o.soil[0] : '?';
  h.topography = o.topography;
  if (!o.curve.empty() == !o.site.empty())
    BadInput("give one of --curve FILE (sa_g,annual_rate) or --site LAT,LON with --hazard GRID");
  if (!o.curve.empty()) {
    h.kind = config::HazardSpec::Kind::kCurve;
    h.curve = o.curve;
    h.period_s = *o.period;
    h.damping = o.damping;
  } else {
    const std::vector<double> ll = ParseList(o.site, "--site");
    if (ll.size() != 2) BadInput("--site: expected LAT,LON in degrees");
    if (o.grid.empty()) BadInput("--site needs --hazard FILE (the NTC grid, Allegato B)");
    h.kind = config::HazardSpec::Kind::kNtcGrid;
    h.lat = ll[0];
    h.lon = ll[1];
    h.grid = o.grid;
  }
  auto curve = config::SiteHazard(h, *o.period, o.damping);
  if (!curve) BadInput(curve.error());
  const auto& sa = curve->sa();
  const auto& rate = curve->rate();
  if (o.json) {
    nlohmann::json j = {
        {"period_s", *o.period}, {"damping", o.damping}, {"points", nlohmann::json::array()}};
    for (size_t i = 0; i < sa.size(); ++i)
      j["points"].push_back(
          {{"sa_g", sa[i]}, {"annual_rate", rate[i]}, {"return_period_years", 1 / rate[i]}});
    std::printf("%s\n", j.dump(2).c_str());
  } else {
    std::printf(
        "hazard at Sa(%.4g s), %.3g damping: %zu points, log-log between them and the end "
        "segments' power laws beyond\n",
        *o.period, o.damping, sa.size());
    std::printf("%12s %14s %14s %14s\n", "Sa, g", "annual rate", "return period", "P in 50 years");
    for (size_t i = 0; i < sa.size(); ++i)
      std::printf("%12.5g %14.5g %12.5g y %14.4g\n", sa[i], rate[i], 1 / rate[i],
                  analysis::ProbabilityInYears(rate[i], 50));
  }
  if (!o.csv.empty()) {
    std::ofstream out(o.csv);
    if (!out) BadInput(o.csv + ": cannot be opened for writing");
    out << "sa_g,annual_rate\n";
    for (size_t i = 0; i < sa.size(); ++i) out << Num(sa[i], 12) << "," << Num(rate[i], 12) << "\n";
  }
}

void Spectrum(const SpectrumOptions& o) {
  const GenerateOptions t = Resolve(o);
  const motion::TargetSpectrum target = Target(t);
  std::vector<double> periods;
  if (o.periods.empty()) {
    for (int i = 0; i < 50; ++i) periods.push_back(0.02 * std::pow(200.0, i / 49.0));
  } else {
    periods = ParseList(o.periods, "--periods");
  }
  for (double p : periods)
    if (!(p > 0)) BadInput("--periods: periods must be > 0 s");
  std::vector<std::vector<double>> sa;  // per record, g
  std::vector<std::string> names;
  for (const std::string& f : o.files) {
    auto r = config::ReadRecord(f, o.rec.Format());
    if (!r) BadInput(r.error());
    std::vector<double> s = motion::ResponseSpectrum(*r, periods);
    for (double& v : s) v /= motion::kStandardGravity;
    sa.push_back(std::move(s));
    names.push_back(r->name);
  }
  std::vector<double> mean(periods.size(), 0), sd(periods.size(), 0), tgt;
  for (double p : periods) tgt.push_back(target.SaG(p));
  if (!sa.empty()) {
    for (size_t k = 0; k < periods.size(); ++k) {
      for (const auto& s : sa) mean[k] += s[k] / sa.size();
      for (const auto& s : sa) sd[k] += (s[k] - mean[k]) * (s[k] - mean[k]);
      sd[k] = sa.size() > 1 ? std::sqrt(sd[k] / (sa.size() - 1)) : 0.0;
    }
  }
  if (!o.csv.empty()) {
    std::ofstream out(o.csv);
    if (!out) BadInput(o.csv + ": cannot be opened for writing");
    out << "period_s,target_g";
    for (const auto& n : names) out << ",sa_g:" << n;
    if (!sa.empty()) out << ",mean_g,mean_minus_sd_g,mean_plus_sd_g";
    out << "\n";
    out.precision(8);
    for (size_t k = 0; k < periods.size(); ++k) {
      out << periods[k] << ',' << tgt[k];
      for (const auto& s : sa) out << ',' << s[k];
      if (!sa.empty()) out << ',' << mean[k] << ',' << mean[k] - sd[k] << ',' << mean[k] + sd[k];
      out << "\n";
    }
  }
  if (o.json) {
    nlohmann::json j = {
        {"target", {{"label", target.label()}, {"ag_g", t.ag}, {"f0", t.f0}, {"tc_star_s", t.tc}}},
        {"periods_s", periods},
        {"target_g", tgt}};
    if (!sa.empty()) {
      j["records"] = names;
      j["mean_g"] = mean;
      j["sd_g"] = sd;
    }
    std::cout << j.dump(2) << "\n";
    return;
  }
  std::printf("target: %s, ag %.4f g, F0 %.4f, Tc* %.4f s, soil %c, T%d\n", target.label().c_str(),
              t.ag, t.f0, t.tc, t.soil, t.topography);
  std::printf("%10s %10s%s\n", "T (s)", "target (g)", sa.empty() ? "" : "   mean (g)     sd (g)");
  for (size_t k = 0; k < periods.size(); ++k) {
    std::printf("%10.4f %10.4f", periods[k], tgt[k]);
    if (!sa.empty()) std::printf(" %10.4f %10.4f", mean[k], sd[k]);
    std::printf("\n");
  }
}

void Generate(const GenerateOptions& o) {
  if (o.count < 1) BadInput("--count: must be >= 1");
  if (!(o.duration > 0) || !(o.dt > 0)) BadInput("--duration and --dt must be > 0");
  const motion::TargetSpectrum target = Target(o);
  std::error_code ec;
  std::filesystem::create_directories(o.out, ec);
  if (ec) BadInput(o.out + ": cannot create: " + ec.message());
  nlohmann::json out = nlohmann::json::array();
  for (int i = 0; i < o.count; ++i) {
    motion::SyntheticOptions so;
    so.duration = o.duration;
    so.dt = o.dt;
    so.seed = o.seed + static_cast<unsigned long>(i);
    const motion::SyntheticResult r = motion::GenerateSynthetic(target, so);
    char name[256];
    std::snprintf(name, sizeof name, "%s-%03d.AT2", o.prefix.c_str(), i + 1);
    const std::string path = (std::filesystem::path(o.out) / name).string();
    if (auto w = config::WriteAt2(path, r.record); !w) BadInput(w.error());
    out.push_back({{"file", path},
                   {"seed", so.seed},
                   {"pga_g", motion::PgaG(r.record)},
                   {"mean_misfit", r.mean_misfit},
                   {"max_misfit", r.max_misfit}});
    if (!o.json)
      std::printf("%s  seed %lu  PGA %.3f g  spectral misfit mean %.1f %%, max %.1f %%\n",
                  path.c_str(), static_cast<unsigned long>(so.seed), motion::PgaG(r.record),
                  100 * r.mean_misfit, 100 * r.max_misfit);
  }
  if (o.json) std::cout << out.dump(2) << "\n";
}

}  // namespace

void AddRecordsCommands(CLI::App& app, int& exit_code) {
  CLI::App* records = app.add_subcommand("records", "read, inspect and generate ground motions");
  records->require_subcommand(1);

  CLI::App* inspect =
      records->add_subcommand("inspect", "dt, npts, duration, PGA and Sa of records");
  auto io = std::make_shared<InspectOptions>();
  inspect->add_option("FILE", io->files, "record files")->required();
  inspect->add_flag("--json", io->json, "print JSON");
  inspect->add_option("--periods", io->periods, "periods for Sa, s (comma-separated)")
      ->capture_default_str();
  inspect->add_option("--model", io->model, "also report Sa at T1 of this model");
  io->rec.Add(inspect);
  inspect->callback([io, &exit_code] {
    Inspect(*io);
    exit_code = kOk;
  });

  CLI::App* spec = records->add_subcommand("spectrum",
                                           "target spectrum (NTC from ag/F0/Tc*, a site of the "
                                           "hazard grid, or a table) and record spectra");
  auto so = std::make_shared<SpectrumOptions>();
  spec->add_option("FILE", so->files, "records (optional): their spectra, mean and mean +- sd");
  AddTargetOptions(spec, *so);
  spec->add_option("--periods", so->periods, "periods, s (comma-separated)");
  spec->add_option("--csv", so->csv, "write the spectra for plotting");
  spec->add_flag("--json", so->json, "print JSON");

  CLI::App* haz = records->add_subcommand(
      "hazard",
      "the site's hazard curve: annual rate of exceeding Sa(T), from a PSHA file or the "
      "NTC grid at a site");
  auto ho = std::make_shared<HazardOptions>();
  haz->add_option("--curve", ho->curve, "a PSHA hazard curve: lines sa_g,annual_rate");
  haz->add_option("--site", ho->site, "LAT,LON: the NTC hazard at this site (with --hazard)");
  haz->add_option("--hazard", ho->grid, "the NTC hazard grid file (Allegato B)");
  haz->add_option("--period", ho->period, "the period T of Sa(T), s (the campaign's T1)");
  haz->add_option("--damping", ho->damping, "damping ratio of Sa")->capture_default_str();
  haz->add_option("--soil", ho->soil, "NTC soil category A-E")->capture_default_str();
  haz->add_option("--topography", ho->topography, "NTC topography 1-4")->capture_default_str();
  haz->add_option("--csv", ho->csv, "write the curve as sa_g,annual_rate");
  haz->add_flag("--json", ho->json, "print JSON");
  haz->callback([ho, &exit_code] {
    Hazard(*ho);
    exit_code = kOk;
  });

  CLI::App* sel = records->add_subcommand(
      "select", "choose the records whose mean spectrum best matches a target (Eq. 19)");
  auto se = std::make_shared<SelectOptions>();
  sel->add_option("FILE", se->base.files, "candidate records")->required();
  sel->add_option("--count", se->count, "records to choose (n_s)")->capture_default_str();
  sel->add_option("--tmin", se->t_min, "shortest period matched, s")->capture_default_str();
  sel->add_option("--tmax", se->t_max, "longest period matched, s")->capture_default_str();
  sel->add_option("--nperiods", se->nperiods, "log-spaced periods matched")->capture_default_str();
  sel->add_option("--write", se->write, "write the chosen files as a campaign `records:` list");
  sel->add_option("--plus-sigma", se->plus_sigma, "also match mean + sd to FACTOR x the target");
  sel->add_option("--sigma-weight", se->sigma_weight, "weight of the mean + sd term")
      ->capture_default_str();
  sel->add_flag("--scale", se->scale, "scale each record to fit the target, within bounds");
  sel->add_option("--scale-min", se->scale_min, "smallest scale factor")->capture_default_str();
  sel->add_option("--scale-max", se->scale_max, "largest scale factor")->capture_default_str();
  sel->add_option("--exhaustive-limit", se->exhaustive_limit,
                  "most subsets enumerated before searching")
      ->capture_default_str();
  sel->add_option("--restarts", se->restarts, "search starts (greedy + random)")
      ->capture_default_str();
  sel->add_flag("--json", se->base.json, "print JSON");
  AddTargetOptions(sel, se->base);
  sel->callback([se, &exit_code] {
    Select(*se);
    exit_code = kOk;
  });
  spec->callback([so, &exit_code] {
    Spectrum(*so);
    exit_code = kOk;
  });

  CLI::App* gen = records->add_subcommand(
      "generate", "synthetic spectrum-compatible accelerograms (PEER .AT2 files)");
  auto go = std::make_shared<GenerateOptions>();
  gen->add_option("--out", go->out, "output folder")->capture_default_str();
  gen->add_option("--count", go->count, "number of records")->capture_default_str();
  gen->add_option("--seed", go->seed, "seed of the first record (then seed+1, ...)")
      ->capture_default_str();
  gen->add_option("--duration", go->duration, "s")->capture_default_str();
  gen->add_option("--dt", go->dt, "s")->capture_default_str();
  gen->add_option("--ag", go->ag, "NTC target: ag on rock, g")->capture_default_str();
  gen->add_option("--f0", go->f0, "NTC target: F0")->capture_default_str();
  gen->add_option("--tc", go->tc, "NTC target: Tc*, s")->capture_default_str();
  gen->add_option("--soil", go->soil, "NTC target: soil category A-E")->capture_default_str();
  gen->add_option("--topography", go->topography, "NTC target: topography 1-4")
      ->capture_default_str();
  gen->add_option("--target-table", go->target_table, "target spectrum file: lines 'T Sa_g'");
  gen->add_option("--prefix", go->prefix, "file name prefix")->capture_default_str();
  gen->add_flag("--json", go->json, "print JSON");
  gen->callback([go, &exit_code] {
    Generate(*go);
    exit_code = kOk;
  });
}

}  // namespace vida::cli
