// Nigam-Jennings against brute-force fine-step integration on a real record.
#include <cmath>
#include <filesystem>
#include <numbers>

#include <gtest/gtest.h>

#include "config/record_io.h"
#include "engine/motion/spectrum.h"

namespace vida {
namespace {

double Rk4Psa(const motion::Record& r, double period, int sub) {
  const double w = 2 * std::numbers::pi / period, z = 0.05, h = r.dt / sub;
  double u = 0, v = 0, peak = 0;
  for (size_t k = 0; k + 1 < r.accel.size(); ++k) {
    const double a0 = r.accel[k], da = r.accel[k + 1] - r.accel[k];
    for (int j = 0; j < sub; ++j) {
      auto f = [&](double s, double uu, double vv, double& du, double& dv) {
        du = vv;
        dv = -(a0 + s * da) - 2 * z * w * vv - w * w * uu;
      };
      const double s0 = double(j) / sub, s1 = (j + 0.5) / sub, s2 = (j + 1.0) / sub;
      double k1u, k1v, k2u, k2v, k3u, k3v, k4u, k4v;
      f(s0, u, v, k1u, k1v);
      f(s1, u + h / 2 * k1u, v + h / 2 * k1v, k2u, k2v);
      f(s1, u + h / 2 * k2u, v + h / 2 * k2v, k3u, k3v);
      f(s2, u + h * k3u, v + h * k3v, k4u, k4v);
      u += h / 6 * (k1u + 2 * k2u + 2 * k3u + k4u);
      v += h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
    }
    peak = std::max(peak, std::abs(u));
  }
  return w * w * peak;
}

TEST(SpectrumOnRealRecord, NigamJenningsEqualsBruteForce) {
  const std::filesystem::path f =
      std::filesystem::path(VIDA_SHARED_DIR) / "records/Loma_Prieta_1989/RSN753_LOMAP_CLS000.AT2";
  if (!std::filesystem::exists(f)) GTEST_SKIP() << "../shared/records is absent";
  auto r = config::ReadRecord(f.string());
  ASSERT_TRUE(r) << r.error();
  for (double t : {0.05, 0.2296, 0.5, 1.0, 3.0}) {
    EXPECT_NEAR(motion::PseudoSpectralAcceleration(*r, t) / Rk4Psa(*r, t, 20), 1.0, 1e-7) << "T=" << t;
  }
}

}  // namespace
}  // namespace vida
