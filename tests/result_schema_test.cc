// The one output table (engine/dynamics/result_schema.h) against what is made from it: the wire
// message, the database's columns and docs/schema.md.
#include "engine/dynamics/result_schema.h"

#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <sstream>
#include <type_traits>

#include "proto/messages.h"
#include "store/results_table.h"
#include "store/store.h"
#include "tests/raw_sql.h"

namespace vida {
namespace {

// A value inside output `i`'s range, different for every output.
template <typename T>
T Distinct(int i) {
  if constexpr (std::is_integral_v<T>) return 1000 + 7 * i;
  return 0.015625 * (i + 1);  // every range holds (0, 0.25]; exact in binary
}

// A result whose every output holds a value of its own.
proto::Result Filled() {
  proto::Result r;
  r.job = "j";
  r.cpu_s = 0.5;
  int i = 0;
  dynamics::ForEachOutput([&](const auto& f) {
    r.*f.member = Distinct<typename std::decay_t<decltype(f)>::Type>(i++);
  });
  return r;
}

TEST(ResultSchema, EveryOutputRoundTripsOnTheWire) {
  const proto::Result r = Filled();
  const nlohmann::json j = ToJson(r);
  // One key per output, the job and cpu_s: nothing else goes on the wire.
  EXPECT_EQ(j.size(), static_cast<size_t>(dynamics::kOutputCount) + 2) << j.dump();
  auto back = proto::ResultFromJson(j);
  ASSERT_TRUE(back) << back.error();
  dynamics::ForEachOutput([&](const auto& f) {
    using T = typename std::decay_t<decltype(f)>::Type;
    ASSERT_TRUE(j.contains(f.name)) << f.name;
    EXPECT_EQ(j[f.name].template get<T>(), r.*f.member) << f.name;
    EXPECT_EQ((*back).*f.member, r.*f.member) << f.name;
    EXPECT_EQ(std::is_integral_v<T>, j[f.name].is_number_integer()) << f.name;
    // Every output is required.
    nlohmann::json missing = j;
    missing.erase(f.name);
    EXPECT_FALSE(proto::ResultFromJson(missing)) << f.name;
  });
  EXPECT_EQ(back->cpu_s, 0.5);
  EXPECT_EQ(back->job, "j");
}

// Values just outside each kind of range (the upper ends themselves are honest: Proto tests).
std::vector<double> Outside(dynamics::Range range) {
  using dynamics::Range;
  constexpr double kUp = 1 + 1e-9;
  switch (range) {
    case Range::kCount:
      return {-1, dynamics::kMaxCount + 1.0};
    case Range::kInputEnergy:
      return {-1e-8, -kUp * dynamics::kMaxEnergyJ, kUp * dynamics::kMaxEnergyJ};
    case Range::kEnergy:
      return {-1e-300, kUp * dynamics::kMaxEnergyJ};
    case Range::kFraction:
      return {-1e-300, kUp};
    case Range::kDisplacement:
      return {-1e-300, kUp * dynamics::kMaxDispM};
    case Range::kResidual:
      return {-kUp * dynamics::kMaxBalanceResidual, kUp * dynamics::kMaxBalanceResidual};
    case Range::kDuration:
      return {-1e-300, kUp * dynamics::kMaxDurationS};
    case Range::kHeldTime:
      return {-1e-300, kUp * 2 * dynamics::kMaxDurationS};
    case Range::kSpeed:
      return {-1e-300, kUp * dynamics::kMaxSpeedMs};
    case Range::kImpulse:
      return {-1e-300, kUp * dynamics::kMaxImpulseNs};
    case Range::kStress:
      return {-1e-300, kUp * dynamics::kMaxStressPa};
    case Range::kForce:
      return {-1e-300, kUp * dynamics::kMaxForceN};
  }
  return {};
}

TEST(ResultSchema, EveryOutputIsCheckedAgainstItsRange) {
  const nlohmann::json honest = ToJson(Filled());
  ASSERT_TRUE(proto::ResultFromJson(honest));
  dynamics::ForEachOutput([&](const auto& f) {
    using T = typename std::decay_t<decltype(f)>::Type;
    for (double v : Outside(f.range)) {
      nlohmann::json bad = honest;
      bad["e_tot"] = 0.0;  // no round-off allowance for a negative input energy
      bad[f.name] = static_cast<T>(v);
      auto r = proto::ResultFromJson(bad);
      ASSERT_FALSE(r) << f.name << " = " << v;
      EXPECT_NE(r.error().find(std::string("'") + f.name + "'"), std::string::npos) << r.error();
    }
  });
}

std::string Slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// The cells of a markdown table row, `\|` kept inside a cell.
std::vector<std::string> Cells(const std::string& row) {
  std::vector<std::string> cells;
  std::string cell;
  for (size_t i = 1; i < row.size(); ++i) {
    if (row[i] == '\\' && i + 1 < row.size() && row[i + 1] == '|') {
      cell += '|';
      ++i;
    } else if (row[i] == '|') {
      const size_t a = cell.find_first_not_of(' '), b = cell.find_last_not_of(' ');
      cells.push_back(a == std::string::npos ? "" : cell.substr(a, b - a + 1));
      cell.clear();
    } else {
      cell += row[i];
    }
  }
  return cells;
}

// docs/schema.md's results table, read as a reader sees it: name and unit of each row, and the
// database's own columns: they agree name for name, in order; the units are the table's.
TEST(ResultSchema, DocsAndDatabaseColumnsAgree) {
  const std::string doc = Slurp(std::string(VIDA_SOURCE_DIR) + "/docs/schema.md");
  std::istringstream lines(doc.substr(doc.find("### `results`")));
  std::string line;
  while (std::getline(lines, line) && !line.starts_with("|")) {
  }                                                             // the heading and its note
  std::vector<std::pair<std::string, std::string>> documented;  // name, unit
  for (; !line.empty() && line[0] == '|'; std::getline(lines, line)) {
    const auto cells = Cells(line);
    ASSERT_EQ(cells.size(), 3u) << line;
    if (cells[0] == "column" || cells[0].starts_with("---")) continue;
    documented.emplace_back(cells[0], cells[1]);
  }
  const std::string path = ::testing::TempDir() + "/schema-columns.db";
  std::remove(path.c_str());
  ASSERT_TRUE(store::Store::Open(path));
  std::string error;
  const auto info = vida::testing::RawRows(path, "PRAGMA table_info(results)", &error);
  ASSERT_EQ(error, "");
  std::vector<std::string> columns;
  for (const auto& row : info) columns.push_back(row[1]);
  std::vector<std::string> names;
  for (const auto& [name, unit] : documented) names.push_back(name);
  EXPECT_EQ(names, columns) << "docs/schema.md is stale: cmake --build build --target schema_doc";

  std::map<std::string, std::string> unit_of;
  for (const store::ResultColumn& c : store::ResultColumns()) unit_of[c.name] = c.unit;
  for (const auto& [name, unit] : documented) EXPECT_EQ(unit, unit_of[name]) << name;
  // And the SQL type is the output's C++ type.
  std::map<std::string, std::string> type_of;
  for (const auto& row : info) type_of[row[1]] = row[2];
  dynamics::ForEachOutput([&](const auto& f) {
    using T = typename std::decay_t<decltype(f)>::Type;
    EXPECT_EQ(type_of[f.column], std::is_integral_v<T> ? "INTEGER" : "REAL") << f.column;
    EXPECT_EQ(unit_of[f.column], f.unit) << f.column;
  });
  // The section is exactly what the generator writes.
  auto regenerated = store::WithResultsTable(doc);
  ASSERT_TRUE(regenerated) << regenerated.error();
  EXPECT_TRUE(*regenerated == doc)
      << "docs/schema.md is stale: cmake --build build --target schema_doc";
}

}  // namespace
}  // namespace vida
