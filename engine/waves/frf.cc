#include "engine/waves/frf.h"

#include <Eigen/Sparse>
#include <Eigen/SparseLU>
#include <cmath>
#include <complex>
#include <numbers>

#include "engine/common/check.h"
#include "engine/model/structure.h"

namespace vida::waves {

std::vector<double> Frf(const PipeCell& c, const std::vector<double>& freqs, const FrfOptions& o) {
  VIDA_CHECK(o.spans >= 1 && o.elements_per_span >= 1, "need spans and elements");
  using C = std::complex<double>;
  const int ne = o.spans * o.elements_per_span;
  const int n = 2 * (ne + 1);  // (w, theta) per node
  const double le = c.span / o.elements_per_span;
  const Eigen::Matrix4d ke = model::BeamStiffness(c.ej, le);
  const Eigen::Matrix4d me = model::BeamConsistentMass(c.rho_a, le);
  const double wn = PinnedOmega(c);
  // DOF 1 (rotation of node 0) is prescribed; rigid supports remove the translations of the
  // support nodes. The rest are unknowns.
  std::vector<int> map(n, -1);
  int m = 0;
  auto support = [&](int node) { return node % o.elements_per_span == 0; };
  for (int node = 0; node <= ne; ++node) {
    if (!(o.rigid && support(node))) map[2 * node] = m++;
    if (node != 0) map[2 * node + 1] = m++;
  }
  const int out = map[2 * ne + 1];
  std::vector<double> frf;
  frf.reserve(freqs.size());
  for (double f : freqs) {
    const double w = 2 * std::numbers::pi * f;
    const C ej_factor(1.0, 2 * o.zeta * w / wn);
    std::vector<Eigen::Triplet<C>> trip;
    Eigen::VectorXcd rhs = Eigen::VectorXcd::Zero(m);
    for (int e = 0; e < ne; ++e) {
      const Eigen::Matrix4cd d = ej_factor * ke.cast<C>() - (w * w) * me.cast<C>();
      for (int a = 0; a < 4; ++a) {
        const int ga = map[2 * e + a];
        if (ga < 0) continue;
        for (int b = 0; b < 4; ++b) {
          const int full_b = 2 * e + b;
          if (full_b == 1) {
            rhs(ga) -= d(a, b) * 1.0;  // unit imposed rotation at the left end
            continue;
          }
          const int gb = map[full_b];
          if (gb >= 0) trip.emplace_back(ga, gb, d(a, b));
        }
      }
    }
    if (!o.rigid) {
      for (int node = 0; node <= ne; node += o.elements_per_span) {
        const int g = map[2 * node];
        trip.emplace_back(g, g, C(c.k_support - c.m_support * w * w, 0));
      }
    }
    Eigen::SparseMatrix<C> a(m, m);
    a.setFromTriplets(trip.begin(), trip.end());
    Eigen::SparseLU<Eigen::SparseMatrix<C>> lu;
    lu.compute(a);
    if (lu.info() != Eigen::Success) {
      frf.push_back(std::nan(""));
      continue;
    }
    const Eigen::VectorXcd x = lu.solve(rhs);
    frf.push_back(20 * std::log10(std::abs(x(out)) + 1e-300));
  }
  return frf;
}

}  // namespace vida::waves
