#include "store/store.h"

#include <malloc.h>
#include <sqlite3.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <functional>
#include <type_traits>

#include "engine/common/check.h"
#include "engine/common/clock.h"
#include "store/results_table.h"
#include "store/schema.sql.h"

namespace vida::store {

namespace {

double Now() { return SystemClock::Default().Wall(); }

// surrogate_models has transform, back_transform, noise_json and q2_original (docs/surrogate.md):
// the ALTER TABLE statements a database of an older vida needs, from the
// rows of its PRAGMA table_info(surrogate_models) (the name is column 1). Its old rows keep
// NULL there (read as transform none, no noise, no Q^2 in the output's units, and the measure
// o1 for O1 and n_imp for O2).
std::string AddMissingSurrogateColumns(const std::vector<std::vector<std::string>>& info) {
  std::string sql;
  for (const char* column : {"transform TEXT", "back_transform TEXT", "noise_json TEXT",
                             "q2_original REAL", "measure TEXT"}) {
    const std::string name = std::string(column).substr(0, std::string(column).find(' '));
    bool have = false;
    for (const auto& row : info) have = have || (row.size() > 1 && row[1] == name);
    if (!have) sql += std::string("ALTER TABLE surrogate_models ADD COLUMN ") + column + "; ";
  }
  return sql;
}

class Bind {
 public:
  explicit Bind(sqlite3_stmt* s) : s_(s) {
    sqlite3_reset(s_);
    sqlite3_clear_bindings(s_);
  }
  Bind& Text(const std::string& v) {
    sqlite3_bind_text(s_, ++i_, v.data(), static_cast<int>(v.size()), SQLITE_TRANSIENT);
    return *this;
  }
  Bind& Real(double v) {
    sqlite3_bind_double(s_, ++i_, v);
    return *this;
  }
  Bind& Int(long v) {
    sqlite3_bind_int64(s_, ++i_, v);
    return *this;
  }
  Bind& Null() {
    sqlite3_bind_null(s_, ++i_);
    return *this;
  }
  Bind& Blob(const void* p, size_t n) {
    sqlite3_bind_blob64(s_, ++i_, p, n, SQLITE_TRANSIENT);
    return *this;
  }

