// Ad-hoc SQL on a campaign database file, for tests only: what the store never lets a caller do
// (drop a table, hand-edit a value). Its own connection, closed on return. REQUIRES: a file, not
// ":memory:"; no Store holds a write transaction on it.
#pragma once

#include <sqlite3.h>

#include <string>

namespace vida::testing {

// Runs `sql` (one or more statements); returns SQLite's error message, or "" on success.
inline std::string RawSql(const std::string& path, const std::string& sql) {
  sqlite3* db = nullptr;
  std::string error;
  if (sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READWRITE, nullptr) != SQLITE_OK) {
    error = db ? sqlite3_errmsg(db) : "cannot open";
  } else {
    char* e = nullptr;
    if (sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &e) != SQLITE_OK) error = e ? e : "?";
    sqlite3_free(e);
  }
  sqlite3_close(db);
  return error;
}

}  // namespace vida::testing
