#include "engine/dynamics/oscillator.h"

#include <cmath>

#include "engine/common/check.h"

namespace vida::dynamics {

namespace {

constexpr double kCriticalBand = 1e-4;

}  // namespace

Oscillator::Oscillator(double omega, double zeta) : omega_(omega), zeta_(zeta) {
  VIDA_CHECK(omega > 0 && zeta >= 0, "oscillator needs omega > 0, zeta >= 0");
  if (std::abs(zeta_ - 1.0) < kCriticalBand)
    zeta_ = zeta_ < 1.0 ? 1.0 - kCriticalBand : 1.0 + kCriticalBand;
  sigma_ = zeta_ * omega_;
  under_ = zeta_ < 1.0;
  if (under_) {
    wd_ = omega_ * std::sqrt(1.0 - zeta_ * zeta_);
    inv_wd_ = 1.0 / wd_;
  } else {
    wr_ = omega_ * std::sqrt(zeta_ * zeta_ - 1.0);
    inv_d_ = 1.0 / (2.0 * wr_);
  }
  inv_w2_ = 1.0 / (omega_ * omega_);
}

Transition Oscillator::WithIntegrals(double t, const Transition& at) const {
  Transition r = at;
  const double w2 = omega_ * omega_;
  if (under_) {
    // z = e^{lambda t}, lambda = -sigma + i wd. T12 = Im z / wd, T11 = Re z + sigma Im z / wd,
    // T22 = Re z - sigma Im z / wd, T21 = -w^2 Im z / wd.
    // The factors of At(t) are e^{x}, cos y and sin y for x = -sigma t, y = wd t. int z =
    // (z - 1) / lambda with z - 1 = expm1(x) cos y + (cos y - 1), cos y - 1 = -sin^2 y /
    // (1 + cos y) when cos y > 0 (no cancellation), and 1 / lambda = conj(lambda) / w^2.
    // z^2 = e^{2 lambda t} from the same factors: e^{2x} = (e^x)^2, expm1(2x) = expm1(x)
    // (2 + expm1(x)), cos 2y - 1 = -2 sin^2 y, sin 2y = 2 sin y cos y. One libm call (expm1) in
    // all; accurate to a few units in the last place, like the libm forms they replace.
    const double x = -sigma_ * t;
    const double em1x = std::expm1(x);
    const double c = r.cos, sn = r.sin;
    const double cm1 = c > 0 ? -sn * sn / (1.0 + c) : c - 1.0;
    const double re1 = em1x * c + cm1, im1 = r.exp * sn;
    const double int_re = (-sigma_ * re1 + wd_ * im1) * inv_w2_;
    const double int_im = -(wd_ * re1 + sigma_ * im1) * inv_w2_;
    r.j2 = int_im / wd_;
    r.j1 = int_re + sigma_ * r.j2;
    // int Re^2, Im^2, Re Im from |z|^2 = e^{-2 sigma t} and z^2 = e^{2 lambda t}.
    const double expm1_x2 = em1x * (2.0 + em1x);
    const double mu_abs = -2.0 * sigma_;
    const double abs2 = mu_abs == 0.0 ? t : expm1_x2 / mu_abs;
    const double exp_x2 = r.exp * r.exp;
    const double cos_y2 = 1.0 - 2.0 * sn * sn, sin_y2 = 2.0 * sn * c;
    const double re2 = expm1_x2 * cos_y2 - 2.0 * sn * sn, im2 = exp_x2 * sin_y2;
    const double h = 0.5 * inv_w2_;  // 1 / (2 lambda) = conj(lambda) / (2 w^2)
    const double z2_re = (-sigma_ * re2 + wd_ * im2) * h;
    const double z2_im = -(wd_ * re2 + sigma_ * im2) * h;
    const double pp = 0.5 * (abs2 + z2_re);  // int Re^2
    const double qq = 0.5 * (abs2 - z2_re);  // int Im^2
    const double rq = 0.5 * z2_im;           // int Re Im
    const double k = sigma_ / wd_;
    r.g11 = w2 * w2 / (wd_ * wd_) * qq;
    r.g12 = -w2 / wd_ * (rq - k * qq);
    r.g22 = pp - 2.0 * k * rq + k * k * qq;
  } else {
    const double l1 = -sigma_ + wr_, l2 = -sigma_ - wr_;
    // E_mu = (e^{mu t} - 1) / mu for mu = l1, l2, 2 l1, l1 + l2, 2 l2 from m1 = expm1(l1 t) and
    // m2 = expm1(l2 t): expm1(2 l t) = m (2 + m), expm1((l1 + l2) t) = m1 (1 + m2) + m2 (terms
    // of one sign, l1, l2 < 0: no cancellation). Two libm calls instead of five.
    const double m1 = std::expm1(l1 * t), m2 = std::expm1(l2 * t);
    const auto quotient = [t](double em1, double mu) { return mu == 0.0 ? t : em1 / mu; };
    const double E1 = quotient(m1, l1), E2 = quotient(m2, l2);
    const double E11 = quotient(m1 * (2.0 + m1), 2 * l1),
                 E12 = quotient(m1 * (1.0 + m2) + m2, l1 + l2),
                 E22 = quotient(m2 * (2.0 + m2), 2 * l2);
    const double d = 2.0 * wr_;
    r.j2 = (E1 - E2) / d;
    r.j1 = 0.5 * (E1 + E2) + sigma_ * r.j2;
    const double inv = 1.0 / (d * d);
    r.g11 = w2 * w2 * inv * (E11 - 2 * E12 + E22);
    r.g12 = -w2 * inv * (l1 * E11 - (l1 + l2) * E12 + l2 * E22);
    r.g22 = inv * (l1 * l1 * E11 - 2 * l1 * l2 * E12 + l2 * l2 * E22);
  }
  return r;
}

namespace {
double IntPow(double x, int k) {
  double r = 1.0;
  for (int i = 0; i < k; ++i) r *= x;
  return r;
}
}  // namespace

Oscillator::BoundTerms Oscillator::Terms(double u0, double v0) const {
  // Under-damped: q_h = R e^{-sigma t} cos(wd t - theta), whose k-th derivative has
  // amplitude R w^k e^{-sigma t}. Over-damped: q_h = A e^{l1 t} + B e^{l2 t}.
  BoundTerms b;
  if (under_) {
    const double c = (v0 + sigma_ * u0) / wd_;
    b.n = 1;
    b.amp[0] = std::sqrt(u0 * u0 + c * c);
    b.base[0] = omega_;
    b.rate[0] = sigma_;
    return b;
  }
  const double l1 = -sigma_ + wr_, l2 = -sigma_ - wr_, d = l1 - l2;
  b.n = 2;
  b.amp[0] = std::abs((v0 - l2 * u0) / d);
  b.amp[1] = std::abs((l1 * u0 - v0) / d);
  b.base[0] = -l1;
  b.base[1] = -l2;
  b.rate[0] = -l1;
  b.rate[1] = -l2;
  return b;
}

double Oscillator::DerivativeBound(double u0, double v0, int k, double a) const {
  const BoundTerms b = Terms(u0, v0);
  double r = 0;
  for (int j = 0; j < b.n; ++j)
    r += b.amp[j] * IntPow(b.base[j], k) * (a > 0 ? std::exp(-b.rate[j] * a) : 1.0);
  return r;
}

}  // namespace vida::dynamics
