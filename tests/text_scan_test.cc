#include "config/text_scan.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace vida::config {
namespace {

std::vector<std::string> AllLines(const std::string& text) {
  LineCursor c(text);
  std::vector<std::string> out;
  std::string_view line;
  while (c.Next(line)) out.emplace_back(line);
  return out;
}

TEST(LineCursor, EveryLineEndingReadsAlike) {
  const std::vector<std::string> want{"a", "", "b c"};
  for (const std::string eol : {"\n", "\r\n", "\r", "\r\r\n", "\r\r\r\n"})
    EXPECT_EQ(AllLines("a" + eol + eol + "b c" + eol), want)
        << "ending of " << eol.size() << " characters";
  EXPECT_EQ(AllLines("a\r\r\nb"), (std::vector<std::string>{"a", "b"}));
  EXPECT_EQ(AllLines("a\r\rb"), (std::vector<std::string>{"a", "", "b"}));  // two old Mac lines
}

TEST(LineCursor, NumbersLinesAndSavesItsPosition) {
  LineCursor c("x\r\r\ny\nz");
  std::string_view line;
  ASSERT_TRUE(c.Next(line));
  const LineCursor saved = c;
  ASSERT_TRUE(c.Next(line));
  EXPECT_EQ(line, "y");
  EXPECT_EQ(c.number(), 2u);
  LineCursor again = saved;
  ASSERT_TRUE(again.Next(line));
  EXPECT_EQ(line, "y");
  EXPECT_EQ(again.rest(), "z");
}

TEST(ScanNumber, FortranDExponentsSignsAndTouchingNumbers) {
  EXPECT_DOUBLE_EQ(*ParseNumber(".1000D-01"), 0.01);
  EXPECT_DOUBLE_EQ(*ParseNumber(" -2.5d+02 "), -250.0);
  EXPECT_DOUBLE_EQ(*ParseNumber("+3E1"), 30.0);
  EXPECT_DOUBLE_EQ(*ParseNumber("7."), 7.0);
  const std::string touching = "-1.0E-07-2.0D-07+3";
  std::vector<double> got;
  std::size_t pos = 0;
  double v = 0;
  while (pos < touching.size() && ScanNumber(touching, pos, v) == NumberScan::kOk) got.push_back(v);
  EXPECT_EQ(got, (std::vector<double>{-1e-7, -2e-7, 3.0}));
  EXPECT_EQ(pos, touching.size());
}

TEST(ScanNumber, RejectsWhatIsNotADecimalNumber) {
  for (const char* s : {"", ".", "-", "E5", "0x1p3", "1.0.2", "1,5", "12abc", "1e", "--1"})
    EXPECT_FALSE(ParseNumber(s)) << s;
  std::size_t pos = 0;
  double v = 0;
  EXPECT_EQ(ScanNumber("NaN", pos, v), NumberScan::kNonFinite);
  EXPECT_EQ(ScanNumber("-inf", pos, v), NumberScan::kNonFinite);
  EXPECT_EQ(ScanNumber("1e999", pos, v), NumberScan::kOutOfRange);
  EXPECT_EQ(pos, 0u);
}

TEST(ParseCount, WholeNumbersThatFitALong) {
  EXPECT_EQ(*ParseCount(" 59220 "), 59220);
  EXPECT_EQ(*ParseCount("-3"), -3);
  EXPECT_EQ(*ParseCount("+4"), 4);
  for (const char* s : {"", "3.0", "1e3", "+-3", "99999999999999999999", "12 x"})
    EXPECT_FALSE(ParseCount(s)) << s;
}

}  // namespace
}  // namespace vida::config
