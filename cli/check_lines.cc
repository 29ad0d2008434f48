#include "cli/check_lines.h"

#include <algorithm>
#include <cstdio>

#include "config/job_estimate.h"
#include "engine/motion/intensity.h"

namespace vida::cli {

namespace {

// What `vida check` says of the stages' jobs (config/job_estimate.h), one line each: the
// validation designs, the simulated front's grid, refinement (an upper bound: it stops at its
// target), and the IDA (designs x records x Sa levels, exact for a fixed Sa grid, an upper bound
// for hunt-and-fill, which may stop a record before its budget, and for designs still to be
// picked from the Pareto front); the last line ends with the jobs in all.
std::vector<std::string> StageLines(const scheduler::PreparedCampaign& c) {
  const config::StagesSpec& s = c.spec.stages;
  const config::JobEstimate e = config::EstimateJobs(c.spec);
  const std::string records = " record(s))";  // closes the parenthesis of each line
  std::vector<std::string> lines;
  if (e.validation > 0)
    lines.push_back("  validation stage: " + std::to_string(e.validation) + " jobs (" +
                    std::to_string(s.validation_points) + " design(s) x " +
                    std::to_string(e.records) + records);
  if (e.direct > 0)
    lines.push_back("  simulated front: " + std::to_string(e.direct) + " jobs (" +
                    std::to_string(s.direct_grid[0]) + " x " + std::to_string(s.direct_grid[1]) +
                    " x " + std::to_string(s.direct_grid[2]) + " design(s) x " +
                    std::to_string(e.records) + records);
  if (e.refinement > 0)
    lines.push_back("  refinement: at most " + std::to_string(e.refinement) + " jobs (" +
                    "a budget of " + std::to_string(s.refine_budget) + " design(s) x " +
                    std::to_string(e.records) + records);
  if (s.ida) {
    const bool picked = s.designs.empty();
    std::string why;
    if (picked) why += "designs picked from the Pareto front";
    if (s.hunt_fill)
      why += std::string(why.empty() ? "" : ", ") +
             "hunt-and-fill may stop a record before its budget";
    lines.push_back(std::string("  IDA stage: ") + (e.ida_bound ? "at most " : "") +
                    std::to_string(e.ida) + " jobs (" + std::to_string(e.ida_designs) +
                    " design(s) x " + std::to_string(e.ida_records) + " record(s) x " +
                    std::to_string(e.ida_levels) +
                    (s.hunt_fill ? " runs of hunt-and-fill budget" : " Sa levels") + ")" +
                    (e.ida_bound ? ", an upper bound: " + why : ""));
  }
  if (!lines.empty())
    lines.back() += "; " + std::string(e.bound() ? "at most " : "") + std::to_string(e.total()) +
                    " jobs in all";
  return lines;
}

// What the records hold, for `vida check`: their samples in all and in memory, and the largest
// RECORD message against the limit of one message.
std::string RecordLine(const scheduler::PreparedCampaign& c) {
  long samples = 0;
  size_t largest = 0;
  for (const scheduler::LoadedRecord& r : c.records) {
    samples += r.row.npts;
    largest = std::max(largest, scheduler::RecordMessageBytes(r.row.hash, r.row.dt_s, r.row.name,
                                                              r.record.accel.size()));
  }
  char b[160];
  std::snprintf(b, sizeof b,
                "  records: %ld samples in all (%.1f MiB in memory); the largest RECORD message "
                "%.2f MiB",
                samples, samples * 8.0 / (1 << 20), largest / double(1 << 20));
  return b;
}

// One line per record found (the first kListedRecords): its name, sampling interval, duration,
// PGA and intensity in the campaign's measure, then the file (or generator) it came from.
constexpr size_t kListedRecords = 100;
std::vector<std::string> RecordList(const scheduler::PreparedCampaign& c) {
  std::vector<std::string> lines;
  const std::string measure = motion::MeasureLabel(c.intensity);
  const std::string unit = motion::MeasureUnit(c.intensity.measure);
  for (size_t i = 0; i < c.records.size() && i < kListedRecords; ++i) {
    const store::RecordRow& r = c.records[i].row;
    char b[200];
    std::snprintf(b, sizeof b, "    %-24s dt %.4g s, %7.2f s, PGA %.3f g, %s %.3f %s",
                  r.name.c_str(), r.dt_s, r.duration_s, r.pga_g, measure.c_str(),
                  r.im.value_or(r.sa_period_g), unit.c_str());
    lines.push_back(std::string(b) + "  (" + r.source + ")");
  }
  if (c.records.size() > kListedRecords)
    lines.push_back("    ... and " + std::to_string(c.records.size() - kListedRecords) +
                    " more (vida records inspect FILES gives each)");
  return lines;
}

}  // namespace

std::vector<std::string> CheckLines(const scheduler::PreparedCampaign& c) {
  std::vector<std::string> lines = StageLines(c);
  if (!c.records.empty()) {
    lines.push_back(RecordLine(c));
    for (std::string& l : RecordList(c)) lines.push_back(std::move(l));
  }
  lines.push_back("  limits: " + std::to_string(config::kMaxJobs) + " jobs and " +
                  std::to_string(scheduler::kMaxSamplesInAll) + " record samples a campaign, " +
                  std::to_string(proto::kMaxMessageBytes >> 20) +
                  " MiB a RECORD message (docs/guide.md, section 4)");
  return lines;
}

}  // namespace vida::cli
