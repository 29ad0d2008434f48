#include "stages/pareto.h"

#include <optional>
#include <vector>

#include "engine/analysis/pareto.h"
#include "stages/surrogate.h"
#include "store/stage_tables.h"

namespace vida::stages {

Status RunPareto(store::Store& st, const config::StagesSpec& s) {
  auto m1 = LoadSurrogate(st, "o1");
  if (!m1) return Error{m1.error()};
  auto m2 = LoadSurrogate(st, "o2");
  if (!m2) return Error{m2.error()};
  const Vec lo = m1->lower(), hi = m1->upper();
  const int g = s.grid;
  auto at = [&](int k, int i) { return lo(k) + (hi(k) - lo(k)) * i / (g - 1); };
  std::vector<double> o1, o2;
  std::vector<Vec> pts;
  std::vector<store::ParetoGridRow> grid;
  for (int i = 0; i < g; ++i)
    for (int j = 0; j < g; ++j)
      for (int k = 0; k < g; ++k) {
        const Vec p = (Vec(3) << at(0, i), at(1, j), at(2, k)).finished();
        const auto a = m1->Predict(p), b = m2->Predict(p);
        o1.push_back(a.mean);
        o2.push_back(b.mean);
        pts.push_back(p);
        grid.push_back({p(0), p(1), p(2), a.mean, b.mean, a.variance, b.variance});
      }
  std::vector<store::ParetoFrontRow> fronts;
  const auto front = analysis::ParetoFront(o1, o2);
  for (size_t r = 0; r < front.size(); ++r) {
    const Vec& p = pts[front[r]];
    fronts.push_back({store::FrontKind::kGlobal, std::nullopt, static_cast<long>(r), p(0), p(1),
                      p(2), o1[front[r]], o2[front[r]]});
  }
  std::vector<double> levels = s.sa_levels;
  if (levels.empty())
    for (int k = 0; k < 5; ++k) levels.push_back(lo(2) + (hi(2) - lo(2)) * k / 4.0);
  for (double sa : levels) {
    std::vector<double> a, b;
    std::vector<Vec> q;
    for (int i = 0; i < g; ++i)
      for (int j = 0; j < g; ++j) {
        const Vec p = (Vec(3) << at(0, i), at(1, j), sa).finished();
        a.push_back(m1->Predict(p).mean);
        b.push_back(m2->Predict(p).mean);
        q.push_back(p);
      }
    const auto f = analysis::ParetoFront(a, b);
    for (size_t r = 0; r < f.size(); ++r)
      fronts.push_back({store::FrontKind::kSa, sa, static_cast<long>(r), q[f[r]](0), q[f[r]](1), sa,
                        a[f[r]], b[f[r]]});
  }
  VIDA_RETURN_IF_ERROR(store::ReplaceParetoGrid(st, grid));
  VIDA_RETURN_IF_ERROR(store::ReplaceParetoFronts(st, fronts));
  return st.Flush();
}

}  // namespace vida::stages
