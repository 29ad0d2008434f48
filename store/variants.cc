#include "store/variants.h"

#include <sqlite3.h>

#include <filesystem>
#include <set>
#include <utility>

namespace vida::store {

namespace {

constexpr const char* kSchema = R"SQL(
CREATE TABLE IF NOT EXISTS variants_meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS variants (
  name TEXT PRIMARY KEY, position INTEGER NOT NULL, database TEXT NOT NULL,
  overrides TEXT NOT NULL, identity TEXT NOT NULL, results_from TEXT, state TEXT NOT NULL,
  jobs INTEGER, done INTEGER, failed INTEGER, choose_by TEXT, decision TEXT, reason TEXT,
  chosen_gap REAL, chosen_cor REAL, first_gap REAL, first_cor REAL
);
CREATE TABLE IF NOT EXISTS decision_robustness (
  gap REAL NOT NULL, cor REAL NOT NULL, variant TEXT NOT NULL, score_kind TEXT NOT NULL,
  score REAL, rank INTEGER, regret REAL, chosen_by TEXT, compares INTEGER NOT NULL,
  worst_regret REAL, robust INTEGER NOT NULL, PRIMARY KEY (gap, cor, variant)
);
)SQL";

// The copies of each variant's tables: (its table or view, the parent's table).
constexpr std::pair<const char*, const char*> kCopies[] = {
    {"results_view", "variant_results"},
    {"design_choice", "variant_design_choice"},
    {"fragility", "variant_fragility"},
    {"ida_designs", "variant_ida_designs"},
};

// A prepared statement of the variants database, finalised when it goes.
class Stmt {
 public:
  Stmt(sqlite3* db, const std::string& sql) {
    ok_ = sqlite3_prepare_v2(db, sql.c_str(), -1, &s_, nullptr) == SQLITE_OK;
  }
  ~Stmt() { sqlite3_finalize(s_); }
  Stmt(const Stmt&) = delete;
  Stmt& operator=(const Stmt&) = delete;
  bool ok() const { return ok_; }
  sqlite3_stmt* get() { return s_; }
  void Text(int i, const std::string& v) {
    sqlite3_bind_text(s_, i, v.c_str(), static_cast<int>(v.size()), SQLITE_TRANSIENT);
  }
  void Text(int i, const std::optional<std::string>& v) {
    if (v)
      Text(i, *v);
    else
      sqlite3_bind_null(s_, i);
  }
  void Real(int i, std::optional<double> v) {
    if (v)
      sqlite3_bind_double(s_, i, *v);
    else
      sqlite3_bind_null(s_, i);
  }
  void Int(int i, std::optional<long> v) {
    if (v)
      sqlite3_bind_int64(s_, i, *v);
    else
      sqlite3_bind_null(s_, i);
  }
  int Step() { return sqlite3_step(s_); }
  std::string ColText(int c) {
    const unsigned char* t = sqlite3_column_text(s_, c);
    return t ? reinterpret_cast<const char*>(t) : "";
  }
  std::optional<std::string> OptText(int c) {
    if (sqlite3_column_type(s_, c) == SQLITE_NULL) return std::nullopt;
    return ColText(c);
  }
  std::optional<double> OptReal(int c) {
    if (sqlite3_column_type(s_, c) == SQLITE_NULL) return std::nullopt;
    return sqlite3_column_double(s_, c);
  }
  std::optional<long> OptInt(int c) {
    if (sqlite3_column_type(s_, c) == SQLITE_NULL) return std::nullopt;
    return static_cast<long>(sqlite3_column_int64(s_, c));
  }

 private:
  sqlite3_stmt* s_ = nullptr;
  bool ok_ = false;
};

std::string Quoted(const std::string& name) {
  std::string q = "\"";
  for (char c : name) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

// The columns (name, declared type) of `table` in schema `schema`; empty when it does not exist.
std::vector<std::pair<std::string, std::string>> Columns(sqlite3* db, const std::string& schema,
                                                         const std::string& table) {
  std::vector<std::pair<std::string, std::string>> out;
  Stmt s(db, "PRAGMA " + schema + ".table_info(" + Quoted(table) + ")");
  if (!s.ok()) return out;
  while (s.Step() == SQLITE_ROW) out.emplace_back(s.ColText(1), s.ColText(2));
  return out;
}

}  // namespace

bool IsVariantsDatabase(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) return false;
  sqlite3* db = nullptr;
  bool yes = false;
  if (sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr) == SQLITE_OK) {
    Stmt s(db,
           "SELECT count(*) FROM sqlite_master WHERE type = 'table' AND name = 'variants_meta'");
    yes = s.ok() && s.Step() == SQLITE_ROW && sqlite3_column_int(s.get(), 0) == 1;
  }
  sqlite3_close(db);
  return yes;
}

