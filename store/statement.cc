#include "store/statement.h"

#include <sqlite3.h>

namespace vida::store {

Expected<Statement> Statement::Read(Store& st, const char* sql, const char* what) {
  auto s = st.Prepare(sql);
  if (!s) return Error{s.error()};
  sqlite3_reset(*s);
  sqlite3_clear_bindings(*s);
  return Statement(st, *s, what);
}

Expected<Statement> Statement::Write(Store& st, const char* sql, const char* what) {
  VIDA_RETURN_IF_ERROR(st.Begin());
  return Read(st, sql, what);
}

Statement::Statement(Statement&& o) noexcept
    : st_(o.st_), s_(o.s_), what_(o.what_), bound_(o.bound_), bad_(std::move(o.bad_)) {
  o.s_ = nullptr;
}

Statement::~Statement() {
  if (s_) sqlite3_reset(s_);
}

void Statement::BindOne(long v) { sqlite3_bind_int64(s_, ++bound_, v); }
void Statement::BindOne(double v) { sqlite3_bind_double(s_, ++bound_, v); }
void Statement::BindOne(const std::string& v) {
  sqlite3_bind_text(s_, ++bound_, v.data(), static_cast<int>(v.size()), SQLITE_TRANSIENT);
}
void Statement::BindOne(const std::optional<std::string>& v) {
  if (v) {
    BindOne(*v);
  } else {
    sqlite3_bind_null(s_, ++bound_);
  }
}

void Statement::BindOne(const std::optional<double>& v) {
  if (v)
    BindOne(*v);
  else
    sqlite3_bind_null(s_, ++bound_);
}

void Statement::BindOne(const std::optional<long>& v) {
  if (v)
    BindOne(*v);
  else
    sqlite3_bind_null(s_, ++bound_);
}

Expected<bool> Statement::Next() {
  if (!bad_.empty()) return Error{st_->path() + ": " + what_ + ": " + bad_};
  const int rc = sqlite3_step(s_);
  if (rc == SQLITE_ROW) return true;
  if (rc == SQLITE_DONE) return false;
  return st_->Fault(what_);
}

Status Statement::Run() {
  const int rc = sqlite3_step(s_);
  if (rc != SQLITE_DONE && rc != SQLITE_ROW) return st_->WriteFault(what_);
  ++st_->writes_;
  return Status::Ok();
}

long Statement::changes() const { return sqlite3_changes(st_->db_); }

void Statement::Bad(int col, const char* wanted) {
  if (!bad_.empty()) return;
  const char* name = sqlite3_column_name(s_, col);
  bad_ = std::string("column '") + (name ? name : "?") + "' ";
  if (sqlite3_column_type(s_, col) == SQLITE_NULL) {
    bad_ += std::string("is NULL where ") + wanted + " must be";
  } else {
    const unsigned char* t = sqlite3_column_text(s_, col);
    bad_ +=
        std::string("holds '") + (t ? reinterpret_cast<const char*>(t) : "") + "', not " + wanted;
  }
}

long Statement::Int(int col) {
  if (sqlite3_column_type(s_, col) != SQLITE_INTEGER) {
    Bad(col, "an integer");
    return 0;
  }
  return static_cast<long>(sqlite3_column_int64(s_, col));
}

double Statement::Real(int col) {
  const int type = sqlite3_column_type(s_, col);
  if (type != SQLITE_FLOAT && type != SQLITE_INTEGER) {
    Bad(col, "a number");
    return 0;
  }
  return sqlite3_column_double(s_, col);
}

std::string Statement::Text(int col) {
  if (sqlite3_column_type(s_, col) != SQLITE_TEXT) {
    Bad(col, "a text");
    return {};
  }
  const unsigned char* t = sqlite3_column_text(s_, col);
  return std::string(reinterpret_cast<const char*>(t),
                     static_cast<size_t>(sqlite3_column_bytes(s_, col)));
}

std::optional<long> Statement::OptInt(int col) {
  if (sqlite3_column_type(s_, col) == SQLITE_NULL) return std::nullopt;
  return Int(col);
}

std::optional<double> Statement::OptReal(int col) {
  if (sqlite3_column_type(s_, col) == SQLITE_NULL) return std::nullopt;
  return Real(col);
}

std::optional<std::string> Statement::OptText(int col) {
  if (sqlite3_column_type(s_, col) == SQLITE_NULL) return std::nullopt;
  return Text(col);
}

int Statement::columns() const { return sqlite3_column_count(s_); }

std::string Statement::ColumnName(int col) const {
  const char* n = sqlite3_column_name(s_, col);
  return n ? n : "";
}

std::string Statement::ColumnType(int col) const {
  const char* t = sqlite3_column_decltype(s_, col);
  return t ? t : "";
}

Cell Statement::Value(int col) {
  switch (sqlite3_column_type(s_, col)) {
    case SQLITE_NULL:
      return std::monostate{};
    case SQLITE_INTEGER:
      return static_cast<long>(sqlite3_column_int64(s_, col));
    case SQLITE_FLOAT:
      return sqlite3_column_double(s_, col);
    case SQLITE_TEXT:
      return Text(col);
    default:
      Bad(col, "a number or a text");
      return std::monostate{};
  }
}

}  // namespace vida::store
