// Scanning record files held in one buffer: lines as views into it (no string per line) and
// numbers as Fortran and C programs write them. Used by config/record_io.cc.
#pragma once

#include <cstddef>
#include <optional>
#include <string_view>

namespace vida::config {

// Walks the lines of a text without copying them. Every CR ends a line, and CRs right before an
// LF belong to that LF's ending, so LF, CRLF, CR and CR CR LF (a file converted twice) read alike.
// A copy is a saved position (cheap). Not thread-safe; the text must outlive it.
class LineCursor {
 public:
  explicit LineCursor(std::string_view text) : text_(text) {}
  // The next line without its ending; false at the end of the text.
  bool Next(std::string_view& line);
  // 1-based number of the line last returned by Next (0 before the first).
  std::size_t number() const { return number_; }
  // The text not yet returned.
  std::string_view rest() const { return text_.substr(pos_); }

 private:
  std::string_view text_;
  std::size_t pos_ = 0;
  std::size_t number_ = 0;
};

// What scanning one number found.
enum class NumberScan {
  kOk,          // `value` holds it
  kNotNumber,   // the text at the position is not a number
  kNonFinite,   // NaN or infinity written out ("nan", "-Inf", ...)
  kOutOfRange,  // too large for a double (or a nonzero value that rounds to 0)
};

// Reads the number that starts at `pos` in `s` and moves `pos` past it. Accepts an optional
// sign, digits with an optional point, and an exponent written E, e, D or d (Fortran's double
// precision: ".1000D-01" is 0.01). Numbers may touch ("-1.0E-07-2.0E-07" is two). Hexadecimal
// and locale-dependent forms are not numbers here. On anything but kOk, `pos` is unchanged.
NumberScan ScanNumber(std::string_view s, std::size_t& pos, double& value);

// `s` without leading and trailing blanks (spaces, tabs) is exactly one number; else nullopt.
std::optional<double> ParseNumber(std::string_view s);

// `s` without leading and trailing blanks is exactly one whole number (optional sign) that
// fits a long; else nullopt.
std::optional<long> ParseCount(std::string_view s);

// `s` without leading and trailing blanks.
std::string_view TrimBlanks(std::string_view s);

}  // namespace vida::config