std::string VariantsFolder(const std::string& parent_db) {
  std::filesystem::path p(parent_db);
  p.replace_extension(".variants");
  return p.string();
}

Status CopyCampaignDatabase(const std::string& from, const std::string& to,
                            const std::string& name) {
  std::error_code ec;
  if (std::filesystem::exists(to, ec)) return Error{to + ": exists: not copied over"};
  const std::string tmp = to + ".copying";
  std::filesystem::remove(tmp, ec);
  sqlite3* db = nullptr;
  std::string error;
  if (sqlite3_open_v2(from.c_str(), &db, SQLITE_OPEN_READONLY, nullptr) != SQLITE_OK) {
    error = from + ": opening: " + (db ? sqlite3_errmsg(db) : "out of memory");
  } else {
    Stmt s(db, "VACUUM INTO ?");
    if (s.ok()) s.Text(1, tmp);
    if (!s.ok() || s.Step() != SQLITE_DONE)
      error = from + ": copying to " + to + ": " + sqlite3_errmsg(db);
  }
  sqlite3_close(db);
  db = nullptr;
  if (error.empty()) {
    if (sqlite3_open_v2(tmp.c_str(), &db, SQLITE_OPEN_READWRITE, nullptr) == SQLITE_OK) {
      Stmt s(db, "UPDATE campaign SET name = ?");
      if (s.ok()) s.Text(1, name);
      if (!s.ok() || s.Step() != SQLITE_DONE)
        error = tmp + ": naming its campaign: " + sqlite3_errmsg(db);
    } else {
      error = tmp + ": opening the copy: " + (db ? sqlite3_errmsg(db) : "out of memory");
    }
    sqlite3_close(db);
  }
  if (error.empty()) {
    std::filesystem::rename(tmp, to, ec);
    if (ec) error = tmp + ": cannot be renamed to " + to + ": " + ec.message();
  }
  if (!error.empty()) {
    std::filesystem::remove(tmp, ec);
    return Error{error};
  }
  return Status::Ok();
}

Expected<std::unique_ptr<VariantsStore>> VariantsStore::Open(const std::string& path,
                                                             bool read_only) {
  std::unique_ptr<VariantsStore> v(new VariantsStore());
  v->path_ = path;
  v->read_only_ = read_only;
  const int flags = read_only ? SQLITE_OPEN_READONLY : SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE;
  if (sqlite3_open_v2(path.c_str(), &v->db_, flags | SQLITE_OPEN_NOMUTEX, nullptr) != SQLITE_OK)
    return v->Fault("opening");
  sqlite3_busy_timeout(v->db_, 5000);
  {
    Stmt s(v->db_,
           "SELECT count(*), coalesce(sum(name = 'variants_meta'), 0), "
           "coalesce(sum(name = 'campaign'), 0) FROM sqlite_master WHERE type = 'table'");
    if (!s.ok() || s.Step() != SQLITE_ROW) return v->Fault("reading its tables");
    const long tables = sqlite3_column_int64(s.get(), 0);
    if (sqlite3_column_int64(s.get(), 2) == 1)
      return Error{path +
                   ": is a campaign database, not the database of a variants campaign: give "
                   "another --db"};
    if (tables > 0 && sqlite3_column_int64(s.get(), 1) == 0)
      return Error{path + ": is an SQLite database, but not a vida variants database"};
    if (read_only && tables == 0) return Error{path + ": not a vida variants database"};
  }
  if (read_only) return v;
  if (Status r = v->Exec("PRAGMA journal_mode=WAL"); !r) return r.as_error();
  // decision_robustness is derived (computed anew by every run): one of an earlier layout is
  // dropped and made again rather than migrated.
  if (const auto cols = Columns(v->db_, "main", "decision_robustness"); !cols.empty()) {
    bool has = false;
    for (const auto& c : cols) has = has || c.first == "compares";
    if (!has)
      if (Status r = v->Exec("DROP TABLE decision_robustness"); !r) return r.as_error();
  }
  if (Status r = v->Exec(kSchema); !r) return r.as_error();
  Stmt version(v->db_, "SELECT value FROM variants_meta WHERE key = 'schema_version'");
  if (version.ok() && version.Step() == SQLITE_ROW &&
      std::stoi(version.ColText(0)) > kVariantsSchemaVersion)
    return Error{path + ": variants database version " + version.ColText(0) +
                 " is newer than this vida understands (" + std::to_string(kVariantsSchemaVersion) +
                 ")"};
  if (Status r = v->Exec("INSERT OR IGNORE INTO variants_meta VALUES ('schema_version', '" +
                         std::to_string(kVariantsSchemaVersion) + "')");
      !r)
    return r.as_error();
  return v;
}

