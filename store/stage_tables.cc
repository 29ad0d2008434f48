#include "store/stage_tables.h"

#include <limits>
#include <nlohmann/json.hpp>

#include "store/rows.h"
#include "store/statement.h"

namespace vida::store {

namespace {

// Empties a table with `clear`, then inserts each row with `insert`, bound by `bind`.
template <typename Row, typename F>
Status Replace(Store& st, const char* clear, const char* insert, const char* what,
               const std::vector<Row>& rows, F bind) {
  auto c = Statement::Write(st, clear, what);
  if (!c) return Error{c.error()};
  VIDA_RETURN_IF_ERROR(c->Run());
  for (const Row& row : rows) {
    auto s = Statement::Write(st, insert, what);
    if (!s) return Error{s.error()};
    bind(s.value(), row);
    VIDA_RETURN_IF_ERROR(s->Run());
  }
  return Status::Ok();
}

// What a read of a later stage's table returns when the table is missing (no rows: a database
// made before it, opened read-only) or the check failed (the error).
template <typename Row>
Expected<std::vector<Row>> Empty(const Expected<bool>& has) {
  if (!has) return Error{has.error()};
  return std::vector<Row>{};
}

// The vectors of a surrogate model are stored as JSON arrays (docs/schema.md).
std::string Json(const std::vector<double>& v) { return nlohmann::json(v).dump(); }

template <typename T>
Expected<T> FromJson(const Store& st, const std::string& text, const char* column) {
  try {
    return nlohmann::json::parse(text).get<T>();
  } catch (const nlohmann::json::exception&) {
    return Error{st.path() + ": surrogate_models." + column + " is not a list of numbers: '" +
                 text.substr(0, 60) + "'"};
  }
}

}  // namespace

Status ReplaceSurrogateModels(Store& st, const std::vector<SurrogateModelRow>& models) {
  return Replace(
      st, "DELETE FROM surrogate_models",
      "INSERT INTO surrogate_models (output, trend, kernel, theta_json, nugget, sigma2,"
      " beta_json, lower_json, upper_json, inputs_json, outputs_json, neg_log_likelihood,"
      " loo_mse, q2, points, transform, back_transform, noise_json, q2_original, measure)"
      " VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, nullif(?, ''), ?, ?)",
      "writing the surrogate models", models, [](Statement& s, const SurrogateModelRow& m) {
        // No noise: '' binds as NULL (a JSON list is never empty text).
        const std::string noise = m.noise ? Json(*m.noise) : std::string();
        s.Bind(m.output, m.trend, m.kernel, Json(m.theta), m.nugget, m.sigma2, Json(m.beta),
               Json(m.lower), Json(m.upper), nlohmann::json(m.inputs).dump(), Json(m.outputs),
               m.neg_log_likelihood, m.loo_mse, m.q2, m.points, m.transform, m.back_transform,
               noise, m.q2_original, m.measure);
      });
}

Expected<std::optional<SurrogateModelRow>> SurrogateModel(Store& st, const std::string& output) {
  auto s = Statement::Read(
      st,
      "SELECT output, trend, kernel, theta_json, nugget, sigma2, beta_json, lower_json,"
      " upper_json, inputs_json, outputs_json, neg_log_likelihood, loo_mse, q2, points,"
      " coalesce(transform, 'none'), coalesce(back_transform, 'median'), noise_json, q2_original,"
      " coalesce(measure, CASE output WHEN 'o1' THEN 'o1' ELSE 'n_imp' END)"
      " FROM surrogate_models WHERE output = ?",
      "reading a surrogate model");
  if (!s) return Error{s.error()};
  s->Bind(output);
  struct Raw {
    SurrogateModelRow m;
    std::string theta, beta, lower, upper, inputs, outputs;
    std::optional<std::string> noise;
  };
  auto raw = FirstRow(s.value(), [](Statement& r) {
    Raw x;
    x.m.output = r.Text(0);
    x.m.trend = r.Text(1);
    x.m.kernel = r.Text(2);
    x.theta = r.Text(3);
    x.m.nugget = r.Real(4);
    x.m.sigma2 = r.Real(5);
    x.beta = r.Text(6);
    x.lower = r.Text(7);
    x.upper = r.Text(8);
    x.inputs = r.Text(9);
    x.outputs = r.Text(10);
    x.m.neg_log_likelihood = r.Real(11);
    x.m.loo_mse = r.Real(12);
    x.m.q2 = r.Real(13);
    x.m.points = r.Int(14);
    x.m.transform = r.Text(15);
    x.m.back_transform = r.Text(16);
    x.noise = r.OptText(17);
    x.m.q2_original = r.OptReal(18);
    x.m.measure = r.Text(19);
    return x;
  });
  if (!raw) return Error{raw.error()};
  if (!*raw) return std::optional<SurrogateModelRow>();
  Raw& x = raw.value().value();
  using Numbers = std::vector<double>;
  for (auto [text, to, column] : {std::tuple{&x.theta, &x.m.theta, "theta_json"},
                                  {&x.beta, &x.m.beta, "beta_json"},
                                  {&x.lower, &x.m.lower, "lower_json"},
                                  {&x.upper, &x.m.upper, "upper_json"},
                                  {&x.outputs, &x.m.outputs, "outputs_json"}}) {
    auto v = FromJson<Numbers>(st, *text, column);
    if (!v) return Error{v.error()};
    *to = std::move(v).value();
  }
  if (x.noise) {
    auto v = FromJson<Numbers>(st, *x.noise, "noise_json");
    if (!v) return Error{v.error()};
    x.m.noise = std::move(v).value();
  }
  auto inputs = FromJson<std::vector<Numbers>>(st, x.inputs, "inputs_json");
  if (!inputs) return Error{inputs.error()};
  x.m.inputs = std::move(inputs).value();
  return std::optional<SurrogateModelRow>(std::move(x.m));
}

Status ReplaceParetoGrid(Store& st, const std::vector<ParetoGridRow>& rows) {
  return Replace(st, "DELETE FROM pareto_grid",
                 "INSERT INTO pareto_grid (gap, cor, sa, o1, o2, o1_var, o2_var)"
                 " VALUES (?, ?, ?, ?, ?, ?, ?)",
                 "writing the Pareto grid", rows, [](Statement& s, const ParetoGridRow& r) {
                   s.Bind(r.gap_m, r.cor, r.sa_g, r.o1, r.o2, r.o1_var, r.o2_var);
                 });
}

Expected<std::vector<ParetoGridRow>> ParetoGrid(Store& st) {
  auto s = Statement::Read(st,
                           "SELECT gap, cor, sa, o1, o2, o1_var, o2_var FROM pareto_grid"
                           " ORDER BY sa, gap, cor",
                           "reading the Pareto grid");
  if (!s) return Error{s.error()};
  return AllRows(s.value(), [](Statement& r) {
    return ParetoGridRow{r.Real(0), r.Real(1), r.Real(2), r.Real(3),
                         r.Real(4), r.Real(5), r.Real(6)};
  });
}

Status ReplaceParetoFronts(Store& st, const std::vector<ParetoFrontRow>& rows) {
  return Replace(st, "DELETE FROM pareto_front",
                 "INSERT INTO pareto_front (front, sa_level, rank, gap, cor, sa, o1, o2)"
                 " VALUES (?, ?, ?, ?, ?, ?, ?, ?)",
                 "writing the Pareto fronts", rows, [](Statement& s, const ParetoFrontRow& r) {
                   s.Bind(std::string(r.front == FrontKind::kGlobal ? "global" : "sa"), r.sa_level,
                          r.rank, r.gap_m, r.cor, r.sa_g, r.o1, r.o2);
                 });
}

Expected<std::vector<ParetoFrontRow>> ParetoFronts(Store& st) {
  auto s =
      Statement::Read(st,
                      "SELECT front = 'sa', sa_level, rank, gap, cor, sa, o1, o2 FROM pareto_front"
                      " ORDER BY front, sa_level, rank",
                      "reading the Pareto fronts");
  if (!s) return Error{s.error()};
  // The table's CHECK allows 'global' and 'sa' only.
  return AllRows(s.value(), [](Statement& r) {
    return ParetoFrontRow{r.Int(0) ? FrontKind::kSa : FrontKind::kGlobal,
                          r.OptReal(1),
                          r.Int(2),
                          r.Real(3),
                          r.Real(4),
                          r.Real(5),
                          r.Real(6),
                          r.Real(7)};
  });
}

Status ReplaceIdaDesigns(Store& st, const std::vector<IdaDesignRow>& rows) {
  return Replace(st, "DELETE FROM ida_designs",
                 "INSERT INTO ida_designs (design, gap, cor, source) VALUES (?, ?, ?, ?)",
                 "writing the IDA designs", rows, [](Statement& s, const IdaDesignRow& r) {
                   s.Bind(r.design, r.gap_m, r.cor, r.source);
                 });
}

Expected<std::vector<IdaDesignRow>> IdaDesigns(Store& st) {
  auto s = Statement::Read(st, "SELECT design, gap, cor, source FROM ida_designs ORDER BY design",
                           "reading the IDA designs");
  if (!s) return Error{s.error()};
  return AllRows(s.value(), [](Statement& r) {
    return IdaDesignRow{r.Int(0), r.Real(1), r.Real(2), r.Text(3)};
  });
}

namespace {

// Whether `table` has `column`: a database of an older vida opened read-only (vida report) has
// not been migrated by Store::Open, and lacks the columns added since.
Expected<bool> HasColumn(Store& st, const char* table, const char* column) {
  auto s = Statement::Read(st, "SELECT count(*) FROM pragma_table_info(?) WHERE name = ?",
                           "reading a table's columns");
  if (!s) return Error{s.error()};
  s->Bind(std::string(table), std::string(column));
  auto n = FirstRow(s.value(), [](Statement& r) { return r.Int(0); });
  if (!n) return Error{n.error()};
  return n->value_or(0) > 0;
}

std::optional<double> OptBool(const std::optional<bool>& b) {
  if (!b) return std::nullopt;
  return *b ? 1.0 : 0.0;  // an INTEGER column stores 1.0 as 1
}

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

}  // namespace

Status ReplaceFragilityFits(Store& st, const std::vector<FragilityRow>& rows) {
  return Replace(st, "DELETE FROM fragility",
                 "INSERT INTO fragility (design, threshold, method, median_sa, beta, used,"
                 " censored, median_lo, median_hi, beta_lo, beta_hi, biased, degenerate)"
                 " VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                 "writing the fragility fits", rows, [](Statement& s, const FragilityRow& r) {
                   s.Bind(r.design, r.threshold, r.method, r.median_sa, r.beta, r.used, r.censored,
                          r.median_lo, r.median_hi, r.beta_lo, r.beta_hi, OptBool(r.biased),
                          r.degenerate);
                 });
}

