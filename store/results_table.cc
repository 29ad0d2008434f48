#include "store/results_table.h"

#include <algorithm>
#include <type_traits>

#include "engine/dynamics/result_schema.h"

namespace vida::store {

namespace {

constexpr const char* kHeading = "### `results`";
constexpr const char* kNowSql = "((julianday('now') - 2440587.5) * 86400.0)";

std::vector<ResultColumn> MakeColumns() {
  std::vector<ResultColumn> c = {
      {"job_seq", "INTEGER PRIMARY KEY REFERENCES jobs(seq)", "", "the job (`jobs.seq`)"},
      {"job_id", "TEXT NOT NULL", "", "its id (`jobs.id`)"},
  };
  dynamics::ForEachOutput([&](const auto& f) {
    using T = typename std::decay_t<decltype(f)>::Type;
    // Columns added by a later schema version are nullable: a migrated database has no value
    // for its older rows.
    std::string sql = std::is_integral_v<T> ? "INTEGER" : "REAL";
    if (f.since == 1) sql += " NOT NULL";
    c.push_back({f.column, sql, f.unit, f.doc, f.since});
  });
  c.push_back({"cpu_s", "REAL NOT NULL", "s", "time the worker spent on the job (wall clock)"});
  c.push_back({"worker", "TEXT NOT NULL", "", "worker name"});
  c.push_back({"received_at", std::string("REAL NOT NULL DEFAULT ") + kNowSql, "s",
               "when the scheduler stored it"});
  return c;
}

// A markdown table cell: a '|' in the text would end it.
std::string Cell(const std::string& s) {
  std::string out;
  for (char ch : s) {
    if (ch == '|') out += '\\';
    out += ch;
  }
  return out;
}

}  // namespace

const std::vector<ResultColumn>& ResultColumns() {
  static const std::vector<ResultColumn> columns = MakeColumns();
  return columns;
}

std::string ResultsTableSql() {
  size_t width = 0;
  for (const ResultColumn& c : ResultColumns()) width = std::max(width, c.name.size());
  std::string sql = "CREATE TABLE IF NOT EXISTS results (\n";
  const auto& columns = ResultColumns();
  for (size_t i = 0; i < columns.size(); ++i) {
    sql += "  " + columns[i].name + std::string(width + 1 - columns[i].name.size(), ' ') +
           columns[i].sql;
    sql += i + 1 < columns.size() ? ",\n" : "\n";
  }
  return sql + ");\n";
}

std::vector<std::string> ResultsMigrationSql(int from, const std::vector<std::string>& present) {
  std::vector<std::string> sql;
  for (const ResultColumn& c : ResultColumns())
    if (c.since > from && std::find(present.begin(), present.end(), c.name) == present.end())
      sql.push_back("ALTER TABLE results ADD COLUMN " + c.name + " " + c.sql);
  if (from < 2) sql.push_back("UPDATE results SET n_imp_all = n_imp");
  return sql;
}

std::string ResultsInsertSql() {
  std::string names, marks;
  for (const ResultColumn& c : ResultColumns()) {
    names += (names.empty() ? "" : ", ") + c.name;
    marks += marks.empty() ? "?" : ", ?";
  }
  return "INSERT OR IGNORE INTO results (" + names + ") VALUES (" + marks + ")";
}

std::string ResultsTableMarkdown() {
  std::string md = "| column | unit | meaning |\n|---|---|---|\n";
  for (const ResultColumn& c : ResultColumns())
    md += "| " + c.name + " | " + (c.unit.empty() ? "" : Cell(c.unit) + " ") + "| " + Cell(c.doc) +
          " |\n";
  return md;
}

Expected<std::string> WithResultsTable(const std::string& doc) {
  const size_t heading = doc.find(std::string("\n") + kHeading);
  if (heading == std::string::npos) return Error{std::string("no heading ") + kHeading};
  const size_t table = doc.find("\n|", heading + 1);
  const size_t next_heading = doc.find("\n#", heading + 1);
  if (table == std::string::npos || table > next_heading)
    return Error{std::string("no table under ") + kHeading};
  // The table ends at the first line that is not a table row.
  size_t end = table + 1;
  while (end < doc.size() && doc[end] == '|') {
    const size_t eol = doc.find('\n', end);
    end = eol == std::string::npos ? doc.size() : eol + 1;
  }
  return doc.substr(0, table + 1) + ResultsTableMarkdown() + doc.substr(end);
}

}  // namespace vida::store
