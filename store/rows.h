// Reading all the rows of a Statement into structs; internal to store/.
#pragma once

#include <optional>
#include <vector>

#include "store/statement.h"

namespace vida::store {

// Every row of `s`, each made by `row(s)`.
template <typename F>
auto AllRows(Statement& s, F row) -> Expected<std::vector<decltype(row(s))>> {
  std::vector<decltype(row(s))> out;
  while (true) {
    auto more = s.Next();
    if (!more) return Error{more.error()};
    if (!*more) return out;
    out.push_back(row(s));
  }
}

// The first row of `s`, or none.
template <typename F>
auto FirstRow(Statement& s, F row) -> Expected<std::optional<decltype(row(s))>> {
  auto more = s.Next();
  if (!more) return Error{more.error()};
  if (!*more) return std::optional<decltype(row(s))>();
  auto r = row(s);
  // Also returns a column read against its type.
  if (auto end = s.Next(); !end) return Error{end.error()};
  return std::optional<decltype(row(s))>(std::move(r));
}

}  // namespace vida::store
