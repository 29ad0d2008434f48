#include "stages/robustness.h"

#include <gtest/gtest.h>

namespace vida::stages {
namespace {

store::DesignChoiceRow Design(double gap, double cor, std::optional<double> volume, bool chosen) {
  store::DesignChoiceRow d;
  d.gap_m = gap;
  d.cor = cor;
  d.fitted_volume = volume;
  d.chosen = chosen;
  d.choose_by = "volume";
  return d;
}

const store::RobustnessRow& Row(const std::vector<store::RobustnessRow>& rows, double gap,
                                const std::string& variant) {
  for (const store::RobustnessRow& r : rows)
    if (r.gap_m == gap && r.variant == variant) return r;
  ADD_FAILURE() << "no row for gap " << gap << " under " << variant;
  static const store::RobustnessRow none;
  return none;
}

// Two variants that choose differently: A's choice (gap 0.06) costs 10 % under B, B's choice
// (gap 0.08) costs 50 % under A, so A's is the robust one. A design that only A ran, and that
// nobody chose or ranks first (0.04), is not a candidate: it has no rows, but it counts in A's
// ranks. B's thin design (0.03, scored below its coverage limit) counts for nothing.
TEST(DecisionRobustness, TheRobustChoiceHasTheSmallestWorstCaseRegret) {
  store::DesignChoiceRow thin = Design(0.03, 0.5, 10, false);
  thin.coverage = 0.2;
  const std::vector<VariantDecision> v = {
      {"A",
       {Design(0.04, 0.5, 110, false), Design(0.06, 0.5, 100, true),
        Design(0.08, 0.5, 150, false)}},
      {"B", {thin, Design(0.06, 0.5, 220, false), Design(0.08, 0.5, 200, true)}, 0.5},
  };
  const auto rows = DecisionRobustness(v);
  ASSERT_EQ(rows.size(), 4u);  // 2 candidates x 2 variants
  EXPECT_DOUBLE_EQ(*Row(rows, 0.06, "A").regret, 0.0);
  EXPECT_DOUBLE_EQ(*Row(rows, 0.06, "B").regret, 0.1);
  EXPECT_DOUBLE_EQ(*Row(rows, 0.08, "A").regret, 0.5);
  EXPECT_DOUBLE_EQ(*Row(rows, 0.08, "B").regret, 0.0);
  EXPECT_EQ(*Row(rows, 0.06, "A").rank, 1);
  EXPECT_EQ(*Row(rows, 0.06, "B").rank, 2);
  EXPECT_EQ(*Row(rows, 0.08, "A").rank, 3);
  EXPECT_EQ(*Row(rows, 0.08, "B").rank, 1);
  EXPECT_DOUBLE_EQ(*Row(rows, 0.06, "A").worst_regret, 0.1);
  EXPECT_DOUBLE_EQ(*Row(rows, 0.08, "B").worst_regret, 0.5);
  EXPECT_TRUE(Row(rows, 0.06, "A").robust);
  EXPECT_TRUE(Row(rows, 0.06, "B").robust);
  EXPECT_FALSE(Row(rows, 0.08, "A").robust);
  EXPECT_EQ(*Row(rows, 0.06, "B").chosen_by, "A");
  EXPECT_EQ(*Row(rows, 0.08, "A").chosen_by, "B");
  EXPECT_DOUBLE_EQ(*Row(rows, 0.06, "B").score, 220);
}

// A variant that does not score every candidate does not compare them: the worst case is over
// the variants that do, and the design that variant leaves unscored may still be the robust one.
TEST(DecisionRobustness, AVariantThatScoresSomeCandidatesOnlyDoesNotDecide) {
  const std::vector<VariantDecision> v = {
      {"A", {Design(0.06, 0.5, 100, true), Design(0.08, 0.5, 101, false)}},
      {"B", {Design(0.06, 0.5, std::nullopt, false), Design(0.08, 0.5, 300, true)}},
      {"C", {Design(0.06, 0.5, 120, false), Design(0.08, 0.5, 100, true)}},
  };
  const auto rows = DecisionRobustness(v);
  EXPECT_FALSE(Row(rows, 0.06, "B").score);
  EXPECT_FALSE(Row(rows, 0.06, "B").compares);
  EXPECT_FALSE(Row(rows, 0.08, "B").compares);  // a variant compares all or none
  EXPECT_TRUE(Row(rows, 0.08, "A").compares);
  EXPECT_DOUBLE_EQ(*Row(rows, 0.06, "A").worst_regret, 0.2);   // C's, not B's
  EXPECT_DOUBLE_EQ(*Row(rows, 0.08, "C").worst_regret, 0.01);  // A's
  EXPECT_TRUE(Row(rows, 0.08, "A").robust);
  // No variant compares: no worst case, no robust choice.
  const auto none = DecisionRobustness(
      {{"A", {Design(0.06, 0.5, 100, true), Design(0.08, 0.5, std::nullopt, false)}},
       {"B", {Design(0.06, 0.5, std::nullopt, false), Design(0.08, 0.5, 100, true)}}});
  ASSERT_EQ(none.size(), 4u);
  for (const store::RobustnessRow& r : none) {
    EXPECT_FALSE(r.worst_regret);
    EXPECT_FALSE(r.robust);
  }
}

// No variant chooses (every decision "none"): every design scored somewhere is a candidate, and
// the one with the smallest worst case is still named.
TEST(DecisionRobustness, WithoutAnyChoiceEveryScoredDesignIsACandidate) {
  const std::vector<VariantDecision> v = {
      {"A", {Design(0.06, 0.5, 100, false), Design(0.08, 0.5, 120, false)}},
      {"B", {Design(0.06, 0.5, 130, false), Design(0.08, 0.5, 100, false)}},
  };
  const auto rows = DecisionRobustness(v);
  ASSERT_EQ(rows.size(), 4u);
  EXPECT_FALSE(Row(rows, 0.06, "A").chosen_by);
  EXPECT_TRUE(Row(rows, 0.08, "A").robust);  // worst 0.2 against 0.3
}

// A variant that chooses none (its records do not separate its designs) still ranks them: its
// leader is a candidate, scored under every variant.
TEST(DecisionRobustness, AVariantsLeaderIsACandidateThoughItChoseNone) {
  const std::vector<VariantDecision> v = {
      {"A", {Design(0.06, 0.5, 100, true), Design(0.08, 0.5, 120, false)}},
      {"B",
       {Design(0.06, 0.5, 130, false), Design(0.08, 0.5, 100, false),
        Design(0.04, 0.5, 101, false)}},
  };
  const auto rows = DecisionRobustness(v);
  ASSERT_EQ(rows.size(), 4u);  // 0.06 (A's choice) and 0.08 (B's leader), not 0.04
  EXPECT_FALSE(Row(rows, 0.08, "B").chosen_by);
  EXPECT_EQ(*Row(rows, 0.08, "B").rank, 1);
  EXPECT_TRUE(Row(rows, 0.08, "A").robust);  // worst 0.2 against 0.3
  EXPECT_TRUE(Leader(v[1]) == std::pair(0.08, 0.5));
}

// A design every variant scores is a candidate though none chose it or ranks it first: it may be
// the one that costs least at worst. One that a variant ran but cannot score is not: it would
// take that variant out of the comparison.
TEST(DecisionRobustness, ADesignEveryVariantRanIsACandidate) {
  const std::vector<VariantDecision> v = {
      {"A",
       {Design(0.04, 0.5, 100, true), Design(0.06, 0.5, 105, false),
        Design(0.08, 0.5, 200, false)}},
      {"B",
       {Design(0.04, 0.5, 200, false), Design(0.06, 0.5, 105, false),
        Design(0.08, 0.5, 100, true)}},
  };
  const auto rows = DecisionRobustness(v);
  ASSERT_EQ(rows.size(), 6u);
  EXPECT_FALSE(Row(rows, 0.06, "A").chosen_by);
  EXPECT_TRUE(Row(rows, 0.06, "A").robust);  // +5 % at worst, against +100 % for either choice
  EXPECT_DOUBLE_EQ(*Row(rows, 0.06, "B").worst_regret, 0.05);
  std::vector<VariantDecision> w = v;
  w[0].designs.push_back(Design(0.07, 0.5, 90, false));
  w[0].designs.push_back(Design(0.05, 0.5, 300, false));
  w[1].designs.push_back(Design(0.07, 0.5, 200, false));
  w[1].designs.push_back(Design(0.05, 0.5, std::nullopt, false));
  const auto more = DecisionRobustness(w);
  EXPECT_EQ(more.size(), 8u);  // + 0.07, A's leader now; not 0.05, which B cannot score
  EXPECT_DOUBLE_EQ(*Row(more, 0.07, "B").worst_regret, 1.0);
  EXPECT_TRUE(Row(more, 0.06, "A").compares);
  EXPECT_TRUE(Row(more, 0.06, "A").robust);
}

// A variant that ranks by risk scores the annual rate, not the volume.
TEST(DecisionRobustness, AVariantRankingByRiskScoresTheAnnualRate) {
  store::DesignChoiceRow a = Design(0.06, 0.5, 100, true), b = Design(0.08, 0.5, 50, false);
  a.choose_by = b.choose_by = "risk";
  a.annual_rate = 1e-3;
  b.annual_rate = 2e-3;
  const auto rows = DecisionRobustness(
      {{"R", {a, b}}, {"V", {Design(0.06, 0.5, 100, false), Design(0.08, 0.5, 50, true)}}});
  EXPECT_EQ(Row(rows, 0.06, "R").score_kind, "risk");
  EXPECT_DOUBLE_EQ(*Row(rows, 0.08, "R").regret, 1.0);
  EXPECT_DOUBLE_EQ(*Row(rows, 0.06, "V").regret, 1.0);
  EXPECT_DOUBLE_EQ(*Row(rows, 0.06, "R").worst_regret, 1.0);
}

}  // namespace
}  // namespace vida::stages