Expected<std::vector<FragilityRow>> FragilityFits(Store& st) {
  auto intervals = HasColumn(st, "fragility", "median_lo");
  if (!intervals) return Error{intervals.error()};
  auto coherent = HasColumn(st, "fragility", "biased");
  if (!coherent) return Error{coherent.error()};
  auto s = Statement::Read(
      st,
      *coherent    ? "SELECT design, threshold, method, median_sa, beta, used, censored, median_lo,"
                     " median_hi, beta_lo, beta_hi, biased, degenerate FROM fragility"
                     " ORDER BY design, threshold"
      : *intervals ? "SELECT design, threshold, method, median_sa, beta, used, censored, median_lo,"
                     " median_hi, beta_lo, beta_hi, NULL, NULL FROM fragility"
                     " ORDER BY design, threshold"
                   : "SELECT design, threshold, method, median_sa, beta, used, censored, NULL,"
                     " NULL, NULL, NULL, NULL, NULL FROM fragility ORDER BY design, threshold",
      "reading the fragility fits");
  if (!s) return Error{s.error()};
  return AllRows(s.value(), [](Statement& r) {
    FragilityRow f{r.Int(0), r.Real(1),    r.Text(2),    r.OptReal(3), r.OptReal(4), r.Int(5),
                   r.Int(6), r.OptReal(7), r.OptReal(8), r.OptReal(9), r.OptReal(10)};
    if (auto b = r.OptInt(11)) f.biased = *b != 0;
    f.degenerate = r.OptInt(12);
    return f;
  });
}

