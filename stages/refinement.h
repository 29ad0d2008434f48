// Adaptive refinement of the surrogate (surrogate: {refine: {budget, batch, target_q2}}):
// rounds of `batch` new design points where the surrogate is uncertain near its
// front, simulated under every campaign record as campaign jobs (point kind "refine"), until
// the surrogate's Q^2 reaches `target_q2` or `budget` points were added.
//
// A round judges the surrogate by the smaller Q^2 of its two outputs, out of sample when the
// validation stage has run (surrogate_validation), else leave-one-out (surrogate_models), both
// in the fitted space. It picks the new points from 4000 uniform candidates in the campaign's
// box (seeded by the round) by the score
//   (s1^2 / v1 + s2^2 / v2) * P(non-dominated),
// the latent predictive variances s_k^2 of the two outputs over the variances v_k of their
// fitted point values, times the probability that the candidate is dominated by none of the
// predicted front's points (each output normal and independent: the product over the front of
// 1 - Phi((mu1_f - mu1) / s1) Phi((mu2 - mu2_f) / s2)), greedily, no two of a round closer than
// 0.1 in the unit cube. Each round is a row of surrogate_refinement; the points are jobs, so a
// re-run resumes with the points already added counted against the budget.
#pragma once

#include <string>

#include "config/campaign_config.h"
#include "store/stage_tables.h"
#include "store/store.h"

namespace vida::stages {

// Judges the current surrogate and, unless the target or the budget is reached, inserts the
// next round's jobs. Returns the round (added 0 and `stop` set when refinement ends).
Expected<store::RefinementRow> PlanRefinement(store::Store& st, const config::StagesSpec& s);

}  // namespace vida::stages
