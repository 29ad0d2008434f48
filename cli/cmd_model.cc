// vida model info CONFIG [--json]
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <numbers>

#include "cli/api.h"
#include "cli/commands.h"
#include "cli/common.h"
#include "config/model_config.h"
#include "engine/model/structure.h"

namespace vida::cli {

namespace {

// `vida model info --json`: periods, damping and effective masses of the modes.
nlohmann::json InfoJson(const model::Structure& s) {
  const model::Modes& m = s.modes();
  const double total = s.influence().dot(s.mass() * s.influence());
  nlohmann::json j;
  j["t1_s"] = s.t1();
  j["total_mass_kg"] = total;
  j["rayleigh"] = {{"alpha", s.rayleigh().alpha}, {"beta", s.rayleigh().beta}};
  j["dofs"] = s.dofs();
  j["modes"] = nlohmann::json::array();
  for (Index i = 0; i < m.omega.size(); ++i) {
    j["modes"].push_back({{"mode", i + 1},
                          {"frequency_hz", m.omega(i) / (2 * std::numbers::pi)},
                          {"period_s", 2 * std::numbers::pi / m.omega(i)},
                          {"damping_ratio", m.zeta(i)},
                          {"participation", m.participation(i)},
                          {"effective_mass_kg", m.effective_mass(i)}});
  }
  return j;
}

void ModelInfo(const std::string& path, bool json) {
  auto spec = config::LoadModelConfig(path);
  if (!spec) BadInput(spec.error());
  auto s = model::Structure::Build(*spec);
  if (!s) BadInput(path + ": model: " + s.error());
  const model::Modes& m = s->modes();
  const double total = s->influence().dot(s->mass() * s->influence());
  if (json) {
    std::cout << InfoJson(*s).dump(2) << "\n";
    return;
  }
  std::printf("model %s: %ld DOFs, %d nodes, span %.3f m, mass %.1f kg (translating)\n",
              path.c_str(), static_cast<long>(s->dofs()), s->nodes(), spec->pipe.span, total);
  std::string nodes;
  for (const model::BumperSpec& b : spec->bumpers)
    nodes += (nodes.empty() ? "" : ", ") + std::to_string(b.node);
  std::printf("T1 = %.5f s   Rayleigh alpha = %.6g 1/s, beta = %.6g s   %s %s\n\n", s->t1(),
              s->rayleigh().alpha, s->rayleigh().beta,
              spec->bumpers.size() == 1 ? "bumper at node" : "bumpers at nodes", nodes.c_str());
  std::printf("%4s %12s %10s %9s %12s %14s %8s\n", "mode", "freq (Hz)", "T (s)", "zeta", "Gamma",
              "M_eff (kg)", "M_eff %");
  for (Index i = 0; i < m.omega.size(); ++i) {
    const double f = m.omega(i) / (2 * std::numbers::pi);
    std::printf("%4ld %12.4f %10.5f %9.4f %12.4g %14.2f %8.3f\n", static_cast<long>(i + 1), f,
                1 / f, m.zeta(i), m.participation(i), m.effective_mass(i),
                100 * m.effective_mass(i) / total);
  }
}

}  // namespace

nlohmann::json ModelInfoJson(const std::string& path) {
  auto spec = config::LoadModelConfig(path);
  if (!spec) BadInput(spec.error());
  auto s = model::Structure::Build(*spec);
  if (!s) BadInput(path + ": model: " + s.error());
  return InfoJson(*s);
}

void AddModelCommands(CLI::App& app, int& exit_code) {
  CLI::App* model = app.add_subcommand("model", "inspect a structural model");
  model->require_subcommand(1);
  CLI::App* info = model->add_subcommand("info", "frequencies, periods, damping, effective masses");
  struct Options {
    std::string path;
    bool json = false;
  };
  auto o = std::make_shared<Options>();  // kept alive by the callback
  info->add_option("CONFIG", o->path, "YAML file with a model: section")->required();
  info->add_flag("--json", o->json, "print JSON");
  info->callback([o, &exit_code] {
    ModelInfo(o->path, o->json);
    exit_code = kOk;
  });
}

}  // namespace vida::cli
