// The surrogate checked against new simulations (stages/validation.h): a surrogate of a
// function the CCD can follow passes; one of a sharp ridge between the CCD's levels is warned
// about; the designs are the maximin Latin hypercube in the campaign's box.
#include "stages/validation.h"

#include <gtest/gtest.h>

#include <cmath>

#include "engine/design/design.h"
#include "stages/refinement.h"
#include "stages/surrogate.h"
#include "stages/testing/stage_fixture.h"
#include "store/reads.h"
#include "store/stage_tables.h"

namespace vida::stages {
namespace {

std::vector<std::array<double, 3>> Ccd() {
  std::vector<std::array<double, 3>> out;
  for (const design::Point& p : design::CentralComposite({0.04, 0.08}, {0.01, 0.99}, {0.6, 3.4},
                                                         design::CcdVariant::kFaceCentred, 0, 1))
    out.push_back({p.gap, p.cor, p.sa});
  return out;
}

// Smooth in every factor (its log1p count nearly linear), records 10 % apart.
testing::Outcome Smooth(const store::JobRow& j) {
  const double n =
      std::exp(2 + 1.2 * j.sa_g - 15 * j.gap_m + j.cor) * (j.record_hash == "ha" ? 1.0 : 1.1);
  return {0.01 + 0.02 * j.cor * (1 - j.cor) + 0.003 * j.sa_g, std::lround(n)};
}

// A ridge in COR at 0.3, 0.1 wide: the CCD's levels 0.01, 0.5 and 0.99 never see it.
testing::Outcome Ridge(const store::JobRow& j) {
  const double r = std::exp(-std::pow((j.cor - 0.3) / 0.1, 2));
  return {0.01 + 0.05 * r, std::lround(10 + 2000 * r * j.sa_g)};
}

config::StagesSpec Stages() {
  config::StagesSpec s;
  s.surrogate = true;
  s.starts = 3;
  s.validation = true;
  s.validation_points = 20;
  return s;
}

std::vector<store::ValidationRow> Validate(const testing::OutcomeOf& f,
                                           std::vector<std::string>* log) {
  auto st = testing::StageCampaign();
  testing::CampaignResults(*st, Ccd(), f);
  const config::StagesSpec s = Stages();
  auto fit = RunSurrogate(*st, s);
  EXPECT_TRUE(fit) << fit.error();
  auto n = PlanValidation(*st, s);
  EXPECT_TRUE(n) << n.error();
  EXPECT_EQ(*n, 20 * 2);  // designs x records
  EXPECT_EQ(*PlanValidation(*st, s), 0);
  for (const store::JobRow& j : testing::PendingOf(*st, "validation")) {
    EXPECT_DOUBLE_EQ(j.scale_factor, j.sa_g / (j.record_hash == "ha" ? 0.5 : 0.25));
    testing::StoreResult(*st, j, f);
  }
  EXPECT_TRUE(st->Flush());
  auto lines = RunValidation(*st, s);
  EXPECT_TRUE(lines) << lines.error();
  if (lines) *log = *lines;
  auto points = store::ValidationPoints(*st);
  EXPECT_TRUE(points);
  EXPECT_EQ(points->size(), 40u);  // 20 per output
  for (const store::ValidationPointRow& p : *points) {
    EXPECT_LE(p.lower, p.predicted);
    EXPECT_LE(p.predicted, p.upper);
    EXPECT_EQ(p.records, 2);
    if (p.output == "o2") {
      EXPECT_GE(p.lower, 0);  // a count's interval stays at or above 0
    }
  }
  return *store::Validation(*st);
}

TEST(Validation, ASurrogateOfASmoothFunctionPasses) {
  std::vector<std::string> log;
  const auto rows = Validate(Smooth, &log);
  ASSERT_EQ(rows.size(), 2u);
  for (const store::ValidationRow& r : rows) {
    SCOPED_TRACE(r.output);
    EXPECT_EQ(r.points, 20);
    EXPECT_EQ(r.records, 40);
    ASSERT_TRUE(r.q2);
    EXPECT_GT(*r.q2, 0.95);
    EXPECT_GE(r.coverage, 0.8);
    EXPECT_FALSE(r.warning) << *r.warning;
  }
  EXPECT_EQ(rows[1].transform, "log1p");
  ASSERT_EQ(log.size(), 2u);
  EXPECT_EQ(log[1].find("WARNING"), std::string::npos) << log[1];
}

TEST(Validation, ARidgeTheCcdCannotSeeIsWarnedAbout) {
  std::vector<std::string> log;
  const auto rows = Validate(Ridge, &log);
  ASSERT_EQ(rows.size(), 2u);
  for (const store::ValidationRow& r : rows) {
    SCOPED_TRACE(r.output);
    ASSERT_TRUE(r.warning);
    EXPECT_TRUE((r.q2 && *r.q2 < kWarnQ2) || r.coverage < kWarnCoverage);
  }
  EXPECT_EQ(log[0].rfind("WARNING: the o1 surrogate", 0), 0u) << log[0];
}

}  // namespace
}  // namespace vida::stages

