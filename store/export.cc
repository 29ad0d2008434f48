#include "store/export.h"

#include <utility>

namespace vida::store {

namespace {

struct Unit {
  const char* column;  // as the view names it
  const char* unit;
  const char* suffix;
};

// The units of the views' columns (docs/schema.md).
constexpr Unit kUnits[] = {
    {"gap", "m", "m"},
    {"sa", "g", "g"},
    {"sa_level", "g", "g"},
    {"median_sa", "g", "g"},
    {"median_lo", "g", "g"},
    {"median_hi", "g", "g"},
    {"e_in", "J", "j"},
    {"e_dam", "J", "j"},
    {"e_imp", "J", "j"},
    {"e_tot", "J", "j"},
    {"e_gain", "J", "j"},
    {"max_abs_disp", "m", "m"},
    {"mean_max_abs_disp", "m", "m"},
    {"max_impact_speed", "m/s", "ms"},
    {"impulse_sum", "N s", "ns"},
    {"max_bending_stress", "Pa", "pa"},
    {"mean_max_bending_stress", "Pa", "pa"},
    {"max_support_force", "N", "n"},
    {"mean_max_support_force", "N", "n"},
    {"cpu_s", "s", "s"},
    {"dt_s", "s", "s"},
    {"duration_s", "s", "s"},
};

ExportColumn Column(const std::string& view_name, const std::optional<std::string>& edp) {
  // The thresholds are in the units of their EDP.
  const std::string key = view_name == "threshold" && edp ? *edp : view_name;
  std::string unit, suffix;
  for (const Unit& u : kUnits)
    if (key == u.column) unit = u.unit, suffix = u.suffix;
  const std::string tail = "_" + suffix;
  const bool has = view_name.size() > tail.size() &&
                   view_name.compare(view_name.size() - tail.size(), tail.size(), tail) == 0;
  // The declared type is the caller's to set: it has the statement.
  return {suffix.empty() || has ? view_name : view_name + tail, unit, ""};
}

Expected<std::string> Sql(Store& st, ExportKind what) {
  auto need = [&](const char* table) -> Expected<bool> {
    auto h = st.HasTable(table);
    if (!h) return Error{h.error()};
    if (!*h)
      return Error{st.path() + ": has no " + table +
                   " table (a database of an older vida: open it once with this one's `vida run`)"};
    return true;
  };
  switch (what) {
    case ExportKind::kResults:
      return std::string(
          "SELECT * FROM results_view ORDER BY stage, design_point, record, record_hash, job_id");
    case ExportKind::kDesignMeans:
      return std::string("SELECT * FROM design_means ORDER BY stage, design_point");
    case ExportKind::kIda:
      return std::string("SELECT * FROM ida_curves ORDER BY design, record, record_hash, sa");
    case ExportKind::kFragility:
      for (const char* t : {"fragility", "design_choice"})
        if (auto n = need(t); !n) return Error{n.error()};
      return std::string(
          "SELECT f.*, c.gap, c.cor, c.chosen FROM fragility f"
          " LEFT JOIN design_choice c ON c.design = f.design ORDER BY f.design, f.threshold");
    case ExportKind::kFronts: {
      if (auto n = need("pareto_front"); !n) return Error{n.error()};
      std::string sql =
          "SELECT 'surrogate' AS source, front, sa_level, rank, gap, cor, sa, o1, o2,"
          " NULL AS records FROM pareto_front";
      auto direct = st.HasTable("direct_front");
      if (!direct) return Error{direct.error()};
      if (*direct)
        sql +=
            " UNION ALL SELECT 'simulated', front, sa_level, rank, gap, cor, sa, o1, o2, records"
            " FROM direct_front";
      return sql + " ORDER BY source, front, sa_level, rank, gap, cor";
    }
  }
  return Error{"unknown export"};
}

}  // namespace

Expected<ExportKind> ParseExportKind(const std::string& what) {
  static const std::pair<const char*, ExportKind> kKinds[] = {
      {"results", ExportKind::kResults}, {"design_means", ExportKind::kDesignMeans},
      {"ida", ExportKind::kIda},         {"fragility", ExportKind::kFragility},
      {"fronts", ExportKind::kFronts},
  };
  for (const auto& [name, kind] : kKinds)
    if (what == name) return kind;
  return Error{"'" + what + "' is not one of " + ExportKindList()};
}

std::string ExportKindList() { return "results, design_means, ida, fragility, fronts"; }

Expected<ExportTable> ReadExport(Store& st, ExportKind what,
                                 const std::optional<std::string>& fragility_edp) {
  auto sql = Sql(st, what);
  if (!sql) return Error{sql.error()};
  auto s = Statement::Read(st, sql->c_str(), "reading the table to export");
  if (!s) return Error{s.error()};
  ExportTable t;
  for (int c = 0; c < s->columns(); ++c) {
    t.columns.push_back(Column(s->ColumnName(c), fragility_edp));
    t.columns.back().type = s->ColumnType(c);
  }
  for (;;) {
    auto more = s->Next();
    if (!more) return Error{more.error()};
    if (!*more) break;
    std::vector<Cell> row;
    row.reserve(t.columns.size());
    for (int c = 0; c < s->columns(); ++c) row.push_back(s->Value(c));
    t.rows.push_back(std::move(row));
  }
  return t;
}

}  // namespace vida::store
