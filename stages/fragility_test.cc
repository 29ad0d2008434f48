// The fragility stage (stages::RunFragility) on synthetic IDA curves stored in a campaign
// database: what it stores where a threshold is out of reach, automatic against explicit
// thresholds, the bootstrap intervals and their overlap (docs/fragility.md).
#include "stages/fragility.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <random>

#include "engine/analysis/fragility.h"
#include "store/stage_tables.h"
#include "store/store.h"

namespace vida {
namespace {

using store::DesignChoiceRow;
using store::FragilityRow;
using store::FragilitySurfaceRow;

constexpr int kRecords = 12;
const std::vector<double> kSa{0.25, 0.5, 0.75, 1.0, 1.25, 1.5, 1.75, 2.0, 2.5, 3.0};

// A record's impact count at `sa`: 100 k (sa / 0.5)^2, k lognormal over the records (spread
// 0.25) times the design's factor; a design with factor f reaches a threshold at sa / sqrt(f).
long Impacts(double k, double sa) { return std::lround(100 * k * (sa / 0.5) * (sa / 0.5)); }

std::vector<double> RecordFactors() {
  std::mt19937_64 rng(42);
  std::normal_distribution<double> g(0, 1);
  std::vector<double> k;
  for (int r = 0; r < kRecords; ++r) k.push_back(std::exp(0.25 * g(rng)));
  return k;
}

// A campaign whose IDA ran designs with these factors on kRecords records at kSa.
std::unique_ptr<store::Store> Ida(const std::vector<double>& factors) {
  auto s = store::Store::Open(":memory:");
  EXPECT_TRUE(s) << s.error();
  store::CampaignRow c;
  c.name = "fragility";
  c.model_json = c.integrator_json = "{}";
  c.t1_s = c.period_s = 0.23;
  EXPECT_TRUE((*s)->CreateCampaign(c));
  for (int r = 0; r < kRecords; ++r)
    EXPECT_TRUE((*s)->PutRecord({"h" + std::to_string(100 + r), "r" + std::to_string(r) + ".AT2",
                                 "x", "synthetic", 0.01, 3, 0.02, 0.3, 0.6},
                                {1, 2, 3}));
  std::vector<store::IdaDesignRow> designs;
  for (size_t d = 0; d < factors.size(); ++d)
    designs.push_back({static_cast<long>(d), 0.04 + 0.01 * d, 0.5, "config"});
  EXPECT_TRUE(store::ReplaceIdaDesigns(**s, designs));
  const auto k = RecordFactors();
  for (size_t d = 0; d < factors.size(); ++d)
    for (int r = 0; r < kRecords; ++r)
      for (double sa : kSa) {
        store::JobRow j;
        j.id = "d" + std::to_string(d) + "r" + std::to_string(r) + "s" + std::to_string(sa);
        j.stage = "ida";
        j.design_point = static_cast<long>(d);
        j.point_kind = "ida";
        j.record_hash = "h" + std::to_string(100 + r);
        j.gap_m = designs[d].gap_m;
        j.cor = designs[d].cor;
        j.sa_g = sa;
        EXPECT_EQ(*(*s)->InsertJobs({j}), 1);
        store::ResultRow res;
        res.job_seq = *(*s)->JobSeq(j.id);
        res.job_id = j.id;
        res.n_imp = Impacts(k[static_cast<size_t>(r)] * factors[d], sa);
        res.n_contact_steps = 10 * res.n_imp;  // a fixed-step count, ten times as many
        res.worker = "w";
        res.attempts = 1;
        EXPECT_TRUE(*(*s)->Complete(res));
      }
  EXPECT_TRUE((*s)->Flush());
  return std::move(s).value();
}

config::StagesSpec Spec(std::vector<double> thresholds) {
  config::StagesSpec s;
  s.ida = s.fragility = true;
  s.edp = "n_imp";
  s.window = 1;
  s.thresholds = std::move(thresholds);
  s.method = "mle";
  s.bootstrap = 100;
  s.bootstrap_seed = 3;
  return s;
}

TEST(FragilityStage, UnreachableThresholdsStoreNullAndCoverBelowOne) {
  // The largest count is 100 x 1.6 x 36 ~ 6000: thresholds 1e5 and 2e5 are never reached.
  auto st = Ida({1.0});
  ASSERT_TRUE(stages::RunFragility(*st, Spec({100, 200, 400, 800, 1e5, 2e5})));
  auto fits = store::FragilityFits(*st);
  ASSERT_TRUE(fits) << fits.error();
  ASSERT_EQ(fits->size(), 6u);
  for (const FragilityRow& f : *fits) {
    EXPECT_EQ(f.used + f.censored, kRecords);
    EXPECT_EQ(f.method, "mle");
    if (f.threshold > 1e4) {
      EXPECT_EQ(f.median_sa, std::nullopt);
      EXPECT_EQ(f.beta, std::nullopt);
      EXPECT_EQ(f.median_lo, std::nullopt);
      EXPECT_EQ(f.censored, kRecords);
    } else {
      ASSERT_TRUE(f.median_sa) << f.threshold;
      // Every record reaches these thresholds, and their capacities are nested (a record's rises
      // with the threshold): the joint maximum-likelihood fit is then the lognormal's closed form
      // over the records' capacities (the lowest level of kSa at which each record's count
      // reaches the threshold), each median the geometric mean of its threshold's capacities and
      // one beta^2 the pooled mean square over the fitted thresholds, computed here from the k.
      double pooled = 0;
      long n = 0;
      double mean = 0;
      for (double t : {100.0, 200.0, 400.0, 800.0}) {
        std::vector<double> caps;
        for (double k : RecordFactors())
          for (double sa : kSa)
            if (Impacts(k, sa) >= t) {
              caps.push_back(std::log(sa));
              break;
            }
        ASSERT_EQ(caps.size(), static_cast<size_t>(kRecords));
        double m = 0;
        for (double c : caps) m += c / kRecords;
        for (double c : caps) pooled += (c - m) * (c - m);
        n += kRecords;
        if (t == f.threshold) mean = m;
      }
      // Measured: the median within 4e-11, beta within 6e-9 (the solver's tolerance).
      EXPECT_NEAR(*f.median_sa / std::exp(mean), 1.0, 1e-9) << f.threshold;
      EXPECT_NEAR(*f.beta / std::sqrt(pooled / n), 1.0, 1e-7) << f.threshold;
      EXPECT_EQ(f.biased, false);
      ASSERT_TRUE(f.median_lo && f.median_hi);
      EXPECT_LE(*f.median_lo, *f.median_hi);
    }
  }
  auto surface = store::FragilitySurface(*st);
  ASSERT_TRUE(surface) << surface.error();
  ASSERT_EQ(surface->size(), 6 * kSa.size());
  long nulls = 0;
  for (const FragilitySurfaceRow& r : *surface) {
    if (r.threshold > 1e4) {
      EXPECT_EQ(r.p, std::nullopt);  // no fit: NULL, never 0
      EXPECT_EQ(r.observed, 0.0);    // no record reached it: an observed fraction of 0
      ++nulls;
    } else {
      ASSERT_TRUE(r.p);
      EXPECT_GE(*r.p, 0.0);
      EXPECT_LE(*r.p, 1.0);
    }
  }
  // The empirical fractions: at 0.25 g no record has 100 impacts (about 25), at 3 g all have.
  EXPECT_EQ(surface->front().threshold, 100);
  EXPECT_EQ(surface->front().sa_g, kSa.front());
  EXPECT_EQ(surface->front().observed, 0.0);
  EXPECT_EQ((*surface)[kSa.size() - 1].observed, 1.0);
  const auto k = RecordFactors();
  const long at_1g =
      std::count_if(k.begin(), k.end(), [](double x) { return Impacts(x, 1.0) >= 400; });
  EXPECT_EQ((*surface)[2 * kSa.size() + 3].threshold, 400);
  EXPECT_EQ((*surface)[2 * kSa.size() + 3].sa_g, 1.0);
  EXPECT_DOUBLE_EQ(*(*surface)[2 * kSa.size() + 3].observed, at_1g / double(kRecords));
  EXPECT_EQ(nulls, 2 * static_cast<long>(kSa.size()));
  auto choice = store::DesignChoices(*st);
  ASSERT_TRUE(choice) << choice.error();
  ASSERT_EQ(choice->size(), 1u);
  const DesignChoiceRow& c = (*choice)[0];
  // Fitted: the band [100, 800] of [100, 2e5].
  ASSERT_TRUE(c.coverage);
  EXPECT_NEAR(*c.coverage, 700.0 / (2e5 - 100), 1e-12);
  ASSERT_TRUE(c.fitted_volume);
  // 0.35 % of its surface: too little to choose it on (stages.fragility.min_coverage 50 %).
  EXPECT_FALSE(c.chosen);
  EXPECT_EQ(c.decision, "none");
  ASSERT_TRUE(c.reason);
  EXPECT_NE(c.reason->find("rests on 0.35 % of its surface, below stages.fragility.min_coverage"),
            std::string::npos)
      << *c.reason;
  ASSERT_TRUE(c.volume_lo && c.volume_hi);
  EXPECT_LT(*c.volume_lo, *c.volume_hi);
  EXPECT_EQ(c.resamples, 100);
  // The volume is that of the fitted rows alone.
  std::vector<std::vector<double>> rows;
  for (const FragilitySurfaceRow& r : *surface)
    if (r.threshold < 1e4) {
      if (r.sa_g == kSa.front()) rows.emplace_back();
      rows.back().push_back(*r.p);
    }
  EXPECT_NEAR(*c.fitted_volume / analysis::SurfaceVolume(kSa, {100, 200, 400, 800}, rows), 1.0,
              1e-12);
}

TEST(FragilityStage, AutomaticThresholdsLieInsideTheIdaRange) {
  auto st = Ida({1.0, 0.5});
  config::StagesSpec spec = Spec({});
  spec.threshold_levels = 8;
  ASSERT_TRUE(stages::RunFragility(*st, spec));
  // The rule, recomputed from every record's largest count under each design (window 1: no
  // smoothing; the counts grow with Sa, so the largest is at the top level).
  const auto k = RecordFactors();
  std::vector<std::vector<double>> maxima;
  for (double f : {1.0, 0.5}) {
    maxima.emplace_back();
    for (double kr : k) maxima.back().push_back(static_cast<double>(Impacts(kr * f, kSa.back())));
  }
  const auto want = analysis::AutomaticThresholds(maxima, 8);
  ASSERT_TRUE(want);
  auto fits = store::FragilityFits(*st);
  ASSERT_TRUE(fits) << fits.error();
  ASSERT_EQ(fits->size(), 16u);
  for (size_t j = 0; j < 8; ++j) {
    EXPECT_DOUBLE_EQ((*fits)[j].threshold, (*want)[j]);
    EXPECT_DOUBLE_EQ((*fits)[8 + j].threshold, (*want)[j]);
  }
  // Inside the range of both designs: every threshold has a fit, every surface is covered.
  for (const FragilityRow& f : *fits) {
    EXPECT_TRUE(f.median_sa) << f.design << " " << f.threshold;
    EXPECT_GE(f.used, analysis::kMinObserved);
  }
  auto choice = store::DesignChoices(*st);
  ASSERT_TRUE(choice);
  EXPECT_EQ((*choice)[0].coverage, 1.0);
  EXPECT_EQ((*choice)[1].coverage, 1.0);
  EXPECT_TRUE((*choice)[1].chosen);  // half the impacts: the smaller volume
  // Explicit thresholds are used as given.
  ASSERT_TRUE(stages::RunFragility(*st, Spec({150, 300, 450})));
  fits = store::FragilityFits(*st);
  ASSERT_EQ(fits->size(), 6u);
  EXPECT_EQ((*fits)[0].threshold, 150);
  EXPECT_EQ((*fits)[1].threshold, 300);
  EXPECT_EQ((*fits)[2].threshold, 450);
}

// fragility.sa_range: the volume spans the stated intensities (its ends and the levels inside,
// each fit evaluated there), and its mean probability is the volume over the fitted area.
TEST(FragilityStage, TheVolumeSpansTheStatedSaRange) {
  auto st = Ida({1.0, 0.5});
  for (const auto& range : {std::pair{0.6, 2.0}, std::pair{0.1, 4.0}}) {
    config::StagesSpec spec = Spec({150, 300, 450});
    spec.sa_range = range;
    ASSERT_TRUE(stages::RunFragility(*st, spec));
    auto fits = store::FragilityFits(*st);
    auto choice = store::DesignChoices(*st);
    ASSERT_TRUE(fits && choice);
    std::vector<double> grid{range.first};
    for (double sa : kSa)
      if (sa > range.first && sa < range.second) grid.push_back(sa);
    grid.push_back(range.second);
    for (const DesignChoiceRow& c : *choice) {
      // The trapezoidal volume of the stored fits over that grid, by hand.
      std::vector<std::vector<double>> p;
      std::vector<double> thr;
      for (const FragilityRow& f : *fits) {
        if (f.design != c.design) continue;
        ASSERT_TRUE(f.median_sa && f.beta);
        thr.push_back(f.threshold);
        p.emplace_back();
        for (double sa : grid)
          p.back().push_back(analysis::FragilityAt({*f.median_sa, *f.beta}, sa));
      }
      const double want = analysis::SurfaceVolume(grid, thr, p);
      ASSERT_TRUE(c.fitted_volume && c.mean_probability && c.sa_lo && c.sa_hi);
      EXPECT_NEAR(*c.fitted_volume, want, 1e-12 * want) << c.design;
      EXPECT_EQ(*c.sa_lo, range.first);
      EXPECT_EQ(*c.sa_hi, range.second);
      const double area = (range.second - range.first) * (thr.back() - thr.front());
      EXPECT_NEAR(*c.mean_probability, want / area, 1e-12);
      EXPECT_EQ(c.coverage, 1.0);
    }
  }
  // Without a range: the IDA's own levels.
  ASSERT_TRUE(stages::RunFragility(*st, Spec({150, 300, 450})));
  auto choice = store::DesignChoices(*st);
  ASSERT_TRUE(choice);
  EXPECT_EQ((*choice)[0].sa_lo, kSa.front());
  EXPECT_EQ((*choice)[0].sa_hi, kSa.back());
}

// Each EDP is read from its own column: n_contact_steps at ten times the thresholds gives the
// fits of n_imp (the fixture stores ten times n_imp), and an EDP is never read as another.
TEST(FragilityStage, TheEdpIsReadFromItsOwnColumn) {
  auto st = Ida({1.0, 0.5});
  ASSERT_TRUE(stages::RunFragility(*st, Spec({150, 300, 450})));
  auto by_imp = store::FragilityFits(*st);
  config::StagesSpec spec = Spec({1500, 3000, 4500});
  spec.edp = "n_contact_steps";
  ASSERT_TRUE(stages::RunFragility(*st, spec));
  auto by_steps = store::FragilityFits(*st);
  ASSERT_TRUE(by_imp && by_steps);
  ASSERT_EQ(by_imp->size(), by_steps->size());
  for (size_t i = 0; i < by_imp->size(); ++i) {
    ASSERT_TRUE((*by_imp)[i].median_sa && (*by_steps)[i].median_sa);
    EXPECT_EQ(*(*by_steps)[i].median_sa, *(*by_imp)[i].median_sa) << i;
    EXPECT_EQ((*by_steps)[i].threshold, 10 * (*by_imp)[i].threshold);
  }
}

TEST(FragilityStage, TheChoiceSaysWhenIntervalsOverlap) {
  // Designs 0 and 1 differ by 2 %, design 2 has a third of the impacts: 2 is chosen and its
  // interval is clear of the others'; with design 2 gone, 0 and 1 overlap.
  auto st = Ida({1.0, 1.02, 0.33});
  const auto spec = Spec({100, 200, 300, 400, 500});
  ASSERT_TRUE(stages::RunFragility(*st, spec));
  auto choice = store::DesignChoices(*st);
  ASSERT_TRUE(choice);
  ASSERT_EQ(choice->size(), 3u);
  EXPECT_TRUE((*choice)[2].chosen);
  EXPECT_EQ((*choice)[2].overlaps, false);
  EXPECT_EQ((*choice)[0].overlaps, false);
  EXPECT_EQ((*choice)[1].overlaps, false);
  EXPECT_EQ((*choice)[2].smallest_share, 1.0);  // the least volume in every resample
  EXPECT_EQ((*choice)[0].smallest_share, 0.0);
  const auto first = *choice;
  // Seeded: a re-run stores the same intervals.
  ASSERT_TRUE(stages::RunFragility(*st, spec));
  EXPECT_EQ(store::DesignChoices(*st)->at(2).volume_lo, first[2].volume_lo);
  auto close = Ida({1.0, 1.02});
  ASSERT_TRUE(stages::RunFragility(*close, spec));
  choice = store::DesignChoices(*close);
  ASSERT_TRUE(choice);
  // Design 1 has 2 % more impacts: design 0 is the least, but the intervals overlap, so no design
  // is chosen, and every row says why.
  EXPECT_FALSE((*choice)[0].chosen);
  EXPECT_FALSE((*choice)[1].chosen);
  for (const DesignChoiceRow& c : *choice) {
    EXPECT_EQ(c.decision, "none");
    ASSERT_TRUE(c.reason);
    EXPECT_NE(c.reason->find("design 0 (the least, volume"), std::string::npos) << *c.reason;
    EXPECT_NE(c.reason->find("interval overlaps that of design 1"), std::string::npos) << *c.reason;
  }
  EXPECT_EQ((*choice)[0].overlaps, true);
  EXPECT_EQ((*choice)[1].overlaps, true);
  // Yet paired, resample by resample over the same records, design 1 (the same records' counts
  // times 1.02) is never the smaller: what the marginal intervals cannot tell apart, the pairs do.
  EXPECT_EQ((*choice)[0].smallest_share, 1.0);
  EXPECT_EQ((*choice)[1].smallest_share, 0.0);
}

TEST(FragilityStage, AResampleWithoutAVolumeDoesNotCountAgainstItsDesign) {
  // Design 1 has 0.3 of the impacts: only a few records reach 1200 to 1400, so some resamples
  // draw too few of them to fit it. Where it has a volume it is the smaller one; the
  // resamples where it has none do not compare the designs.
  auto st = Ida({1.0, 0.3});
  ASSERT_TRUE(stages::RunFragility(*st, Spec({1200, 1300, 1400})));
  auto choice = store::DesignChoices(*st);
  ASSERT_TRUE(choice);
  ASSERT_TRUE((*choice)[1].chosen);
  EXPECT_EQ((*choice)[0].resamples, 100);
  EXPECT_LT((*choice)[1].resamples, 95);
  EXPECT_GT((*choice)[1].resamples, 50);
  EXPECT_EQ((*choice)[1].smallest_share, 1.0);
  EXPECT_EQ((*choice)[0].smallest_share, 0.0);
}

TEST(FragilityStage, ADesignWithoutAFittedCellHasNoVolumeAndIsNotChosen) {
  // Design 1 has a hundredth of the impacts: it never reaches 1000 or more.
  auto st = Ida({1.0, 0.01});
  auto spec = Spec({1000, 2000, 3000});
  spec.bootstrap = 0;
  ASSERT_TRUE(stages::RunFragility(*st, spec));
  auto choice = store::DesignChoices(*st);
  ASSERT_TRUE(choice);
  // bootstrap: 0, so no interval says the least volume is not chance: no decision.
  EXPECT_FALSE((*choice)[0].chosen);
  EXPECT_EQ((*choice)[0].decision, "none");
  EXPECT_NE((*choice)[0].reason.value_or("").find("has no interval"), std::string::npos);
  EXPECT_EQ((*choice)[0].volume_lo, std::nullopt);
  EXPECT_EQ((*choice)[0].overlaps, std::nullopt);
  EXPECT_EQ((*choice)[0].smallest_share, std::nullopt);
  EXPECT_FALSE((*choice)[1].chosen);
  EXPECT_EQ((*choice)[1].fitted_volume, std::nullopt);
  EXPECT_EQ((*choice)[1].coverage, 0.0);
}

// With the site's hazard stored (a power law k0 Sa^-k), the stage writes each fitted threshold's
// annual rate, which for a lognormal fragility is k0 X_m^-k exp(k^2 beta^2 / 2); the designs are
// then ranked by risk, and the curves of each design never cross (one beta, medians in order).
TEST(FragilityStage, RiskAtTheSiteIsTheClosedFormAndRanksTheDesigns) {
  auto st = Ida({1.0, 0.5});
  const double k0 = 2e-4, k = 2.5;
  std::vector<store::HazardPoint> hazard;
  for (double sa : {0.1, 0.5, 1.0, 2.0, 4.0}) hazard.push_back({sa, k0 * std::pow(sa, -k)});
  ASSERT_TRUE(store::ReplaceHazardCurve(*st, hazard, "test"));
  ASSERT_TRUE(stages::RunFragility(*st, Spec({100, 200, 400, 800})));
  auto fits = store::FragilityFits(*st);
  auto risk = store::RiskRows(*st);
  ASSERT_TRUE(fits && risk);
  ASSERT_EQ(risk->size(), fits->size());
  std::map<long, double> summed;
  for (size_t i = 0; i < fits->size(); ++i) {
    const FragilityRow& f = (*fits)[i];
    const store::RiskRow& r = (*risk)[i];
    ASSERT_EQ(r.design, f.design);
    ASSERT_TRUE(f.median_sa && r.annual_rate) << f.threshold;
    const double expected =
        k0 * std::pow(*f.median_sa, -k) * std::exp(0.5 * k * k * *f.beta * *f.beta);
    EXPECT_NEAR(*r.annual_rate / expected, 1.0, 1e-12) << f.design << " " << f.threshold;
    EXPECT_NEAR(*r.return_period_years, 1 / *r.annual_rate, 1e-9 / *r.annual_rate);
    EXPECT_NEAR(*r.p_50_years, 1 - std::exp(-50 * *r.annual_rate), 1e-15);
    ASSERT_TRUE(r.rate_lo && r.rate_hi);
    EXPECT_LE(*r.rate_lo, *r.rate_hi);
    summed[f.design] += *r.annual_rate;
    if (i > 0 && (*fits)[i - 1].design == f.design) {
      EXPECT_EQ(*f.beta, *(*fits)[i - 1].beta);            // one beta per design
      EXPECT_GE(*f.median_sa, *(*fits)[i - 1].median_sa);  // medians in order
    }
  }
  auto choice = store::DesignChoices(*st);
  ASSERT_TRUE(choice);
  for (const DesignChoiceRow& c : *choice) {
    EXPECT_EQ(c.choose_by, "risk");
    ASSERT_TRUE(c.annual_rate);
    EXPECT_NEAR(*c.annual_rate / summed[c.design], 1.0, 1e-12);
  }
  // Half the impacts: the lower risk. Chosen only if its coverage and interval allow it.
  EXPECT_LT(*(*choice)[1].annual_rate, *(*choice)[0].annual_rate);
  EXPECT_EQ((*choice)[1].chosen, (*choice)[1].decision == std::optional<std::string>("chosen"));
  EXPECT_FALSE((*choice)[0].chosen);
}

// Ranking by risk needs the site's hazard: asked for without one, the stage refuses as bad input.
TEST(FragilityStage, ChoosingByRiskWithoutAHazardIsRefused) {
  auto st = Ida({1.0});
  auto spec = Spec({100, 200});
  spec.choose_by = "risk";
  auto r = stages::RunFragility(*st, spec);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.code(), ErrorCode::kBadInput);
}
}  // namespace
}  // namespace vida