VariantsStore::~VariantsStore() { sqlite3_close(db_); }

Error VariantsStore::Fault(const std::string& what) const {
  return Error{path_ + ": " + what + ": " + (db_ ? sqlite3_errmsg(db_) : "out of memory")};
}

Status VariantsStore::Exec(const std::string& sql) {
  char* message = nullptr;
  if (sqlite3_exec(db_, sql.c_str(), nullptr, nullptr, &message) == SQLITE_OK) return Status::Ok();
  std::string m = message ? message : "failed";
  sqlite3_free(message);
  return Error{path_ + ": " + m};
}

Status VariantsStore::SetConfig(const std::string& config_path, const std::string& config_text) {
  Stmt s(db_, "INSERT OR REPLACE INTO variants_meta VALUES (?, ?)");
  if (!s.ok()) return Fault("storing the config");
  for (const auto& [k, v] : {std::pair<std::string, std::string>{"config_path", config_path},
                             {"config_text", config_text}}) {
    sqlite3_reset(s.get());
    s.Text(1, k);
    s.Text(2, v);
    if (s.Step() != SQLITE_DONE) return Fault("storing the config");
  }
  return Status::Ok();
}

Expected<std::optional<std::string>> VariantsStore::ConfigText() {
  Stmt s(db_, "SELECT value FROM variants_meta WHERE key = 'config_text'");
  if (!s.ok()) return Fault("reading the config");
  if (s.Step() != SQLITE_ROW) return std::optional<std::string>{};
  return std::optional<std::string>{s.ColText(0)};
}

Status VariantsStore::ReplaceVariants(const std::vector<VariantRow>& rows) {
  VIDA_RETURN_IF_ERROR(Exec("BEGIN IMMEDIATE"));
  auto rollback = [&](Error e) {
    (void)Exec("ROLLBACK");
    return e;
  };
  std::set<std::string> listed;
  for (const VariantRow& r : rows) listed.insert(r.name);
  std::vector<std::string> gone;
  {
    Stmt s(db_, "SELECT name FROM variants");
    if (!s.ok()) return rollback(Fault("reading the variants"));
    while (s.Step() == SQLITE_ROW)
      if (!listed.count(s.ColText(0))) gone.push_back(s.ColText(0));
  }
  for (const std::string& name : gone) {
    for (const auto& [from, to] : kCopies) {
      if (Columns(db_, "main", to).empty()) continue;
      Stmt d(db_, std::string("DELETE FROM ") + to + " WHERE variant = ?");
      d.Text(1, name);
      if (!d.ok() || d.Step() != SQLITE_DONE) return rollback(Fault("removing a variant"));
    }
    for (const char* sql : {"DELETE FROM variants WHERE name = ?",
                            "DELETE FROM decision_robustness WHERE variant = ?"}) {
      Stmt d(db_, sql);
      d.Text(1, name);
      if (!d.ok() || d.Step() != SQLITE_DONE) return rollback(Fault("removing a variant"));
    }
  }
  for (const VariantRow& r : rows)
    if (Status u = UpdateVariant(r); !u) return rollback(u.as_error());
  return Exec("COMMIT");
}

Status VariantsStore::UpdateVariant(const VariantRow& r) {
  Stmt s(db_,
         "INSERT OR REPLACE INTO variants (name, position, database, overrides, identity, "
         "results_from, state, jobs, done, failed, choose_by, decision, reason, chosen_gap, "
         "chosen_cor, first_gap, first_cor) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, "
         "?, ?)");
  if (!s.ok()) return Fault("storing a variant");
  s.Text(1, r.name);
  s.Int(2, r.position);
  s.Text(3, r.database);
  s.Text(4, r.overrides);
  s.Text(5, r.identity);
  s.Text(6, r.results_from);
  s.Text(7, r.state);
  s.Int(8, r.jobs);
  s.Int(9, r.done);
  s.Int(10, r.failed);
  s.Text(11, r.choose_by);
  s.Text(12, r.decision);
  s.Text(13, r.reason);
  s.Real(14, r.chosen_gap);
  s.Real(15, r.chosen_cor);
  s.Real(16, r.first_gap);
  s.Real(17, r.first_cor);
  if (s.Step() != SQLITE_DONE) return Fault("storing variant " + r.name);
  return Status::Ok();
}

