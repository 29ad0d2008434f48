#include "engine/dynamics/impact_law.h"

#include <algorithm>
#include <array>

#include "engine/common/edit_distance.h"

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