Status ReplaceFragilitySurface(Store& st, const std::vector<FragilitySurfaceRow>& rows) {
  return Replace(st, "DELETE FROM fragility_surface",
                 "INSERT INTO fragility_surface (design, threshold, sa, probability, observed)"
                 " VALUES (?, ?, ?, ?, ?)",
                 "writing the fragility surface", rows,
                 [](Statement& s, const FragilitySurfaceRow& r) {
                   s.Bind(r.design, r.threshold, r.sa_g, r.p, r.observed);
                 });
}

Expected<std::vector<FragilitySurfaceRow>> FragilitySurface(Store& st) {
  auto observed = HasColumn(st, "fragility_surface", "observed");
  if (!observed) return Error{observed.error()};
  // No probability where the threshold has no fit: an older vida stored 0 in those cells.
  auto s = Statement::Read(
      st,
      *observed ? "SELECT s.design, s.threshold, s.sa,"
                  " CASE WHEN f.median_sa IS NULL THEN NULL ELSE s.probability END, s.observed"
                  " FROM fragility_surface s LEFT JOIN fragility f"
                  " ON f.design = s.design AND f.threshold = s.threshold"
                  " ORDER BY s.design, s.threshold, s.sa"
                : "SELECT s.design, s.threshold, s.sa,"
                  " CASE WHEN f.median_sa IS NULL THEN NULL ELSE s.probability END, NULL"
                  " FROM fragility_surface s LEFT JOIN fragility f"
                  " ON f.design = s.design AND f.threshold = s.threshold"
                  " ORDER BY s.design, s.threshold, s.sa",
      "reading the fragility surface");
  if (!s) return Error{s.error()};
  return AllRows(s.value(), [](Statement& r) {
    FragilitySurfaceRow row{r.Int(0), r.Real(1), r.Real(2), r.OptReal(3), r.OptReal(4)};
    return row;
  });
}

