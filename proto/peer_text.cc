#include "proto/peer_text.h"

#include <cstdint>
#include <cstdio>

namespace vida::proto {

namespace {

// The length of the UTF-8 sequence at s[i] (2 to 4), with its code point in *cp, or 0 when the
// bytes there are not one (a stray continuation byte, an overlong form, a surrogate, a code
// point beyond U+10FFFF, a sequence cut short).
size_t Utf8At(std::string_view s, size_t i, std::uint32_t* cp) {
  const auto b = [&](size_t k) { return static_cast<unsigned char>(s[i + k]); };
  const unsigned char c = b(0);
  size_t n = 0;
  std::uint32_t v = 0, min = 0;
  if (c >= 0xc2 && c <= 0xdf) {
    n = 2, v = c & 0x1f, min = 0x80;
  } else if (c >= 0xe0 && c <= 0xef) {
    n = 3, v = c & 0x0f, min = 0x800;
  } else if (c >= 0xf0 && c <= 0xf4) {
    n = 4, v = c & 0x07, min = 0x10000;
  } else {
    return 0;
  }
  if (i + n > s.size()) return 0;
  for (size_t k = 1; k < n; ++k) {
    if ((b(k) & 0xc0) != 0x80) return 0;
    v = (v << 6) | (b(k) & 0x3f);
  }
  if (v < min || v > 0x10ffff || (v >= 0xd800 && v <= 0xdfff)) return 0;
  *cp = v;
  return n;
}

// Code points that move the cursor, end a line or reorder text where a reader sees them.
bool Hidden(std::uint32_t cp) {
  return (cp >= 0x80 && cp <= 0x9f) || cp == 0x200e || cp == 0x200f ||
         (cp >= 0x2028 && cp <= 0x202e) || (cp >= 0x2066 && cp <= 0x2069);
}

void Escape(std::string* out, unsigned char c) {
  char b[8];
  std::snprintf(b, sizeof b, "\\x%02x", c);
  *out += b;
}

}  // namespace

std::string Truncated(std::string_view s, size_t max) {
  if (s.size() <= max) return std::string(s);
  const std::string marker = " ... (" + std::to_string(s.size()) + " bytes cut)";
  size_t keep = max > marker.size() ? max - marker.size() : 0;
  while (keep > 0 && (static_cast<unsigned char>(s[keep]) & 0xc0) == 0x80) --keep;
  return std::string(s.substr(0, keep)) + marker;
}

std::string Printable(std::string_view s) {
  std::string out;
  out.reserve(s.size());
  for (size_t i = 0; i < s.size();) {
    const unsigned char c = static_cast<unsigned char>(s[i]);
    if (c >= 0x20 && c < 0x7f) {
      out.push_back(static_cast<char>(c));
      ++i;
      continue;
    }
    std::uint32_t cp = 0;
    const size_t n = c >= 0x80 ? Utf8At(s, i, &cp) : 0;
    if (n > 0 && !Hidden(cp)) {
      out.append(s.substr(i, n));
    } else {
      for (size_t k = 0; k < (n > 0 ? n : 1); ++k)
        Escape(&out, static_cast<unsigned char>(s[i + k]));
    }
    i += n > 0 ? n : 1;
  }
  return out;
}

}  // namespace vida::proto
