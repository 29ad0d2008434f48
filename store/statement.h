// One prepared statement of a Store, internal to store/ (the only folder that holds SQL text):
// parameters bound in order, never spliced into the text, and columns read by their type.
//
// A column read against its type (NULL where a value must be, text where a number must be) is
// not turned into 0: the read records it and the next Next() returns it as an error naming the
// column. Columns that may be NULL are read with the Opt* accessors.
//
// Not thread-safe (one Store, one thread). REQUIRES: at most one live Statement per SQL text
// (the Store caches one prepared statement per text).
#pragma once

#include <optional>
#include <string>
#include <variant>

#include "store/store.h"

namespace vida::store {

// A value of any column type: NULL, an integer, a real or a text (blobs are not read this way).
using Cell = std::variant<std::monostate, long, double, std::string>;

class Statement {
 public:
  // A read. `what` says what it reads, for errors ("reading the IDA curves").
  static Expected<Statement> Read(Store& st, const char* sql, const char* what);
  // A write inside the store's open transaction (committed by Store::Flush).
  static Expected<Statement> Write(Store& st, const char* sql, const char* what);
  Statement(Statement&& o) noexcept;
  Statement& operator=(Statement&&) = delete;
  ~Statement();  // resets: a read left half-way must not keep its snapshot open

  template <typename... A>
  Statement& Bind(const A&... a) {
    (BindOne(a), ...);
    return *this;
  }

  // Steps once: true with a row to read, false when done. Returns the error of a column read
  // against its type on the row before.
  Expected<bool> Next();
  // Runs a write to its end (and counts it among the store's pending writes).
  Status Run();
  // Rows changed by the last Run().
  long changes() const;

  long Int(int col);
  double Real(int col);
  std::string Text(int col);
  std::optional<long> OptInt(int col);
  std::optional<double> OptReal(int col);
  std::optional<std::string> OptText(int col);
  // The columns of the result and their names; any column read as its own type (a blob is an
  // error, as a column read against its type is).
  int columns() const;
  std::string ColumnName(int col) const;
  // The declared type of a column that is a table's column ("REAL", "INTEGER", "TEXT"), through
  // views too; "" for an expression.
  std::string ColumnType(int col) const;
  Cell Value(int col);

 private:
  Statement(Store& st, sqlite3_stmt* s, const char* what) : st_(&st), s_(s), what_(what) {}
  void BindOne(long v);
  void BindOne(int v) { BindOne(static_cast<long>(v)); }
  void BindOne(double v);
  void BindOne(const std::string& v);
  void BindOne(const std::optional<double>& v);
  void BindOne(const std::optional<long>& v);
  void BindOne(const std::optional<std::string>& v);
  void Bad(int col, const char* wanted);

  Store* st_;
  sqlite3_stmt* s_;
  const char* what_;
  int bound_ = 0;
  std::string bad_;  // the first column read against its type, as an error message
};

}  // namespace vida::store
