#include "stages/validation.h"

#include <cmath>
#include <cstdio>

#include "engine/design/design.h"
#include "engine/surrogate/transform.h"
#include "scheduler/campaign.h"
#include "stages/stage_points.h"
#include "stages/surrogate.h"
#include "store/reads.h"
#include "store/stage_tables.h"

namespace vida::stages {

namespace {

constexpr const char* kStage = "validation";

std::string Fixed(const char* format, double v) {
  char b[48];
  std::snprintf(b, sizeof b, format, v);
  return b;
}

// 1 - SSE / SST of `got` against `want`; none when `want` does not vary.
std::optional<double> Q2(const std::vector<double>& want, const std::vector<double>& got) {
  double mean = 0;
  for (double w : want) mean += w / static_cast<double>(want.size());
  double sse = 0, sst = 0;
  for (size_t i = 0; i < want.size(); ++i) {
    sse += (want[i] - got[i]) * (want[i] - got[i]);
    sst += (want[i] - mean) * (want[i] - mean);
  }
  if (!(sst > 0)) return std::nullopt;
  return 1 - sse / sst;
}

double Rmse(const std::vector<double>& want, const std::vector<double>& got) {
  double sse = 0;
  for (size_t i = 0; i < want.size(); ++i) sse += (want[i] - got[i]) * (want[i] - got[i]);
  return std::sqrt(sse / static_cast<double>(want.size()));
}

}  // namespace

Expected<long> PlanValidation(store::Store& st, const config::StagesSpec& s) {
  if (!s.validation) return 0L;
  auto camp = st.Campaign();
  if (!camp) return Error{camp.error()};
  if (!*camp) return Error{"validation: no campaign in the database"};
  auto box = store::StageBox(st, "campaign");
  if (!box) return Error{box.error()};
  if (!*box) return Error{"validation: the campaign has no jobs to take the design box from"};
  auto recs = store::Records(st);
  if (!recs) return Error{recs.error()};
  if (recs->empty()) return Error{"validation: needs the campaign's records (it has none)"};
  const store::DesignBox& b = **box;
  const auto points =
      design::MaximinLatinHypercube({b.gap_lo, b.gap_hi}, {b.cor_lo, b.cor_hi}, {b.sa_lo, b.sa_hi},
                                    s.validation_points, s.validation_seed);
  const std::string prefix = scheduler::JobIdPrefix(**camp);
  scheduler::JobInserter jobs(st);
  for (size_t p = 0; p < points.size(); ++p)
    for (const store::RecordRow& rec : *recs)
      jobs.Add(scheduler::StageJob(prefix, **camp, kStage, static_cast<long>(p), "lhs", rec,
                                   points[p].gap, points[p].cor, points[p].sa));
  auto added = jobs.Finish();
  if (!added) return added;
  VIDA_RETURN_IF_ERROR(st.Flush());
  return added;
}

Expected<std::vector<std::string>> RunValidation(store::Store& st, const config::StagesSpec& s) {
  if (!s.validation) return std::vector<std::string>{};
  // O2 is checked on the count the stored model was fitted to.
  auto o2 = store::SurrogateModel(st, "o2");
  if (!o2) return Error{"validation: " + o2.error()};
  if (!*o2) return Error{"validation: no surrogate model for o2: run the surrogate stage first"};
  auto v = StagePointValues(st, kStage, (*o2)->measure);
  if (!v) return Error{"validation: " + v.error()};
  if (v->x.rows() < 3)
    return Error{"validation: fewer than 3 validation points simulated (vida run simulates them)"};
  std::vector<store::ValidationRow> rows;
  std::vector<store::ValidationPointRow> points;
  std::vector<std::string> log;
  for (const auto& [name, values] :
       {std::pair{std::string("o1"), &v->o1}, std::pair{std::string("o2"), &v->o2}}) {
    auto model = LoadSurrogate(st, name);
    if (!model) return Error{"validation: " + model.error()};
    const surrogate::Transform t = model->transform();
    auto pv = surrogate::TransformedPointValues(*values, t);
    if (!pv) return Error{"validation (" + name + "): " + pv.error()};
    std::vector<double> z, mu, y, y_hat;
    long inside = 0, records = 0;
    for (Index i = 0; i < v->x.rows(); ++i) {
      const Vec x = v->x.row(i).transpose();
      const surrogate::Prediction p = model->latent().Predict(x);
      const double noise = pv->noise.size() ? pv->noise(i) : 0.0;
      const double half = 1.96 * std::sqrt(std::max(0.0, p.variance) + noise);
      const double zi = pv->mean(i);
      if (std::abs(zi - p.mean) <= half) ++inside;
      z.push_back(zi);
      mu.push_back(p.mean);
      y.push_back(surrogate::Inverse(t, zi));
      y_hat.push_back(surrogate::Inverse(t, p.mean));
      const long n = static_cast<long>((*values)[static_cast<size_t>(i)].size());
      records += n;
      points.push_back({name, x(0), x(1), x(2), n, y.back(), y_hat.back(),
                        surrogate::Inverse(t, p.mean - half),
                        surrogate::Inverse(t, p.mean + half)});
    }
    store::ValidationRow row;
    row.output = name;
    row.transform = surrogate::Name(t);
    row.points = static_cast<long>(z.size());
    row.records = records;
    row.q2 = Q2(z, mu);
    row.q2_original = Q2(y, y_hat);
    row.rmse = Rmse(z, mu);
    row.rmse_original = Rmse(y, y_hat);
    row.coverage = static_cast<double>(inside) / static_cast<double>(z.size());
    std::string line = name + ": out-of-sample Q^2 " +
                       (row.q2 ? Fixed("%.3f", *row.q2) : std::string("n/a (no spread)")) + " (" +
                       row.transform + " space; " +
                       (row.q2_original ? Fixed("%.3f", *row.q2_original) : std::string("n/a")) +
                       " in the output's units), RMSE " + Fixed("%.4g", row.rmse_original) +
                       ", 95 % interval coverage " + Fixed("%.0f", 100 * row.coverage) +
                       " % over " + std::to_string(row.points) + " points";
    std::string warn;
    if (row.q2 && *row.q2 < kWarnQ2) warn = "Q^2 below " + Fixed("%.1f", kWarnQ2);
    if (row.coverage < kWarnCoverage)
      warn += (warn.empty() ? "" : " and ") + std::string("coverage below ") +
              Fixed("%.0f", 100 * kWarnCoverage) + " %";
    if (!warn.empty()) {
      row.warning = "the " + name + " surrogate does not predict new simulations well: " + warn;
      line = "WARNING: " + *row.warning + "; " + line;
    }
    log.push_back(line);
    rows.push_back(std::move(row));
  }
  VIDA_RETURN_IF_ERROR(store::ReplaceValidation(st, rows, points));
  VIDA_RETURN_IF_ERROR(st.Flush());
  return log;
}

}  // namespace vida::stages
