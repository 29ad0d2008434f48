#include "config/model_config.h"

#include "config/yaml_reader.h"
#include "engine/model/structure.h"

namespace vida::config {

model::ModelSpec ParseModel(const MapReader& m) {
  model::ModelSpec s;
  {
    const MapReader p = m.Map("pipe");
    s.pipe.outer_diameter = p.Number("outer_diameter", 0.0);
    s.pipe.inner_diameter = p.Number("inner_diameter", 0.0);
    s.pipe.area = p.Number("area", 0.0);
    s.pipe.inertia = p.Number("inertia", 0.0);
    s.pipe.youngs_modulus = p.Number("youngs_modulus");
    s.pipe.density = p.Number("density");
    s.pipe.added_mass_per_length = p.Number("added_mass_per_length", 0.0);
    s.pipe.span = p.Number("span");
    s.pipe.elements = p.Integer("elements", 8);
    if (s.pipe.elements > 500) p.Fail("elements", "at most 500 (the span's matrices are dense)");
    p.Finish();
  }
  m.EachMap("supports", [&](const MapReader& sp) {
    model::SupportSpec x;
    x.node = sp.Integer("node");
    x.stiffness = sp.Number("stiffness", 0.0);
    x.rotational_stiffness = sp.Number("rotational_stiffness", 0.0);
    x.mass = sp.Number("mass", 0.0);
    x.fix_translation = sp.Bool("fix_translation", false);
    x.fix_rotation = sp.Bool("fix_rotation", false);
    sp.Finish();
    s.supports.push_back(x);
  });
  if (m.Has("damping")) {
    const MapReader d = m.Map("damping");
    const MapReader r = d.Map("rayleigh");
    s.damping.ratio = r.Number("ratio", 0.02);
    const bool modes = r.Has("modes"), freqs = r.Has("frequencies"),
               coeffs = r.Has("alpha") || r.Has("beta");
    if (modes + freqs + coeffs > 1) r.Fail("", "give one of modes, frequencies or alpha/beta");
    if (freqs) {
      const auto f = r.Numbers("frequencies");
      if (f.size() != 2) r.Fail("frequencies", "must be two frequencies in Hz");
      for (double v : f)
        if (!(v > 0 && v <= 10000)) r.Fail("frequencies", "frequencies must be in (0, 10000] Hz");
      s.damping.kind = model::DampingSpec::Kind::kFrequencies;
      s.damping.frequency_a_hz = f[0];
      s.damping.frequency_b_hz = f[1];
    } else if (coeffs) {
      s.damping.kind = model::DampingSpec::Kind::kCoefficients;
      s.damping.alpha = r.Number("alpha", 0.0);
      s.damping.beta = r.Number("beta", 0.0);
    } else if (modes) {
      const auto md = r.Numbers("modes");
      if (md.size() != 2) r.Fail("modes", "must be two mode numbers");
      for (double v : md)
        if (v < 1 || v > 1000 || v != static_cast<int>(v))
          r.Fail("modes", "mode numbers are integers in 1..1000");
      s.damping.mode_a = static_cast<int>(md[0]);
      s.damping.mode_b = static_cast<int>(md[1]);
    }
    r.Finish();
    d.Finish();
  }
  // `bumper: {...}` (one) or `bumpers: [{...}, ...]`; the one-bumper form is the list of one.
  const bool one = m.Has("bumper"), many = m.Has("bumpers");
  if (one && many)
    m.Fail("bumpers", "give either bumper (one bumper) or bumpers (a list), not both");
  auto read_bumper = [](const MapReader& b) {
    model::BumperSpec x;
    x.node = b.Integer("node");
    x.v_min = b.Number("v_min", 1.0e-4);
    x.count_speed = b.Number("count_speed", 1.0e-3);
    if (b.Has("episode_gap")) x.episode_gap = b.Number("episode_gap");
    x.count_dt = b.Number("count_dt", model::kDefaultCountDt);
    if (b.Has("gap")) x.gap = b.Number("gap");
    if (b.Has("cor")) x.cor = b.Number("cor");
    b.Finish();
    return x;
  };
  s.bumpers.clear();
  if (many) {
    m.EachMap("bumpers", [&](const MapReader& b) { s.bumpers.push_back(read_bumper(b)); });
  } else {
    s.bumpers.push_back(read_bumper(m.Map("bumper")));
  }
  m.Finish();
  // Semantic checks (nodes exist, positive sizes, ...) with the same key paths.
  auto built = model::Structure::Build(s);
  if (!built) {
    std::string e = built.error();
    // The engine names bumpers[i]; the one-bumper form was written as `bumper`.
    const std::string first = "bumpers[0]";
    if (!many && e.compare(0, first.size(), first) == 0) e = "bumper" + e.substr(first.size());
    const auto colon = e.find(": ");
    if (colon != std::string::npos && e.find(' ') > colon)
      m.FailAt(e.substr(0, colon), e.substr(colon + 2));
    m.Fail("", e);
  }
  return s;
}

Expected<model::ModelSpec> LoadModelConfig(const std::string& path) {
  try {
    const YAML::Node root = LoadYamlFile(path);
    if (!root.IsMap() || !root["model"]) {
      return Error{path + ": model: is required (a `model:` section)"};
    }
    const MapReader top(root, "", path);
    return ParseModel(top.Map("model"));
  } catch (const ConfigError& e) {
    return Error{e.what()};
  }
}

}  // namespace vida::config
