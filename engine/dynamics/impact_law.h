// How an impact changes the velocities (PHYSICS.md par. 4): the contact law as a strategy
// object, as in Project Chrono, chosen by name from one registry.
//
// An impact on the translation DOF g with coefficient of restitution e is the jump
//   xdot+ = xdot- + d s,   s = -(1 + e) xdot-_g / d_g,
// so that the struck DOF's velocity becomes -e times its incoming value. The law gives the
// direction d for a mass matrix (the whole span's, or the span's with some nodes held, in
// which case g indexes the free DOFs) and the kinetic-energy change of one such jump.
//
// Thread-safety: the laws are immutable; the registry's instances live for the whole program
// and may be used from any thread.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "engine/common/eigen.h"
#include "engine/common/expected.h"

namespace vida::dynamics {

class ImpactLaw {
 public:
  virtual ~ImpactLaw() = default;
  // The name in configs, on the wire and on the command line ("mass_impulse").
  virtual const char* name() const = 0;
  // The velocity-jump direction d (not normalised; d_g != 0). REQUIRES: mass symmetric
  // positive definite, 0 <= g < mass.rows().
  virtual Vec Direction(const Mat& mass, Index g) const = 0;
  // Kinetic-energy change T+ - T- (J) of one impact with restitution `cor` on the velocities
  // `v` (m/s, rad/s). Negative is dissipation; a positive value is an impact that adds
  // energy. The default applies the jump along Direction() and compares 1/2 v^T M v.
  virtual double EnergyChange(const Mat& mass, Index g, const Vec& v, double cor) const;
};

// Impulse J e_g through the mass matrix: d = M^-1 e_g. The loss is 1/2 (1 - e^2) m* v_g^2
// with the effective mass m* = 1 / (e_g^T M^-1 e_g): never an energy gain (Newton's law
// applied to the span, as in Chrono's impulse-based contact).
class MassImpulseLaw final : public ImpactLaw {
 public:
  const char* name() const override { return "mass_impulse"; }
  Vec Direction(const Mat& mass, Index g) const override;
  double EnergyChange(const Mat& mass, Index g, const Vec& v, double cor) const override;
};

// Only the struck node's velocity flips: d = e_g (what the paper's MATLAB most likely did).
// The change, -1/2 (1 - e^2) M_gg v_g^2 - (1 + e) v_g sum_{j != g} M_gj v_j, has a term in
// the neighbours' velocities through the consistent mass matrix and can be positive.
class NodalVelocityLaw final : public ImpactLaw {
 public:
  const char* name() const override { return "nodal_velocity"; }
  Vec Direction(const Mat& mass, Index g) const override;
};

// The default law, mass_impulse.
const ImpactLaw& DefaultImpactLaw();

// The law registered under `name`; an error names the known laws and, for a near miss, the
// one meant ("unknown impact law 'mass_impuls' (did you mean mass_impulse?); one of
// mass_impulse, nodal_velocity").
Expected<const ImpactLaw*> MakeImpactLaw(std::string_view name);

// The registered names in registry order, and joined with ", " for messages.
std::vector<std::string> ImpactLawNames();
std::string ImpactLawList();

}  // namespace vida::dynamics
