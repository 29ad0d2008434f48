#include "config/record_io.h"

#include <gtest/gtest.h>
#include <sys/resource.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>

#include "engine/motion/record.h"
#include "tests/shared_data.h"

namespace vida::config {
namespace {

namespace fs = std::filesystem;

const std::string kShared = VIDA_SHARED_DIR;

// Writes `text` to a temporary file and returns its path.
class TempFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("vida-rec-" + std::to_string(::getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string Write(const std::string& name, const std::string& text) {
    const std::string p = (dir_ / name).string();
    std::ofstream(p, std::ios::binary) << text;
    return p;
  }
  fs::path dir_;
};

TEST(SharedRecords, EveryIndexedRecordParsesWithItsNptsDtAndPga) {
  const fs::path index = fs::path(kShared) / "records" / "index.json";
  VIDA_REQUIRE_SHARED(index);
  const nlohmann::json j = nlohmann::json::parse(std::ifstream(index));
  int checked = 0;
  for (const auto& e : j) {
    const std::string file =
        (fs::path(kShared) / "records" / e["file"].get<std::string>()).string();
    const std::string fmt = e["format"];
    std::vector<int> columns{1};
    RecordFormat f;
    if (fmt == "peer-at2") {
      f.kind = RecordFormat::Kind::kPeer;
    } else if (fmt == "smtk-cor-acc") {
      f.kind = RecordFormat::Kind::kEsm;
    } else if (fmt == "two-component") {
      f.kind = RecordFormat::Kind::kText;
      f.units = e["units"].get<std::string>();
      f.dt = e["dt"].get<double>();
      columns = {1, 2};
    } else {
      FAIL() << "unknown format " << fmt;
    }
    for (int c : columns) {
      f.column = c;
      auto r = ReadRecord(file, f);
      ASSERT_TRUE(r) << r.error();
      EXPECT_EQ(static_cast<long>(r->accel.size()), e["npts"].get<long>()) << file;
      EXPECT_NEAR(r->dt, e["dt"].get<double>(), 1e-12) << file;
      double pga = e["pga_g"].get<double>();
      if (e.contains("pga_g_per_column")) pga = e["pga_g_per_column"][c - 1].get<double>();
      EXPECT_NEAR(motion::PgaG(*r), pga, 5.01e-5) << file << " column " << c;  // index: 4 decimals
      ++checked;
    }
  }
  EXPECT_GE(checked, 36);
}

TEST_F(TempFiles, PeerLayoutsAndLineEndings) {
  const std::string body = "  .1000000E-01  -.2000000E-01   .3000000E-01\n  -.4000000E-01\n";
  for (const std::string eol : {"\n", "\r\n", "\r", "\r\r\n"}) {
    std::string text = "PEER NGA STRONG MOTION DATABASE RECORD" + eol + "Test, 1/1/2000, X, 0" +
                       eol + "ACCELERATION TIME SERIES IN UNITS OF G" + eol +
                       "NPTS=      4, DT=   .0100 SEC,  filter text" + eol;
    std::string b = body;
    for (size_t p = b.find('\n'); p != std::string::npos; p = b.find('\n', p + eol.size()))
      b.replace(p, 1, eol);
    auto r = ReadRecord(Write("a.AT2", text + b));
    ASSERT_TRUE(r) << r.error();
    ASSERT_EQ(r->accel.size(), 4u);
    EXPECT_NEAR(r->accel[3], -0.04 * motion::kStandardGravity, 1e-12);
    EXPECT_EQ(r->dt, 0.01);
    EXPECT_EQ(r->description, "Test, 1/1/2000, X, 0");
  }
  // Legacy layout "n dt NPTS, DT".
  auto r = ReadRecord(
      Write("b.AT2", "PEER\nx\nACCELERATION IN UNITS OF G\n   3   0.02   NPTS, DT\n1 2 3\n"));
  ASSERT_TRUE(r) << r.error();
  EXPECT_EQ(r->accel.size(), 3u);
  EXPECT_EQ(r->dt, 0.02);
}

TEST_F(TempFiles, EsmKeyValueHeaderAndTouchingFields) {
  const std::string esm =
      "EVENT_NAME: TEST\nSTATION_CODE: ABC\nNDATA: 4\nSAMPLING_INTERVAL_S: 0.010000\n"
      "UNITS: cm/s^2\nUSER5:\n1.5\n-2.5\n3.0\n4.0\n";
  auto r = ReadRecord(Write("a.ASC", esm));
  ASSERT_TRUE(r) << r.error();
  EXPECT_EQ(r->accel.size(), 4u);
  EXPECT_NEAR(r->accel[1], -0.025, 1e-15);
  EXPECT_NE(r->description.find("TEST"), std::string::npos);
  const std::string itaca =
      "Time Increment (s)            : 0.005\nNumber of Data                : 3\n"
      "Accelaration time series in m/s/s\n-1.0000000E-07-2.0000000E-07 3.0000000E-07\n";
  r = ReadRecord(Write("b.acc", itaca));
  ASSERT_TRUE(r) << r.error();
  ASSERT_EQ(r->accel.size(), 3u);
  EXPECT_NEAR(r->accel[1], -2e-7, 1e-20);
}

TEST_F(TempFiles, DeclaredUnitsThatContradictTheHeaderAreAnErrorNamingBoth) {
  const std::string peer =
      Write("c.AT2",
            "PEER\nx\nACCELERATION TIME SERIES IN UNITS OF G\nNPTS=   3, DT= .01 SEC\n"
            "1 2 3\n");
  RecordFormat f;
  f.units = "m/s2";
  auto r = ReadRecord(peer, f);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().find(peer + ":3: the config declares units m/s2 but the file's header says "
                                  "'ACCELERATION TIME SERIES IN UNITS OF G'"),
            std::string::npos)
      << r.error();
  f.units = "g";  // the same units: no fault
  r = ReadRecord(peer, f);
  ASSERT_TRUE(r) << r.error();
  EXPECT_NEAR(r->accel[0], motion::kStandardGravity, 1e-12);
  const std::string esm = Write("c.ASC",
                                "EVENT_NAME: TEST\nNDATA: 2\nSAMPLING_INTERVAL_S: 0.01\n"
                                "UNITS: m/s^2\n1.0\n2.0\n");
  RecordFormat g;
  g.units = "g";
  r = ReadRecord(esm, g);
  ASSERT_FALSE(r);
  EXPECT_NE(
      r.error().find(esm + ":4: the config declares units g but the file's header says m/s^2"),
      std::string::npos)
      << r.error();
  g.units = "m/s2";
  EXPECT_TRUE(ReadRecord(esm, g));
}

TEST_F(TempFiles, TextColumnsTimeColumnAndFixedWidth) {
  RecordFormat f;
  f.kind = RecordFormat::Kind::kText;
  f.units = "g";
  f.time_column = 1;
  f.column = 2;
  auto r = ReadRecord(Write("t.txt", "# t a\n0.0 0.1\n0.01 0.2\n0.02 -0.1\n"), f);
  ASSERT_TRUE(r) << r.error();
  EXPECT_NEAR(r->dt, 0.01, 1e-12);
  EXPECT_NEAR(r->accel[2], -0.1 * motion::kStandardGravity, 1e-12);
  RecordFormat w;
  w.kind = RecordFormat::Kind::kText;
  w.units = "m/s2";
  w.dt = 0.005;
  w.fixed_width = 6;
  w.column = 0;  // every field is a sample, in order
  w.header_lines = 1;
  r = ReadRecord(Write("w.txt", "HEADER\n  1.00 -2.00  3.00\n"), w);
  ASSERT_TRUE(r) << r.error();
  EXPECT_EQ(r->accel, (std::vector<double>{1, -2, 3}));
}

TEST_F(TempFiles, WrittenAt2ReadsBack) {
  motion::Record rec;
  rec.dt = 0.005;
  rec.description = "round trip";
  for (int i = 0; i < 23; ++i) rec.accel.push_back(std::sin(0.3 * i) * 3.0);
  const std::string p = (dir_ / "rt.AT2").string();
  ASSERT_TRUE(WriteAt2(p, rec));
  auto r = ReadRecord(p);
  ASSERT_TRUE(r) << r.error();
  ASSERT_EQ(r->accel.size(), rec.accel.size());
  for (size_t i = 0; i < rec.accel.size(); ++i) EXPECT_NEAR(r->accel[i], rec.accel[i], 1e-9);
  EXPECT_EQ(r->dt, rec.dt);
}

// Files converted to DOS endings twice end their lines in CR CR LF: every CR ends a line, so
// they read as the LF file does, and errors name the same lines.
TEST_F(TempFiles, CrCrLfFilesReadAsTheirLfOriginal) {
  const std::string lf =
      "EVENT_NAME: TEST\nNDATA: 4\nSAMPLING_INTERVAL_S: 0.01\nUNITS: cm/s^2\n1.5 -2.5\n3.0\n4.0\n";
  std::string crcrlf;
  for (char c : lf) crcrlf += c == '\n' ? std::string("\r\r\n") : std::string(1, c);
  auto a = ReadRecord(Write("lf.ASC", lf));
  auto b = ReadRecord(Write("crcrlf.ASC", crcrlf));
  ASSERT_TRUE(a) << a.error();
  ASSERT_TRUE(b) << b.error();
  EXPECT_EQ(b->accel, a->accel);
  EXPECT_EQ(b->dt, a->dt);
  std::string bad =
      "PEER\r\r\nx\r\r\nUNITS OF G\r\r\nNPTS=   3, DT= .0100 SEC\r\r\n1 2\r\r\n3 x\r\r\n";
  auto r = ReadRecord(Write("bad.AT2", bad));
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().find("bad.AT2:6: not a number: 'x'"), std::string::npos) << r.error();
}

// Fortran writes double precision with a D exponent: .1000D-01 is 0.01, never 0.1.
TEST_F(TempFiles, FortranDExponentsInHeadersAndData) {
  auto r = ReadRecord(Write("d.AT2",
                            "PEER\nx\nUNITS OF G\nNPTS=    3, DT= .1000D-01 SEC\n"
                            "  .1000D+01  -.2000D+00\n  .3000d-01\n"));
  ASSERT_TRUE(r) << r.error();
  EXPECT_DOUBLE_EQ(r->dt, 0.01);
  ASSERT_EQ(r->accel.size(), 3u);
  EXPECT_NEAR(r->accel[1], -0.2 * motion::kStandardGravity, 1e-12);
  EXPECT_NEAR(r->accel[2], 0.03 * motion::kStandardGravity, 1e-12);
  r = ReadRecord(
      Write("d.ASC", "NDATA: 2\nSAMPLING_INTERVAL_S: 0.5D-02\nUNITS: m/s^2\n1.0D-07-2.0D-07\n"));
  ASSERT_TRUE(r) << r.error();
  EXPECT_DOUBLE_EQ(r->dt, 0.005);
  EXPECT_EQ(r->accel, (std::vector<double>{1e-7, -2e-7}));
  RecordFormat w;
  w.kind = RecordFormat::Kind::kText;
  w.units = "m/s2";
  w.dt = 0.01;
  w.fixed_width = 10;
  w.column = 0;
  r = ReadRecord(Write("d.txt", " 0.125D+01-0.500D-01\n"), w);
  ASSERT_TRUE(r) << r.error();
  EXPECT_EQ(r->accel, (std::vector<double>{1.25, -0.05}));
}

// A negative count in an ESM header once indexed before the samples (the line printed was
// garbage, ASan saw the overflow): it is an error at its line.
TEST_F(TempFiles, EsmCountMustBeAWholeNumberAtLeastZero) {
  const std::string tail = "SAMPLING_INTERVAL_S: 0.01\nUNITS: g\n1 2 3\n";
  for (const std::string ndata : {"-1", "-3", "-9223372036854775808"}) {
    auto r = ReadRecord(Write("neg.ASC", "EVENT_NAME: X\nNDATA: " + ndata + "\n" + tail));
    ASSERT_FALSE(r);
    EXPECT_NE(r.error().find("neg.ASC:2: NDATA must be >= 0, not " + ndata), std::string::npos)
        << r.error();
  }
  auto r = ReadRecord(Write("big.ASC", "NDATA: 99999999999999999999\n" + tail));
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().find("big.ASC:1: NDATA is not a whole number"), std::string::npos)
      << r.error();
  r = ReadRecord(Write("zero.ASC", "NDATA: 0\n" + tail));
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().find("zero.ASC:4: has more values than NPTS = 0 (line 1): value 1 is here"),
            std::string::npos)
      << r.error();
}

