#include "store/export.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <random>
#include <sstream>
#include <utility>

#include "store/rows.h"
#include "store/stage_tables.h"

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
    {"pga_g", "g", "g"},
    {"sa_period_g", "g", "g"},
    {"annual_rate", "1/year", "per_year"},
    {"rate_lo", "1/year", "per_year"},
    {"rate_hi", "1/year", "per_year"},
};

}  // namespace

ExportColumn ExportColumnOf(const std::string& view_name, const std::optional<std::string>& edp) {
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

namespace {

Expected<std::string> Sql(Store& st, ExportKind what) {
  auto need = [&](const char* table) -> Status {
    auto h = st.HasTable(table);
    if (!h) return Error{h.error()};
    if (!*h)
      return Error{st.path() + ": has no " + table +
                   " table (a database of an older vida: open it once with this one's `vida run`)"};
    return Status::Ok();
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
      for (const char* t : {"fragility", "design_choice"}) VIDA_RETURN_IF_ERROR(need(t));
      return std::string(
          "SELECT f.*, c.gap, c.cor, c.chosen FROM fragility f"
          " LEFT JOIN design_choice c ON c.design = f.design ORDER BY f.design, f.threshold");
    case ExportKind::kFronts: {
      VIDA_RETURN_IF_ERROR(need("pareto_front"));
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
    case ExportKind::kRisk:
      for (const char* t : {"risk", "design_choice"}) VIDA_RETURN_IF_ERROR(need(t));
      return std::string(
          "SELECT r.*, c.gap, c.cor, c.chosen FROM risk r"
          " LEFT JOIN design_choice c ON c.design = r.design ORDER BY r.design, r.threshold");
    case ExportKind::kSurface:
      for (const char* t : {"fragility_surface", "design_choice"}) VIDA_RETURN_IF_ERROR(need(t));
      return std::string(
          "SELECT s.design, c.gap, c.cor, s.threshold, s.sa, s.probability, s.observed"
          " FROM fragility_surface s LEFT JOIN design_choice c ON c.design = s.design"
          " ORDER BY s.design, s.threshold, s.sa");
    case ExportKind::kParetoGrid:
      VIDA_RETURN_IF_ERROR(need("pareto_grid"));
      return std::string("SELECT * FROM pareto_grid ORDER BY gap, cor, sa");
    case ExportKind::kRecords: {
      // Every column but the samples; those of a database that predates some are absent.
      auto info = Statement::Read(st, "SELECT name FROM pragma_table_info('records')",
                                  "reading the records' columns");
      if (!info) return Error{info.error()};
      auto cols = AllRows(info.value(), [](Statement& r) { return r.Text(0); });
      if (!cols) return Error{cols.error()};
      std::string list;
      for (const std::string& c : *cols)
        if (c != "samples") list += (list.empty() ? "" : ", ") + c;
      return "SELECT " + list + " FROM records ORDER BY name, hash";
    }
    case ExportKind::kValidation:
      for (const char* t : {"surrogate_validation_points", "surrogate_validation"})
        VIDA_RETURN_IF_ERROR(need(t));
      return std::string(
          "SELECT p.*, v.transform, v.q2, v.q2_original, v.coverage FROM"
          " surrogate_validation_points p LEFT JOIN surrogate_validation v ON v.output = p.output"
          " ORDER BY p.output, p.gap, p.cor, p.sa");
  }
  return Error{"unknown export"};
}

}  // namespace

Expected<ExportKind> ParseExportKind(const std::string& what) {
  static const std::pair<const char*, ExportKind> kKinds[] = {
      {"results", ExportKind::kResults}, {"design_means", ExportKind::kDesignMeans},
      {"ida", ExportKind::kIda},         {"fragility", ExportKind::kFragility},
      {"fronts", ExportKind::kFronts},   {"risk", ExportKind::kRisk},
      {"surface", ExportKind::kSurface}, {"pareto_grid", ExportKind::kParetoGrid},
      {"records", ExportKind::kRecords}, {"validation", ExportKind::kValidation},
  };
  for (const auto& [name, kind] : kKinds)
    if (what == name) return kind;
  return Error{"'" + what + "' is not one of " + ExportKindList()};
}

std::string ExportKindList() {
  return "results, design_means, ida, fragility, fronts, risk, surface, pareto_grid, records, "
         "validation";
}

Expected<ExportTable> ReadExport(Store& st, ExportKind what,
                                 const std::optional<std::string>& fragility_edp) {
  auto sql = Sql(st, what);
  if (!sql) return Error{sql.error()};
  auto s = Statement::Read(st, sql->c_str(), "reading the table to export");
  if (!s) return Error{s.error()};
  ExportTable t;
  for (int c = 0; c < s->columns(); ++c) {
    t.columns.push_back(ExportColumnOf(s->ColumnName(c), fragility_edp));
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

namespace {

// What kind of SQLite file the first bytes of a file show, or "" (sqlite.org/fileformat.html:
// the database header, section 1.3; the WAL header, 4.1; the rollback journal header, 3).
std::string SqliteKind(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
  if (fd < 0) return "";
  unsigned char b[16] = {};
  ssize_t n = 0;
  do {
    n = ::read(fd, b, sizeof b);
  } while (n < 0 && errno == EINTR);
  ::close(fd);
  if (n == 16 && std::memcmp(b, "SQLite format 3", 16) == 0) return "a SQLite database";
  if (n >= 4 && b[0] == 0x37 && b[1] == 0x7f && b[2] == 0x06 && (b[3] == 0x82 || b[3] == 0x83))
    return "a SQLite write-ahead log (a database's -wal file)";
  static const unsigned char kJournal[8] = {0xd9, 0xd5, 0x05, 0xf9, 0x20, 0xa1, 0x63, 0xd7};
  if (n >= 8 && std::memcmp(b, kJournal, 8) == 0)
    return "a SQLite rollback journal (a database's -journal file)";
  return "";
}

std::string Folder(const std::string& path) {
  const std::filesystem::path parent = std::filesystem::path(path).parent_path();
  return parent.empty() ? "." : parent.string();
}

}  // namespace

Status CheckExportOutput(const std::string& output, const std::string& db) {
  const std::string at = output + ": ";
  const std::string keep = " (vida export writes CSV or JSON: give -o a new file name)";
  struct stat o {};
  if (::stat(output.c_str(), &o) == 0) {
    if (S_ISDIR(o.st_mode)) return Error{at + "is a folder: give -o a file name"};
    struct stat d {};
    if (::stat(db.c_str(), &d) == 0 && o.st_dev == d.st_dev && o.st_ino == d.st_ino)
      return Error{at + "is the campaign database --db " + db +
                   " itself (the same file by another name or link): the export would destroy "
                   "it; nothing was written" +
                   keep};
    if (!S_ISREG(o.st_mode))
      return Error{at +
                   "is not a regular file (a device, pipe or socket): give -o a file name, or "
                   "-o - (or no -o) for standard output"};
    if (const std::string kind = SqliteKind(output); !kind.empty())
      return Error{at + "is " + kind + ": vida export never writes over one; nothing was written" +
                   keep};
  } else if (errno != ENOENT) {
    return Error{at + "cannot be examined: " + std::strerror(errno)};
  }
  const std::string folder = Folder(output);
  // A name in /dev or /proc (/dev/stdout, /dev/fd/1) stands for a device or a descriptor: its
  // symlink must not be replaced by a file, and the export has no business there.
  std::error_code ec;
  const std::string real = std::filesystem::weakly_canonical(folder, ec).string();
  for (const char* special : {"/dev", "/proc"}) {
    const size_t n = std::strlen(special);
    if (!ec && real.compare(0, n, special) == 0 && (real.size() == n || real[n] == '/'))
      return Error{at + "is in " + special +
                   ": give -o a file name, or -o - (or no -o) for standard output"};
  }
  struct stat f {};
  if (::stat(folder.c_str(), &f) != 0 || !S_ISDIR(f.st_mode))
    return Error{at + "its folder " + folder + " does not exist"};
  if (::access(folder.c_str(), W_OK | X_OK) != 0)
    return Error{at + "its folder " + folder + " is not writable: " + std::strerror(errno)};
  return Status::Ok();
}

Status WriteReplacing(const std::string& path, const std::string& text) {
  const std::string folder = Folder(path);
  const std::string name = std::filesystem::path(path).filename().string();
  std::random_device random;
  std::string tmp;
  int fd = -1;
  for (int attempt = 0; fd < 0; ++attempt) {
    char suffix[32];
    std::snprintf(suffix, sizeof suffix, "%08x%08x", random(), random());
    tmp = (std::filesystem::path(folder) / ("." + name + ".vida-" + suffix)).string();
    fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0666);
    if (fd < 0 && (errno != EEXIST || attempt == 100))
      return Error{path + ": cannot create a file in " + folder + ": " + std::strerror(errno)};
  }
  auto fail = [&](const std::string& what) {
    const std::string why = std::strerror(errno);
    if (fd >= 0) ::close(fd);
    ::unlink(tmp.c_str());
    return Error{path + ": " + what + " failed: " + why + "; " + path + " is as it was"};
  };
  for (size_t done = 0; done < text.size();) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) return fail("write");
    done += static_cast<size_t>(n);
  }
  if (::fsync(fd) != 0) return fail("fsync");
  const int closed = ::close(fd);
  fd = -1;
  if (closed != 0) return fail("close");
  if (::rename(tmp.c_str(), path.c_str()) != 0) return fail("rename");
  return Status::Ok();
}

Expected<std::string> PelicunFragilityCsv(Store& st, const std::string& edp) {
  auto fits = FragilityFits(st);
  if (!fits) return Error{fits.error()};
  auto choices = DesignChoices(st);
  if (!choices) return Error{choices.error()};
  std::map<long, std::vector<const FragilityRow*>> by_design;
  for (const FragilityRow& f : *fits)
    if (f.median_sa && f.beta) by_design[f.design].push_back(&f);
  if (by_design.empty()) return Error{st.path() + ": no design has a fitted fragility curve"};
  size_t most = 0;
  for (const auto& [d, v] : by_design) most = std::max(most, v.size());
  std::ostringstream out;
  out << "ID,Incomplete,Demand-Type,Demand-Unit,Demand-Offset,Demand-Directional";
  for (size_t k = 1; k <= most; ++k)
    out << ",LS" << k << "-Family,LS" << k << "-Theta_0,LS" << k << "-Theta_1";
  out << ",Comment\n";
  char num[40];
  auto n = [&](double v) {
    std::snprintf(num, sizeof num, "%.10g", v);
    return std::string(num);
  };
  for (const auto& [design, rows] : by_design) {
    out << "vida.design-" << design << ",0,Spectral Acceleration,g,0,1";
    std::string thresholds;
    for (size_t k = 0; k < most; ++k) {
      if (k < rows.size()) {
        out << ",lognormal," << n(*rows[k]->median_sa) << "," << n(*rows[k]->beta);
        thresholds += (k ? " " : "") + std::string("LS") + std::to_string(k + 1) + ": " + edp +
                      " >= " + n(rows[k]->threshold);
      } else {
        out << ",,,";
      }
    }
    std::string where;
    for (const DesignChoiceRow& c : *choices)
      if (c.design == design) where = "gap " + n(c.gap_m) + " m, COR " + n(c.cor) + "; ";
    out << ",\"" << where << thresholds << "\"\n";
  }
  return out.str();
}

}  // namespace vida::store
