#include "engine/waves/dispersion.h"

#include <Eigen/Dense>
#include <cmath>
#include <functional>
#include <numbers>
#include <unsupported/Eigen/MatrixFunctions>

#include "engine/model/structure.h"

namespace vida::waves {

PipeCell CellOf(const model::ModelSpec& spec, const model::Structure& s) {
  PipeCell c;
  c.ej = spec.pipe.youngs_modulus * s.section_inertia();
  c.rho_a = s.mass_per_length();
  c.span = spec.pipe.span;
  for (const auto& sp : spec.supports) {
    c.k_support += sp.stiffness;
    c.m_support += sp.mass;
  }
  return c;
}

namespace {

constexpr double kPi = std::numbers::pi;

// EJ* and rho A w^2 * under the damping model; Omega^4 = rhoAw2* / EJ*.
void Effective(const PipeCell& c, double w, Damping d, double zeta, Complex& ej, Complex& raw2) {
  const double wn = PinnedOmega(c);
  ej = c.ej;
  raw2 = c.rho_a * w * w;
  if (d == Damping::kInternal) ej += Complex(0, w * 2 * zeta * c.ej / wn);
  if (d == Damping::kExternal) raw2 -= Complex(0, w * 2 * zeta * c.rho_a * wn);
}

std::vector<double> Edges(double f_max, double df, const std::function<double(double)>& g) {
  std::vector<double> edges;
  double f0 = df * 0.5, g0 = g(f0);
  for (double f1 = f0 + df; f1 <= f_max; f1 += df) {
    const double g1 = g(f1);
    if ((g0 < 0) != (g1 < 0)) {
      double a = f0, b = f1, ga = g0;
      for (int it = 0; it < 80; ++it) {
        const double m = 0.5 * (a + b), gm = g(m);
        if ((gm < 0) == (ga < 0)) {
          a = m;
          ga = gm;
        } else {
          b = m;
        }
      }
      edges.push_back(0.5 * (a + b));
    }
    f0 = f1;
    g0 = g1;
  }
  return edges;
}

}  // namespace

double PinnedOmega(const PipeCell& c) {
  return kPi * kPi / (c.span * c.span) * std::sqrt(c.ej / c.rho_a);
}

Complex PropagationConstant(Complex c) {
  Complex mu = std::log(c + std::sqrt(c * c - 1.0));
  if (mu.real() < 0) mu = -mu;
  double im = std::remainder(mu.imag(), 2 * kPi);  // (-pi, pi]
  if (std::abs(mu.real()) < 1e-12)
    mu = Complex(0, std::abs(im));
  else
    mu = Complex(mu.real(), std::abs(im));
  return mu;
}

Complex RigidMu(const PipeCell& c, double f, Damping d, double zeta) {
  const double w = 2 * kPi * f;
  Complex ej, raw2;
  Effective(c, w, d, zeta, ej, raw2);
  const Complex ol = std::pow(raw2 / ej, 0.25) * c.span;
  const Complex cot = std::cos(ol) / std::sin(ol), coth = std::cosh(ol) / std::sinh(ol);
  const Complex csch = 1.0 / std::sinh(ol), csc = 1.0 / std::sin(ol);
  return PropagationConstant(-(cot - coth) / (csch - csc));
}

std::pair<Complex, Complex> FlexibleMu(const PipeCell& c, double f, Damping d, double zeta) {
  const double w = 2 * kPi * f;
  Complex ej, raw2;
  Effective(c, w, d, zeta, ej, raw2);
  // y = [w, w', w'', w''']: y' = A y over the span (EJ w'''' = rho A w^2 w).
  Eigen::Matrix4cd a = Eigen::Matrix4cd::Zero();
  a(0, 1) = a(1, 2) = a(2, 3) = 1.0;
  a(3, 0) = raw2 / ej;
  const Eigen::Matrix4cd field = (a * c.span).exp();
  // The support: EJ [w''']+- = -(k_v - m_pr w^2) w.
  Eigen::Matrix4cd point = Eigen::Matrix4cd::Identity();
  point(3, 0) = -(c.k_support - c.m_support * w * w) / ej;
  const Eigen::Matrix4cd t = point * field;
  // det(T - l I) = l^4 - a1 l^3 + a2 l^2 - a1 l + 1 (palindromic: det T = 1, reciprocal pairs):
  // with cosh mu = (l + 1/l) / 2, 4 cosh^2 mu - 2 a1 cosh mu + (a2 - 2) = 0 (Eq. 5).
  const Complex a1 = t.trace();
  const Complex a2 = 0.5 * (a1 * a1 - (t * t).trace());
  const Complex psi = 4.0, chi = -2.0 * a1, eta = a2 - 2.0;
  const Complex disc = std::sqrt(chi * chi - 4.0 * psi * eta);
  Complex c1 = (-chi + disc) / (2.0 * psi), c2 = (-chi - disc) / (2.0 * psi);
  if (std::abs(c1) > std::abs(c2)) std::swap(c1, c2);
  return {PropagationConstant(c1), PropagationConstant(c2)};
}

std::vector<double> RigidBandEdges(const PipeCell& c, double f_max, double df) {
  return Edges(f_max, df, [&](double f) {
    const double w = 2 * kPi * f;
    const double ol = std::pow(c.rho_a * w * w / c.ej, 0.25) * c.span;
    const double v =
        -(1 / std::tan(ol) - 1 / std::tanh(ol)) / (1 / std::sinh(ol) - 1 / std::sin(ol));
    return std::abs(v) - 1.0;
  });
}

std::vector<double> FlexibleBandEdges(const PipeCell& c, double f_max, double df) {
  return Edges(f_max, df, [&](double f) {
    // Propagating when a root cosh mu is real with |cosh mu| <= 1.
    const auto [m1, m2] = FlexibleMu(c, f);
    auto g = [](Complex mu) {
      const Complex ch = std::cosh(mu);
      return std::abs(ch.real()) - 1.0 + std::abs(ch.imag());
    };
    return std::min(g(m1), g(m2));
  });
}

}  // namespace vida::waves
