// Nigam-Jennings against brute-force fine-step integration on a real record.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "config/record_io.h"
#include "engine/motion/spectrum.h"
#include "engine/testing/brute_force.h"
#include "tests/shared_data.h"

namespace vida {
namespace {

TEST(SpectrumOnRealRecord, NigamJenningsEqualsBruteForce) {
  const std::filesystem::path f =
      std::filesystem::path(VIDA_SHARED_DIR) / "records/Loma_Prieta_1989/RSN753_LOMAP_CLS000.AT2";
  VIDA_REQUIRE_SHARED(f);
  auto r = config::ReadRecord(f.string());
  ASSERT_TRUE(r) << r.error();
  for (double t : {0.05, 0.2296, 0.5, 1.0, 3.0}) {
    EXPECT_NEAR(motion::PseudoSpectralAcceleration(*r, t) / testing::BruteForcePsa(*r, t, 0.05, 20),
                1.0, 1e-7)
        << "T=" << t;
  }
}

}  // namespace
}  // namespace vida