// Column options out of range are the reader's errors, naming the option, never an index.
TEST_F(TempFiles, TextColumnOptionsOutOfRangeNameTheOption) {
  const std::string p = Write("t.txt", "0.0 0.1\n0.01 0.2\n0.02 -0.1\n");
  struct Case {
    int column;
    std::optional<int> time_column;
    std::string expect;
  };
  for (const Case& c :
       {Case{2, 0, "time_column must be 1..10000, not 0"},
        Case{2, -100000000, "time_column must be 1..10000, not -100000000"},
        Case{2, 100000000, "time_column must be 1..10000, not 100000000"},
        Case{-1, std::nullopt, "column must be 1..10000 (or 0 for every value), not -1"},
        Case{100000000, std::nullopt, "column must be 1..10000"},
        Case{2, 2, "time_column and column are the same column"},
        Case{0, 1, "column 0 (every value) excludes a time column"}}) {
    RecordFormat f;
    f.kind = RecordFormat::Kind::kText;
    f.units = "g";
    f.dt = 0.01;
    f.column = c.column;
    f.time_column = c.time_column;
    auto r = ReadRecord(p, f);
    ASSERT_FALSE(r) << c.expect;
    EXPECT_NE(r.error().find(p + ": " + c.expect), std::string::npos) << r.error();
  }
}

