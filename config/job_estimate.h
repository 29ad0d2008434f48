// How many jobs a campaign file asks for, stage by stage, before anything runs: what
// `vida check` prints and what LoadCampaign bounds (kMaxJobs), so that `vida check` refuses
// what `vida run` could not do.
#pragma once

#include <string>

#include "config/campaign_config.h"

namespace vida::config {

// The most jobs one campaign may make, its stages' included (their upper bounds where a stage
// decides as it goes): the scale vida is measured at (docs/performance.md: 10^7 jobs expanded
// in 233 s at a peak RSS of 176 MB into a 1.84 GB database; `vida status` in 0.14 s).
inline constexpr long kMaxJobs = 10'000'000;

struct JobEstimate {
  long records = 0;     // the campaign's records (0 for a bifurcation sweep)
  long points = 0;      // the design's points (benchmark jobs, sweep points)
  long campaign = 0;    // the design's jobs: points x records (benchmark jobs, sweep points)
  long validation = 0;  // stages.validation: points x records
  long direct = 0;      // stages.pareto with source simulations | both: grid designs x records
  long refinement = 0;  // stages.surrogate.refine: at most budget x records
  long ida = 0;         // stages.ida: designs x records x levels
  long ida_designs = 0, ida_records = 0, ida_levels = 0;
  bool ida_bound = false;  // ida is an upper bound (designs picked from the front, hunt-and-fill)
  long total() const { return campaign + validation + direct + refinement + ida; }
  // Whether total() is an upper bound (refinement, or an IDA upper bound).
  bool bound() const { return refinement > 0 || ida_bound; }
};

// The jobs of a parsed spec (its records already counted in spec.records.names).
JobEstimate EstimateJobs(const CampaignSpec& spec);
// The jobs of the stages after the campaign (validation, direct, refinement, ida) into `e`, for
// a campaign of `records` records (`vida status` of a stored campaign: its stored records).
void EstimateStageJobs(const StagesSpec& s, long records, JobEstimate* e);

// "campaign 540, validation 600, simulated front 20606020, refinement at most 1200, IDA at
// most 144": the stages that make jobs.
std::string DescribeJobs(const JobEstimate& e);

}  // namespace vida::config
