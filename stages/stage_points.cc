#include "stages/stage_points.h"

#include <optional>

#include "store/reads.h"

namespace vida::stages {

Expected<StagePoints> StagePointValues(store::Store& st, const std::string& stage,
                                       const std::string& o2) {
  auto rows = store::StageResults(st, stage);
  if (!rows) return Error{rows.error()};
  std::vector<Vec> xs;
  StagePoints c;
  std::optional<long> last;
  for (const store::PointResult& r : *rows) {
    if (last != r.design_point) {
      xs.push_back((Vec(3) << r.gap_m, r.cor, r.sa_g).finished());
      c.o1.emplace_back();
      c.o2.emplace_back();
      last = r.design_point;
    }
    c.o1.back().push_back(r.o1);
    const std::optional<double> count = r.Count(o2);
    if (!count)
      return Error{"the " + stage + " stage's results hold no " + o2 +
                   " (stored by an older vida, or not a count): choose another stages.surrogate.o2 "
                   "or run the stage's jobs again in a new database"};
    c.o2.back().push_back(*count);
  }
  c.x.resize(static_cast<Index>(xs.size()), 3);
  for (size_t i = 0; i < xs.size(); ++i) c.x.row(static_cast<Index>(i)) = xs[i].transpose();
  return c;
}

}  // namespace vida::stages
