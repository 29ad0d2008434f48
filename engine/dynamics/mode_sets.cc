#include "engine/dynamics/mode_sets.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

#include "engine/common/check.h"
#include "engine/model/structure.h"

namespace vida::dynamics {

namespace {

// The DOFs of an n-DOF span that move when the DOFs `held` are held, ascending.
std::vector<Index> Moving(Index n, const std::vector<Index>& held) {
  std::vector<Index> r;
  for (Index i = 0; i < n; ++i)
    if (std::find(held.begin(), held.end(), i) == held.end()) r.push_back(i);
  return r;
}

// The submatrix of rows `rows` and columns `cols`.
Mat Sub(const Mat& a, const std::vector<Index>& rows, const std::vector<Index>& cols) {
  Mat r(static_cast<Index>(rows.size()), static_cast<Index>(cols.size()));
  for (size_t i = 0; i < rows.size(); ++i)
    for (size_t j = 0; j < cols.size(); ++j)
      r(static_cast<Index>(i), static_cast<Index>(j)) = a(rows[i], cols[j]);
  return r;
}

// Column g of a on the rows `rows`.
Vec Column(const Mat& a, const std::vector<Index>& rows, Index g) {
  Vec r(static_cast<Index>(rows.size()));
  for (size_t i = 0; i < rows.size(); ++i) r(static_cast<Index>(i)) = a(rows[i], g);
  return r;
}

// Selection (|to| x |from|): picks the DOFs `to` out of a vector on the DOFs `from`.
Mat Selector(const std::vector<Index>& to, const std::vector<Index>& from) {
  Mat s = Mat::Zero(static_cast<Index>(to.size()), static_cast<Index>(from.size()));
  for (size_t i = 0; i < to.size(); ++i)
    for (size_t j = 0; j < from.size(); ++j)
      if (to[i] == from[j]) s(static_cast<Index>(i), static_cast<Index>(j)) = 1.0;
  return s;
}

Index Position(const std::vector<Index>& v, Index x) {
  const auto it = std::find(v.begin(), v.end(), x);
  return it == v.end() ? -1 : static_cast<Index>(it - v.begin());
}

// Weights below 1e-12 of the largest are rounding noise of exact zeros (symmetry): they are
// set to zero, and the modes left with no weight are dropped from the probes.
void SelectProbeModes(ProbeWeights& s) {
  s.modes.clear();
  for (Index i = 0; i < s.w_q.size(); ++i) {
    // Compare each weight with the largest of its own kind scaled to the mode (the three
    // kinds have different units).
    bool any = false;
    for (Vec* w : {&s.w_q, &s.w_qd, &s.w_qdd}) {
      const double m = w->cwiseAbs().maxCoeff();
      if (std::abs((*w)(i)) <= 1e-12 * m) (*w)(i) = 0.0;
      any = any || (*w)(i) != 0.0;
    }
    if (any) s.modes.push_back(static_cast<int>(i));
  }
}

std::vector<Oscillator> MakeOscillators(const Vec& omega, double alpha, double beta) {
  std::vector<Oscillator> osc;
  for (Index i = 0; i < omega.size(); ++i) {
    const double w = omega(i);
    osc.emplace_back(w, alpha / (2 * w) + beta * w / 2);
  }
  return osc;
}

// The modes of the DOFs `f` (the moving ones of set `st`): the structure's own for the free
// span, else the constrained eigenproblem's.
void SolveModes(const model::Structure& s, const Vec& mr, const std::vector<Index>& f,
                ModeSet& st) {
  const model::Rayleigh& ray = s.rayleigh();
  if (st.held == 0) {
    const model::Modes& modes = s.modes();
    st.osc = MakeOscillators(modes.omega, ray.alpha, ray.beta);
    st.gamma = modes.participation;
    st.psi = modes.phi;
    st.mass = s.mass();
    return;
  }
  const Index nf = static_cast<Index>(f.size());
  const Mat mff = Sub(s.mass(), f, f), kff = Sub(s.stiffness(), f, f);
  Eigen::GeneralizedSelfAdjointEigenSolver<Mat> es(kff, mff);
  VIDA_CHECK(es.info() == Eigen::Success, "constrained modal analysis failed");
  VIDA_CHECK(es.eigenvalues()(0) > 0, "constrained system has a mechanism");
  st.psi = es.eigenvectors();
  st.mass = mff;
  const Vec wc = es.eigenvalues().cwiseSqrt();
  Vec mr_f(nf);
  for (Index i = 0; i < nf; ++i) mr_f(i) = mr(f[static_cast<size_t>(i)]);
  st.osc = MakeOscillators(wc, ray.alpha, ray.beta);
  st.gamma = st.psi.transpose() * mr_f;
}

// The probes, loads, impulse maps and demand maps of set `st` on its moving DOFs `f`.
void FillBumperMaps(const model::Structure& s, const BumperSet& bumpers,
                    const std::vector<Index>& f, ModeSet& st) {
  const Mat& m = s.mass();
  const Mat& k = s.stiffness();
  const model::Rayleigh& ray = s.rayleigh();
  const size_t nb = bumpers.size();
  const Index nf = static_cast<Index>(f.size());
  const unsigned mask = st.held;
  st.load.assign(nb, Vec());
  st.probe.assign(nb, ProbeWeights());
  st.local.assign(nb, -1);
  std::vector<Index> held_dof(nb, -1);
  st.impulse.assign(nb, Vec());
  for (size_t b = 0; b < nb; ++b) {
    if (mask & (1u << b)) {
      held_dof[b] = bumpers.dof[b];
    } else {
      st.impulse[b] = (st.mass * st.psi).row(Position(f, bumpers.dof[b])).transpose();
    }
  }
  st.stress = LinearPeak(s.bending_stress(), st.psi, f, held_dof);
  st.support = LinearPeak(s.support_force(), st.psi, f, held_dof);
  for (size_t b = 0; b < nb; ++b) {
    ProbeWeights& pw = st.probe[b];
    if (mask & (1u << b)) {
      const Vec mfg = Column(m, f, bumpers.dof[b]), kfg = Column(k, f, bumpers.dof[b]);
      const Vec cfg = ray.alpha * mfg + ray.beta * kfg;
      st.load[b] = st.psi.transpose() * kfg;
      pw.w_q = st.load[b];
      pw.w_qd = st.psi.transpose() * cfg;
      pw.w_qdd = st.psi.transpose() * mfg;
    } else {
      st.local[b] = Position(f, bumpers.dof[b]);
      pw.w_q = st.psi.row(st.local[b]).transpose();
      pw.w_qd = Vec::Zero(nf);
      pw.w_qdd = Vec::Zero(nf);
    }
    SelectProbeModes(pw);
  }
}

// The oscillators' constants as the per-step loops read them.
void FillArrays(ModeSet& st) {
  const size_t nm = st.osc.size();
  st.neg_gamma.resize(nm);
  st.inv_w2.resize(nm);
  st.two_sigma.resize(nm);
  st.w2.resize(nm);
  for (size_t i = 0; i < nm; ++i) {
    const Oscillator& o = st.osc[i];
    st.neg_gamma[i] = -st.gamma(static_cast<Index>(i));
    st.inv_w2[i] = o.inv_omega2();
    st.two_sigma[i] = 2.0 * o.sigma();
    st.w2[i] = o.omega() * o.omega();
  }
}

// The changes of coordinates between sets that differ by one node: holding a node drops it
// from the moving DOFs; releasing it adds it back at its held displacement.
void LinkSets(const std::vector<std::vector<Index>>& moving, size_t nb,
              std::vector<ModeSet>& sets) {
  for (unsigned mask = 0; mask < sets.size(); ++mask) {
    ModeSet& st = sets[mask];
    st.to_held.assign(nb, Mat());
    st.to_free.assign(nb, Mat());
    st.from_gap.assign(nb, Vec());
    for (size_t b = 0; b < nb; ++b) {
      const unsigned bit = 1u << b;
      if (!(mask & bit)) {
        const ModeSet& to = sets[mask | bit];
        const Mat sf = Selector(moving[mask | bit], moving[mask]);
        st.to_held[b] = to.psi.transpose() * to.mass * sf * st.psi;
      } else {
        const ModeSet& to = sets[mask & ~bit];
        const Mat sf = Selector(moving[mask], moving[mask & ~bit]);
        st.to_free[b] = to.psi.transpose() * to.mass * sf.transpose() * st.psi;
        Vec eg = Vec::Zero(to.mass.rows());
        eg(to.local[b]) = 1.0;
        st.from_gap[b] = to.psi.transpose() * to.mass * eg;
      }
    }
  }
}

}  // namespace

std::vector<ModeSet> MakeModeSets(const model::Structure& s, const BumperSet& bumpers) {
  const size_t nb = bumpers.size();
  VIDA_CHECK(nb >= 1 && nb <= static_cast<size_t>(model::kMaxBumpers), "number of bumpers");
  const Vec mr = s.mass() * s.influence();
  const unsigned n_sets = 1u << nb;
  std::vector<ModeSet> sets(n_sets);
  std::vector<std::vector<Index>> moving(n_sets);
  for (unsigned mask = 0; mask < n_sets; ++mask) {
    ModeSet& st = sets[mask];
    st.held = mask;
    std::vector<Index> held;
    for (size_t b = 0; b < nb; ++b)
      if (mask & (1u << b)) held.push_back(bumpers.dof[b]);
    moving[mask] = Moving(s.mass().rows(), held);
    SolveModes(s, mr, moving[mask], st);
    FillBumperMaps(s, bumpers, moving[mask], st);
    FillArrays(st);
  }
  LinkSets(moving, nb, sets);
  return sets;
}

}  // namespace vida::dynamics