Expected<std::vector<VariantRow>> VariantsStore::Variants() {
  Stmt s(db_,
         "SELECT name, position, database, overrides, identity, results_from, state, jobs, done, "
         "failed, choose_by, decision, reason, chosen_gap, chosen_cor, first_gap, first_cor FROM "
         "variants ORDER BY position");
  if (!s.ok()) return Fault("reading the variants");
  std::vector<VariantRow> out;
  for (int rc; (rc = s.Step()) == SQLITE_ROW;) {
    VariantRow r;
    r.name = s.ColText(0);
    r.position = *s.OptInt(1);
    r.database = s.ColText(2);
    r.overrides = s.ColText(3);
    r.identity = s.ColText(4);
    r.results_from = s.OptText(5);
    r.state = s.ColText(6);
    r.jobs = s.OptInt(7);
    r.done = s.OptInt(8);
    r.failed = s.OptInt(9);
    r.choose_by = s.OptText(10);
    r.decision = s.OptText(11);
    r.reason = s.OptText(12);
    r.chosen_gap = s.OptReal(13);
    r.chosen_cor = s.OptReal(14);
    r.first_gap = s.OptReal(15);
    r.first_cor = s.OptReal(16);
    out.push_back(std::move(r));
  }
  return out;
}

Status VariantsStore::CopyTable(const std::string& from, const std::string& to,
                                const std::string& name) {
  const auto src = Columns(db_, "v", from);
  if (src.empty()) return Status::Ok();
  auto have = Columns(db_, "main", to);
  if (have.empty()) {
    std::string sql = "CREATE TABLE " + to + " (variant TEXT NOT NULL";
    for (const auto& [col, type] : src)
      sql += ", " + Quoted(col) + (type.empty() ? "" : " " + type);
    VIDA_RETURN_IF_ERROR(Exec(sql + ")"));
    VIDA_RETURN_IF_ERROR(
        Exec("CREATE INDEX IF NOT EXISTS " + to + "_variant ON " + to + " (variant)"));
    if (to == "variant_results")
      VIDA_RETURN_IF_ERROR(Exec("CREATE VIEW IF NOT EXISTS results_view AS SELECT * FROM " + to));
  } else {
    std::set<std::string> names;
    for (const auto& c : have) names.insert(c.first);
    for (const auto& [col, type] : src)
      if (!names.count(col))
        VIDA_RETURN_IF_ERROR(Exec("ALTER TABLE " + to + " ADD COLUMN " + Quoted(col) +
                                  (type.empty() ? "" : " " + type)));
  }
  {
    Stmt d(db_, "DELETE FROM " + to + " WHERE variant = ?");
    d.Text(1, name);
    if (!d.ok() || d.Step() != SQLITE_DONE) return Fault("replacing the copy of " + from);
  }
  std::string cols;
  for (const auto& c : src) cols += ", " + Quoted(c.first);
  Stmt ins(db_, "INSERT INTO " + to + " (variant" + cols + ") SELECT ?" + cols + " FROM v." +
                    Quoted(from));
  if (!ins.ok()) return Fault("copying " + from);
  ins.Text(1, name);
  if (ins.Step() != SQLITE_DONE) return Fault("copying " + from + " of variant " + name);
  return Status::Ok();
}

Status VariantsStore::CopyVariant(const std::string& name, const std::string& variant_db) {
  {
    Stmt a(db_, "ATTACH DATABASE ? AS v");
    a.Text(1, variant_db);
    if (!a.ok() || a.Step() != SQLITE_DONE) return Fault("opening " + variant_db);
  }
  Status copied = Exec("BEGIN IMMEDIATE");
  for (const auto& [from, to] : kCopies) {
    if (!copied) break;
    copied = CopyTable(from, to, name);
  }
  if (copied)
    copied = Exec("COMMIT");
  else
    (void)Exec("ROLLBACK");
  const Status detached = Exec("DETACH DATABASE v");
  return copied ? detached : copied;
}

