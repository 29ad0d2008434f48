#include "engine/dynamics/exact_integrator.h"
#include "engine/dynamics/newmark_integrator.h"
#include "engine/dynamics/simulation.h"

namespace vida::dynamics {

const char* Name(IntegratorKind k) {
  switch (k) {
    case IntegratorKind::kExact: return "exact";
    case IntegratorKind::kNewmark: return "newmark";
  }
  return "?";
}

const char* Name(ImpactLawKind k) {
  switch (k) {
    case ImpactLawKind::kMassImpulse: return "mass_impulse";
    case ImpactLawKind::kNodalVelocity: return "nodal_velocity";
  }
  return "?";
}

Vec ImpactDirection(const Mat& mass, Index g, ImpactLawKind law) {
  Vec e = Vec::Zero(mass.rows());
  e(g) = 1.0;
  if (law == ImpactLawKind::kNodalVelocity) return e;
  // Impulse J e_g applied through the mass matrix: xdot changes along M^-1 e_g.
  return mass.ldlt().solve(e);
}

std::unique_ptr<Integrator> MakeIntegrator(const model::Structure& s, IntegratorKind kind) {
  switch (kind) {
    case IntegratorKind::kExact: return std::make_unique<ExactIntegrator>(s);
    case IntegratorKind::kNewmark: return std::make_unique<NewmarkIntegrator>(s);
  }
  return nullptr;
}

}  // namespace vida::dynamics
