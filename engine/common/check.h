// VIDA_CHECK: the one macro for programmer errors (broken preconditions).
// Expected failures (bad input, a run that cannot meet its tolerance) are values, never checks.
#pragma once

#include <cstdio>
#include <cstdlib>

#define VIDA_CHECK(cond, msg)                                                                 \
  do {                                                                                        \
    if (!(cond)) {                                                                            \
      std::fprintf(stderr, "%s:%d: check failed: %s (%s)\n", __FILE__, __LINE__, #cond, msg); \
      std::abort();                                                                           \
    }                                                                                         \
  } while (0)
