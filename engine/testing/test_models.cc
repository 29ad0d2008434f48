#include "engine/testing/test_models.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numbers>

#include "engine/design/design.h"
#include "engine/motion/synthetic.h"

namespace vida::testing {

model::ModelSpec SpringsOnlyModel() {
  model::ModelSpec s;
  s.pipe.outer_diameter = 0.2731;
  s.pipe.inner_diameter = 0.2639;
  s.pipe.inertia = 3.4977e-5;
  s.pipe.youngs_modulus = 200.0e9;
  s.pipe.density = 7800;
  s.pipe.span = 12.0;
  s.pipe.elements = 8;
  s.supports = {{1, 8.95e6}, {9, 8.95e6}};
  s.damping.ratio = 0.02;
  s.damping.mode_a = 1;
  s.damping.mode_b = 3;
  s.bumpers = {Bumper(5, 1e-4)};
  return s;
}

Mat PaperCcdInputs() {
  const auto pts = design::CentralComposite({0.04, 0.08}, {0.01, 0.99}, {0.6, 3.4},
                                            design::CcdVariant::kFaceCentred, 0, 1);
  Mat x(static_cast<Index>(pts.size()), 3);
  for (size_t i = 0; i < pts.size(); ++i)
    x.row(static_cast<Index>(i)) << pts[i].gap, pts[i].cor, pts[i].sa;
  return x;
}

double SmoothResponse(const Vec& x) {
  return std::sin(40 * x(0)) * x(1) + 0.3 * x(2) * x(2) - x(1) * x(2);
}

model::BumperSpec Bumper(int node, double v_min, std::optional<double> gap,
                         std::optional<double> cor) {
  model::BumperSpec b;
  b.node = node;
  b.v_min = v_min;
  b.gap = gap;
  b.cor = cor;
  b.count_speed = std::max(b.count_speed, v_min);
  return b;
}

model::ModelSpec PaperModel() {
  model::ModelSpec s = SpringsOnlyModel();
  for (auto& sp : s.supports) sp.mass = 11440;
  return s;
}

model::ModelSpec PinnedModel(double k) {
  model::ModelSpec s = SpringsOnlyModel();
  for (auto& sp : s.supports) sp.stiffness = k;
  return s;
}

waves::PipeCell PaperCell() {
  waves::PipeCell c;
  c.ej = 200e9 * 3.4977e-5;
  c.rho_a = 7800 * std::numbers::pi / 4 * (0.2731 * 0.2731 - 0.2639 * 0.2639);
  c.span = 12.0;
  c.k_support = 17.9e6;
  c.m_support = 22880;
  return c;
}

motion::Record SyntheticRecord(double duration, unsigned seed, double dt) {
  motion::NtcParameters p;
  p.ag_g = 0.551;
  p.f0 = 2.339;
  p.tc_star = 0.547;
  motion::SyntheticOptions o;
  o.duration = duration;
  o.dt = dt;
  o.seed = seed;
  o.iterations = 6;
  return motion::GenerateSynthetic(motion::TargetSpectrum::Ntc(p).value(), o).record;
}

SingleImpactCase SingleImpact() {
  SingleImpactCase c;
  c.spec = PaperModel();
  c.spec.bumpers[0].v_min = 0.05;
  c.spec.bumpers[0].count_speed = 0.05;
  c.record.name = "pulse";
  c.record.dt = 0.001;
  c.record.accel.assign(1001, 0.0);
  for (int i = 1; i < 100; ++i) c.record.accel[i] = 5.0;
  c.gap = 0.051;
  return c;
}

std::string SharedDir() {
#ifdef VIDA_SHARED_DIR
  const std::filesystem::path p(VIDA_SHARED_DIR);
#else
  const std::filesystem::path p("../shared");
#endif
  return std::filesystem::exists(p / "records" / "index.json") ? p.string() : "";
}

}  // namespace vida::testing
