#include "engine/model/structure.h"

#include <Eigen/Eigenvalues>
#include <cmath>
#include <numbers>
#include <sstream>

namespace vida::model {

Eigen::Matrix4d BeamStiffness(double ei, double l) {
  Eigen::Matrix4d k;
  const double l2 = l * l;
  k << 12, 6 * l, -12, 6 * l, 6 * l, 4 * l2, -6 * l, 2 * l2, -12, -6 * l, 12, -6 * l, 6 * l, 2 * l2,
      -6 * l, 4 * l2;
  return k * (ei / (l2 * l));
}

Eigen::Matrix4d BeamConsistentMass(double mu, double l) {
  Eigen::Matrix4d m;
  const double l2 = l * l;
  m << 156, 22 * l, 54, -13 * l, 22 * l, 4 * l2, 13 * l, -3 * l2, 54, 13 * l, 156, -22 * l, -13 * l,
      -3 * l2, -22 * l, 4 * l2;
  return m * (mu * l / 420.0);
}

Rayleigh RayleighFromFrequencies(double ratio, double wa, double wb) {
  // zeta(w) = alpha/(2w) + beta w/2 equal to `ratio` at wa and wb.
  return {2.0 * ratio * wa * wb / (wa + wb), 2.0 * ratio / (wa + wb)};
}

Expected<Modes> ComputeModes(const Mat& k, const Mat& m, const Vec& r) {
  Eigen::LLT<Mat> llt(m);
  if (llt.info() != Eigen::Success) return Error{"mass matrix is not positive definite"};
  Eigen::GeneralizedSelfAdjointEigenSolver<Mat> es(k, m,
                                                   Eigen::ComputeEigenvectors | Eigen::Ax_lBx);
  if (es.info() != Eigen::Success) return Error{"modal analysis did not converge"};
  const Vec& lambda = es.eigenvalues();
  const double scale = std::max(1.0, lambda.cwiseAbs().maxCoeff());
  if (lambda(0) <= 1e-10 * scale) {
    return Error{"the model has a rigid-body mode or mechanism (first eigenvalue " +
                 std::to_string(lambda(0)) + "): add supports"};
  }
  Modes modes;
  modes.omega = lambda.cwiseSqrt();
  modes.phi = es.eigenvectors();  // normalised so that phi^T M phi = I
  // Make the sign deterministic: largest component of each mode positive.
  for (Index j = 0; j < modes.phi.cols(); ++j) {
    Index imax;
    modes.phi.col(j).cwiseAbs().maxCoeff(&imax);
    if (modes.phi(imax, j) < 0) modes.phi.col(j) *= -1.0;
  }
  modes.participation = modes.phi.transpose() * (m * r);
  modes.effective_mass = modes.participation.cwiseAbs2();
  modes.zeta = Vec::Zero(modes.omega.size());
  return modes;
}

namespace {

std::string NodeKey(int i) { return "supports[" + std::to_string(i) + "]"; }
// The key path of bumper i: "bumpers[i]" (config/ maps it back to "bumper" for the one-bumper
// form of the YAML).
std::string BumperKey(size_t i) { return "bumpers[" + std::to_string(i) + "]"; }

Status Validate(const ModelSpec& s) {
  const PipeSpec& p = s.pipe;
  auto positive = [](double v) { return std::isfinite(v) && v > 0; };
  if (p.elements < 1) return Error{"pipe.elements: must be at least 1"};
  if (!positive(p.span)) return Error{"pipe.span: must be > 0"};
  if (!positive(p.youngs_modulus)) return Error{"pipe.youngs_modulus: must be > 0"};
  if (!positive(p.density)) return Error{"pipe.density: must be > 0"};
  // The outer diameter places the outer fibre of the bending stress, even when area and inertia
  // are given.
  if (!positive(p.outer_diameter)) return Error{"pipe.outer_diameter: must be > 0"};
  if ((p.area <= 0 || p.inertia <= 0) &&
      !(p.inner_diameter >= 0 && p.inner_diameter < p.outer_diameter))
    return Error{"pipe.inner_diameter: must be in [0, outer_diameter)"};
  if (!(p.added_mass_per_length >= 0)) return Error{"pipe.added_mass_per_length: must be >= 0"};
  const int nodes = p.elements + 1;
  for (size_t i = 0; i < s.supports.size(); ++i) {
    const SupportSpec& sp = s.supports[i];
    const std::string key = NodeKey(static_cast<int>(i));
    if (sp.node < 1 || sp.node > nodes)
      return Error{key + ".node: " + std::to_string(sp.node) + " does not exist (nodes are 1.." +
                   std::to_string(nodes) + ")"};
    if (!(sp.stiffness >= 0)) return Error{key + ".stiffness: must be >= 0"};
    if (!(sp.rotational_stiffness >= 0)) return Error{key + ".rotational_stiffness: must be >= 0"};
    if (!(sp.mass >= 0)) return Error{key + ".mass: must be >= 0"};
  }
  if (s.bumpers.empty()) return Error{"bumpers: needs at least one bumper"};
  if (s.bumpers.size() > static_cast<size_t>(kMaxBumpers))
    return Error{"bumpers: at most " + std::to_string(kMaxBumpers) + " bumpers (got " +
                 std::to_string(s.bumpers.size()) + ")"};
  for (size_t i = 0; i < s.bumpers.size(); ++i) {
    const BumperSpec& b = s.bumpers[i];
    const std::string key = BumperKey(i);
    if (b.node < 1 || b.node > nodes)
      return Error{key + ".node: " + std::to_string(b.node) + " does not exist (nodes are 1.." +
                   std::to_string(nodes) + ")"};
    for (size_t j = 0; j < i; ++j)
      if (s.bumpers[j].node == b.node)
        return Error{key + ".node: " + std::to_string(b.node) + " has a bumper already (" +
                     BumperKey(j) + ")"};
    if (!(b.v_min > 0)) return Error{key + ".v_min: must be > 0"};
    if (!(std::isfinite(b.count_speed) && b.count_speed >= b.v_min))
      return Error{key +
                   ".count_speed: must be >= v_min: n_imp counts the rebounds at least this "
                   "fast, and there are none below v_min"};
    if (b.episode_gap && !(std::isfinite(*b.episode_gap) && *b.episode_gap > 0))
      return Error{key + ".episode_gap: must be > 0"};
    if (!(b.count_dt >= kMinCountDt && b.count_dt <= kMaxCountDt))
      return Error{key + ".count_dt: must be in [1e-7, 1] s (the step of n_contact_steps)"};
    if (b.gap && !(std::isfinite(*b.gap) && *b.gap > 0)) return Error{key + ".gap: must be > 0"};
    if (b.cor && !(*b.cor >= 0 && *b.cor <= 1)) return Error{key + ".cor: must be in [0, 1]"};
    for (const SupportSpec& sp : s.supports)
      if (sp.node == b.node && sp.fix_translation)
        return Error{key + ".node: the bumper node's translation is fixed by a support"};
  }
  const DampingSpec& d = s.damping;
  if (!(d.ratio >= 0 && d.ratio < 1)) return Error{"damping.rayleigh.ratio: must be in [0, 1)"};
  if (d.kind == DampingSpec::Kind::kFrequencies &&
      !(positive(d.frequency_a_hz) && positive(d.frequency_b_hz)))
    return Error{"damping.rayleigh.frequencies: must be > 0"};
  if (d.kind == DampingSpec::Kind::kCoefficients && !(d.alpha >= 0 && d.beta >= 0))
    return Error{"damping.rayleigh.alpha/beta: must be >= 0"};
  return Status::Ok();
}

}  // namespace

Expected<Structure> Structure::Build(const ModelSpec& spec) {
  VIDA_RETURN_IF_ERROR(Validate(spec));
  Structure s;
  s.spec_ = spec;
  const PipeSpec& p = spec.pipe;
  const double pi = std::numbers::pi;
  const double d4 = std::pow(p.outer_diameter, 4) - std::pow(p.inner_diameter, 4);
  s.area_ =
      p.area > 0
          ? p.area
          : pi / 4.0 * (p.outer_diameter * p.outer_diameter - p.inner_diameter * p.inner_diameter);
  s.inertia_ = p.inertia > 0 ? p.inertia : pi / 64.0 * d4;
  s.mass_per_length_ = p.density * s.area_ + p.added_mass_per_length;

  const int nodes = p.elements + 1;
  const Index full = 2 * nodes;
  Mat kf = Mat::Zero(full, full), mf = Mat::Zero(full, full);
  const double le = p.span / p.elements;
  const Eigen::Matrix4d ke = BeamStiffness(p.youngs_modulus * s.inertia_, le);
  const Eigen::Matrix4d me = BeamConsistentMass(s.mass_per_length_, le);
  for (int e = 0; e < p.elements; ++e) {
    kf.block<4, 4>(2 * e, 2 * e) += ke;
    mf.block<4, 4>(2 * e, 2 * e) += me;
  }
  std::vector<bool> fixed(full, false);
  for (const SupportSpec& sp : spec.supports) {
    const Index w = 2 * (sp.node - 1), th = w + 1;
    kf(w, w) += sp.stiffness;
    kf(th, th) += sp.rotational_stiffness;
    mf(w, w) += sp.mass;
    if (sp.fix_translation) fixed[w] = true;
    if (sp.fix_rotation) fixed[th] = true;
  }
  s.full_to_free_.assign(full, -1);
  std::vector<Index> free;
  for (Index i = 0; i < full; ++i)
    if (!fixed[i]) {
      s.full_to_free_[i] = static_cast<Index>(free.size());
      free.push_back(i);
    }
  const Index n = static_cast<Index>(free.size());
  s.m_.resize(n, n);
  s.k_.resize(n, n);
  s.r_ = Vec::Zero(n);
  for (Index a = 0; a < n; ++a) {
    for (Index b = 0; b < n; ++b) {
      s.m_(a, b) = mf(free[a], free[b]);
      s.k_(a, b) = kf(free[a], free[b]);
    }
    s.r_(a) = free[a] % 2 == 0 ? 1.0 : 0.0;
  }
  auto modes = ComputeModes(s.k_, s.m_, s.r_);
  if (!modes) return Error{modes.error()};
  s.modes_ = std::move(modes).value();

  const DampingSpec& d = spec.damping;
  const Index nm = s.modes_.omega.size();
  switch (d.kind) {
    case DampingSpec::Kind::kModes: {
      if (d.mode_a < 1 || d.mode_b < 1 || d.mode_a > nm || d.mode_b > nm || d.mode_a == d.mode_b)
        return Error{"damping.rayleigh.modes: need two different modes in 1.." +
                     std::to_string(nm)};
      s.rayleigh_ = RayleighFromFrequencies(d.ratio, s.modes_.omega(d.mode_a - 1),
                                            s.modes_.omega(d.mode_b - 1));
      break;
    }
    case DampingSpec::Kind::kFrequencies:
      if (d.frequency_a_hz == d.frequency_b_hz)
        return Error{"damping.rayleigh.frequencies: need two different frequencies"};
      s.rayleigh_ =
          RayleighFromFrequencies(d.ratio, 2 * pi * d.frequency_a_hz, 2 * pi * d.frequency_b_hz);
      break;
    case DampingSpec::Kind::kCoefficients:
      s.rayleigh_ = {d.alpha, d.beta};
      break;
  }
  s.c_ = s.rayleigh_.alpha * s.m_ + s.rayleigh_.beta * s.k_;
  for (Index i = 0; i < nm; ++i) {
    const double w = s.modes_.omega(i);
    s.modes_.zeta(i) = s.rayleigh_.alpha / (2 * w) + s.rayleigh_.beta * w / 2;
  }
  for (size_t i = 0; i < spec.bumpers.size(); ++i) {
    const Index dof = s.TranslationDof(spec.bumpers[i].node);
    if (dof < 0) return Error{BumperKey(i) + ".node: its translation is constrained"};
    s.bumper_dofs_.push_back(dof);
  }
  // The curvature of element e at xi = 0 and xi = 1 from the second derivatives of the
  // Hermite shape functions on (w1, th1, w2, th2); a constrained DOF contributes nothing.
  const double ec = p.youngs_modulus * p.outer_diameter / 2;
  s.stress_ = Mat::Zero(2 * p.elements, n);
  for (int e = 0; e < p.elements; ++e) {
    const double start[4] = {-6 / (le * le), -4 / le, 6 / (le * le), -2 / le};
    const double end[4] = {6 / (le * le), 2 / le, -6 / (le * le), 4 / le};
    for (int j = 0; j < 4; ++j) {
      const Index dof = s.full_to_free_[static_cast<size_t>(2 * e + j)];
      if (dof < 0) continue;
      s.stress_(2 * e, dof) = ec * start[j];
      s.stress_(2 * e + 1, dof) = ec * end[j];
    }
  }
  std::vector<std::pair<Index, double>> springs;
  for (const SupportSpec& sp : spec.supports) {
    const Index dof = s.TranslationDof(sp.node);
    if (sp.stiffness > 0 && dof >= 0) springs.emplace_back(dof, sp.stiffness);
  }
  s.support_force_ = Mat::Zero(static_cast<Index>(springs.size()), n);
  for (size_t i = 0; i < springs.size(); ++i)
    s.support_force_(static_cast<Index>(i), springs[i].first) = springs[i].second;
  return s;
}

double Structure::t1() const { return 2.0 * std::numbers::pi / modes_.omega(0); }

Index Structure::TranslationDof(int node) const {
  VIDA_CHECK(node >= 1 && node <= nodes(), "node out of range");
  return full_to_free_[2 * (node - 1)];
}

Index Structure::RotationDof(int node) const {
  VIDA_CHECK(node >= 1 && node <= nodes(), "node out of range");
  return full_to_free_[2 * (node - 1) + 1];
}

}  // namespace vida::model