Status ReplaceDesignChoice(Store& st, const std::vector<DesignChoiceRow>& rows) {
  return Replace(st, "DELETE FROM design_choice",
                 "INSERT INTO design_choice (design, gap, cor, volume, chosen, coverage,"
                 " volume_lo, volume_hi, resamples, overlaps, smallest_share, decision, reason,"
                 " choose_by, annual_rate, mean_probability, sa_lo, sa_hi)"
                 " VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                 "writing the design choice", rows, [](Statement& s, const DesignChoiceRow& r) {
                   s.Bind(r.design, r.gap_m, r.cor, r.fitted_volume, r.chosen ? 1L : 0L, r.coverage,
                          r.volume_lo, r.volume_hi, r.resamples, OptBool(r.overlaps),
                          r.smallest_share, r.decision, r.reason, r.choose_by, r.annual_rate,
                          r.mean_probability, r.sa_lo, r.sa_hi);
                 });
}

Expected<std::vector<DesignChoiceRow>> DesignChoices(Store& st) {
  auto coverage = HasColumn(st, "design_choice", "coverage");
  if (!coverage) return Error{coverage.error()};
  auto decision = HasColumn(st, "design_choice", "decision");
  if (!decision) return Error{decision.error()};
  auto range = HasColumn(st, "design_choice", "mean_probability");
  if (!range) return Error{range.error()};
  // A database opened read-only keeps the columns of the vida that wrote it: NULL for the rest.
  auto s = Statement::Read(
      st,
      *range      ? "SELECT design, gap, cor, volume, chosen, coverage, volume_lo, volume_hi,"
                    " resamples, overlaps, smallest_share, decision, reason, choose_by,"
                    " annual_rate, mean_probability, sa_lo, sa_hi FROM design_choice"
                    " ORDER BY design"
      : *decision ? "SELECT design, gap, cor, volume, chosen, coverage, volume_lo, volume_hi,"
                    " resamples, overlaps, smallest_share, decision, reason, choose_by,"
                    " annual_rate, NULL, NULL, NULL FROM design_choice ORDER BY design"
      : *coverage ? "SELECT design, gap, cor, volume, chosen, coverage, volume_lo, volume_hi,"
                    " resamples, overlaps, smallest_share, NULL, NULL, NULL, NULL, NULL, NULL,"
                    " NULL FROM design_choice ORDER BY design"
                  : "SELECT design, gap, cor, volume, chosen, NULL, NULL, NULL, 0, NULL, NULL,"
                    " NULL, NULL, NULL, NULL, NULL, NULL, NULL FROM design_choice"
                    " ORDER BY design",
      "reading the design choice");
  if (!s) return Error{s.error()};
  return AllRows(s.value(), [](Statement& r) {
    DesignChoiceRow d;
    d.design = r.Int(0);
    d.gap_m = r.Real(1);
    d.cor = r.Real(2);
    d.fitted_volume = r.OptReal(3);
    d.chosen = r.Int(4) != 0;
    d.coverage = r.OptReal(5);
    d.volume_lo = r.OptReal(6);
    d.volume_hi = r.OptReal(7);
    d.resamples = r.OptInt(8).value_or(0);
    if (auto o = r.OptInt(9)) d.overlaps = *o != 0;
    d.smallest_share = r.OptReal(10);
    d.decision = r.OptText(11);
    d.reason = r.OptText(12);
    d.choose_by = r.OptText(13);
    d.annual_rate = r.OptReal(14);
    d.mean_probability = r.OptReal(15);
    d.sa_lo = r.OptReal(16);
    d.sa_hi = r.OptReal(17);
    return d;
  });
}

