// Record metadata: PEER AT2 header line 2, index.json beside the records,
// the records table's nullable columns and their migration, the views that show them.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "config/record_io.h"
#include "store/export.h"
#include "store/store.h"
#include "tests/raw_sql.h"
#include "tests/shared_data.h"

namespace vida {
namespace {

namespace fs = std::filesystem;

TEST(At2Line2, NgaLayout) {
  const config::RecordMetadata m =
      config::ParseAt2Line2("Imperial Valley-02, 5/19/1940, El Centro Array #9, 180");
  EXPECT_EQ(m.event, "Imperial Valley-02");
  EXPECT_EQ(m.date, "1940-05-19");
  EXPECT_EQ(m.year, 1940);
  EXPECT_EQ(m.station, "El Centro Array #9");
  EXPECT_EQ(m.component, "180");
  EXPECT_FALSE(m.magnitude);  // never in the header
  EXPECT_EQ(m.source, "AT2 header");
}

TEST(At2Line2, StationWithCommas) {
  const config::RecordMetadata m = config::ParseAt2Line2("Ev, 11/12/1999, Lamont, Site B, E");
  EXPECT_EQ(m.station, "Lamont, Site B");
  EXPECT_EQ(m.component, "E");
  EXPECT_EQ(m.date, "1999-11-12");
}

TEST(At2Line2, LegacyLayoutKeepsTheTwoDigitYearAsWritten) {
  const config::RecordMetadata m = config::ParseAt2Line2(
      "IMPERIAL VALLEY 5/19/40 0439, EL CENTRO ARRAY #9, 180 (USGS STATION 117)");
  EXPECT_EQ(m.event, "IMPERIAL VALLEY");
  EXPECT_EQ(m.date, "5/19/40");
  EXPECT_FALSE(m.year);  // 1940 or 2040: not guessed
  EXPECT_EQ(m.station, "EL CENTRO ARRAY #9");
  EXPECT_EQ(m.component, "180");
}

TEST(At2Line2, FreeTextGivesNothing) {
  const config::RecordMetadata m =
      config::ParseAt2Line2("Data for El Centro 1940 North South Component (Peknold Version)");
  EXPECT_FALSE(m.event || m.date || m.year || m.station || m.component || m.source);
}

class IndexFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("vida-meta-" + std::to_string(::getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_ / "Event_1999");
    record_ = (dir_ / "Event_1999" / "RSN1_X.AT2").string();
    std::ofstream(record_) << "PEER NGA STRONG MOTION DATABASE RECORD\n"
                              "Duzce Turkey, 11/12/1999, Lamont 362, E\n"
                              "ACCELERATION TIME SERIES IN UNITS OF G\n"
                              "NPTS=    4, DT=   .0100 SEC\n"
                              "0.1 0.2 -0.1 0.0\n";
  }
  void TearDown() override { fs::remove_all(dir_); }
  Expected<config::RecordMetadata> Read() {
    auto r = config::ReadRecord(record_);
    EXPECT_TRUE(r) << r.error();
    return config::RecordMetadataFor(record_, {}, *r);
  }
  void Index(const std::string& text) { std::ofstream((dir_ / "index.json").string()) << text; }
  fs::path dir_;
  std::string record_;
};

TEST_F(IndexFiles, HeaderAloneWithoutAnIndex) {
  auto m = Read();
  ASSERT_TRUE(m) << m.error();
  EXPECT_EQ(m->event, "Duzce Turkey");
  EXPECT_EQ(m->station, "Lamont 362");
  EXPECT_EQ(m->source, "AT2 header");
  EXPECT_FALSE(m->magnitude);
}

TEST_F(IndexFiles, IndexInAParentFolderCompletesAndReplacesTheHeader) {
  Index(R"([{"file": "Other/y.AT2", "magnitude": 5.0},
            {"file": "Event_1999/RSN1_X.AT2", "event": "Duzce, Turkey", "year": 1999,
             "magnitude": 7.14, "component": "E", "station": null}])");
  auto m = Read();
  ASSERT_TRUE(m) << m.error();
  EXPECT_EQ(m->event, "Duzce, Turkey");
  EXPECT_EQ(m->magnitude, 7.14);
  EXPECT_EQ(m->year, 1999);
  EXPECT_EQ(m->station, "Lamont 362");  // null in the index: the header's stays
  EXPECT_EQ(m->source, "AT2 header + index.json");
}

