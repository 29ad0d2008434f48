// Ad-hoc SQL on a campaign database file, for tests only: what the store never lets a caller do
// (drop a table, hand-edit a value). Its own connection, closed on return. REQUIRES: a file, not
// ":memory:"; no Store holds a write transaction on it.
#pragma once

#include <sqlite3.h>

#include <string>
#include <vector>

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

// The rows of one query, every value as text (NULL as ""); SQLite's error message in `*error`.
inline std::vector<std::vector<std::string>> RawRows(const std::string& path,
                                                     const std::string& sql, std::string* error) {
  std::vector<std::vector<std::string>> rows;
  sqlite3* db = nullptr;
  sqlite3_stmt* st = nullptr;
  error->clear();
  if (sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr) != SQLITE_OK ||
      sqlite3_prepare_v2(db, sql.c_str(), -1, &st, nullptr) != SQLITE_OK) {
    *error = db ? sqlite3_errmsg(db) : "cannot open";
  } else {
    int rc;
    while ((rc = sqlite3_step(st)) == SQLITE_ROW) {
      auto& row = rows.emplace_back();
      for (int c = 0; c < sqlite3_column_count(st); ++c) {
        const unsigned char* v = sqlite3_column_text(st, c);
        row.emplace_back(v ? reinterpret_cast<const char*>(v) : "");
      }
    }
    if (rc != SQLITE_DONE) *error = sqlite3_errmsg(db);
  }
  sqlite3_finalize(st);
  sqlite3_close(db);
  return rows;
}

}  // namespace vida::testing
