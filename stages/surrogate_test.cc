// The surrogate and pareto stages (stages/surrogate.h, stages/pareto.h) on a campaign database
// built through the store's own writers, whose counts span 0..~10^4 across the CCD: no negative
// count anywhere in pareto_grid, Q^2 and the transform stored for each output, the model rebuilt
// exactly from its row; the surrogate_models columns added to a database of an older vida; the
// `surrogate:` keys.
#include "stages/surrogate.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <random>

#include "config/campaign_config.h"
#include "engine/design/design.h"
#include "stages/pareto.h"
#include "store/reads.h"
#include "store/stage_tables.h"
#include "store/store.h"
#include "tests/raw_sql.h"

namespace vida::stages {
namespace {

std::string File(const std::string& name) {
  const std::string d = ::testing::TempDir() + "/surrogate_stage_" + name;
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d + "/c.db";
}

// The median count of the synthetic campaign: 0 at the lowest Sa, ~10^4 at the largest gap,
// lowest COR and highest Sa.
double LatentCount(double gap, double cor, double sa) {
  const double a = (gap - 0.04) / 0.04, c = 1 - (cor - 0.01) / 0.98, s = (sa - 0.6) / 2.8;
  return 9.2 * s * (0.35 + 0.65 * a * a) * (0.3 + 0.7 * c);
}

// A face-centred CCD over Table 1 with `records` records per point: per record
// n_imp = round(expm1(L(x) + 0.4 eps)) (0 where L is 0), O1 a smooth ratio plus noise.
std::unique_ptr<store::Store> SyntheticCampaign(const std::string& path, int records) {
  auto s = store::Store::Open(path);
  EXPECT_TRUE(s) << s.error();
  store::CampaignRow c;
  c.name = "surrogate";
  c.model_json = c.integrator_json = "{}";
  c.t1_s = c.period_s = 0.23;
  EXPECT_TRUE((*s)->CreateCampaign(c));
  for (int r = 0; r < records; ++r) {
    const std::string h = "h" + std::to_string(r);
    EXPECT_TRUE((*s)->PutRecord(
        {h, "r" + std::to_string(r) + ".AT2", "x", "", 0.01, 3, 0.02, 0.3, 0.6}, {1, 2, 3}));
  }
  const auto pts = design::CentralComposite({0.04, 0.08}, {0.01, 0.99}, {0.6, 3.4},
                                            design::CcdVariant::kFaceCentred, 0, 1);
  std::mt19937_64 rng(17);
  std::normal_distribution<double> g(0, 1);
  for (size_t p = 0; p < pts.size(); ++p) {
    const double l = LatentCount(pts[p].gap, pts[p].cor, pts[p].sa);
    for (int r = 0; r < records; ++r) {
      store::JobRow j;
      j.id = "j" + std::to_string(p) + "-" + std::to_string(r);
      j.stage = "campaign";
      j.design_point = static_cast<long>(p);
      j.point_kind = "factorial";
      j.record_hash = "h" + std::to_string(r);
      j.gap_m = pts[p].gap;
      j.cor = pts[p].cor;
      j.sa_g = pts[p].sa;
      EXPECT_EQ(*(*s)->InsertJobs({j}), 1);
      store::ResultRow res;
      res.job_seq = *(*s)->JobSeq(j.id);
      res.job_id = j.id;
      res.n_imp = l == 0 ? 0 : std::lround(std::expm1(std::max(0.0, l + 0.4 * g(rng))));
      res.o1 =
          std::clamp(0.2 + 0.6 * pts[p].cor * (1.2 - pts[p].sa / 3.4) + 0.05 * g(rng), 0.0, 1.0);
      res.max_abs_disp = 0.01;
      res.cpu_s = 0.01;
      res.worker = "w";
      res.attempts = 1;
      EXPECT_TRUE(*(*s)->Complete(res));
    }
  }
  EXPECT_TRUE((*s)->Flush());
  return std::move(s).value();
}

config::StagesSpec Stages() {
  config::StagesSpec s;
  s.surrogate = s.pareto = true;
  s.grid = 11;
  return s;
}

TEST(SurrogateStage, CountsSpanningDecadesAreNeverPredictedNegative) {
  auto st = SyntheticCampaign(":memory:", 4);
  auto means = store::DesignMeans(*st, "campaign");
  ASSERT_TRUE(means);
  long lo = 1 << 30, hi = 0;
  for (const auto& m : *means) lo = std::min(lo, m.min_n_imp), hi = std::max(hi, m.max_n_imp);
  EXPECT_EQ(lo, 0);
  EXPECT_GT(hi, 5000);  // the data spans 0..~10^4
  const config::StagesSpec s = Stages();
  ASSERT_TRUE(RunSurrogate(*st, s));
  ASSERT_TRUE(RunPareto(*st, s));
  auto grid = store::ParetoGrid(*st);
  ASSERT_TRUE(grid) << grid.error();
  ASSERT_EQ(grid->size(), 11u * 11 * 11);
  double top = 0;
  for (const store::ParetoGridRow& r : *grid) {
    ASSERT_GE(r.o2, 0) << "at gap " << r.gap_m << " COR " << r.cor << " Sa " << r.sa_g;
    ASSERT_GE(r.o2_var, 0);
    ASSERT_GE(r.o1_var, 0);
    top = std::max(top, r.o2);
  }
  EXPECT_GT(top, 1000);
  auto fronts = store::ParetoFronts(*st);
  ASSERT_TRUE(fronts);
  ASSERT_FALSE(fronts->empty());
  for (const auto& f : *fronts) EXPECT_GE(f.o2, 0);
  for (const char* out : {"o1", "o2"}) {
    auto m = store::SurrogateModel(*st, out);
    ASSERT_TRUE(m && *m) << out;
    const store::SurrogateModelRow& r = **m;
    EXPECT_EQ(r.transform, std::string(out) == "o2" ? "log1p" : "none");
    EXPECT_EQ(r.back_transform, "median");
    EXPECT_TRUE(std::isfinite(r.q2)) << out;
    ASSERT_TRUE(r.q2_original) << out;
    EXPECT_TRUE(std::isfinite(*r.q2_original));
    ASSERT_TRUE(r.noise) << out;  // stochastic Kriging: 4 records per point
    EXPECT_EQ(r.noise->size(), 15u);
    for (double v : *r.noise) EXPECT_GE(v, 0);
    std::printf("%s: transform %s, Q2 %.4f, Q2 in its units %.4f\n", out, r.transform.c_str(), r.q2,
                *r.q2_original);
  }
  // The model rebuilt from its row predicts what the grid stored, bit for bit.
  auto m2 = LoadSurrogate(*st, "o2");
  ASSERT_TRUE(m2) << m2.error();
  EXPECT_TRUE(m2->latent().stochastic());
  const store::ParetoGridRow& last = grid->back();
  const surrogate::Prediction p =
      m2->Predict((Vec(3) << last.gap_m, last.cor, last.sa_g).finished());
  EXPECT_EQ(p.mean, last.o2);
  EXPECT_EQ(p.variance, last.o2_var);
}

TEST(SurrogateStage, LeaveOneOutPointsAreStoredAndGiveTheStoredQ2) {
  auto st = SyntheticCampaign(":memory:", 4);
  ASSERT_TRUE(RunSurrogate(*st, Stages()));
  auto points = store::LooPoints(*st);
  ASSERT_TRUE(points) << points.error();
  ASSERT_EQ(points->size(), 2u * 15);
  for (const char* out : {"o1", "o2"}) {
    auto m = store::SurrogateModel(*st, out);
    ASSERT_TRUE(m && *m && (*m)->q2_original);
    std::vector<double> y, yhat;
    long inside = 0;
    for (const store::ValidationPointRow& p : *points) {
      if (p.output != out) continue;
      EXPECT_EQ(p.records, 4);
      EXPECT_LE(p.lower, p.predicted);
      EXPECT_LE(p.predicted, p.upper);
      if (std::string(out) == "o2") {
        EXPECT_GE(p.lower, 0);  // log1p: never a negative count
      }
      inside += p.lower <= p.simulated && p.simulated <= p.upper;
      y.push_back(p.simulated);
      yhat.push_back(p.predicted);
    }
    ASSERT_EQ(y.size(), 15u);
    // The stored points are those the stored Q^2 (output's units) was computed from.
    double mean = 0, var = 0, ss = 0;
    for (double v : y) mean += v / 15;
    for (size_t i = 0; i < y.size(); ++i) {
      var += (y[i] - mean) * (y[i] - mean);
      ss += (y[i] - yhat[i]) * (y[i] - yhat[i]);
    }
    EXPECT_NEAR(1 - ss / var, *(*m)->q2_original, 1e-12) << out;
    // How many points the interval holds is the model's quality, reported, not asserted
    // (engine/surrogate's tests check the residual variance itself).
    std::printf("%s: leave-one-out 95 %% interval holds %ld of 15 points\n", out, inside);
  }
  // A refit replaces the points instead of adding to them.
  ASSERT_TRUE(RunSurrogate(*st, Stages()));
  auto again = store::LooPoints(*st);
  ASSERT_TRUE(again);
  EXPECT_EQ(again->size(), 2u * 15);
}

TEST(SurrogateStage, TheUntransformedDeterministicFitOfTheSameDataGoesNegative) {
  // Today's fit (transform none, no noise) on the same campaign: what the transform prevents.
  auto st = SyntheticCampaign(":memory:", 4);
  config::StagesSpec s = Stages();
  s.transform = "none";
  s.stochastic = false;
  ASSERT_TRUE(RunSurrogate(*st, s));
  ASSERT_TRUE(RunPareto(*st, s));
  auto grid = store::ParetoGrid(*st);
  ASSERT_TRUE(grid);
  long negative = 0;
  for (const auto& r : *grid) negative += r.o2 < 0;
  std::printf("untransformed: %ld of %zu grid counts negative\n", negative, grid->size());
  EXPECT_GT(negative, 0);
  auto m = store::SurrogateModel(*st, "o2");
  ASSERT_TRUE(m && *m);
  EXPECT_EQ((*m)->transform, "none");
  EXPECT_FALSE((*m)->noise);  // NULL, not a list of zeros
}

TEST(SurrogateStage, OneRecordPerPointFitsDeterministically) {
  auto st = SyntheticCampaign(":memory:", 1);
  ASSERT_TRUE(RunSurrogate(*st, Stages()));
  auto m = store::SurrogateModel(*st, "o2");
  ASSERT_TRUE(m && *m);
  EXPECT_FALSE((*m)->noise);  // no record-to-record variance to know
  auto l = LoadSurrogate(*st, "o2");
  ASSERT_TRUE(l) << l.error();
  EXPECT_FALSE(l->latent().stochastic());
}

TEST(SurrogateStage, LogOfAZeroCountIsAnErrorNamingTheTransform) {
  auto st = SyntheticCampaign(":memory:", 2);
  config::StagesSpec s = Stages();
  s.transform = "log";
  auto r = RunSurrogate(*st, s);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().find("surrogate (o2): design point"), std::string::npos) << r.error();
  EXPECT_NE(r.error().find("use log1p"), std::string::npos) << r.error();
}

TEST(SurrogateStage, AnOlderDatabaseGainsTheColumnsAndItsModelsReadAsUntransformed) {
  const std::string path = File("older");
  {
    auto st = SyntheticCampaign(path, 2);
    config::StagesSpec s = Stages();
    s.transform = "none";
    s.stochastic = false;
    ASSERT_TRUE(RunSurrogate(*st, s));
  }
  // The table as an older vida made it: without the five columns.
  ASSERT_EQ(testing::RawSql(
                path,
                "CREATE TABLE old AS SELECT output, trend, kernel, theta_json, nugget, sigma2,"
                " beta_json, lower_json, upper_json, inputs_json, outputs_json,"
                " neg_log_likelihood, loo_mse, q2, points, created_at FROM surrogate_models;"
                " DROP TABLE surrogate_models; ALTER TABLE old RENAME TO surrogate_models"),
            "");
  auto st = store::Store::Open(path);
  ASSERT_TRUE(st) << st.error();
  std::string error;
  const auto cols = testing::RawRows(
      path, "SELECT name FROM pragma_table_info('surrogate_models') ORDER BY cid", &error);
  ASSERT_EQ(error, "");
  ASSERT_GE(cols.size(), 5u);
  EXPECT_EQ(cols[cols.size() - 5][0], "transform");
  EXPECT_EQ(cols[cols.size() - 2][0], "q2_original");
  EXPECT_EQ(cols.back()[0], "measure");
  auto m = store::SurrogateModel(**st, "o2");
  ASSERT_TRUE(m && *m) << (m ? "" : m.error());
  EXPECT_EQ((*m)->measure, "n_imp");  // an older vida's O2
  EXPECT_EQ((*m)->transform, "none");
  EXPECT_FALSE((*m)->noise);
  EXPECT_FALSE((*m)->q2_original);
  ASSERT_TRUE(LoadSurrogate(**st, "o2"));
  ASSERT_TRUE(RunPareto(**st, Stages()));
  // Opened again: nothing left to add.
  st->reset();
  ASSERT_TRUE(store::Store::Open(path));
}

TEST(SurrogateStage, TheNewColumnsRoundTripAndNoneStaysNull) {
  auto st = store::Store::Open(":memory:");
  ASSERT_TRUE(st) << st.error();
  store::SurrogateModelRow m;
  m.output = "o2";
  m.trend = "constant";
  m.kernel = "gaussian";
  m.theta = {0.1, 0.2, 0.3};
  m.beta = {1};
  m.lower = {0, 0, 0};
  m.upper = {1, 1, 1};
  m.inputs = {{0, 0, 0}, {1, 1, 1}};
  m.outputs = {0.5, 1.5};
  m.transform = "log1p";
  m.noise = std::vector<double>{1.0 / 3.0, 0};
  m.q2_original = -0.125;
  store::SurrogateModelRow plain = m;
  plain.output = "o1";
  plain.transform = "logit";
  plain.noise.reset();
  plain.q2_original.reset();
  ASSERT_TRUE(store::ReplaceSurrogateModels(**st, {m, plain}));
  ASSERT_TRUE((*st)->Flush());
  auto a = store::SurrogateModel(**st, "o2");
  ASSERT_TRUE(a && *a);
  EXPECT_EQ((*a)->transform, "log1p");
  EXPECT_EQ((*a)->back_transform, "median");
  EXPECT_EQ((*a)->noise, m.noise);  // bit for bit
  EXPECT_EQ((*a)->q2_original, -0.125);
  auto b = store::SurrogateModel(**st, "o1");
  ASSERT_TRUE(b && *b);
  EXPECT_EQ((*b)->transform, "logit");
  EXPECT_FALSE((*b)->noise);
  EXPECT_FALSE((*b)->q2_original);
}

TEST(SurrogateConfig, DefaultsAndKeyedFaults) {
  auto d = config::StagesFromText("stages: {surrogate: {}}\n", "c.yaml");
  ASSERT_TRUE(d) << d.error();
  EXPECT_EQ(d->transform, "log1p");
  EXPECT_EQ(d->o1_transform, "none");
  EXPECT_TRUE(d->stochastic);
  auto g = config::StagesFromText(
      "stages: {surrogate: {transform: log, o1_transform: logit, stochastic: false}}\n", "c.yaml");
  ASSERT_TRUE(g) << g.error();
  EXPECT_EQ(g->transform, "log");
  EXPECT_EQ(g->o1_transform, "logit");
  EXPECT_FALSE(g->stochastic);
  for (const auto& [text, message] : std::vector<std::pair<std::string, std::string>>{
           {"stages: {surrogate: {transform: sqrt}}\n",
            "stages.surrogate.transform: must be none, log1p or log"},
           {"stages: {surrogate: {transform: logit}}\n",
            "stages.surrogate.transform: must be none, log1p or log"},
           {"stages: {surrogate: {o1_transform: log1p}}\n",
            "stages.surrogate.o1_transform: must be none or logit"},
           {"stages: {surrogate: {stochastic: 2}}\n", "stages.surrogate.stochastic: must be true"},
           {"stages: {surrogate: {tranform: log1p}}\n",
            "stages.surrogate.tranform: unknown key, did you mean `transform`?"}}) {
    auto r = config::StagesFromText(text, "c.yaml");
    ASSERT_FALSE(r) << text;
    EXPECT_NE(r.error().find(message), std::string::npos) << r.error();
    EXPECT_NE(r.error().find("c.yaml"), std::string::npos) << r.error();
  }
}

}  // namespace
}  // namespace vida::stages