Status VariantsStore::ReplaceRobustness(const std::vector<RobustnessRow>& rows) {
  VIDA_RETURN_IF_ERROR(Exec("BEGIN IMMEDIATE; DELETE FROM decision_robustness"));
  Stmt s(db_,
         "INSERT INTO decision_robustness (gap, cor, variant, score_kind, score, rank, regret, "
         "chosen_by, compares, worst_regret, robust) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)");
  if (!s.ok()) {
    const Error e = Fault("storing decision_robustness");
    (void)Exec("ROLLBACK");
    return e;
  }
  for (const RobustnessRow& r : rows) {
    sqlite3_reset(s.get());
    s.Real(1, r.gap_m);
    s.Real(2, r.cor);
    s.Text(3, r.variant);
    s.Text(4, r.score_kind);
    s.Real(5, r.score);
    s.Int(6, r.rank);
    s.Real(7, r.regret);
    s.Text(8, r.chosen_by);
    s.Int(9, r.compares ? 1L : 0L);
    s.Real(10, r.worst_regret);
    s.Int(11, r.robust ? 1L : 0L);
    if (s.Step() != SQLITE_DONE) {
      const Error e = Fault("storing decision_robustness");
      (void)Exec("ROLLBACK");
      return e;
    }
  }
  return Exec("COMMIT");
}

Expected<std::vector<RobustnessRow>> VariantsStore::Robustness() {
  Stmt s(db_,
         "SELECT r.gap, r.cor, r.variant, r.score_kind, r.score, r.rank, r.regret, r.chosen_by, "
         "r.compares, r.worst_regret, r.robust FROM decision_robustness r LEFT JOIN variants v ON "
         "v.name = r.variant ORDER BY r.gap, r.cor, v.position");
  if (!s.ok()) return Fault("reading decision_robustness");
  std::vector<RobustnessRow> out;
  while (s.Step() == SQLITE_ROW) {
    RobustnessRow r;
    r.gap_m = *s.OptReal(0);
    r.cor = *s.OptReal(1);
    r.variant = s.ColText(2);
    r.score_kind = s.ColText(3);
    r.score = s.OptReal(4);
    r.rank = s.OptInt(5);
    r.regret = s.OptReal(6);
    r.chosen_by = s.OptText(7);
    r.compares = s.OptInt(8).value_or(0) != 0;
    r.worst_regret = s.OptReal(9);
    r.robust = s.OptInt(10).value_or(0) != 0;
    out.push_back(std::move(r));
  }
  return out;
}

std::string VariantsExportList() {
  return "results, design_choice, fragility, ida_designs, variants, robustness";
}

Expected<ExportTable> VariantsStore::Export(const std::string& what) {
  // In the variants' order, then each table's own.
  const std::string by = " LEFT JOIN variants AS w ON w.name = t.variant ORDER BY w.position";
  std::string sql;
  if (what == "results")
    sql = "SELECT t.* FROM variant_results t" + by + ", t.stage, t.design_point, t.record, t.sa";
  else if (what == "design_choice")
    sql = "SELECT t.* FROM variant_design_choice t" + by + ", t.design";
  else if (what == "fragility")
    sql = "SELECT t.* FROM variant_fragility t" + by + ", t.design, t.threshold";
  else if (what == "ida_designs")
    sql = "SELECT t.* FROM variant_ida_designs t" + by + ", t.design";
  else if (what == "variants")
    sql = "SELECT * FROM variants ORDER BY position";
  else if (what == "robustness")
    sql = "SELECT t.* FROM decision_robustness t" + by + ", t.gap, t.cor";
  else
    return Error{"'" + what + "' is not one of " + VariantsExportList() + " (" + path_ +
                 " is the database of a variants campaign)"};
  Stmt s(db_, sql);
  if (!s.ok())
    return Error{path_ + ": has no table for '" + what +
                 "' yet (no variant has finished; vida status --db " + path_ + ")"};
  ExportTable t;
  const int n = sqlite3_column_count(s.get());
  for (int c = 0; c < n; ++c) {
    t.columns.push_back(ExportColumnOf(sqlite3_column_name(s.get(), c), std::nullopt));
    const char* type = sqlite3_column_decltype(s.get(), c);
    t.columns.back().type = type ? type : "";
  }
  for (int rc; (rc = s.Step()) != SQLITE_DONE;) {
    if (rc != SQLITE_ROW) return Fault("reading " + what);
    std::vector<Cell> row;
    for (int c = 0; c < n; ++c) {
      switch (sqlite3_column_type(s.get(), c)) {
        case SQLITE_INTEGER:
          row.emplace_back(static_cast<long>(sqlite3_column_int64(s.get(), c)));
          break;
        case SQLITE_FLOAT:
          row.emplace_back(sqlite3_column_double(s.get(), c));
          break;
        case SQLITE_NULL:
          row.emplace_back(std::monostate{});
          break;
        default:
          row.emplace_back(s.ColText(c));
      }
    }
    t.rows.push_back(std::move(row));
  }
  return t;
}

}  // namespace vida::store
