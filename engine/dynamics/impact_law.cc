#include "engine/dynamics/impact_law.h"

#include <algorithm>
#include <array>

namespace vida::dynamics {

namespace {

const MassImpulseLaw kMassImpulse;
const NodalVelocityLaw kNodalVelocity;
// The registry: the only place that lists the laws.
const std::array<const ImpactLaw*, 2> kLaws = {&kMassImpulse, &kNodalVelocity};

Vec Unit(Index n, Index g) {
  Vec e = Vec::Zero(n);
  e(g) = 1.0;
  return e;
}

// Levenshtein distance, for "did you mean".
size_t EditDistance(std::string_view a, std::string_view b) {
  std::vector<size_t> row(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    size_t diag = row[0];
    row[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      const size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diag = up;
    }
  }
  return row[b.size()];
}

}  // namespace

double ImpactLaw::EnergyChange(const Mat& mass, Index g, const Vec& v, double cor) const {
  const Vec d = Direction(mass, g);
  const Vec after = v + d * (-(1.0 + cor) * v(g) / d(g));
  return 0.5 * after.dot(mass * after) - 0.5 * v.dot(mass * v);
}

Vec MassImpulseLaw::Direction(const Mat& mass, Index g) const {
  // Impulse J e_g applied through the mass matrix: xdot changes along M^-1 e_g.
  return mass.ldlt().solve(Unit(mass.rows(), g));
}

double MassImpulseLaw::EnergyChange(const Mat& mass, Index g, const Vec& v, double cor) const {
  const double m_eff = 1.0 / Direction(mass, g)(g);
  return -0.5 * (1.0 - cor * cor) * m_eff * v(g) * v(g);
}

Vec NodalVelocityLaw::Direction(const Mat& mass, Index g) const { return Unit(mass.rows(), g); }

const ImpactLaw& DefaultImpactLaw() { return kMassImpulse; }

Expected<const ImpactLaw*> MakeImpactLaw(std::string_view name) {
  for (const ImpactLaw* law : kLaws)
    if (name == law->name()) return law;
  std::string msg = "unknown impact law '" + std::string(name) + "'";
  const ImpactLaw* best = nullptr;
  size_t best_d = 4;  // a near miss: at most 3 edits
  for (const ImpactLaw* law : kLaws) {
    const size_t d = EditDistance(name, law->name());
    if (d < best_d) {
      best_d = d;
      best = law;
    }
  }
  if (best) msg += std::string(" (did you mean ") + best->name() + "?)";
  return Error{msg + "; one of " + ImpactLawList()};
}

std::vector<std::string> ImpactLawNames() {
  std::vector<std::string> names;
  for (const ImpactLaw* law : kLaws) names.emplace_back(law->name());
  return names;
}

std::string ImpactLawList() {
  std::string s;
  for (const ImpactLaw* law : kLaws) s += (s.empty() ? "" : ", ") + std::string(law->name());
  return s;
}

}  // namespace vida::dynamics
