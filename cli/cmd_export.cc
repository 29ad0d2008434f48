// vida export --db F --what TABLE --format csv|json|json-table|pelicun [-o F]
#include <charconv>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>

#include "cli/api.h"
#include "cli/commands.h"
#include "cli/common.h"
#include "config/campaign_config.h"
#include "store/export.h"
#include "store/store.h"
#include "store/variants.h"

namespace vida::cli {

namespace {

struct ExportOptions {
  std::string db, what, format = "csv", output;
};

// The shortest text that reads back as the same double.
std::string Shortest(double v) {
  char b[64];
  const auto r = std::to_chars(b, b + sizeof b, v);
  return std::string(b, r.ptr);
}

// RFC 4180: a field with a comma, a quote or a line break is quoted, its quotes doubled.
std::string CsvField(const std::string& s) {
  if (s.find_first_of(",\"\r\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

// A missing value is an empty field, never 0.
std::string CsvCell(const store::Cell& c) {
  if (std::holds_alternative<long>(c)) return std::to_string(std::get<long>(c));
  if (std::holds_alternative<double>(c)) return Shortest(std::get<double>(c));
  if (std::holds_alternative<std::string>(c)) return CsvField(std::get<std::string>(c));
  return "";
}

nlohmann::json JsonCell(const store::Cell& c) {
  if (std::holds_alternative<long>(c)) return std::get<long>(c);
  if (std::holds_alternative<double>(c)) return std::get<double>(c);
  if (std::holds_alternative<std::string>(c)) return std::get<std::string>(c);
  return nullptr;
}

void WriteCsv(std::ostream& out, const store::ExportTable& t) {
  for (size_t i = 0; i < t.columns.size(); ++i)
    out << (i ? "," : "") << CsvField(t.columns[i].name);
  out << "\n";
  for (const auto& row : t.rows) {
    for (size_t i = 0; i < row.size(); ++i) out << (i ? "," : "") << CsvCell(row[i]);
    out << "\n";
  }
}

// One object a row, as pandas reads it: pd.read_json(path, orient="records").
void WriteJsonRecords(std::ostream& out, const store::ExportTable& t) {
  nlohmann::json j = nlohmann::json::array();
  for (const auto& row : t.rows) {
    nlohmann::json r = nlohmann::json::object();
    for (size_t i = 0; i < row.size(); ++i) r[t.columns[i].name] = JsonCell(row[i]);
    j.push_back(std::move(r));
  }
  out << j.dump(1) << "\n";
}

// The table with its columns' units: {what, database, columns: [{name, unit}], rows: [...]}.
void WriteJsonTable(std::ostream& out, const store::ExportTable& t, const ExportOptions& o) {
  nlohmann::json j;
  j["what"] = o.what;
  j["database"] = o.db;
  j["columns"] = nlohmann::json::array();
  for (const store::ExportColumn& c : t.columns)
    j["columns"].push_back(
        {{"name", c.name},
         {"unit", c.unit.empty() ? nlohmann::json(nullptr) : nlohmann::json(c.unit)}});
  j["rows"] = nlohmann::json::array();
  for (const auto& row : t.rows) {
    nlohmann::json r = nlohmann::json::object();
    for (size_t i = 0; i < row.size(); ++i) r[t.columns[i].name] = JsonCell(row[i]);
    j["rows"].push_back(std::move(r));
  }
  out << j.dump(1) << "\n";
}

// The fragility fits as pelicun reads its damage models (store/export.h).
std::string PelicunOf(const std::string& db) {
  if (!std::filesystem::exists(db)) BadInput("--db: " + db + ": no such file");
  auto st = store::Store::OpenReadOnly(db);
  if (!st) BadInput(st.error());
  std::string edp = "n_imp";
  auto camp = (*st)->Campaign();
  if (camp && *camp)
    if (auto stages = config::StagesFromText((*camp)->config_text, (*camp)->config_path))
      edp = stages->edp;
  auto csv = store::PelicunFragilityCsv(**st, edp);
  if (!csv) BadInput(csv.error());
  return *csv;
}

int Export(const ExportOptions& o) {
  if (o.format != "csv" && o.format != "json" && o.format != "json-table" && o.format != "pelicun")
    BadInput("--format: '" + o.format + "' is not one of csv, json, json-table, pelicun");
  if (o.format == "pelicun" && o.what != "fragility")
    BadInput("--format pelicun: only for --what fragility (pelicun's damage-model table)");
  const bool to_file = !o.output.empty() && o.output != "-";
  if (to_file)
    if (auto ok = store::CheckExportOutput(o.output, o.db); !ok) BadInput("-o " + ok.error());
  store::ExportTable table;
  std::ostringstream text;
  if (o.format == "pelicun") {
    text << PelicunOf(o.db);
  } else {
    table = ExportTableOf(o.db, o.what);
    if (o.format == "csv")
      WriteCsv(text, table);
    else if (o.format == "json")
      WriteJsonRecords(text, table);
    else
      WriteJsonTable(text, table, o);
  }
  if (!to_file) {
    std::cout << text.str();
    std::cout.flush();
    if (!std::cout) RunFailed("writing the export to standard output failed");
    return kOk;
  }
  if (auto w = store::WriteReplacing(o.output, text.str()); !w) RunFailed(w.error());
  if (o.format == "pelicun")
    std::fprintf(stderr, "vida export: the fragility fits as a pelicun damage model to %s\n",
                 o.output.c_str());
  else
    std::fprintf(stderr, "vida export: %zu %s row(s) to %s\n", table.rows.size(), o.what.c_str(),
                 o.output.c_str());
  return kOk;
}

}  // namespace

store::ExportTable ExportTableOf(const std::string& db, const std::string& what) {
  if (store::IsVariantsDatabase(db)) {
    auto vs = store::VariantsStore::Open(db, /*read_only=*/true);
    if (!vs) BadInput(vs.error());
    auto table = (*vs)->Export(what);
    if (!table) BadInput("--what: " + table.error());
    return std::move(table).value();
  }
  auto kind = store::ParseExportKind(what);
  if (!kind) BadInput("--what: " + kind.error());
  if (!std::filesystem::exists(db)) BadInput("--db: " + db + ": no such file");
  auto st = store::Store::OpenReadOnly(db);
  if (!st) BadInput(st.error());
  // The fragility thresholds are in the units of the EDP the stored config names.
  std::optional<std::string> edp;
  if (*kind == store::ExportKind::kFragility) {
    auto camp = (*st)->Campaign();
    if (camp && *camp)
      if (auto stages = config::StagesFromText((*camp)->config_text, (*camp)->config_path))
        edp = stages->edp;
  }
  auto table = store::ReadExport(**st, *kind, edp);
  if (!table) RunFailed(table.error());
  return std::move(table).value();
}

void AddExportCommand(CLI::App& app, int& exit_code) {
  CLI::App* c = app.add_subcommand(
      "export", "write a table of a campaign database as CSV or JSON (units in the column names)");
  auto o = std::make_shared<ExportOptions>();
  c->add_option("--db", o->db, "campaign database")->required();
  c->add_option("--what", o->what,
                "the table: " + store::ExportKindList() +
                    "; of a variants campaign's database: " + store::VariantsExportList())
      ->required();
  c->add_option("--format", o->format,
                "csv; json (a list of row objects: pd.read_json(f, orient=\"records\")); "
                "json-table (the columns with their units, then the rows); or pelicun (with "
                "--what fragility: pelicun's damage-model CSV)")
      ->capture_default_str();
  c->add_option("-o,--output", o->output,
                "file to write (default: standard output); never the database, any SQLite file or "
                "a symlink's target (a symlink there is replaced by the file)");
  c->footer(
      "Column names carry their unit as a suffix (gap_m, sa_g, e_imp_j, max_impact_speed_ms); "
      "--format json-table lists each column's unit. A missing value is an empty field (CSV) or "
      "null (JSON), never 0.");
  c->callback([o, &exit_code] { exit_code = Export(*o); });
}

}  // namespace vida::cli
