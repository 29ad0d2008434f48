#include "proto/model_json.h"

#include "engine/dynamics/integrator_registry.h"

namespace vida::proto {

using nlohmann::json;

namespace {

// One bumper that takes the design's gap and COR is written as "bumper": {"node", "v_min",
// "count_speed"[, "episode_gap"]}; anything else as "bumpers": [...].
bool LegacyBumper(const model::ModelSpec& m) {
  return m.bumpers.size() == 1 && !m.bumpers[0].gap && !m.bumpers[0].cor;
}

// A bumper's counting parameters: count_speed always, episode_gap when the model fixes it,
// count_dt when it is not the default (a model of the default hashes as before it existed).
json BumperToJson(const model::BumperSpec& b) {
  json x = {{"node", b.node}, {"v_min", b.v_min}, {"count_speed", b.count_speed}};
  if (b.episode_gap) x["episode_gap"] = *b.episode_gap;
  if (b.count_dt != model::kDefaultCountDt) x["count_dt"] = b.count_dt;
  return x;
}

json BumpersToJson(const model::ModelSpec& m) {
  json list = json::array();
  for (const model::BumperSpec& b : m.bumpers) {
    json x = BumperToJson(b);
    if (b.gap) x["gap"] = *b.gap;
    if (b.cor) x["cor"] = *b.cor;
    list.push_back(x);
  }
  return list;
}

model::BumperSpec BumperFromJson(const json& j) {
  model::BumperSpec b;
  b.node = j.at("node");
  b.v_min = j.at("v_min");
  // A model stored by vida-engine 0.1 has no count_speed: it counted every rebound above v_min.
  b.count_speed = j.contains("count_speed") ? j.at("count_speed").get<double>() : b.v_min;
  if (j.contains("episode_gap")) b.episode_gap = j.at("episode_gap").get<double>();
  if (j.contains("count_dt")) b.count_dt = j.at("count_dt").get<double>();
  if (j.contains("gap")) b.gap = j.at("gap").get<double>();
  if (j.contains("cor")) b.cor = j.at("cor").get<double>();
  return b;
}

}  // namespace

json ModelToJson(const model::ModelSpec& m) {
  json supports = json::array();
  for (const auto& s : m.supports)
    supports.push_back({{"node", s.node},
                        {"stiffness", s.stiffness},
                        {"rotational_stiffness", s.rotational_stiffness},
                        {"mass", s.mass},
                        {"fix_translation", s.fix_translation},
                        {"fix_rotation", s.fix_rotation}});
  const auto& p = m.pipe;
  const auto& d = m.damping;
  json j = {{"pipe",
             {{"outer_diameter", p.outer_diameter},
              {"inner_diameter", p.inner_diameter},
              {"area", p.area},
              {"inertia", p.inertia},
              {"youngs_modulus", p.youngs_modulus},
              {"density", p.density},
              {"added_mass_per_length", p.added_mass_per_length},
              {"span", p.span},
              {"elements", p.elements}}},
            {"supports", supports},
            {"damping",
             {{"kind", static_cast<int>(d.kind)},
              {"ratio", d.ratio},
              {"mode_a", d.mode_a},
              {"mode_b", d.mode_b},
              {"frequency_a_hz", d.frequency_a_hz},
              {"frequency_b_hz", d.frequency_b_hz},
              {"alpha", d.alpha},
              {"beta", d.beta}}}};
  if (LegacyBumper(m)) {
    j["bumper"] = BumperToJson(m.bumpers[0]);
  } else {
    j["bumpers"] = BumpersToJson(m);
  }
  return j;
}

Expected<model::ModelSpec> ModelFromJson(const json& j) {
  try {
    model::ModelSpec m;
    const json& p = j.at("pipe");
    m.pipe.outer_diameter = p.at("outer_diameter");
    m.pipe.inner_diameter = p.at("inner_diameter");
    m.pipe.area = p.at("area");
    m.pipe.inertia = p.at("inertia");
    m.pipe.youngs_modulus = p.at("youngs_modulus");
    m.pipe.density = p.at("density");
    m.pipe.added_mass_per_length = p.at("added_mass_per_length");
    m.pipe.span = p.at("span");
    m.pipe.elements = p.at("elements");
    for (const json& s : j.at("supports")) {
      model::SupportSpec x;
      x.node = s.at("node");
      x.stiffness = s.at("stiffness");
      x.rotational_stiffness = s.at("rotational_stiffness");
      x.mass = s.at("mass");
      x.fix_translation = s.at("fix_translation");
      x.fix_rotation = s.at("fix_rotation");
      m.supports.push_back(x);
    }
    const json& d = j.at("damping");
    const int kind = d.at("kind");
    if (kind < 0 || kind > 2) return Error{"model: unknown damping kind"};
    m.damping.kind = static_cast<model::DampingSpec::Kind>(kind);
    m.damping.ratio = d.at("ratio");
    m.damping.mode_a = d.at("mode_a");
    m.damping.mode_b = d.at("mode_b");
    m.damping.frequency_a_hz = d.at("frequency_a_hz");
    m.damping.frequency_b_hz = d.at("frequency_b_hz");
    m.damping.alpha = d.at("alpha");
    m.damping.beta = d.at("beta");
    m.bumpers.clear();
    if (j.contains("bumpers")) {
      for (const json& b : j.at("bumpers")) m.bumpers.push_back(BumperFromJson(b));
    } else {
      m.bumpers.push_back(BumperFromJson(j.at("bumper")));
    }
    return m;
  } catch (const json::exception& e) {
    return Error{std::string("model: ") + e.what()};
  }
}

json IntegratorToJson(const dynamics::SimulationOptions& o) {
  return {{"integrator", dynamics::Name(o.integrator)},
          {"impact_law", o.impact_law->name()},
          {"newmark_dt", o.newmark_dt},
          {"free_decay", o.free_decay},
          {"rest_fraction", o.rest_fraction},
          {"max_free_decay", o.max_free_decay}};
}

Expected<dynamics::SimulationOptions> IntegratorFromJson(const json& j) {
  try {
    dynamics::SimulationOptions o;
    const std::string name = j.at("integrator");
    const auto kind = dynamics::IntegratorKindFromName(name);
    if (!kind) return Error{"integrator: unknown kind '" + name + "' (" + kind.error() + ")"};
    o.integrator = *kind;
    const auto law = dynamics::MakeImpactLaw(j.at("impact_law").get<std::string>());
    if (!law) return Error{"integrator: " + law.error()};
    o.impact_law = *law;
    o.newmark_dt = j.at("newmark_dt");
    o.free_decay = j.at("free_decay");
    o.rest_fraction = j.at("rest_fraction");
    o.max_free_decay = j.at("max_free_decay");
    return o;
  } catch (const json::exception& e) {
    return Error{std::string("integrator: ") + e.what()};
  }
}

}  // namespace vida::proto