TEST_F(IndexFiles, AnIndexWithoutTheRecordChangesNothing) {
  Index(R"([{"file": "Event_1999/other.AT2", "magnitude": 5.0}])");
  auto m = Read();
  ASSERT_TRUE(m) << m.error();
  EXPECT_FALSE(m->magnitude);
  EXPECT_EQ(m->source, "AT2 header");
}

TEST_F(IndexFiles, BadIndexIsAnErrorNamingIt) {
  Index("{not json");
  auto m = Read();
  ASSERT_FALSE(m);
  EXPECT_NE(m.error().find("index.json: is not valid JSON"), std::string::npos) << m.error();
  Index(R"([{"file": "Event_1999/RSN1_X.AT2", "magnitude": "seven"}])");
  m = Read();
  ASSERT_FALSE(m);
  EXPECT_NE(m.error().find("index.json: entry for Event_1999/RSN1_X.AT2: magnitude: expected a "
                           "number"),
            std::string::npos)
      << m.error();
}

// Every PEER record of the shared set: the metadata index.json gives, and for the NGA files the
// date of their header.
TEST(SharedRecords, MetadataOfEveryAt2File) {
  const fs::path root = fs::path(VIDA_SHARED_DIR) / "records";
  VIDA_REQUIRE_SHARED(root / "index.json");
  std::ifstream in((root / "index.json").string());
  const nlohmann::json index = nlohmann::json::parse(in);
  int checked = 0;
  for (const nlohmann::json& e : index) {
    if (e["format"] != "peer-at2") continue;
    const std::string path = (root / e["file"].get<std::string>()).string();
    auto r = config::ReadRecord(path);
    ASSERT_TRUE(r) << r.error();
    auto m = config::RecordMetadataFor(path, {}, *r);
    ASSERT_TRUE(m) << m.error();
    EXPECT_EQ(m->event, e["event"].get<std::string>()) << path;
    EXPECT_EQ(m->station, e["station"].get<std::string>()) << path;
    EXPECT_EQ(m->magnitude, e["magnitude"].get<double>()) << path;
    EXPECT_EQ(m->year, e["year"].get<int>()) << path;
    if (r->description.rfind("Imperial Valley-02,", 0) == 0) {
      EXPECT_EQ(m->date, "1940-05-19");
    }
    ++checked;
  }
  EXPECT_GE(checked, 25);
}

class MetadataStore : public ::testing::Test {
 protected:
  void SetUp() override {
    path_ = (fs::temp_directory_path() /
             ("vida-meta-store-" + std::to_string(::getpid()) + "-" +
              ::testing::UnitTest::GetInstance()->current_test_info()->name() + ".db"))
                .string();
    Remove();
  }
  void TearDown() override { Remove(); }
  void Remove() {
    for (const char* ext : {"", "-wal", "-shm"}) fs::remove(path_ + ext);
  }
  std::vector<std::vector<std::string>> Rows(const std::string& sql) {
    std::string e;
    auto r = testing::RawRows(path_, sql, &e);
    EXPECT_EQ(e, "");
    return r;
  }
  std::string path_;
};

store::RecordRow Row() {
  return {"h1", "a.AT2", "a/a.AT2", "A, 1/2/2000, S, 90", 0.01, 3, 0.02, 0.3, 0.5};
}

TEST_F(MetadataStore, UnknownIsNullAndKnownIsUpdatedLater) {
  {
    auto s = store::Store::Open(path_);
    ASSERT_TRUE(s) << s.error();
    ASSERT_TRUE((*s)->PutRecord(Row(), {1, 2, 3}));
    ASSERT_TRUE((*s)->Flush());
  }
  EXPECT_EQ(Rows("SELECT typeof(event), typeof(magnitude), typeof(metadata_source) FROM records"),
            (std::vector<std::vector<std::string>>{{"null", "null", "null"}}));
  {
    auto s = store::Store::Open(path_);
    ASSERT_TRUE(s) << s.error();
    store::RecordRow r = Row();
    r.event = "A";
    r.magnitude = 6.5;
    r.metadata_source = "AT2 header + index.json";
    ASSERT_TRUE((*s)->PutRecord(r, {1, 2, 3}));
    ASSERT_TRUE((*s)->PutRecord(Row(), {1, 2, 3}));  // nothing known: what was stays
    ASSERT_TRUE((*s)->Flush());
  }
  EXPECT_EQ(Rows("SELECT event, magnitude, typeof(station) FROM records"),
            (std::vector<std::vector<std::string>>{{"A", "6.5", "null"}}));
}

