// Numbers in messages: printf's %.*g, `digits` significant digits ("0.064", "1e+03").
#pragma once

#include <cstdio>
#include <string>

namespace vida {

inline std::string Num(double v, int digits = 6) {
  char b[40];
  std::snprintf(b, sizeof b, "%.*g", digits, v);
  return b;
}

}  // namespace vida
