#include "engine/motion/synthetic.h"

#include <gtest/gtest.h>

#include "engine/motion/spectrum.h"

namespace vida::motion {
namespace {

TargetSpectrum Priolo() { return TargetSpectrum::Ntc({0.551, 2.339, 0.547, 'A', 1, 0.05}).value(); }

// Measured (seed 11, deterministic): mean misfit 0.0087, max 0.057 over the matched periods;
// Sa/target at the five periods below within 0.935..1.039. The bounds are a little above those.
TEST(Synthetic, MatchesTargetSpectrum) {
  SyntheticOptions o;
  o.duration = 30;
  o.seed = 11;
  const SyntheticResult r = GenerateSynthetic(Priolo(), o);
  EXPECT_LT(r.mean_misfit, 0.02);
  EXPECT_LT(r.max_misfit, 0.08);
  // Independent check at periods in the matched range.
  for (double t : {0.1, 0.23, 0.5, 1.0, 2.0}) {
    const double sa = PseudoSpectralAcceleration(r.record, t) / kStandardGravity;
    EXPECT_NEAR(sa / Priolo().SaG(t), 1.0, 0.08) << "T=" << t;
  }
  EXPECT_EQ(r.record.accel.size(), 6001u);
}

TEST(Synthetic, SameSeedSameRecordOtherSeedOtherRecord) {
  SyntheticOptions o;
  o.duration = 10;
  o.iterations = 3;
  o.seed = 5;
  const Record a = GenerateSynthetic(Priolo(), o).record;
  const Record b = GenerateSynthetic(Priolo(), o).record;
  o.seed = 6;
  const Record c = GenerateSynthetic(Priolo(), o).record;
  EXPECT_EQ(a.accel, b.accel);
  EXPECT_NE(a.accel, c.accel);
}

}  // namespace
}  // namespace vida::motion