namespace vida::stages {
namespace {

// The smaller validation Q^2 of the two outputs (fitted space).
double SmallerQ2(store::Store& st) {
  double q = 1e9;
  const auto rows = store::Validation(st);
  EXPECT_TRUE(rows) << rows.error();
  for (const store::ValidationRow& v : *rows) q = std::min(q, v.q2.value_or(-1e9));
  return q;
}

TEST(Refinement, RaisesTheValidationQ2OnARidgeAndStopsAtTheBudget) {
  auto st = testing::StageCampaign();
  testing::CampaignResults(*st, Ccd(), Ridge);
  config::StagesSpec s = Stages();
  s.refine = true;
  s.refine_budget = 24;
  s.refine_batch = 8;
  s.refine_target_q2 = 0.999;  // out of reach: the budget stops it
  ASSERT_TRUE(PlanValidation(*st, s));
  for (const store::JobRow& j : testing::PendingOf(*st, "validation"))
    testing::StoreResult(*st, j, Ridge);
  ASSERT_TRUE(st->Flush());
  auto fit = [&] {
    ASSERT_TRUE(RunSurrogate(*st, s));
    ASSERT_TRUE(RunValidation(*st, s));
  };
  fit();
  const double before = SmallerQ2(*st);
  std::vector<store::RefinementRow> rounds;
  for (int guard = 0; guard < 10; ++guard) {
    auto r = PlanRefinement(*st, s);
    ASSERT_TRUE(r) << r.error();
    rounds.push_back(*r);
    if (r->added == 0) break;
    const auto jobs = testing::PendingOf(*st, "campaign");
    EXPECT_EQ(static_cast<long>(jobs.size()), r->added * 2);  // points x records
    for (const store::JobRow& j : jobs) {
      EXPECT_EQ(j.point_kind, "refine");
      testing::StoreResult(*st, j, Ridge);
    }
    ASSERT_TRUE(st->Flush());
    fit();
  }
  // Three rounds of 8, then the stop.
  ASSERT_EQ(rounds.size(), 4u);
  EXPECT_EQ(rounds[2].total, 24);
  EXPECT_EQ(rounds[3].added, 0);
  EXPECT_EQ(rounds[3].stop, "budget spent");
  EXPECT_EQ(*store::DistinctPoints(*st, "campaign", "refine"), 24);
  EXPECT_EQ(store::RefinementRounds(*st)->size(), 4u);
  // Measured: the smaller validation Q^2 goes from -0.300 (the CCD never sees the ridge) to
  // 0.988.
  const double after = SmallerQ2(*st);
  EXPECT_LT(before, kWarnQ2);
  EXPECT_GT(after, 0.9) << "before " << before;
  // A re-run resumes: the budget is spent, nothing more is planned.
  auto again = PlanRefinement(*st, s);
  ASSERT_TRUE(again);
  EXPECT_EQ(again->added, 0);
  EXPECT_EQ(again->round, 5);
}

}  // namespace
}  // namespace vida::stages
