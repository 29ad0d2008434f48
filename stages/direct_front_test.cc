// The fronts from simulations (stages/direct_front.h): the grid planned over the campaign's
// box, its fronts equal to a brute-force non-dominated filter of the stored means, and the
// check of a surrogate's front against them.
#include "stages/direct_front.h"

#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "engine/analysis/pareto.h"
#include "stages/surrogate.h"
#include "stages/testing/stage_fixture.h"
#include "store/reads.h"
#include "store/stage_tables.h"

namespace vida::stages {
namespace {

using store::JobRow;

// The two-record campaign of the stage tests with the corners of its design box as campaign jobs
// (no results: only the box is read from them).
std::unique_ptr<store::Store> Campaign() {
  auto s = testing::StageCampaign();
  std::vector<JobRow> corners;
  for (double gap : {0.04, 0.08})
    for (double cor : {0.01, 0.99})
      for (double sa : {0.6, 3.4}) {
        JobRow j;
        j.id = "c" + std::to_string(corners.size());
        j.stage = "campaign";
        j.point_kind = "factorial";
        j.record_hash = "ha";
        j.gap_m = gap;
        j.cor = cor;
        j.sa_g = sa;
        corners.push_back(j);
      }
  EXPECT_EQ(*s->InsertJobs(corners), 8);
  EXPECT_TRUE(s->Flush());
  return s;
}

config::StagesSpec Stages() {
  config::StagesSpec s;
  s.pareto = true;
  s.front_source = config::StagesSpec::FrontSource::kSimulations;
  s.direct_grid = {3, 4, 2};
  return s;
}

// A made-up pair of objectives with a real trade-off (more dissipation, more impacts), and
// (with `spread`) a record-to-record spread, so that the means decide the front.
double O1(const JobRow& j) { return j.cor * (1.1 - j.cor) * j.sa_g / j.gap_m * 1e-3; }
bool spread = true;
long NImp(const JobRow& j) {
  return std::lround(100 * j.cor * j.sa_g + 400 * (0.08 - j.gap_m) +
                     (spread && j.record_hash == "ha" ? 7 : 0));
}

testing::Outcome Made(const JobRow& j) { return {O1(j), NImp(j)}; }

std::vector<JobRow> Pending(store::Store& st) { return testing::PendingOf(st, "direct"); }

// Stores a result for every pending direct job; with `campaign_too`, each also as a
// campaign-stage job with the same result (a surrogate fitted to them).
void RunAll(store::Store& st, bool campaign_too = false) {
  for (const JobRow& j : Pending(st)) {
    testing::StoreResult(st, j, Made);
    if (!campaign_too) continue;
    JobRow c = j;
    c.id = "campaign-" + j.id;
    c.stage = "campaign";
    ASSERT_EQ(*st.InsertJobs({c}), 1);
    testing::StoreResult(st, c, Made);
  }
  ASSERT_TRUE(st.Flush());
}

TEST(DirectFront, PlansTheGridOverTheCampaignBoxOnce) {
  auto st = Campaign();
  auto n = PlanDirectFront(*st, Stages());
  ASSERT_TRUE(n) << n.error();
  EXPECT_EQ(*n, 3 * 4 * 2 * 2);  // points x records
  EXPECT_EQ(*PlanDirectFront(*st, Stages()), 0);
  auto box = store::StageBox(*st, "direct");
  ASSERT_TRUE(box && *box);
  EXPECT_EQ((*box)->gap_lo, 0.04);
  EXPECT_EQ((*box)->gap_hi, 0.08);
  EXPECT_EQ((*box)->cor_hi, 0.99);
  EXPECT_EQ((*box)->sa_lo, 0.6);
  EXPECT_EQ((*box)->sa_hi, 3.4);
  // Each job scales its record to the point's Sa.
  for (const JobRow& j : Pending(*st))
    EXPECT_DOUBLE_EQ(j.scale_factor, j.sa_g / (j.record_hash == "ha" ? 0.5 : 0.25));
  // Nothing planned when the fronts come from the surrogate alone.
  config::StagesSpec surrogate = Stages();
  surrogate.front_source = config::StagesSpec::FrontSource::kSurrogate;
  EXPECT_EQ(*PlanDirectFront(*Campaign(), surrogate), 0);
}

TEST(DirectFront, EqualsABruteForceNonDominatedFilterOfTheMeans) {
  auto st = Campaign();
  ASSERT_TRUE(PlanDirectFront(*st, Stages()));
  RunAll(*st);
  auto lines = RunDirectFront(*st, Stages());
  ASSERT_TRUE(lines) << lines.error();
  EXPECT_EQ(lines->size(), 3u);  // global and two Sa levels
  auto means = store::DesignMeans(*st, "direct");
  ASSERT_TRUE(means);
  ASSERT_EQ(means->size(), 24u);
  auto front = store::DirectFront(*st);
  ASSERT_TRUE(front) << front.error();
  // Brute force: a design is on a front when no other design of its set dominates it.
  auto expected = [&](std::optional<double> level) {
    std::set<std::tuple<double, double, double>> on;
    for (const auto& a : *means) {
      if (level && a.sa_g != *level) continue;
      bool dominated = false;
      for (const auto& b : *means)
        if ((!level || b.sa_g == *level) &&
            analysis::Dominates(b.mean_o1, b.mean_n_imp, a.mean_o1, a.mean_n_imp))
          dominated = true;
      if (!dominated) on.insert({a.gap_m, a.cor, a.sa_g});
    }
    return on;
  };
  auto got = [&](std::optional<double> level) {
    std::set<std::tuple<double, double, double>> on;
    for (const auto& r : *front)
      if (r.sa_level == level) {
        on.insert({r.gap_m, r.cor, r.sa_g});
        EXPECT_EQ(r.records, 2);
      }
    return on;
  };
  EXPECT_EQ(got(std::nullopt), expected(std::nullopt));
  EXPECT_EQ(got(0.6), expected(0.6));
  EXPECT_EQ(got(3.4), expected(3.4));
  EXPECT_GT(got(0.6).size(), 1u);  // a trade-off, not one winner
  // No surrogate configured: nothing to check.
  EXPECT_TRUE(store::FrontChecks(*st)->empty());
}

TEST(DirectFront, ChecksTheSurrogatesFrontOnTheSameGrid) {
  auto st = Campaign();
  ASSERT_TRUE(PlanDirectFront(*st, Stages()));
  // A Kriging model fitted to campaign results at the grid's own points, the same under every
  // record: it interpolates them, so its front on the grid is the simulated one.
  spread = false;
  RunAll(*st, /*campaign_too=*/true);
  spread = true;
  config::StagesSpec s = Stages();
  s.surrogate = true;
  s.front_source = config::StagesSpec::FrontSource::kBoth;
  s.trend = "linear";
  s.starts = 2;
  auto fit = RunSurrogate(*st, s);
  ASSERT_TRUE(fit) << fit.error();
  auto lines = RunDirectFront(*st, s);
  ASSERT_TRUE(lines) << lines.error();
  auto checks = store::FrontChecks(*st);
  ASSERT_TRUE(checks) << checks.error();
  ASSERT_EQ(checks->size(), 3u);
  for (const store::FrontCheckRow& c : *checks) {
    EXPECT_GT(c.hv_direct, 0);
    EXPECT_NEAR(c.hv_surrogate / c.hv_direct, 1.0, 1e-12);
    EXPECT_EQ(c.found, c.direct_size);
    EXPECT_TRUE(c.missed.empty());
    EXPECT_EQ(c.designs, c.sa_level ? 12 : 24);
  }
  // A front it misses: the check names the simulated-front designs the surrogate's lacks.
  auto front = store::DirectFront(*st);
  ASSERT_TRUE(front);
  std::vector<store::FrontCheckRow> one = {(*checks)[0]};
  one[0].found = 0;
  one[0].missed = {{(*front)[0].gap_m, (*front)[0].cor, (*front)[0].sa_g}};
  ASSERT_TRUE(store::ReplaceFrontChecks(*st, one));
  EXPECT_EQ(store::FrontChecks(*st)->at(0).missed, one[0].missed);
  EXPECT_NE((*lines)[0].find("hypervolume"), std::string::npos) << (*lines)[0];
}

TEST(Hypervolume, StaircaseOfTheFront) {
  // Front (O1 up, n_imp up): (1, 10), (2, 20), (4, 40); a dominated point (1.5, 30) adds nothing.
  const std::vector<double> o1 = {2, 1, 1.5, 4}, o2 = {20, 10, 30, 40};
  // Reference (0, 50): 1 x 40 + (2 - 1) x 30 + (4 - 2) x 10.
  EXPECT_DOUBLE_EQ(analysis::Hypervolume(o1, o2, 0, 50), 40 + 30 + 20);
  EXPECT_DOUBLE_EQ(analysis::Hypervolume({1}, {10}, 0, 50), 40);
  EXPECT_DOUBLE_EQ(analysis::Hypervolume({1}, {60}, 0, 50), 0);  // beyond the reference
  EXPECT_DOUBLE_EQ(analysis::Hypervolume({}, {}, 0, 50), 0);
}

}  // namespace
}  // namespace vida::stages
