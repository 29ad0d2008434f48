#include "config/job_estimate.h"

#include "engine/design/design.h"

namespace vida::config {

JobEstimate EstimateJobs(const CampaignSpec& c) {
  JobEstimate e;
  const DesignSpec& d = c.design;
  e.records = static_cast<long>(c.records.names.size());
  switch (d.kind) {
    case DesignSpec::Kind::kBenchmark:
      e.points = e.campaign = d.benchmark_jobs;
      return e;
    case DesignSpec::Kind::kBifurcation:
      e.points = e.campaign = d.bifurcation.points;
      return e;
    case DesignSpec::Kind::kCcd:
      e.points = static_cast<long>(
          design::CentralComposite(d.gap, d.cor, d.sa, d.variant, d.alpha, d.center_points).size());
      break;
    case DesignSpec::Kind::kGrid:
      e.points = static_cast<long>(d.gap_values.size() * d.cor_values.size() * d.sa_values.size());
      break;
  }
  e.campaign = e.points * e.records;
  EstimateStageJobs(c.stages, e.records, &e);
  return e;
}

void EstimateStageJobs(const StagesSpec& s, long records, JobEstimate* e) {
  e->records = records;
  if (s.validation) e->validation = static_cast<long>(s.validation_points) * records;
  if (s.pareto && s.front_source != StagesSpec::FrontSource::kSurrogate)
    e->direct = static_cast<long>(s.direct_grid[0]) * s.direct_grid[1] * s.direct_grid[2] * records;
  if (s.surrogate && s.refine) e->refinement = static_cast<long>(s.refine_budget) * records;
  if (s.ida) {
    e->ida_designs = (s.designs.empty() ? s.pick : static_cast<long>(s.designs.size())) +
                     static_cast<long>(s.also_designs.size());
    e->ida_records = s.ida_records.empty() ? records : static_cast<long>(s.ida_records.size());
    e->ida_levels = s.hunt_fill ? s.hunt.budget : static_cast<long>(s.ida_sa.size());
    e->ida = e->ida_designs * e->ida_records * e->ida_levels;
    e->ida_bound = s.designs.empty() || s.hunt_fill;
  }
}

std::string DescribeJobs(const JobEstimate& e) {
  std::string s = "campaign " + std::to_string(e.campaign);
  auto add = [&s](const char* what, long n, bool bound) {
    if (n > 0) s += std::string(", ") + what + (bound ? " at most " : " ") + std::to_string(n);
  };
  add("validation", e.validation, false);
  add("simulated front", e.direct, false);
  add("refinement", e.refinement, true);
  add("IDA", e.ida, e.ida_bound);
  return s;
}

}  // namespace vida::config