 private:
  sqlite3_stmt* s_;
  int i_ = 0;
};

std::string Col(sqlite3_stmt* s, int i) {
  const unsigned char* t = sqlite3_column_text(s, i);
  return t ? reinterpret_cast<const char*>(t) : "";
}

// Runs SQL for the migrations below (Store::Query and Store::Exec, which are private).
using QueryFn =
    std::function<Expected<std::vector<std::vector<std::string>>>(const std::string& sql)>;
using ExecFn = std::function<Status(const std::string& sql)>;

Expected<std::vector<std::string>> TableColumns(const QueryFn& query, const std::string& table) {
  auto rows = query("SELECT name FROM pragma_table_info('" + table + "')");
  if (!rows) return Error{rows.error()};
  std::vector<std::string> names;
  for (const auto& r : *rows) names.push_back(r[0]);
  return names;
}

bool HasColumn(const std::vector<std::string>& columns, const char* name) {
  return std::find(columns.begin(), columns.end(), name) != columns.end();
}

Status InTransaction(const ExecFn& exec, const std::string& sql) {
  if (auto r = exec("BEGIN; " + sql + " COMMIT"); !r) {
    (void)exec("ROLLBACK");
    return r;
  }
  return Status::Ok();
}

// The fragility stage's tables of a database made by an older vida (docs/fragility.md):
// fragility gains the bootstrap intervals of its fits (NULL in the old rows); fragility_surface
// and design_choice are rebuilt, because a column of each that was NOT NULL must now hold NULL
// (a probability or a volume where no fit exists). The old surface's P = 0 cells of thresholds
// without a fit become NULL; the old volumes are kept, with coverage NULL (not known).
Status MigrateFragilityTables(const QueryFn& query, const ExecFn& exec) {
  auto fragility = TableColumns(query, "fragility");
  if (!fragility) return Error{fragility.error()};
  std::string add;
  for (const char* c : {"median_lo", "median_hi", "beta_lo", "beta_hi"})
    if (!HasColumn(*fragility, c))
      add += std::string("ALTER TABLE fragility ADD COLUMN ") + c + " REAL; ";
  if (!add.empty())
    if (auto r = InTransaction(exec, add); !r)
      return Error{"adding the fit intervals: " + r.error()};
  auto surface = TableColumns(query, "fragility_surface");
  if (!surface) return Error{surface.error()};
  if (!HasColumn(*surface, "observed")) {
    auto r = InTransaction(
        exec,
        "CREATE TABLE fragility_surface_new (design INTEGER NOT NULL, threshold REAL NOT NULL,"
        " sa REAL NOT NULL, probability REAL, observed REAL);"
        " INSERT INTO fragility_surface_new (design, threshold, sa, probability)"
        " SELECT s.design, s.threshold, s.sa,"
        " CASE WHEN f.median_sa IS NULL THEN NULL ELSE s.probability END"
        " FROM fragility_surface s LEFT JOIN fragility f"
        " ON f.design = s.design AND f.threshold = s.threshold;"
        " DROP TABLE fragility_surface;"
        " ALTER TABLE fragility_surface_new RENAME TO fragility_surface;");
    if (!r) return Error{"rebuilding fragility_surface: " + r.error()};
  }
  auto choice = TableColumns(query, "design_choice");
  if (!choice) return Error{choice.error()};
  if (!HasColumn(*choice, "coverage")) {
    auto r = InTransaction(
        exec,
        "CREATE TABLE design_choice_new (design INTEGER PRIMARY KEY, gap REAL NOT NULL,"
        " cor REAL NOT NULL, volume REAL, chosen INTEGER NOT NULL, coverage REAL,"
        " volume_lo REAL, volume_hi REAL, resamples INTEGER, overlaps INTEGER,"
        " smallest_share REAL);"
        " INSERT INTO design_choice_new (design, gap, cor, volume, chosen)"
        " SELECT design, gap, cor, volume, chosen FROM design_choice;"
        " DROP TABLE design_choice;"
        " ALTER TABLE design_choice_new RENAME TO design_choice;");
    if (!r) return Error{"rebuilding design_choice: " + r.error()};
  }
  // Coherent fits and decisions that can say "no decision" (docs/fragility.md): NULL in the
  // rows of an older vida.
  auto fits = TableColumns(query, "fragility");
  if (!fits) return Error{fits.error()};
  auto choices = TableColumns(query, "design_choice");
  if (!choices) return Error{choices.error()};
  std::string more;
  const struct {
    const std::vector<std::string>* have;
    const char *table, *column, *type;
  } kAdded[] = {{&*fits, "fragility", "biased", "INTEGER"},
                {&*fits, "fragility", "degenerate", "INTEGER"},
                {&*choices, "design_choice", "decision", "TEXT"},
                {&*choices, "design_choice", "reason", "TEXT"},
                {&*choices, "design_choice", "choose_by", "TEXT"},
                {&*choices, "design_choice", "annual_rate", "REAL"},
                {&*choices, "design_choice", "mean_probability", "REAL"},
                {&*choices, "design_choice", "sa_lo", "REAL"},
                {&*choices, "design_choice", "sa_hi", "REAL"}};
  for (const auto& a : kAdded)
    if (!HasColumn(*a.have, a.column))
      more +=
          std::string("ALTER TABLE ") + a.table + " ADD COLUMN " + a.column + " " + a.type + "; ";
  if (!more.empty())
    if (auto r = InTransaction(exec, more); !r)
      return Error{"adding the decision columns: " + r.error()};
  return Status::Ok();
}

// The intensity measure's columns (schema version 3, docs/intensity.md): the campaign's
// measure, unit and periods, each record's intensity and each job's. Added to any database
// that lacks them (a new one too: its CREATE TABLE text is version 2's); NULL in older rows.
Status MigrateIntensityColumns(const QueryFn& query, const ExecFn& exec) {
  const struct {
    const char* table;
    const char* column;
  } kColumns[] = {{"campaign", "im_measure TEXT"},
                  {"campaign", "im_unit TEXT"},
                  {"campaign", "im_periods_json TEXT"},
                  {"records", "im REAL"},
                  {"jobs", "im REAL"}};
  std::string add;
  for (const auto& c : kColumns) {
    auto have = TableColumns(query, c.table);
    if (!have) return Error{have.error()};
    const std::string name = std::string(c.column).substr(0, std::string(c.column).find(' '));
    if (!HasColumn(*have, name.c_str()))
      add += std::string("ALTER TABLE ") + c.table + " ADD COLUMN " + c.column + "; ";
  }
  if (add.empty()) return Status::Ok();
  return InTransaction(exec, add);
}

// The record metadata columns (event, station, component, magnitude, ...), added to
// the records table of every database that lacks them; the rows of an older vida keep NULL
// (not known). Idempotent: a database that has them is not written.
Status AddRecordMetadataColumns(const QueryFn& query, const ExecFn& exec) {
  auto have = TableColumns(query, "records");
  if (!have) return Error{have.error()};
  std::string add;
  for (const char* c : {"event TEXT", "event_date TEXT", "event_year INTEGER", "station TEXT",
                        "component TEXT", "magnitude REAL", "metadata_source TEXT"}) {
    const std::string name = std::string(c).substr(0, std::string(c).find(' '));
    if (!HasColumn(*have, name.c_str()))
      add += std::string("ALTER TABLE records ADD COLUMN ") + c + "; ";
  }
  if (add.empty()) return Status::Ok();
  return InTransaction(exec, add);
}

}  // namespace

Error Store::Fault(const std::string& what) const {
  std::string m =
      path_ + ": database error while " + what + ": " + (db_ ? sqlite3_errmsg(db_) : "not open");
  // The operating system's reason, when there is one (EPERM of an immutable file, EROFS, ...).
  if (const int e = db_ ? sqlite3_system_errno(db_) : 0; e != 0)
    m += std::string(" (") + std::strerror(e) + ")";
  return Error{m};
}

Error Store::WriteFault(const std::string& what) {
  if (in_tx_) write_failed_ = true;
  return Fault(what);
}

OpenFailure Store::Classify() const {
  // A file that is not a database, or a damaged one, is the user's input; everything else that
  // SQLite reports while opening (SQLITE_FULL, SQLITE_IOERR, SQLITE_CANTOPEN, SQLITE_READONLY,
  // ...) is the system's, unless the folder named does not exist.
  const int code = db_ ? sqlite3_errcode(db_) : SQLITE_CANTOPEN;
  if (code == SQLITE_NOTADB || code == SQLITE_CORRUPT) return OpenFailure::kBadInput;
  const std::filesystem::path folder = std::filesystem::path(path_).parent_path();
  std::error_code ec;
  if (code == SQLITE_CANTOPEN && !folder.empty() && !std::filesystem::is_directory(folder, ec))
    return OpenFailure::kBadInput;
  return OpenFailure::kSystem;
}

Expected<std::unique_ptr<Store>> Store::Open(const std::string& path, OpenFailure* failure) {
  std::unique_ptr<Store> s(new Store());
  s->path_ = path;
  auto fail = [&](OpenFailure kind, Error e) {
    if (failure) *failure = kind;
    return e;
  };
  // A fault of SQLite's, classified; a fault of the file's content is bad input.
  auto sqlite_fail = [&](Error e) { return fail(s->Classify(), std::move(e)); };
  // NOMUTEX: a Store has one owner thread (store.h), so SQLite's per-call lock is pure cost.
  if (sqlite3_open_v2(path.c_str(), &s->db_,
                      SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_NOMUTEX,
                      nullptr) != SQLITE_OK)
    return sqlite_fail(s->Fault("opening"));
  sqlite3_busy_timeout(s->db_, 5000);
  {
    // Refuse to add vida's tables to somebody else's database.
    auto t = s->Query(
        "SELECT count(*), coalesce(sum(name = 'campaign'), 0) FROM sqlite_master WHERE type = "
        "'table'");
    if (!t) return sqlite_fail(Error{t.error()});
    if ((*t)[0][0] != "0" && (*t)[0][1] == "0")
      return fail(OpenFailure::kBadInput, Error{NotACampaign(*s, path)});
  }
  for (const char* pragma :
       {"PRAGMA journal_mode=WAL", "PRAGMA synchronous=NORMAL", "PRAGMA foreign_keys=ON"}) {
    if (auto r = s->Exec(pragma); !r) return sqlite_fail(Error{r.error()});
  }
  int have = 0;
  auto has_meta =
      s->Query("SELECT count(*) FROM sqlite_master WHERE type = 'table' AND name = 'meta'");
  if (!has_meta) return sqlite_fail(Error{has_meta.error()});
  if ((*has_meta)[0][0] != "0") {
    auto version = s->Query("SELECT value FROM meta WHERE key = 'schema_version'");
    if (!version) return sqlite_fail(Error{version.error()});
    if (!version->empty()) have = std::stoi((*version)[0][0]);
  }
  if (have > kSchemaVersion)
    return fail(
        OpenFailure::kBadInput,
        Error{path + ": database schema version " + std::to_string(have) +
              " is newer than this vida understands (" + std::to_string(kSchemaVersion) + ")"});
  const std::string schema = kSchemaSqlBeforeResults + ResultsTableSql() + kSchemaSqlAfterResults;
  if (auto r = s->Exec(schema); !r) return sqlite_fail(Error{r.error()});
  {
    // The job ids' unique index (schema version 6): made on a new database's empty table, and
    // again on a database whose fresh expansion was interrupted while it was deferred
    // (DeferJobIdIndex). An older database's column UNIQUE counts as one.
    auto indexed = s->HasJobIdIndex();
    if (!indexed) return sqlite_fail(Error{indexed.error()});
    if (!*indexed) {
      auto removed = s->BuildJobIdIndex();
      if (!removed) return sqlite_fail(Error{path + ": indexing the job ids: " + removed.error()});
      if (auto f = s->Flush(); !f)
        return sqlite_fail(Error{path + ": indexing the job ids: " + f.error()});
    }
  }
  {
    auto info = s->Query("PRAGMA table_info(surrogate_models)");
    if (!info) return sqlite_fail(Error{info.error()});
    if (const std::string add = AddMissingSurrogateColumns(*info); !add.empty()) {
      if (auto r = s->Exec("BEGIN; " + add + "COMMIT"); !r) {
        (void)s->Exec("ROLLBACK");
        return sqlite_fail(Error{path + ": adding the surrogate_models columns: " + r.error()});
      }
    }
  }
  // An older database: its results table gains the columns added since (NULL in its rows, or
  // the value they have by definition), and its version is raised, in one transaction.
  if (have >= 1 && have < kSchemaVersion) {
    std::string migrate = "BEGIN; ";
    auto columns = TableColumns([&](const std::string& q) { return s->Query(q); }, "results");
    if (!columns)
      return sqlite_fail(Error{path + ": reading the results columns: " + columns.error()});
    for (const std::string& sql : ResultsMigrationSql(have, *columns)) migrate += sql + "; ";
    migrate += "UPDATE meta SET value = '" + std::to_string(kSchemaVersion) +
               "' WHERE key = 'schema_version'; COMMIT";
    if (auto r = s->Exec(migrate); !r) {
      (void)s->Exec("ROLLBACK");
      return sqlite_fail(Error{path + ": migrating from schema version " + std::to_string(have) +
                               ": " + r.error()});
    }
  }
  if (auto r = MigrateIntensityColumns([&](const std::string& q) { return s->Query(q); },
                                       [&](const std::string& q) { return s->Exec(q); });
      !r)
    return sqlite_fail(Error{path + ": adding the intensity measure's columns: " + r.error()});
  if (auto r = MigrateFragilityTables([&](const std::string& q) { return s->Query(q); },
                                      [&](const std::string& q) { return s->Exec(q); });
      !r)
    return sqlite_fail(Error{path + ": migrating the fragility tables: " + r.error()});
  if (auto r = AddRecordMetadataColumns([&](const std::string& q) { return s->Query(q); },
                                        [&](const std::string& q) { return s->Exec(q); });
      !r)
    return sqlite_fail(Error{path + ": adding the record metadata columns: " + r.error()});
  {
    // result_totals (store/result_totals.h): summed from the results of a database made
    // before it, or of one whose results were edited by hand, or of an older schema version
    // (a vida of version 3 may have written results beside a table made at version 3).
    auto table = s->HasTable("result_totals");
    if (!table) return sqlite_fail(Error{table.error()});
    auto stale = s->ResultTotalsStale();
    if (!stale) return sqlite_fail(Error{stale.error()});
    std::string sql = ResultTotalsTriggersSql();
    if (!*table) sql = std::string(ResultTotalsCreateSql()) + " " + sql;
    if (!*table || *stale || (have >= 1 && have < kResultTotalsSchemaVersion))
      sql += std::string(" ") + ResultTotalsResumSql();
    if (auto r = InTransaction([&](const std::string& q) { return s->Exec(q); }, sql); !r)
      return sqlite_fail(Error{path + ": summing the results into result_totals: " + r.error()});
  }
  // The views as this vida defines them (store/schema.sql.h), in one transaction so that no
  // reader finds one missing; a database that has them already is not written.
  std::string views;
  for (const ViewSql& v : kViews) {
    auto have_view = s->Query(std::string("SELECT sql FROM sqlite_master WHERE type = 'view' AND "
                                          "name = '") +
                              v.name + "'");
    if (!have_view) return sqlite_fail(Error{have_view.error()});
    if (have_view->empty() || (*have_view)[0][0] != v.sql)
      views += std::string("DROP VIEW IF EXISTS ") + v.name + "; " + v.sql + "; ";
  }
  if (!views.empty()) {
    if (auto r = s->Exec("BEGIN; " + views + "COMMIT"); !r) {
      (void)s->Exec("ROLLBACK");
      return sqlite_fail(Error{r.error()});
    }
  }
  if (auto r = s->Exec("INSERT OR IGNORE INTO meta(key, value) VALUES ('schema_version', '" +
                       std::to_string(kSchemaVersion) + "')");
      !r)
    return sqlite_fail(Error{r.error()});
  s->in_place_at_ = Now();
  return s;
}

namespace {

// A path as the path part of an SQLite file: URI (RFC 3986 percent-encoding of what would
// end it or be decoded).
std::string UriPath(const std::string& path) {
  std::string out;
  for (const char ch : path) {
    if (ch == '%' || ch == '?' || ch == '#') {
      char b[4];
      std::snprintf(b, sizeof b, "%%%02X", static_cast<unsigned char>(ch));
      out += b;
    } else {
      out += ch;
    }
  }
  return out;
}

std::uintmax_t FileSize(const std::string& path) {
  std::error_code ec;
  const std::uintmax_t n = std::filesystem::file_size(path, ec);
  return ec ? 0 : n;
}

}  // namespace

std::string Store::NotACampaign(Store& s, const std::string& path) {
  auto v =
      s.Query("SELECT count(*) FROM sqlite_master WHERE type = 'table' AND name = 'variants_meta'");
  if (v && !v->empty() && (*v)[0][0] == "1")
    return path +
           ": is the database of a variants campaign (docs/variants.md), not a campaign: each "
           "variant's campaign database is in " +
           std::filesystem::path(path).replace_extension(".variants").string() +
           "/; give one of those, or use vida status, export and report on this one";
  return path + ": is an SQLite database, but not a vida campaign";
}

Expected<std::unique_ptr<Store>> Store::OpenReader(const std::string& path, bool immutable) {
  std::unique_ptr<Store> s(new Store());
  s->path_ = path;
  const std::string name = immutable ? "file:" + UriPath(path) + "?immutable=1" : path;
  if (sqlite3_open_v2(name.c_str(), &s->db_, SQLITE_OPEN_READONLY | SQLITE_OPEN_URI, nullptr) !=
      SQLITE_OK)
    return s->Fault("opening");
  sqlite3_busy_timeout(s->db_, 5000);
  // The first read is where a WAL database needs its -shm.
  auto t = s->Query("SELECT count(*) FROM sqlite_master WHERE name = 'campaign'");
  if (!t) return Error{t.error()};
  if ((*t)[0][0] != "1") return Error{NotACampaign(*s, path)};
  auto version = s->Query("SELECT value FROM meta WHERE key = 'schema_version'");
  if (!version) return Error{version.error()};
  if (!version->empty()) s->schema_version_ = std::stoi((*version)[0][0]);
  // A newer vida's database may mean other things by the same columns: refused, as Open does.
  if (s->schema_version_ > kSchemaVersion)
    return Error{path + ": database schema version " + std::to_string(s->schema_version_) +
                 " is newer than this vida understands (" + std::to_string(kSchemaVersion) + ")"};
  return s;
}

Expected<bool> Store::HasTable(const std::string& name) {
  auto t =
      Query("SELECT count(*) FROM sqlite_master WHERE type = 'table' AND name = '" + name + "'");
  if (!t) return Error{t.error()};
  return (*t)[0][0] != "0";
}

Expected<std::unique_ptr<Store>> Store::OpenReadOnly(const std::string& path) {
  auto plain = OpenReader(path, /*immutable=*/false);
  if (plain || plain.error().find("unable to open database file") == std::string::npos)
    return plain;
  // SQLite could not make the WAL index DB-shm (a read-only folder or file system). Without
  // it only the main file can be read, which is the whole database when DB-wal is empty.
  if (FileSize(path + "-wal") > 0)
    return Error{path + ": cannot be read here: " + path + "-wal holds results not yet in " + path +
                 ", and SQLite cannot create " + path +
                 "-shm beside it to read them (a read-only folder?);"
                 " copy the database with its -wal file to a writable folder"};
  return OpenReader(path, /*immutable=*/true);
}

Expected<std::string> Store::Archive(const std::string& path) {
  {
    auto s = Open(path);
    if (!s) return Error{s.error()};
    // Everything into the main file, and the WAL truncated, so the file moves whole.
    auto r = (*s)->Query("PRAGMA wal_checkpoint(TRUNCATE)");
    if (!r) return Error{r.error()};
    if (r->empty() || (*r)[0][0] != "0")
      return Error{path +
                   ": its WAL could not be checkpointed (a reader holds it?); nothing was moved"};
  }
  if (FileSize(path + "-wal") > 0)
    return Error{path + "-wal: still holds data after a checkpoint (another process has " + path +
                 " open?); nothing was moved"};
  const std::filesystem::path p(path);
  for (int n = 1;; ++n) {
    std::filesystem::path to = p;
    to.replace_filename(p.stem().string() + "." + std::to_string(n) + p.extension().string());
    std::error_code ec;
    if (std::filesystem::exists(to, ec) || std::filesystem::exists(to.string() + "-wal", ec))
      continue;
    std::filesystem::rename(p, to, ec);
    if (ec) return Error{path + ": cannot be renamed to " + to.string() + ": " + ec.message()};
    // An empty WAL and its index may be left by a reader; they go with the file, so that the
    // new database never meets them.
    for (const char* side : {"-wal", "-shm"})
      if (std::filesystem::exists(path + side, ec))
        std::filesystem::rename(path + side, to.string() + side, ec);
    return to.string();
  }
}

Store::~Store() {
  // The results of the open transaction are committed with their totals, or not at all; none
  // when SQLite rolled the transaction back itself (Begin).
  // A transaction in which a write failed half-way (a result stored, its job not marked done)
  // is not committed either: its jobs run again.
  if (in_tx_ && !sqlite3_get_autocommit(db_))
    sqlite3_exec(db_, !write_failed_ && totals_.WriteTo(*this) ? "COMMIT" : "ROLLBACK", nullptr,
                 nullptr, nullptr);
  for (auto& [sql, st] : cache_) sqlite3_finalize(st);
  if (db_) sqlite3_close(db_);
}

Status Store::Exec(const std::string& sql) {
  char* err = nullptr;
  if (sqlite3_exec(db_, sql.c_str(), nullptr, nullptr, &err) != SQLITE_OK) {
    std::string m = err ? err : "?";
    sqlite3_free(err);
    return Error{path_ + ": database error: " + m};
  }
  return Status::Ok();
}

Expected<sqlite3_stmt*> Store::Prepare(const std::string& sql) {
  for (auto& [s, st] : cache_)
    if (s == sql) return st;
  sqlite3_stmt* st = nullptr;
  if (sqlite3_prepare_v3(db_, sql.c_str(), -1, SQLITE_PREPARE_PERSISTENT, &st, nullptr) !=
      SQLITE_OK)
    return Fault("preparing '" + sql.substr(0, 40) + "'");
  cache_.emplace_back(sql, st);
  return st;
}

Status Store::Begin() {
  if (in_tx_ && !sqlite3_get_autocommit(db_)) return Status::Ok();
  if (in_tx_) {
    // SQLite rolled the transaction back itself (RAISE(ROLLBACK); some SQLITE_FULL, SQLITE_IOERR
    // and SQLITE_NOMEM errors), and the statement that failed reported it: its writes are gone,
    // and so are the pending sums of its results, which must not be committed without them.
    totals_.Clear();
    writes_ = 0;
    write_failed_ = false;
    in_tx_ = false;
  }
  VIDA_RETURN_IF_ERROR(Exec("BEGIN IMMEDIATE"));
  in_tx_ = true;
  return Status::Ok();
}

Status Store::CheckInPlace() {
  int moved = 0;
  // SQLITE_NOTFOUND: not a file (":memory:").
  if (sqlite3_file_control(db_, "main", SQLITE_FCNTL_HAS_MOVED, &moved) != SQLITE_OK)
    return Status::Ok();
  if (moved) {
    const std::time_t since = static_cast<std::time_t>(in_place_at_);
    std::tm tm{};
    gmtime_r(&since, &tm);
    char when[40];
    std::strftime(when, sizeof when, "%Y-%m-%d %H:%M:%S UTC", &tm);
    return Error{"the database file " + path_ +
                 " was moved or deleted while the campaign ran; results since " + when +
                 " are not on disk"};
  }
  in_place_at_ = Now();
  return Status::Ok();
}

Status Store::Flush() {
  const auto roll_back = [&](Error e) -> Status {
    if (in_tx_) sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
    in_tx_ = false;
    writes_ = 0;
    write_failed_ = false;
    totals_.Clear();  // their results are gone with the transaction
    return e;
  };
  if (auto here = CheckInPlace(); !here) return roll_back(Error{here.error()});
  if (!in_tx_) return Status::Ok();
  if (sqlite3_get_autocommit(db_))
    return roll_back(Error{path_ +
                           ": SQLite rolled back the transaction after an error; its writes are"
                           " not stored"});
  if (write_failed_)
    return roll_back(Error{path_ + ": a write of this transaction failed; none of its writes is"
                                   " stored"});
  if (auto t = totals_.WriteTo(*this); !t) return roll_back(Error{t.error()});
  if (sqlite3_exec(db_, "COMMIT", nullptr, nullptr, nullptr) != SQLITE_OK)
    return roll_back(Fault("committing"));
  in_tx_ = false;
  writes_ = 0;
  return Status::Ok();
}

Status Store::WritePendingTotals() { return totals_.WriteTo(*this); }

Expected<bool> Store::ResultTotalsCurrent() {
  // A database of an older version (opened read-only) may have had results written beside the
  // table by a vida that does not keep it.
  if (schema_version_ < kResultTotalsSchemaVersion) return false;
  auto have = HasTable("result_totals");
  if (!have || !*have) return have;
  auto stale = ResultTotalsStale();
  if (!stale) return stale;
  if (*stale) return false;
  VIDA_RETURN_IF_ERROR(WritePendingTotals());
  return true;
}

Expected<bool> Store::ResultTotalsStale() {
  auto stale = Query("SELECT count(*) FROM meta WHERE key = 'result_totals_stale'");
  if (!stale) return Error{stale.error()};
  return (*stale)[0][0] != "0";
}

#define VIDA_STEP(stmt, what)                                             \
  do {                                                                    \
    const int rc_ = sqlite3_step(stmt);                                   \
    if (rc_ != SQLITE_DONE && rc_ != SQLITE_ROW) return WriteFault(what); \
  } while (0)

Expected<std::optional<CampaignRow>> Store::Campaign() {
  auto st = Prepare(
      "SELECT name, config_path, config_text, config_hash, model_hash, model_json, integrator_json,"
      " engine_version, t1_s, period_s, " +
      std::string(schema_version_ >= 3 ? "im_measure, im_unit, im_periods_json"
                                       : "NULL, NULL, NULL") +
      " FROM campaign WHERE id = 1");
  if (!st) return Error{st.error()};
  sqlite3_reset(*st);
  const int rc = sqlite3_step(*st);
  if (rc == SQLITE_DONE) return std::optional<CampaignRow>();
  if (rc != SQLITE_ROW) return Fault("reading the campaign");
  CampaignRow c;
  c.name = Col(*st, 0);
  c.config_path = Col(*st, 1);
  c.config_text = Col(*st, 2);
  c.config_hash = Col(*st, 3);
  c.model_hash = Col(*st, 4);
  c.model_json = Col(*st, 5);
  c.integrator_json = Col(*st, 6);
  c.engine_version = Col(*st, 7);
  c.t1_s = sqlite3_column_double(*st, 8);
  c.period_s = sqlite3_column_double(*st, 9);
  for (auto [col, field] :
       {std::pair{10, &c.im_measure}, std::pair{11, &c.im_unit}, std::pair{12, &c.im_periods_json}})
    if (sqlite3_column_type(*st, col) != SQLITE_NULL) *field = Col(*st, col);
  sqlite3_reset(*st);
  return std::optional<CampaignRow>(c);
}

Status Store::CreateCampaign(const CampaignRow& c) {
  VIDA_RETURN_IF_ERROR(Begin());
  auto st = Prepare(
      "INSERT INTO campaign (id, name, config_path, config_text, config_hash, model_hash, "
      "model_json,"
      " integrator_json, engine_version, t1_s, period_s, im_measure, im_unit, im_periods_json)"
      " VALUES (1, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)");
  if (!st) return Error{st.error()};
  Bind b(*st);
  b.Text(c.name)
      .Text(c.config_path)
      .Text(c.config_text)
      .Text(c.config_hash)
      .Text(c.model_hash)
      .Text(c.model_json)
      .Text(c.integrator_json)
      .Text(c.engine_version)
      .Real(c.t1_s)
      .Real(c.period_s);
  for (const auto* v : {&c.im_measure, &c.im_unit, &c.im_periods_json})
    if (*v)
      b.Text(**v);
    else
      b.Null();
  VIDA_STEP(*st, "creating the campaign");
  auto levels =
      Prepare("INSERT OR REPLACE INTO meta(key, value) VALUES ('design_levels', 'decimal')");
  if (!levels) return Error{levels.error()};
  VIDA_STEP(*levels, "creating the campaign");
  return Status::Ok();
}

Expected<bool> Store::DecimalDesignLevels() {
  auto r = Query(
      "SELECT (SELECT count(*) FROM campaign), (SELECT count(*) FROM meta WHERE key = "
      "'design_levels' AND value = 'decimal')");
  if (!r) return Error{r.error()};
  return (*r)[0][0] == "0" || (*r)[0][1] != "0";
}

Status Store::PutRecord(const RecordRow& r, const std::vector<double>& samples) {
  VIDA_RETURN_IF_ERROR(Begin());
  auto st = Prepare(
      "INSERT INTO records (hash, name, source, description, dt_s, npts, duration_s, pga_g,"
      " sa_period_g, samples, im, event, event_date, event_year, station, component, magnitude,"
      " metadata_source) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)"
      // A record stored before its metadata (or, in a version-2 database, its intensity) was
      // known gets it (the samples, and so the hash and every result, are the same).
      " ON CONFLICT(hash) DO UPDATE SET im = coalesce(records.im, excluded.im),"
      " event = coalesce(excluded.event, records.event),"
      " event_date = coalesce(excluded.event_date, records.event_date),"
      " event_year = coalesce(excluded.event_year, records.event_year),"
      " station = coalesce(excluded.station, records.station),"
      " component = coalesce(excluded.component, records.component),"
      " magnitude = coalesce(excluded.magnitude, records.magnitude),"
      " metadata_source = coalesce(excluded.metadata_source, records.metadata_source)");
  if (!st) return Error{st.error()};
  Bind b(*st);
  b.Text(r.hash)
      .Text(r.name)
      .Text(r.source)
      .Text(r.description)
      .Real(r.dt_s)
      .Int(r.npts)
      .Real(r.duration_s)
      .Real(r.pga_g)
      .Real(r.sa_period_g)
      .Blob(samples.data(), samples.size() * sizeof(double));
  auto real = [&b](const std::optional<double>& v) { v ? b.Real(*v) : b.Null(); };
  auto text = [&b](const std::optional<std::string>& v) { v ? b.Text(*v) : b.Null(); };
  real(r.im);
  text(r.event);
  text(r.event_date);
  r.event_year ? b.Int(*r.event_year) : b.Null();
  text(r.station);
  text(r.component);
  real(r.magnitude);
  text(r.metadata_source);
  VIDA_STEP(*st, "storing a record");
  ++writes_;
  return Status::Ok();
}

Expected<bool> Store::RecordSamples(const std::string& hash, double* dt,
                                    std::vector<double>* samples, std::string* name) {
  auto st = Prepare("SELECT dt_s, samples, name FROM records WHERE hash = ?");
  if (!st) return Error{st.error()};
  Bind(*st).Text(hash);
  const int rc = sqlite3_step(*st);
  if (rc == SQLITE_DONE) return false;
  if (rc != SQLITE_ROW) return Fault("reading a record");
  *dt = sqlite3_column_double(*st, 0);
  const int bytes = sqlite3_column_bytes(*st, 1);
  samples->resize(static_cast<size_t>(bytes) / sizeof(double));
  if (bytes > 0)
    std::memcpy(samples->data(), sqlite3_column_blob(*st, 1), static_cast<size_t>(bytes));
  if (name) *name = Col(*st, 2);
  sqlite3_reset(*st);
  return true;
}

Expected<long> Store::InsertJobs(const std::vector<JobRow>& jobs) {
  VIDA_RETURN_IF_ERROR(Begin());
  auto st = Prepare(
      "INSERT OR IGNORE INTO jobs (id, stage, kind, design_point, point_kind, record_hash, gap_m, "
      "cor,"
      " sa_g, scale_factor, im, status, attempts)"
      " VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, 'pending', 0)");
  if (!st) return Error{st.error()};
  long added = 0;
  for (const JobRow& j : jobs) {
    Bind b(*st);
    b.Text(j.id).Text(j.stage).Text(j.kind).Int(j.design_point).Text(j.point_kind);
    if (j.record_hash.empty())
      b.Null();
    else
      b.Text(j.record_hash);
    b.Real(j.gap_m).Real(j.cor).Real(j.sa_g).Real(j.scale_factor);
    if (j.im)
      b.Real(*j.im);
    else
      b.Null();
    VIDA_STEP(*st, "inserting jobs");
    const int changed = sqlite3_changes(db_);
    added += changed;
    if (changed && j.harmonic) {
      auto h = Prepare(
          "INSERT INTO harmonic_jobs (job_seq, amplitude_ms2, frequency_hz, samples_per_period,"
          " transient_periods, kept_periods) VALUES (?, ?, ?, ?, ?, ?)");
      if (!h) return Error{h.error()};
      Bind(*h)
          .Int(static_cast<long>(sqlite3_last_insert_rowid(db_)))
          .Real(j.harmonic->amplitude_ms2)
          .Real(j.harmonic->frequency_hz)
          .Int(j.harmonic->samples_per_period)
          .Int(j.harmonic->transient_periods)
          .Int(j.harmonic->kept_periods);
      VIDA_STEP(*h, "inserting harmonic jobs");
    }
  }
  return added;
}

Expected<bool> Store::HasJobIdIndex() {
  // A unique index whose one column is id: jobs_id, or the sqlite_autoindex_jobs_1 of a column
  // UNIQUE (schema versions 1-5).
  auto rows = Query(
      "SELECT count(*) FROM pragma_index_list('jobs') l WHERE l.\"unique\" = 1"
      " AND (SELECT group_concat(name) FROM pragma_index_info(l.name)) = 'id'");
  if (!rows) return Error{rows.error()};
  return (*rows)[0][0] != "0";
}

Expected<bool> Store::DeferJobIdIndex() {
  auto rows = Query(
      "SELECT (SELECT count(*) FROM sqlite_master WHERE type = 'index' AND name = 'jobs_id'),"
      " EXISTS (SELECT 1 FROM jobs)");
  if (!rows) return Error{rows.error()};
  if ((*rows)[0][0] == "0" || (*rows)[0][1] != "0") return false;
  VIDA_RETURN_IF_ERROR(Begin());
  if (auto r = Exec("DROP INDEX jobs_id"); !r) return WriteFault("deferring the job id index");
  return true;
}

Expected<long> Store::BuildJobIdIndex() {
  VIDA_RETURN_IF_ERROR(Begin());
  constexpr const char* kCreate = "CREATE UNIQUE INDEX jobs_id ON jobs(id)";
  // One sort of the ids, and nothing else, when they are all different (the usual case: a
  // benchmark's or a grid's ids are); a failed CREATE is undone alone, in the transaction.
  if (sqlite3_exec(db_, kCreate, nullptr, nullptr, nullptr) == SQLITE_OK) return 0L;
  if (sqlite3_errcode(db_) != SQLITE_CONSTRAINT) return WriteFault("indexing the job ids");
  // A design that names a job twice (a CCD's repeated centre point): the later rows go, in one
  // more sort and one scan of the jobs.
  for (const char* sql :
       {"CREATE TEMP TABLE repeated_ids AS SELECT id, min(seq) AS first FROM jobs GROUP BY id"
        " HAVING count(*) > 1",
        "CREATE TEMP TABLE repeats AS SELECT j.seq FROM jobs j JOIN temp.repeated_ids r"
        " ON r.id = j.id WHERE j.seq != r.first",
        "DELETE FROM harmonic_jobs WHERE job_seq IN (SELECT seq FROM temp.repeats)"})
    if (auto r = Exec(sql); !r) return WriteFault("removing the repeated jobs");
  if (auto r = Exec("DELETE FROM jobs WHERE seq IN (SELECT seq FROM temp.repeats)"); !r)
    return WriteFault("removing the repeated jobs");
  const long removed = sqlite3_changes(db_);
  if (auto r = Exec("DROP TABLE temp.repeats; DROP TABLE temp.repeated_ids"); !r)
    return WriteFault("removing the repeated jobs");
  if (sqlite3_exec(db_, kCreate, nullptr, nullptr, nullptr) != SQLITE_OK)
    return WriteFault("indexing the job ids");
  return removed;
}

Expected<long> Store::ResetLeases() {
  VIDA_RETURN_IF_ERROR(Begin());
  // The interrupted attempt was not the job's fault: give it back.
  if (auto r =
          Exec("UPDATE jobs SET status = 'pending', attempts = max(attempts - 1, 0), worker = NULL,"
               " lease_deadline = NULL WHERE status = 'leased'");
      !r)
    return Error{r.error()};
  const long n = sqlite3_changes(db_);
  VIDA_RETURN_IF_ERROR(Flush());
  return n;
}

namespace {

// The columns of a job as PendingJobs and WithdrawResults read them.
constexpr const char* kJobColumns =
    "SELECT seq, id, stage, kind, design_point, point_kind, coalesce(record_hash, ''), gap_m, cor,"
    " sa_g, scale_factor, attempts, h.amplitude_ms2, h.frequency_hz, h.samples_per_period,"
    " h.transient_periods, h.kept_periods FROM jobs LEFT JOIN harmonic_jobs h ON h.job_seq = seq";

JobRow JobOfRow(sqlite3_stmt* st) {
  JobRow j;
  j.seq = sqlite3_column_int64(st, 0);
  j.id = Col(st, 1);
  j.stage = Col(st, 2);
  j.kind = Col(st, 3);
  j.design_point = sqlite3_column_int64(st, 4);
  j.point_kind = Col(st, 5);
  j.record_hash = Col(st, 6);
  j.gap_m = sqlite3_column_double(st, 7);
  j.cor = sqlite3_column_double(st, 8);
  j.sa_g = sqlite3_column_double(st, 9);
  j.scale_factor = sqlite3_column_double(st, 10);
  j.attempts = sqlite3_column_int(st, 11);
  if (sqlite3_column_type(st, 12) != SQLITE_NULL) {
    HarmonicJob h;
    h.amplitude_ms2 = sqlite3_column_double(st, 12);
    h.frequency_hz = sqlite3_column_double(st, 13);
    h.samples_per_period = sqlite3_column_int(st, 14);
    h.transient_periods = sqlite3_column_int(st, 15);
    h.kept_periods = sqlite3_column_int(st, 16);
    j.harmonic = h;
  }
  return j;
}

}  // namespace

Expected<std::vector<JobRow>> Store::PendingJobs(long after, int limit) {
  static const std::string kSql =
      std::string(kJobColumns) + " WHERE status = 'pending' AND seq > ? ORDER BY seq LIMIT ?";
  auto st = Prepare(kSql);
  if (!st) return Error{st.error()};
  Bind(*st).Int(after).Int(limit);
  std::vector<JobRow> out;
  while (true) {
    const int rc = sqlite3_step(*st);
    if (rc == SQLITE_DONE) break;
    if (rc != SQLITE_ROW) return Fault("reading pending jobs");
    out.push_back(JobOfRow(*st));
  }
  return out;
}

Expected<std::vector<JobRow>> Store::WithdrawResults(const std::string& worker,
                                                     const std::string& reason) {
  VIDA_RETURN_IF_ERROR(Begin());
  // The open transaction's sums go into result_totals first: the table is summed anew from the
  // results below, which then counts them once.
  VIDA_RETURN_IF_ERROR(WritePendingTotals());
  std::vector<long> seqs;
  {
    auto st = Prepare("SELECT job_seq FROM results WHERE worker = ? ORDER BY job_seq");
    if (!st) return Error{st.error()};
    Bind(*st).Text(worker);
    while (true) {
      const int rc = sqlite3_step(*st);
      if (rc == SQLITE_DONE) break;
      if (rc != SQLITE_ROW) return WriteFault("finding the results of a worker");
      seqs.push_back(sqlite3_column_int64(*st, 0));
    }
  }
  if (seqs.empty()) return std::vector<JobRow>{};
  for (const char* sql :
       {"DELETE FROM poincare WHERE job_seq IN (SELECT job_seq FROM results WHERE worker = ?)",
        "DELETE FROM harmonic_results WHERE job_seq IN"
        " (SELECT job_seq FROM results WHERE worker = ?)"}) {
    auto st = Prepare(sql);
    if (!st) return Error{st.error()};
    Bind(*st).Text(worker);
    VIDA_STEP(*st, "withdrawing the results of a worker");
  }
  {
    auto st = Prepare(
        "UPDATE jobs SET status = 'pending', worker = NULL, lease_deadline = NULL, error = ?,"
        " updated_at = ? WHERE seq IN (SELECT job_seq FROM results WHERE worker = ?)");
    if (!st) return Error{st.error()};
    Bind(*st).Text(reason).Real(Now()).Text(worker);
    VIDA_STEP(*st, "withdrawing the results of a worker");
  }
  {
    auto st = Prepare("DELETE FROM results WHERE worker = ?");
    if (!st) return Error{st.error()};
    Bind(*st).Text(worker);
    VIDA_STEP(*st, "withdrawing the results of a worker");
  }
  if (auto r = Exec(ResultTotalsResumSql()); !r) return WriteFault("summing the results anew");
  writes_ += static_cast<int>(seqs.size());
  static const std::string kOne = std::string(kJobColumns) + " WHERE seq = ?";
  std::vector<JobRow> jobs;
  jobs.reserve(seqs.size());
  for (const long seq : seqs) {
    auto st = Prepare(kOne);
    if (!st) return Error{st.error()};
    Bind(*st).Int(seq);
    if (sqlite3_step(*st) != SQLITE_ROW) return WriteFault("reading a withdrawn job");
    jobs.push_back(JobOfRow(*st));
    sqlite3_reset(*st);
  }
  return jobs;
}

Expected<long> Store::RetryFailed() {
  VIDA_RETURN_IF_ERROR(Begin());
  auto st = Prepare(
      "UPDATE jobs SET status = 'pending', attempts = 0, worker = NULL, lease_deadline = NULL,"
      " error = NULL, updated_at = ? WHERE status = 'failed'");
  if (!st) return Error{st.error()};
  Bind(*st).Real(Now());
  VIDA_STEP(*st, "putting the failed jobs back");
  const long n = sqlite3_changes(db_);
  ++writes_;
  return n;
}

Expected<long> Store::JobSeq(const std::string& id) {
  auto st = Prepare("SELECT seq FROM jobs WHERE id = ?");
  if (!st) return Error{st.error()};
  Bind(*st).Text(id);
  const int rc = sqlite3_step(*st);
  if (rc == SQLITE_DONE) return -1L;
  if (rc != SQLITE_ROW) return Fault("finding a job");
  const long seq = sqlite3_column_int64(*st, 0);
  sqlite3_reset(*st);
  return seq;
}

Status Store::Lease(long job, const std::string& worker, double deadline, int attempts) {
  return LeaseRange(job, job, worker, deadline, attempts);
}

Status Store::LeaseRange(long first, long last, const std::string& worker, double deadline,
                         int attempts) {
  VIDA_RETURN_IF_ERROR(Begin());
  auto st = Prepare(
      "UPDATE jobs SET status = 'leased', worker = ?, lease_deadline = ?, attempts = ?,"
      " updated_at = ? WHERE seq BETWEEN ? AND ? AND status != 'done'");
  if (!st) return Error{st.error()};
  Bind(*st).Text(worker).Real(deadline).Int(attempts).Real(Now()).Int(first).Int(last);
  VIDA_STEP(*st, "leasing a job");
  writes_ += static_cast<int>(last - first + 1);
  return Status::Ok();
}

Status Store::Requeue(long job, int attempts, const std::string& reason) {
  VIDA_RETURN_IF_ERROR(Begin());
  auto st = Prepare(
      "UPDATE jobs SET status = 'pending', worker = NULL, lease_deadline = NULL,"
      " attempts = ?, error = ?, updated_at = ? WHERE seq = ? AND status = 'leased'");
  if (!st) return Error{st.error()};
  Bind(*st).Int(attempts).Text(reason).Real(Now()).Int(job);
  VIDA_STEP(*st, "re-queuing a job");
  ++writes_;
  return Status::Ok();
}

Expected<bool> Store::Complete(const ResultRow& r) {
  auto stored = CompleteBatch({r});
  if (!stored) return Error{stored.error()};
  return static_cast<bool>(stored->front());
}

Expected<std::vector<bool>> Store::CompleteBatch(const std::vector<ResultRow>& rows) {
  VIDA_RETURN_IF_ERROR(Begin());
  static const std::string kInsert = ResultsInsertSql();
  auto ins = Prepare(kInsert);
  if (!ins) return Error{ins.error()};
  std::vector<bool> stored(rows.size(), false);
  // One INSERT per row, in order: a job named twice in the batch has its first row stored (or
  // found stored), so its later rows change nothing and are duplicates, as a row is of a
  // result stored before.
  long duplicates = 0;
  const double received = Now();  // the batch's results arrived in one message
  for (size_t i = 0; i < rows.size(); ++i) {
    const ResultRow& r = rows[i];
    ++writes_;
    // In the column order of ResultColumns().
    Bind bind(*ins);
    bind.Int(r.job_seq).Text(r.job_id);
    dynamics::ForEachOutput([&](const auto& f) {
      if constexpr (std::is_integral_v<typename std::decay_t<decltype(f)>::Type>)
        bind.Int(r.*f.member);
      else
        bind.Real(r.*f.member);
    });
    bind.Real(r.cpu_s).Text(r.worker).Real(received);
    VIDA_STEP(*ins, "storing a result");
    if (sqlite3_changes(db_) == 0) {  // the job has a result already: it is kept
      ++duplicates;
      continue;
    }
    stored[i] = true;
    if (r.harmonic) {
      auto hr = Prepare(
          "INSERT INTO harmonic_results (job_seq, orbit_period, n_imp_kept) VALUES (?, ?, ?)");
      if (!hr) return Error{hr.error()};
      Bind(*hr).Int(r.job_seq).Int(r.harmonic->orbit_period).Int(r.harmonic->n_imp_kept);
      VIDA_STEP(*hr, "storing a harmonic result");
      auto pc = Prepare("INSERT INTO poincare (job_seq, k, disp_m, vel_ms) VALUES (?, ?, ?, ?)");
      if (!pc) return Error{pc.error()};
      const std::vector<double>& v = r.harmonic->poincare;
      for (size_t k = 0; k + 1 < v.size(); k += 2) {
        Bind(*pc).Int(r.job_seq).Int(static_cast<long>(k / 2)).Real(v[k]).Real(v[k + 1]);
        VIDA_STEP(*pc, "storing stroboscopic samples");
      }
    }
  }
  // The jobs of the stored results are done: by seq, one UPDATE per run of consecutive seqs
  // with the same attempts and worker (each seq in the run has its result stored above). It
  // returns each job's stage, for the totals of the transaction (store/result_totals.h).
  std::vector<const ResultRow*> done;
  done.reserve(rows.size());
  for (size_t i = 0; i < rows.size(); ++i)
    if (stored[i]) done.push_back(&rows[i]);
  std::sort(done.begin(), done.end(),
            [](const ResultRow* a, const ResultRow* b) { return a->job_seq < b->job_seq; });
  auto up = Prepare(
      "UPDATE jobs SET status = 'done', attempts = ?, worker = ?, lease_deadline = NULL,"
      " error = NULL, updated_at = ? WHERE seq BETWEEN ? AND ? RETURNING seq, stage");
  if (!up) return Error{up.error()};
  const double now = Now();
  for (size_t first = 0; first < done.size();) {
    size_t last = first;
    while (last + 1 < done.size() && done[last + 1]->job_seq == done[last]->job_seq + 1 &&
           done[last + 1]->attempts == done[first]->attempts &&
           done[last + 1]->worker == done[first]->worker)
      ++last;
    Bind(*up)
        .Int(done[first]->attempts)
        .Text(done[first]->worker)
        .Real(now)
        .Int(done[first]->job_seq)
        .Int(done[last]->job_seq);
    // RETURNING: the first step makes every change; then one row per job of the run.
    long marked = 0;
    while (true) {
      const int rc = sqlite3_step(*up);
      if (rc == SQLITE_DONE) break;
      if (rc != SQLITE_ROW) return WriteFault("marking jobs done");
      const long k = sqlite3_column_int64(*up, 0) - done[first]->job_seq;
      VIDA_CHECK(k >= 0 && first + static_cast<size_t>(k) <= last,
                 "a job marked done outside its run");
      const unsigned char* stage = sqlite3_column_text(*up, 1);
      totals_.Add(stage ? reinterpret_cast<const char*>(stage) : "", *done[first + k], received);
      ++marked;
    }
    if (marked != static_cast<long>(last - first + 1))
      return Error{path_ + ": marking jobs " + std::to_string(done[first]->job_seq) + ".." +
                   std::to_string(done[last]->job_seq) + " done changed " + std::to_string(marked) +
                   " of them"};
    first = last + 1;
  }
  if (duplicates > 0) {
    auto dup = Prepare("UPDATE campaign SET duplicates = duplicates + ?");
    if (!dup) return Error{dup.error()};
    Bind(*dup).Int(duplicates);
    VIDA_STEP(*dup, "counting duplicate results");
  }
  return stored;
}

Status Store::Fail(long job, int attempts, const std::string& reason) {
  VIDA_RETURN_IF_ERROR(Begin());
  auto st = Prepare(
      "UPDATE jobs SET status = 'failed', attempts = ?, error = ?, lease_deadline = NULL,"
      " updated_at = ? WHERE seq = ? AND status != 'done'");
  if (!st) return Error{st.error()};
  Bind(*st).Int(attempts).Text(reason).Real(Now()).Int(job);
  VIDA_STEP(*st, "marking a job failed");
  ++writes_;
  return Status::Ok();
}

Status Store::UpsertWorker(const std::string& id, const std::string& host, long pid, int threads,
                           const std::string& status) {
  VIDA_RETURN_IF_ERROR(Begin());
  auto st = Prepare(
      "INSERT INTO workers (id, host, pid, threads, status, connected_at, last_seen)"
      " VALUES (?, ?, ?, ?, ?, ?, ?) ON CONFLICT(id) DO UPDATE SET status = excluded.status,"
      " last_seen = excluded.last_seen");
  if (!st) return Error{st.error()};
  const double now = Now();
  Bind(*st).Text(id).Text(host).Int(pid).Int(threads).Text(status).Real(now).Real(now);
  VIDA_STEP(*st, "recording a worker");
  ++writes_;
  return Status::Ok();
}

Status Store::TouchWorker(const std::string& id, const std::string& status) {
  VIDA_RETURN_IF_ERROR(Begin());
  // A worker quarantined in this run stays so, whatever its sessions do next (a new run's HELLO
  // makes it active again: UpsertWorker).
  auto st = Prepare(
      "UPDATE workers SET status = CASE status WHEN 'quarantined' THEN status ELSE ? END,"
      " last_seen = ? WHERE id = ?");
  if (!st) return Error{st.error()};
  Bind(*st).Text(status).Real(Now()).Text(id);
  VIDA_STEP(*st, "updating a worker");
  ++writes_;
  return Status::Ok();
}

Expected<StatusCounts> Store::Counts() {
  // Without a scan of the jobs (`vida status` on 10^7 jobs in well under a second): count(*) of a
  // table walks its b-tree's pages, not its rows; the leased and failed jobs are few and counted
  // on the jobs_status index; a job is done exactly when the results table holds its row
  // (Complete writes both in one transaction, and WithdrawResults undoes both in one), so the done
  // jobs are count(*) of the results; the pending ones are the rest. count(*) of the results walks
  // every page of the table (~1 s at 10^7 results); the results of a database that has
  // result_totals are its sum, the same count in every transaction (store/result_totals.h), this
  // connection's pending ones written to it first.
  auto totals = ResultTotalsCurrent();
  if (!totals) return Error{totals.error()};
  auto rows = Query(
      std::string("SELECT (SELECT count(*) FROM jobs), (SELECT count(*) FROM jobs WHERE status ="
                  " 'leased'), ") +
      (*totals ? "(SELECT coalesce(sum(results), 0) FROM result_totals)"
               : "(SELECT count(*) FROM results)") +
      ", (SELECT count(*) FROM jobs WHERE status = 'failed'),"
      " (SELECT coalesce(max(duplicates), 0) FROM campaign)");
  if (!rows) return Error{rows.error()};
  const auto& r = (*rows)[0];
  StatusCounts c;
  c.total = std::stol(r[0]);
  c.leased = std::stol(r[1]);
  c.done = std::stol(r[2]);
  c.failed = std::stol(r[3]);
  c.duplicates = std::stol(r[4]);
  c.pending = c.total - c.leased - c.done - c.failed;
  return c;
}

Expected<long> Store::CacheKiB() {
  auto rows = Query("PRAGMA cache_size");
  if (!rows) return Error{rows.error()};
  const long v = std::stol((*rows)[0][0]);
  if (v < 0) return -v;
  auto page = Query("PRAGMA page_size");  // a positive size counts pages
  if (!page) return Error{page.error()};
  return v * std::stol((*page)[0][0]) / 1024;
}

Status Store::SetCacheKiB(long kib) {
  VIDA_RETURN_IF_ERROR(Exec("PRAGMA cache_size = -" + std::to_string(kib)));
  // A smaller cache: its pages go back to the system, not only to malloc's free lists (else a
  // scheduler that expanded a large campaign would keep its 128 MiB for the whole run).
  sqlite3_db_release_memory(db_);
  malloc_trim(0);
  return Status::Ok();
}

Expected<bool> Store::IntegrityOk() {
  auto rows = Query("PRAGMA integrity_check");
  if (!rows) return Error{rows.error()};
  return !rows->empty() && (*rows)[0][0] == "ok";
}

Expected<std::vector<std::vector<std::string>>> Store::Query(const std::string& sql) {
  sqlite3_stmt* st = nullptr;
  if (sqlite3_prepare_v2(db_, sql.c_str(), -1, &st, nullptr) != SQLITE_OK) return Fault("querying");
  std::vector<std::vector<std::string>> out;
  while (true) {
    const int rc = sqlite3_step(st);
    if (rc == SQLITE_DONE) break;
    if (rc != SQLITE_ROW) {
      sqlite3_finalize(st);
      return Fault("querying");
    }
    std::vector<std::string> row;
    for (int i = 0; i < sqlite3_column_count(st); ++i) row.push_back(Col(st, i));
    out.push_back(std::move(row));
  }
  sqlite3_finalize(st);
  return out;
}

}  // namespace vida::store
