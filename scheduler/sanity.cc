#include "scheduler/sanity.h"

#include <cstdio>

#include "store/reads.h"

namespace vida::scheduler {

namespace {

std::string Number(const char* format, double v) {
  char b[48];
  std::snprintf(b, sizeof b, format, v);
  return b;
}

}  // namespace

Expected<std::vector<std::string>> SanityWarnings(store::Store& st, const config::StagesSpec& s) {
  std::vector<std::string> out;
  auto stress = store::StressAbove(st, s.yield_stress_pa);
  if (!stress) return Error{stress.error()};
  for (const store::Exceedance& e : *stress)
    out.push_back(e.stage + ": bending stress up to " + Number("%.1f", e.largest / 1e6) + " MPa" +
                  (e.record ? " (" + *e.record + ")" : "") + " in " + std::to_string(e.count) +
                  " run(s), above the steel's yield " + Number("%.0f", s.yield_stress_pa / 1e6) +
                  " MPa (stages.checks.yield_stress): the pipe is modelled linear-elastic, so "
                  "these runs' demands are beyond what the model can say");
  auto scale = store::ScaleAbove(st, s.max_scale);
  if (!scale) return Error{scale.error()};
  for (const store::Exceedance& e : *scale)
    out.push_back(e.stage + ": records scaled by up to " + Number("%.1f", e.largest) +
                  (e.record ? " (" + *e.record + ")" : "") + " in " + std::to_string(e.count) +
                  " job(s), above stages.checks.max_scale " + Number("%g", s.max_scale) +
                  ": a record scaled that far stands for no earthquake it came from; choose "
                  "records closer to the levels, or lower the levels");
  return out;
}

}  // namespace vida::scheduler
