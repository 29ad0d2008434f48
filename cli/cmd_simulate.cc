// vida simulate: one span, one record, one design point.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>

#include "cli/api.h"
#include "cli/commands.h"
#include "cli/common.h"
#include "config/model_config.h"
#include "config/record_io.h"
#include "config/unit_sanity.h"
#include "engine/dynamics/integrator_registry.h"
#include "engine/dynamics/simulate.h"
#include "engine/model/structure.h"

namespace vida::cli {

namespace {

motion::Record HarmonicRecord(const std::string& spec, std::optional<double> sample_dt) {
  const std::vector<double> v = ParseList(spec, "--harmonic");
  if (v.size() != 3) BadInput("--harmonic: expected AMP_MS2,FREQ_HZ,DURATION_S");
  const double amp = v[0], f = v[1], dur = v[2];
  if (!(std::abs(amp) <= 1000)) BadInput("--harmonic: the amplitude must be at most 1000 m/s^2");
  if (!(f > 0 && f <= 1000) || !(dur > 0 && dur <= 3600))
    BadInput("--harmonic: the frequency must be in (0, 1000] Hz and the duration in (0, 3600] s");
  const double dt = sample_dt.value_or(std::min(1e-3, 1.0 / (200.0 * f)));
  if (!(dt > 0)) BadInput("--sample-dt: must be > 0");
  return motion::Harmonic(amp, f, dur, dt);
}

// The range of each numeric option: checked by CLI11 on the command line, and again by
// Simulate() for callers that did not parse one (the Python module).
CLI::Validator Range(const std::string& flag) {
  if (flag == "--gap") return Positive(10, "m");
  if (flag == "--cor") return Within(0, 1);
  if (flag == "--sa") return Positive(20, "g");
  if (flag == "--scale") return Positive(1e6);
  if (flag == "--period") return Positive(10, "s");
  if (flag == "--dt") return Within(1e-7, 0.1, "s");
  if (flag == "--count-speed") return Within(1e-9, 100, "m/s");
  if (flag == "--episode-gap") return Within(1e-9, 3600, "s");
  if (flag == "--count-dt") return Within(model::kMinCountDt, model::kMaxCountDt, "s");
  return Positive(1, "s");  // --sample-dt
}

void CheckRange(const std::string& flag, std::optional<double> v) {
  if (!v) return;
  std::string text = Num(*v, 17);
  if (const std::string e = Range(flag)(text); !e.empty()) BadInput(flag + ": " + e);
}

}  // namespace

SimulateOutcome Simulate(const SimulateOptions& o) {
  for (const auto& [flag, v] : {std::pair<std::string, std::optional<double>>{"--gap", o.gap},
                                {"--cor", o.cor},
                                {"--sa", o.sa},
                                {"--scale", o.scale},
                                {"--period", o.period},
                                {"--dt", o.dt},
                                {"--count-speed", o.count_speed},
                                {"--episode-gap", o.episode_gap},
                                {"--count-dt", o.count_dt},
                                {"--sample-dt", o.sample_dt}})
    CheckRange(flag, v);
  auto spec = config::LoadModelConfig(o.model);
  if (!spec) BadInput(spec.error());
  // The counting options apply to every bumper of the model.
  for (model::BumperSpec& b : spec->bumpers) {
    if (o.count_speed) b.count_speed = *o.count_speed;
    if (o.episode_gap) b.episode_gap = *o.episode_gap;
    if (o.count_dt) b.count_dt = *o.count_dt;
  }
  auto structure = model::Structure::Build(*spec);
  if (!structure) {
    std::string e = structure.error();
    if (o.count_speed && e.find(".count_speed:") != std::string::npos)
      BadInput("--count-speed: " + e.substr(e.find(".count_speed:") + 14));
    if (o.count_dt && e.find(".count_dt:") != std::string::npos)
      BadInput("--count-dt: " + e.substr(e.find(".count_dt:") + 11));
    BadInput(o.model + ": " + e);
  }
  if (o.record.empty() + o.harmonic.empty() + !o.samples != 2)
    BadInput("give exactly one of --record and --harmonic");
  motion::Record record;
  if (o.samples) {
    record = *o.samples;
  } else if (!o.harmonic.empty()) {
    record = HarmonicRecord(o.harmonic, o.sample_dt);
  } else {
    auto r = config::ReadRecord(o.record, o.rec.Format());
    if (!r) BadInput(r.error());
    record = std::move(r).value();
    if (auto w = config::PgaWarning(motion::PgaG(record), o.rec.Format().units))
      std::fprintf(stderr, "vida simulate: warning: %s: %s\n", o.record.c_str(), w->c_str());
  }
  // Unit sanity (config/unit_sanity.h): warnings, the run goes on.
  if (auto w = config::GapWarning(o.gap))
    std::fprintf(stderr, "vida simulate: warning: --gap: %s\n", w->c_str());
  if (o.sa)
    if (auto w = config::SaWarning(*o.sa, motion::Measure::kSaT1))
      std::fprintf(stderr, "vida simulate: warning: --sa: %s\n", w->c_str());
  dynamics::SimulationOptions so;
  so.gap = o.gap;
  so.cor = o.cor;
  const auto kind = dynamics::IntegratorKindFromName(o.integrator);
  if (!kind) BadInput("--integrator: " + kind.error());
  so.integrator = *kind;
  const auto law = dynamics::MakeImpactLaw(o.impact_law);
  if (!law) BadInput("--impact-law: " + law.error());
  so.impact_law = *law;
  if (o.dt) so.newmark_dt = *o.dt;
  so.free_decay = !o.no_decay;
  if (auto v = dynamics::Validate(so); !v) BadInput("--" + v.error());
  dynamics::Intensity in;
  if (o.sa && o.scale) BadInput("give one of --sa and --scale");
  if (o.sa)
    in.sa_g = *o.sa;
  else
    in.scale = o.scale.value_or(1.0);
  in.period = o.period;

  std::ofstream hist;
  dynamics::HistorySink sink;
  if (!o.history.empty()) {
    hist.open(o.history);
    if (!hist) BadInput(o.history + ": cannot be opened for writing");
    hist << "t_s,disp_m,vel_ms,e_in_j,e_dam_j,e_imp_j,e_kin_j,e_strain_j,contact\n";
    hist.precision(10);
    sink = [&hist](const dynamics::HistorySample& s) {
      hist << s.t << ',' << s.disp << ',' << s.vel << ',' << s.e_in << ',' << s.e_dam << ','
           << s.e_imp << ',' << s.e_kin << ',' << s.e_strain << ',' << (s.in_contact ? 1 : 0)
           << '\n';
    };
  }
  auto rep = dynamics::Simulate(*structure, record, in, so, sink);
  if (!rep) BadInput(rep.error());
  const dynamics::SimulationResult& r = rep->result;
  nlohmann::json j = {
      {"ok", r.ok},
      {"integrator", dynamics::Name(so.integrator)},
      {"record", o.samples            ? o.samples_label
                 : o.harmonic.empty() ? o.record
                                      : "harmonic:" + o.harmonic},
      {"gap", so.gap},
      {"cor", so.cor},
      {"e_kin_end", r.e_kin},
      {"e_strain_end", r.e_strain},
      {"t1", rep->t1},
      {"period", rep->period},
      {"sa_record", rep->sa_record_g},
      {"sa_target", rep->sa_target_g},
      {"scale_factor", rep->scale_factor},
      {"duration", r.duration},
      {"decay_time", r.decay_time},
      {"steps", r.steps},
      {"cpu_seconds", r.cpu_seconds},
  };
  // Every output of a run (engine/dynamics/result_schema.h), under the names of the wire.
  dynamics::ForEachOutput([&](const auto& f) { j[f.name] = r.*f.member; });
  // Per bumper, in the model's order (their sums and maximum are the totals above).
  nlohmann::json bumpers = nlohmann::json::array();
  for (size_t i = 0; i < r.bumpers.size(); ++i) {
    const dynamics::BumperTally& b = r.bumpers[i];
    bumpers.push_back({{"node", b.node},
                       {"count_speed", spec->bumpers[i].count_speed},
                       {"count_dt", spec->bumpers[i].count_dt},
                       {"n_imp", b.n_imp},
                       {"n_imp_all", b.n_imp_all},
                       {"n_episodes", b.n_episodes},
                       {"n_contacts", b.n_contacts},
                       {"n_contact_steps", b.n_contact_steps},
                       {"contact_time", b.contact_time},
                       {"e_imp", b.e_imp},
                       {"max_abs_disp", b.max_abs_disp}});
  }
  j["bumpers"] = bumpers;
  if (so.integrator == dynamics::IntegratorKind::kNewmark) j["dt"] = so.newmark_dt;
  if (!r.ok) j["message"] = r.message;
  if (hist.is_open()) {
    hist.flush();
    if (!hist) BadInput(o.history + ": write failed");
  }
  return {std::move(j), r.ok};
}

void AddSimulateCommand(CLI::App& app, int& exit_code) {
  CLI::App* sim =
      app.add_subcommand("simulate", "simulate one span with its bumpers under one record");
  auto o = std::make_shared<SimulateOptions>();
  sim->add_option("--model", o->model, "YAML file with a model: section")->required();
  sim->add_option("--record", o->record, "ground-motion record file");
  sim->add_option("--harmonic", o->harmonic,
                  "AMP_MS2,FREQ_HZ,DURATION_S: harmonic ground acceleration");
  sim->add_option("--gap", o->gap, "clearance to each bumper, m")
      ->required()
      ->check(Range("--gap"));
  sim->add_option("--cor", o->cor, "coefficient of restitution, [0, 1]")
      ->required()
      ->check(Range("--cor"));
  sim->add_option("--sa", o->sa, "target Sa(T1), g (5 % damping)")->check(Range("--sa"));
  sim->add_option("--scale", o->scale, "plain scale factor on the record")->check(Range("--scale"));
  sim->add_option("--period", o->period, "period of the intensity measure, s (default T1)")
      ->check(Range("--period"));
  sim->add_option("--integrator", o->integrator, dynamics::IntegratorList())->capture_default_str();
  sim->add_option("--impact-law", o->impact_law, "one of " + dynamics::ImpactLawList())
      ->capture_default_str();
  sim->add_option("--dt", o->dt, "Newmark step, s (default 1e-5)")->check(Range("--dt"));
  sim->add_option("--count-speed", o->count_speed,
                  "n_imp counts the rebounds approaching at least this fast, m/s (every bumper; "
                  "default the model's, 1e-3)")
      ->check(Range("--count-speed"));
  sim->add_option("--episode-gap", o->episode_gap,
                  "a new impact episode after this long off the bumper, s (default T1/4)")
      ->check(Range("--episode-gap"));
  sim->add_option("--count-dt", o->count_dt,
                  "n_contact_steps counts the steps of this length in which a node touches its "
                  "bumper, s (every bumper; default the model's, 1e-5)")
      ->check(Range("--count-dt"));
  sim->add_option("--sample-dt", o->sample_dt, "sampling of --harmonic, s")
      ->check(Range("--sample-dt"));
  sim->add_flag("--no-decay", o->no_decay, "stop at the end of the record (no free decay)");
  sim->add_option("--history", o->history, "write a CSV time history of the (first) bumper node");
  o->rec.Add(sim);
  sim->callback([o, &exit_code] {
    const SimulateOutcome out = Simulate(*o);
    std::cout << out.json.dump(2) << "\n";
    exit_code = out.ok ? kOk : kRunFailed;
    if (!out.ok) std::cerr << "vida: simulation failed: " << out.json.value("message", "") << "\n";
  });
}

}  // namespace vida::cli
