// The assembled finite-element model of one span: mass, stiffness and damping matrices on
// the free degrees of freedom, the influence vector, and its undamped modes.
//
// Thread-safety: immutable after Build(); share one instance between threads freely.
#pragma once

#include <string>
#include <vector>

#include "engine/common/eigen.h"
#include "engine/common/expected.h"
#include "engine/model/model_spec.h"

namespace vida::model {

// Undamped modes of (K, M), ascending, mass-normalised (Phi^T M Phi = I).
struct Modes {
  Vec omega;           // rad/s
  Mat phi;             // columns are mode shapes
  Vec zeta;            // modal damping ratio under the Rayleigh model
  Vec participation;   // Gamma_i = phi_i^T M r (kg^0.5 with mass-normalised modes)
  Vec effective_mass;  // Gamma_i^2, kg
};

// Solves K phi = w^2 M phi. Returns an error when M is not positive definite or K has a
// zero/negative eigenvalue (a mechanism).
Expected<Modes> ComputeModes(const Mat& k, const Mat& m, const Vec& r);

// Rayleigh coefficients that give `ratio` at the circular frequencies wa and wb.
struct Rayleigh {
  double alpha = 0.0;  // 1/s
  double beta = 0.0;   // s
};
Rayleigh RayleighFromFrequencies(double ratio, double wa, double wb);

class Structure {
 public:
  static Expected<Structure> Build(const ModelSpec& spec);

  const ModelSpec& spec() const { return spec_; }
  Index dofs() const { return m_.rows(); }
  const Mat& mass() const { return m_; }
  const Mat& stiffness() const { return k_; }
  const Mat& damping() const { return c_; }
  const Vec& influence() const { return r_; }  // 1 on translations, 0 on rotations
  const Rayleigh& rayleigh() const { return rayleigh_; }
  const Modes& modes() const { return modes_; }
  double t1() const;  // first undamped period, s

  // Index of a node's translation (or rotation) among the free DOFs; -1 if constrained.
  // REQUIRES: 1 <= node <= nodes().
  Index TranslationDof(int node) const;
  Index RotationDof(int node) const;
  int nodes() const { return spec_.pipe.elements + 1; }
  // The free DOF of each bumper's translation, in ModelSpec::bumpers order.
  const std::vector<Index>& bumper_dofs() const { return bumper_dofs_; }
  Index bumper_dof() const { return bumper_dofs_.front(); }  // the first bumper's

  // Demand maps, linear in the free DOFs u (PHYSICS.md par. 5):
  // bending_stress() * u is the outer-fibre bending stress |M| c / I = E c |w''| (Pa) at both
  // ends of every element (rows 2e and 2e + 1, element e from node e + 1), from the Hermite
  // curvature of the element. The curvature is linear along an element, so its largest value
  // over the element is at one of these two ends.
  const Mat& bending_stress() const { return stress_; }
  // support_force() * u is the force in each translational support spring, k w (N), one row
  // per support with stiffness > 0 and a free translation, in ModelSpec::supports order.
  const Mat& support_force() const { return support_force_; }

  double section_area() const { return area_; }
  double section_inertia() const { return inertia_; }
  double mass_per_length() const { return mass_per_length_; }

 private:
  ModelSpec spec_;
  double area_ = 0, inertia_ = 0, mass_per_length_ = 0;
  std::vector<Index> full_to_free_;  // full DOF (2 per node) -> free DOF or -1
  std::vector<Index> bumper_dofs_;
  Mat m_, k_, c_;
  Mat stress_, support_force_;
  Vec r_;
  Rayleigh rayleigh_;
  Modes modes_;
};

// Element matrices of a 2-node Euler-Bernoulli beam, DOFs (w1, th1, w2, th2).
Eigen::Matrix4d BeamStiffness(double ei, double length);
Eigen::Matrix4d BeamConsistentMass(double mass_per_length, double length);

}  // namespace vida::model