Status ReplaceDirectFront(Store& st, const std::vector<DirectFrontRow>& rows) {
  return Replace(st, "DELETE FROM direct_front",
                 "INSERT INTO direct_front (front, sa_level, rank, gap, cor, sa, o1, o2, records)"
                 " VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?)",
                 "writing the simulated Pareto fronts", rows,
                 [](Statement& s, const DirectFrontRow& r) {
                   s.Bind(std::string(r.front == FrontKind::kGlobal ? "global" : "sa"), r.sa_level,
                          r.rank, r.gap_m, r.cor, r.sa_g, r.o1, r.o2, r.records);
                 });
}

Expected<std::vector<DirectFrontRow>> DirectFront(Store& st) {
  if (auto has = st.HasTable("direct_front"); !has || !*has) return Empty<DirectFrontRow>(has);
  auto s = Statement::Read(st,
                           "SELECT front = 'sa', sa_level, rank, gap, cor, sa, o1, o2, records"
                           " FROM direct_front ORDER BY front, sa_level, rank",
                           "reading the simulated Pareto fronts");
  if (!s) return Error{s.error()};
  return AllRows(s.value(), [](Statement& r) {
    DirectFrontRow row;
    static_cast<ParetoFrontRow&>(row) = {r.Int(0) ? FrontKind::kSa : FrontKind::kGlobal,
                                         r.OptReal(1),
                                         r.Int(2),
                                         r.Real(3),
                                         r.Real(4),
                                         r.Real(5),
                                         r.Real(6),
                                         r.Real(7)};
    row.records = r.Int(8);
    return row;
  });
}

Status ReplaceFrontChecks(Store& st, const std::vector<FrontCheckRow>& rows) {
  return Replace(st, "DELETE FROM front_check",
                 "INSERT INTO front_check (sa_level, designs, direct_size, surrogate_size, found,"
                 " hv_direct, hv_surrogate, missed_json) VALUES (?, ?, ?, ?, ?, ?, ?, ?)",
                 "writing the front checks", rows, [](Statement& s, const FrontCheckRow& r) {
                   s.Bind(r.sa_level, r.designs, r.direct_size, r.surrogate_size, r.found,
                          r.hv_direct, r.hv_surrogate, nlohmann::json(r.missed).dump());
                 });
}

