// n_contact_steps (engine/dynamics/demands.h) on a real record: the count taken from the exact
// contact phases against a naive fixed-step code that flips at every step beyond the gap
// (engine/testing/naive_flip.h), at two steps.
#include <gtest/gtest.h>

#include <filesystem>

#include "config/record_io.h"
#include "engine/dynamics/impact_law.h"
#include "engine/dynamics/simulation.h"
#include "engine/model/structure.h"
#include "engine/motion/spectrum.h"
#include "engine/testing/naive_flip.h"
#include "engine/testing/test_models.h"
#include "tests/shared_data.h"

namespace vida {
namespace {

TEST(ContactStepsOnRealRecord, AgreeWithANaiveFixedStepCode) {
  const std::filesystem::path f = std::filesystem::path(VIDA_SHARED_DIR) /
                                  "records/Northridge_1994/RSN1084_NORTHR_SCS052.AT2";
  VIDA_REQUIRE_SHARED(f);
  auto rec = config::ReadRecord(f.string());
  ASSERT_TRUE(rec) << rec.error();
  // The first 10 s (the strong motion), scaled to Sa(T1) = 3 g: the node rests on its bumper
  // for part of each swing.
  motion::Record r = *rec;
  r.accel.resize(static_cast<size_t>(10.0 / r.dt) + 1);
  const model::Structure base = model::Structure::Build(testing::PaperModel()).value();
  const double scale =
      3.0 * motion::kStandardGravity / motion::PseudoSpectralAcceleration(r, base.t1());
  for (double& a : r.accel) a *= scale;
  for (double dt : {1e-4, 1e-5}) {
    model::ModelSpec spec = testing::PaperModel();
    spec.bumpers[0].count_dt = dt;
    const model::Structure s = model::Structure::Build(spec).value();
    dynamics::SimulationOptions o;
    o.gap = 0.04;
    o.cor = 0.5;
    o.impact_law = dynamics::MakeImpactLaw("nodal_velocity").value();
    o.free_decay = false;
    const dynamics::SimulationResult x =
        dynamics::MakeIntegrator(s, dynamics::IntegratorKind::kExact)->Run(r, o);
    ASSERT_TRUE(x.ok) << x.message;
    const testing::NaiveFlips naive = testing::NaiveFlipCount(s, r, o.gap, o.cor, dt);
    ASSERT_GT(naive.flips, 100);
    // Measured: 4415 / 4359 at dt 1e-4 s (+1.3 %), 42503 / 41336 at 1e-5 s (+2.8 %).
    EXPECT_NEAR(static_cast<double>(x.n_contact_steps) / static_cast<double>(naive.flips), 1.0,
                0.04)
        << "dt " << dt << ": exact " << x.n_contact_steps << " (contact " << x.contact_time
        << " s, n_imp_all " << x.n_imp_all << "), naive " << naive.flips << " (beyond "
        << naive.beyond_time << " s)";
  }
}

}  // namespace
}  // namespace vida