TEST_F(MetadataStore, AnOlderDatabaseGainsTheColumnsOnce) {
  {
    auto s = store::Store::Open(path_);
    ASSERT_TRUE(s) << s.error();
    ASSERT_TRUE((*s)->PutRecord(Row(), {1, 2, 3}));
    ASSERT_TRUE((*s)->Flush());
  }
  // The records table and views of an older vida (without the metadata columns).
  std::string drop = "DROP VIEW results_view; DROP VIEW design_means; DROP VIEW ida_curves;";
  for (const char* c : {"event", "event_date", "event_year", "station", "component", "magnitude",
                        "metadata_source"})
    drop += std::string(" ALTER TABLE records DROP COLUMN ") + c + ";";
  ASSERT_EQ(testing::RawSql(path_, drop), "");
  ASSERT_EQ(Rows("SELECT count(*) FROM pragma_table_info('records') WHERE name = 'event'"),
            (std::vector<std::vector<std::string>>{{"0"}}));
  for (int twice = 0; twice < 2; ++twice) {
    auto s = store::Store::Open(path_);
    ASSERT_TRUE(s) << s.error();
  }
  EXPECT_EQ(Rows("SELECT count(*) FROM pragma_table_info('records') WHERE name IN ('event',"
                 " 'event_date', 'event_year', 'station', 'component', 'magnitude',"
                 " 'metadata_source')"),
            (std::vector<std::vector<std::string>>{{"7"}}));
  EXPECT_EQ(Rows("SELECT typeof(event) FROM records"),
            (std::vector<std::vector<std::string>>{{"null"}}));
  // The views show them.
  EXPECT_EQ(Rows("SELECT count(*) FROM pragma_table_info('results_view') WHERE name IN ('event',"
                 " 'station', 'component', 'magnitude', 'record_description')"),
            (std::vector<std::vector<std::string>>{{"5"}}));
}

TEST(Export, KindsAndUnits) {
  EXPECT_TRUE(store::ParseExportKind("fronts"));
  auto bad = store::ParseExportKind("front");
  ASSERT_FALSE(bad);
  EXPECT_EQ(bad.error(),
            "'front' is not one of results, design_means, ida, fragility, fronts, risk, surface, "
            "pareto_grid, records, validation");
  for (const char* k : {"surface", "pareto_grid", "records", "validation"})
    EXPECT_TRUE(store::ParseExportKind(k)) << k;
  auto s = store::Store::Open(":memory:");
  ASSERT_TRUE(s) << s.error();
  auto t = store::ReadExport(**s, store::ExportKind::kResults);
  ASSERT_TRUE(t) << t.error();
  EXPECT_TRUE(t->rows.empty());
  auto unit = [&](const std::string& name) -> std::optional<std::string> {
    for (const store::ExportColumn& c : t->columns)
      if (c.name == name) return c.unit;
    return std::nullopt;
  };
  EXPECT_EQ(unit("gap_m"), "m");
  EXPECT_EQ(unit("sa_g"), "g");
  EXPECT_EQ(unit("e_imp_j"), "J");
  EXPECT_EQ(unit("max_impact_speed_ms"), "m/s");
  EXPECT_EQ(unit("cpu_s"), "s");  // already named with its unit
  EXPECT_EQ(unit("cor"), "");
  EXPECT_EQ(unit("magnitude"), "");
  EXPECT_FALSE(unit("gap"));
  auto f = store::ReadExport(**s, store::ExportKind::kFragility, "max_abs_disp");
  ASSERT_TRUE(f) << f.error();
  bool threshold_m = false;
  for (const store::ExportColumn& c : f->columns) threshold_m |= c.name == "threshold_m";
  EXPECT_TRUE(threshold_m);
}

}  // namespace
}  // namespace vida