Expected<std::vector<FrontCheckRow>> FrontChecks(Store& st) {
  if (auto has = st.HasTable("front_check"); !has || !*has) return Empty<FrontCheckRow>(has);
  auto s =
      Statement::Read(st,
                      "SELECT sa_level, designs, direct_size, surrogate_size, found, hv_direct,"
                      " hv_surrogate, missed_json FROM front_check ORDER BY sa_level",
                      "reading the front checks");
  if (!s) return Error{s.error()};
  std::vector<FrontCheckRow> out;
  std::string bad;
  auto rows = AllRows(s.value(), [&](Statement& r) {
    FrontCheckRow row{r.OptReal(0), r.Int(1),  r.Int(2),  r.Int(3),
                      r.Int(4),     r.Real(5), r.Real(6), {}};
    try {
      row.missed = nlohmann::json::parse(r.Text(7)).get<std::vector<std::array<double, 3>>>();
    } catch (const nlohmann::json::exception&) {
      bad = st.path() + ": front_check.missed_json is not a list of (gap, COR, Sa)";
    }
    return row;
  });
  if (!rows) return rows;
  if (!bad.empty()) return Error{bad};
  return rows;
}

namespace {

// The points of surrogate_validation_points or surrogate_loo_points (one shape).
Status ReplacePoints(Store& st, const std::string& table,
                     const std::vector<ValidationPointRow>& points) {
  const std::string clear = "DELETE FROM " + table, what = "writing " + table;
  const std::string insert = "INSERT INTO " + table +
                             " (output, gap, cor, sa, records, simulated, predicted, lower, upper)"
                             " VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?)";
  return Replace(st, clear.c_str(), insert.c_str(), what.c_str(), points,
                 [](Statement& s, const ValidationPointRow& p) {
                   s.Bind(p.output, p.gap_m, p.cor, p.sa_g, p.records, p.simulated, p.predicted,
                          p.lower, p.upper);
                 });
}

Expected<std::vector<ValidationPointRow>> ReadPoints(Store& st, const std::string& table) {
  if (auto has = st.HasTable(table); !has || !*has) return Empty<ValidationPointRow>(has);
  const std::string sql =
      "SELECT output, gap, cor, sa, records, simulated, predicted, lower, upper FROM " + table +
      " ORDER BY output, sa, gap, cor";
  const std::string what = "reading " + table;
  auto s = Statement::Read(st, sql.c_str(), what.c_str());
  if (!s) return Error{s.error()};
  return AllRows(s.value(), [](Statement& r) {
    return ValidationPointRow{r.Text(0), r.Real(1), r.Real(2), r.Real(3), r.Int(4),
                              r.Real(5), r.Real(6), r.Real(7), r.Real(8)};
  });
}

}  // namespace

Status ReplaceValidation(Store& st, const std::vector<ValidationRow>& rows,
                         const std::vector<ValidationPointRow>& points) {
  auto r =
      Replace(st, "DELETE FROM surrogate_validation",
              "INSERT INTO surrogate_validation (output, transform, points, records, q2,"
              " q2_original, rmse, rmse_original, coverage, warning)"
              " VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
              "writing the surrogate validation", rows, [](Statement& s, const ValidationRow& v) {
                s.Bind(v.output, v.transform, v.points, v.records, v.q2, v.q2_original, v.rmse,
                       v.rmse_original, v.coverage, v.warning);
              });
  if (!r) return r;
  return ReplacePoints(st, "surrogate_validation_points", points);
}

Expected<std::vector<ValidationRow>> Validation(Store& st) {
  if (auto has = st.HasTable("surrogate_validation"); !has || !*has)
    return Empty<ValidationRow>(has);
  auto s = Statement::Read(st,
                           "SELECT output, transform, points, records, q2, q2_original, rmse,"
                           " rmse_original, coverage, warning FROM surrogate_validation"
                           " ORDER BY output",
                           "reading the surrogate validation");
  if (!s) return Error{s.error()};
  return AllRows(s.value(), [](Statement& r) {
    return ValidationRow{r.Text(0),    r.Text(1), r.Int(2),  r.Int(3),  r.OptReal(4),
                         r.OptReal(5), r.Real(6), r.Real(7), r.Real(8), r.OptText(9)};
  });
}

Expected<std::vector<ValidationPointRow>> ValidationPoints(Store& st) {
  return ReadPoints(st, "surrogate_validation_points");
}