// Peak resident memory of the process so far, bytes (Linux reports KiB).
long PeakRssBytes() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss * 1024L;
}

// Resident memory now, bytes.
long RssBytes() {
  long pages = 0, resident = 0;
  std::ifstream("/proc/self/statm") >> pages >> resident;
  return resident * ::sysconf(_SC_PAGESIZE);
}

// A large record is read without a string per line: the peak grows by the file (one buffer)
// and the samples, well under 4x the file (one string per line cost 25x). The bound holds even
// if an earlier test raised the peak: growth is measured from the resident size before.
TEST_F(TempFiles, LargeFileReadsWithinFourTimesItsSize) {
  const std::string p = (dir_ / "big.txt").string();
  long rows = 0;
  {
    std::ofstream out(p, std::ios::binary);
    char line[64];
    for (long bytes = 0; bytes < 50L << 20; ++rows) {
      const int n =
          std::snprintf(line, sizeof line, "%.3f %.6E\n", 0.005 * static_cast<double>(rows),
                        std::sin(0.01 * static_cast<double>(rows)));
      out.write(line, n);
      bytes += n;
    }
  }
  const long size = static_cast<long>(fs::file_size(p));
  RecordFormat f;
  f.kind = RecordFormat::Kind::kText;
  f.units = "g";
  f.time_column = 1;
  f.column = 2;
  const long before = RssBytes();
  auto r = ReadRecord(p, f);
  const long growth = PeakRssBytes() - before;
  ASSERT_TRUE(r) << r.error();
  EXPECT_EQ(static_cast<long>(r->accel.size()), rows);
  EXPECT_NEAR(r->dt, 0.005, 1e-9);
  EXPECT_LT(growth, 4 * size) << "peak grew by " << growth / (1 << 20) << " MiB for a "
                              << (size >> 20) << " MiB file";
  std::printf("peak RSS growth %.2f x the file (%ld MiB)\n",
              static_cast<double>(growth) / static_cast<double>(size), size >> 20);
}

