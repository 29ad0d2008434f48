// Frequency response of a finite periodic pipe (paper Eq. 9, Figs. 7c and 8c): `spans` spans of
// Euler-Bernoulli elements, supported at every span end either rigidly (pinned) or by the rack
// (spring k_v with the mass m_pr); a harmonic rotation imposed at the left end, the rotation
// read at the right end, FRF = 20 log10 |phi_out / phi_in| in dB. Internal damping as in
// Eq. (3): EJ -> EJ (1 + 2 i zeta w / w_n).
#pragma once

#include <vector>

#include "engine/waves/dispersion.h"

namespace vida::waves {

struct FrfOptions {
  int spans = 40;
  int elements_per_span = 8;
  bool rigid = true;   // pinned supports (PPR_r) or rack supports (PPR_f)
  double zeta = 0.01;  // internal damping ratio at the first pinned frequency
};

// FRF (dB) at each frequency (Hz).
std::vector<double> Frf(const PipeCell& cell, const std::vector<double>& f_hz, const FrfOptions& o);

}  // namespace vida::waves