Status ReplaceLooPoints(Store& st, const std::vector<ValidationPointRow>& points) {
  return ReplacePoints(st, "surrogate_loo_points", points);
}

Expected<std::vector<ValidationPointRow>> LooPoints(Store& st) {
  return ReadPoints(st, "surrogate_loo_points");
}

Status AddRefinementRound(Store& st, const RefinementRow& row) {
  auto s = Statement::Write(st,
                            "INSERT OR REPLACE INTO surrogate_refinement (round, added, total, q2,"
                            " q2_source, stop) VALUES (?, ?, ?, ?, ?, ?)",
                            "writing a refinement round");
  if (!s) return Error{s.error()};
  s->Bind(row.round, row.added, row.total, row.q2, row.q2_source, row.stop);
  return s->Run();
}

Expected<std::vector<RefinementRow>> RefinementRounds(Store& st) {
  if (auto has = st.HasTable("surrogate_refinement"); !has || !*has)
    return Empty<RefinementRow>(has);
  auto s =
      Statement::Read(st,
                      "SELECT round, added, total, q2, q2_source, stop FROM surrogate_refinement"
                      " ORDER BY round",
                      "reading the refinement rounds");
  if (!s) return Error{s.error()};
  return AllRows(s.value(), [](Statement& r) {
    return RefinementRow{r.Int(0), r.Int(1), r.Int(2), r.OptReal(3), r.Text(4), r.OptText(5)};
  });
}

Status ReplaceHazardCurve(Store& st, const std::vector<HazardPoint>& points,
                          const std::string& source) {
  std::vector<std::pair<long, HazardPoint>> rows;
  for (size_t i = 0; i < points.size(); ++i) rows.emplace_back(static_cast<long>(i + 1), points[i]);
  return Replace(st, "DELETE FROM hazard_curve",
                 "INSERT INTO hazard_curve (point, sa_g, annual_rate, source) VALUES (?, ?, ?, ?)",
                 "writing the hazard curve", rows,
                 [&source](Statement& s, const std::pair<long, HazardPoint>& r) {
                   s.Bind(r.first, r.second.sa_g, r.second.annual_rate, source);
                 });
}

Expected<std::vector<HazardPoint>> HazardCurvePoints(Store& st) {
  auto have = st.HasTable("hazard_curve");
  if (!have) return Error{have.error()};
  if (!*have) return std::vector<HazardPoint>{};
  auto s = Statement::Read(st, "SELECT sa_g, annual_rate FROM hazard_curve ORDER BY sa_g",
                           "reading the hazard curve");
  if (!s) return Error{s.error()};
  return AllRows(s.value(), [](Statement& r) { return HazardPoint{r.Real(0), r.Real(1)}; });
}

Status ReplaceRisk(Store& st, const std::vector<RiskRow>& rows) {
  return Replace(st, "DELETE FROM risk",
                 "INSERT INTO risk (design, threshold, annual_rate, rate_lo, rate_hi,"
                 " return_period_years, p_50_years, p_50_lo, p_50_hi)"
                 " VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?)",
                 "writing the risk", rows, [](Statement& s, const RiskRow& r) {
                   s.Bind(r.design, r.threshold, r.annual_rate, r.rate_lo, r.rate_hi,
                          r.return_period_years, r.p_50_years, r.p_50_lo, r.p_50_hi);
                 });
}

Expected<std::vector<RiskRow>> RiskRows(Store& st) {
  auto have = st.HasTable("risk");
  if (!have) return Error{have.error()};
  if (!*have) return std::vector<RiskRow>{};
  auto s = Statement::Read(st,
                           "SELECT design, threshold, annual_rate, rate_lo, rate_hi,"
                           " return_period_years, p_50_years, p_50_lo, p_50_hi FROM risk"
                           " ORDER BY design, threshold",
                           "reading the risk");
  if (!s) return Error{s.error()};
  return AllRows(s.value(), [](Statement& r) {
    return RiskRow{r.Int(0),     r.Real(1),    r.OptReal(2), r.OptReal(3), r.OptReal(4),
                   r.OptReal(5), r.OptReal(6), r.OptReal(7), r.OptReal(8)};
  });
}

}  // namespace vida::store
