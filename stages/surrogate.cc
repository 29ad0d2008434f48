#include "stages/surrogate.h"

#include <tuple>
#include <vector>

#include "stages/stage_points.h"
#include "store/reads.h"
#include "store/stage_tables.h"

namespace vida::stages {

namespace {

std::vector<double> Std(const Vec& v) { return std::vector<double>(v.data(), v.data() + v.size()); }
Vec FromStd(const std::vector<double>& v) {
  return Eigen::Map<const Vec>(v.data(), static_cast<Index>(v.size()));
}

// One output's model for RunSurrogate: the mean of the transformed per-record values of each
// point, fitted by stochastic Kriging with their sampling variances (docs/surrogate.md), or by
// deterministic Kriging when `stochastic` is off or no point has two records. Appends each
// point's leave-one-out check to `loo`.
Expected<store::SurrogateModelRow> FitOutput(const std::string& name, const Mat& x,
                                             const std::vector<std::vector<double>>& per_point,
                                             const std::string& transform, bool stochastic,
                                             const surrogate::KrigingOptions& o,
                                             std::vector<store::ValidationPointRow>& loo) {
  const surrogate::Transform t = surrogate::TransformFromName(transform).value();
  auto v = surrogate::TransformedPointValues(per_point, t);
  if (!v) return Error{"surrogate (" + name + "): " + v.error()};
  const bool noisy = stochastic && v->noise.size() > 0;
  auto m = noisy ? surrogate::KrigingModel::Fit(x, v->mean, v->noise, o)
                 : surrogate::KrigingModel::Fit(x, v->mean, o);
  if (!m) return Error{"surrogate (" + name + "): " + m.error()};
  const surrogate::TransformedModel tm(*m, t);
  store::SurrogateModelRow row;
  row.output = name;
  row.trend = surrogate::Name(m->trend());
  row.kernel = surrogate::Name(m->kernel());
  row.theta = Std(m->theta());
  row.nugget = m->nugget();
  row.sigma2 = m->sigma2();
  row.beta = Std(m->beta());
  row.lower = Std(m->lower());
  row.upper = Std(m->upper());
  for (Index i = 0; i < x.rows(); ++i) row.inputs.push_back(Std(x.row(i).transpose()));
  row.outputs = Std(v->mean);
  row.neg_log_likelihood = m->neg_log_likelihood();
  row.loo_mse = m->loo_mse();
  row.q2 = m->q2();
  row.points = static_cast<long>(x.rows());
  row.transform = surrogate::Name(t);
  row.back_transform = "median";
  if (m->stochastic()) row.noise = Std(m->noise());
  row.q2_original = tm.q2_original();
  const std::vector<surrogate::TransformedModel::LooPoint> points = tm.LeaveOneOut();
  for (size_t i = 0; i < points.size(); ++i) {
    const auto& p = points[i];
    const auto r = static_cast<Index>(i);
    loo.push_back({name, x(r, 0), x(r, 1), x(r, 2), static_cast<long>(per_point[i].size()), p.value,
                   p.predicted, p.lower, p.upper});
  }
  return row;
}

}  // namespace

Status RunSurrogate(store::Store& st, const config::StagesSpec& s) {
  auto c = StagePointValues(st, "campaign", s.o2);
  if (!c) return Error{c.error()};
  if (c->x.rows() < 2) return Error{"surrogate: the campaign has no design-point means yet"};
  surrogate::KrigingOptions o;
  o.trend = surrogate::TrendFromName(s.trend).value();
  o.kernel = surrogate::KernelFromName(s.kernel).value();
  o.nugget = s.nugget;
  o.starts = s.starts;
  std::vector<store::SurrogateModelRow> models;
  std::vector<store::ValidationPointRow> loo;
  for (const auto& [name, values, transform] :
       {std::tuple{"o1", &c->o1, &s.o1_transform}, {"o2", &c->o2, &s.transform}}) {
    auto row = FitOutput(name, c->x, *values, *transform, s.stochastic, o, loo);
    if (!row) return Error{row.error()};
    row->measure = std::string(name) == "o1" ? "o1" : s.o2;
    models.push_back(std::move(row).value());
  }
  VIDA_RETURN_IF_ERROR(store::ReplaceSurrogateModels(st, models));
  VIDA_RETURN_IF_ERROR(store::ReplaceLooPoints(st, loo));
  return st.Flush();
}

Expected<surrogate::TransformedModel> LoadSurrogate(store::Store& st, const std::string& output) {
  auto row = store::SurrogateModel(st, output);
  if (!row) return Error{row.error()};
  if (!*row) return Error{"no surrogate model for " + output + ": run the surrogate stage first"};
  const store::SurrogateModelRow& r = **row;
  Mat x(static_cast<Index>(r.inputs.size()), 3);
  for (size_t i = 0; i < r.inputs.size(); ++i) {
    if (r.inputs[i].size() != 3)
      return Error{st.path() + ": surrogate_models: an input that is not (gap, COR, Sa)"};
    x.row(static_cast<Index>(i)) = FromStd(r.inputs[i]).transpose();
  }
  auto trend = surrogate::TrendFromName(r.trend);
  auto kernel = surrogate::KernelFromName(r.kernel);
  if (!trend || !kernel) return Error{"surrogate_models: unknown trend or kernel"};
  auto transform = surrogate::TransformFromName(r.transform);
  if (!transform) return Error{st.path() + ": surrogate_models.transform: " + transform.error()};
  if (r.back_transform != "median")
    return Error{st.path() + ": surrogate_models.back_transform: unknown '" + r.back_transform +
                 "' (median)"};
  auto m = r.noise ? surrogate::KrigingModel::WithHyperparameters(
                         x, FromStd(r.outputs), *trend, *kernel, FromStd(r.theta), r.nugget,
                         FromStd(r.lower), FromStd(r.upper), FromStd(*r.noise), r.sigma2)
                   : surrogate::KrigingModel::WithHyperparameters(
                         x, FromStd(r.outputs), *trend, *kernel, FromStd(r.theta), r.nugget,
                         FromStd(r.lower), FromStd(r.upper));
  if (!m) return Error{st.path() + ": surrogate_models (" + output + "): " + m.error()};
  return surrogate::TransformedModel(std::move(m).value(), *transform);
}

}  // namespace vida::stages