struct BadCase {
  std::string name, text, expect;
  friend void PrintTo(const BadCase& c, std::ostream* os) { *os << c.name; }
};

class BadRecords : public TempFiles, public ::testing::WithParamInterface<BadCase> {};

TEST_P(BadRecords, FailWithFileAndLine) {
  const BadCase& c = GetParam();
  const std::string p = Write("bad.AT2", c.text);
  auto r = ReadRecord(p);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().find(p), std::string::npos) << r.error();
  EXPECT_NE(r.error().find(c.expect), std::string::npos) << r.error();
}

const std::string kHead = "PEER\nx\nUNITS OF G\nNPTS=   3, DT= .0100 SEC\n";
INSTANTIATE_TEST_SUITE_P(
    Faults, BadRecords,
    ::testing::Values(
        BadCase{"empty", "", "is empty"}, BadCase{"nan", kHead + "1 nan 3\n", ":5: value is NaN"},
        BadCase{"inf", kHead + "1 2\n3 inf\n", ":6: value is NaN"},
        BadCase{"fewer", kHead + "1 2\n", "fewer than NPTS = 3"},
        BadCase{"more", kHead + "1 2 3\n4\n", ":6: has more values than NPTS"},
        BadCase{"garbage", kHead + "1 2 x3\n", ":5: not a number"},
        BadCase{"dt0", "PEER\nx\nUNITS OF G\nNPTS=   3, DT= 0.0 SEC\n1 2 3\n",
                ":4: DT must be > 0"},
        BadCase{"dtneg", "PEER\nx\nUNITS OF G\nNPTS=   3, DT= -0.01 SEC\n1 2 3\n", ":4:"},
        BadCase{"units", "PEER\nx\nIN FURLONGS\nNPTS=   3, DT= .01 SEC\n1 2 3\n",
                ":3: cannot tell the units"},
        BadCase{"header", "PEER\nx\nUNITS OF G\nno header here\n1 2 3\n", ":4: expected 'NPTS"}),
    [](const auto& info) { return info.param.name; });

TEST(Records, MissingFileAndUnknownUnits) {
  auto r = ReadRecord("/nonexistent/x.AT2");
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().find("no such file"), std::string::npos);
  EXPECT_FALSE(UnitToSi("furlongs/fortnight2"));
  EXPECT_NEAR(*UnitToSi("cm/s^2"), 0.01, 1e-15);
  EXPECT_NEAR(*UnitToSi("m/s/s"), 1.0, 1e-15);
  EXPECT_NEAR(*UnitToSi("G"), motion::kStandardGravity, 1e-15);
}

}  // namespace
}  // namespace vida::config
