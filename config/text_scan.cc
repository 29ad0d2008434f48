#include "config/text_scan.h"

#include <charconv>
#include <string>
#include <system_error>

namespace vida::config {

namespace {

bool IsDigit(char c) { return c >= '0' && c <= '9'; }
bool IsSign(char c) { return c == '+' || c == '-'; }
bool IsExponentLetter(char c) { return c == 'E' || c == 'e' || c == 'D' || c == 'd'; }

// "nan", "inf", "infinity" in any case, after an optional sign.
bool StartsNonFinite(std::string_view s) {
  if (!s.empty() && IsSign(s[0])) s.remove_prefix(1);
  if (s.size() < 3) return false;
  std::string head(s.substr(0, 3));
  for (char& c : head) c = static_cast<char>(c | 0x20);
  return head == "nan" || head == "inf";
}

// The token (grammar checked by ScanNumber) as a double. std::from_chars neither takes a '+'
// nor a 'D', so the token is copied with both normalised; it does not depend on the locale.
NumberScan Convert(std::string_view token, double& value) {
  if (token[0] == '+') token.remove_prefix(1);
  char small[64];
  std::string large;
  char* first = small;
  if (token.size() > sizeof small) {
    large.resize(token.size());
    first = large.data();
  }
  for (std::size_t i = 0; i < token.size(); ++i)
    first[i] = (token[i] == 'D' || token[i] == 'd') ? 'e' : token[i];
  const auto [ptr, ec] = std::from_chars(first, first + token.size(), value);
  if (ec == std::errc::result_out_of_range) return NumberScan::kOutOfRange;
  if (ec != std::errc() || ptr != first + token.size()) return NumberScan::kNotNumber;
  return NumberScan::kOk;
}

}  // namespace

bool LineCursor::Next(std::string_view& line) {
  if (pos_ >= text_.size()) return false;
  const std::size_t end = text_.find_first_of("\r\n", pos_);
  if (end == std::string_view::npos) {
    line = text_.substr(pos_);
    pos_ = text_.size();
  } else {
    line = text_.substr(pos_, end - pos_);
    std::size_t p = end;
    while (p < text_.size() && text_[p] == '\r') ++p;
    // CRs then an LF are one ending; a CR alone (classic Mac OS) ends one line.
    pos_ = (p < text_.size() && text_[p] == '\n') ? p + 1 : end + 1;
  }
  ++number_;
  return true;
}

NumberScan ScanNumber(std::string_view s, std::size_t& pos, double& value) {
  std::size_t p = pos;
  if (p < s.size() && IsSign(s[p])) ++p;
  std::size_t digits = 0;
  for (; p < s.size() && IsDigit(s[p]); ++p) ++digits;
  if (p < s.size() && s[p] == '.')
    for (++p; p < s.size() && IsDigit(s[p]); ++p) ++digits;
  if (digits == 0)
    return StartsNonFinite(s.substr(pos)) ? NumberScan::kNonFinite : NumberScan::kNotNumber;
  // An exponent only counts with its digits: "1.0E" is 1.0 followed by the text "E".
  if (p < s.size() && IsExponentLetter(s[p])) {
    std::size_t q = p + 1;
    if (q < s.size() && IsSign(s[q])) ++q;
    if (q < s.size() && IsDigit(s[q]))
      for (p = q; p < s.size() && IsDigit(s[p]);) ++p;
  }
  const NumberScan r = Convert(s.substr(pos, p - pos), value);
  if (r == NumberScan::kOk) pos = p;
  return r;
}

std::string_view TrimBlanks(std::string_view s) {
  const auto b = s.find_first_not_of(" \t");
  if (b == std::string_view::npos) return {};
  return s.substr(b, s.find_last_not_of(" \t") - b + 1);
}

std::optional<double> ParseNumber(std::string_view s) {
  const std::string_view t = TrimBlanks(s);
  std::size_t pos = 0;
  double v = 0;
  if (ScanNumber(t, pos, v) != NumberScan::kOk || pos != t.size()) return std::nullopt;
  return v;
}

std::optional<long> ParseCount(std::string_view s) {
  std::string_view t = TrimBlanks(s);
  if (t.size() > 1 && t[0] == '+' && t[1] != '-') t.remove_prefix(1);
  if (t.empty()) return std::nullopt;
  long v = 0;
  const auto [ptr, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
  if (ec != std::errc() || ptr != t.data() + t.size()) return std::nullopt;
  return v;
}

}  // namespace vida::config
