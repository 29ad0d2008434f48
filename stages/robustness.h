// The decision's robustness across the variants of a campaign (docs/variants.md): each variant
// ranks the candidate designs by what its fragility stage ranks by (the volume of Eq. 23, or the
// annual rate at the site), and a design's regret under a variant is what choosing it costs if
// that variant is the truth, as a share of the best the variant allows:
//   regret_v(d) = (S_v(d) - min_d' S_v(d')) / min_d' S_v(d').
// The share, not the difference: variants that count impacts differently (or rank by risk) score
// on scales that do not compare, their shares do. A variant *compares* the candidates when it
// scores every one of them; a design's worst-case regret is its largest over the variants that
// compare (none when no variant does), and the robust choice is the design with the smallest
// worst-case regret (Savage's minimax regret) over them.
//
// Pure: no store, no clock.
#pragma once

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "store/stage_tables.h"
#include "store/variants.h"

namespace vida::stages {

struct VariantDecision {
  std::string variant;
  std::vector<store::DesignChoiceRow> designs;  // its design_choice
  // stages.fragility.min_coverage: a design whose fitted cells cover less of its surface has no
  // score (its volume is not comparable with the others', as the variant's own decision says).
  double min_coverage = 0;
};

// The candidates are the designs some variant chooses or ranks first (its leader: the least
// score, chosen or not: a variant whose records do not separate its designs chooses none, and
// still ranks them), and every design that every variant scores; when there are none, every
// design that some variant scores. One row per
// candidate and variant, in the order of the candidates (by gap, then COR) and of `variants`. The
// best a variant allows, and a candidate's rank, are over every design it scores (its own picks and
// the candidates). Designs are matched by (gap, COR).
std::vector<store::RobustnessRow> DecisionRobustness(const std::vector<VariantDecision>& variants);

// The design with the least score under the variant (its rank 1), if it scores any.
std::optional<std::pair<double, double>> Leader(const VariantDecision& v);

// What a design scores under its variant: the annual rate when the variant ranks by risk, else
// the fitted volume; none without one, or when its coverage is below `min_coverage`.
std::optional<double> Score(const store::DesignChoiceRow& d, double min_coverage = 0);
// "risk" or "volume".
std::string ScoreKind(const store::DesignChoiceRow& d);

}  // namespace vida::stages
