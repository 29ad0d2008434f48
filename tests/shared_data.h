// ../shared (real records, hazard tables) is not part of the repository. A test that needs it
// skips on a developer's machine without it, but fails in CI (the CI variable set, as GitHub
// Actions, GitLab CI and most runners do; CI=false or CI=0 count as unset): there a skip would
// silently drop the only checks against real data, and nobody reads skip counts.
#pragma once

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <string>

namespace vida::testing {

inline bool InCi() {
  const char* ci = std::getenv("CI");
  return ci != nullptr && *ci != '\0' && std::string(ci) != "false" && std::string(ci) != "0";
}

}  // namespace vida::testing

// Skips (locally) or fails (in CI) the current test unless `condition` holds; `missing` says
// what is not there ("X is absent"). In CI a skip would hide a missing input as a pass.
#define VIDA_REQUIRE(condition, missing)                                           \
  do {                                                                             \
    if (!(condition)) {                                                            \
      if (::vida::testing::InCi())                                                 \
        FAIL() << missing << " and CI is set: a skipped check is a missing check"; \
      GTEST_SKIP() << missing << ": not checked";                                  \
    }                                                                              \
  } while (0)

// The same for a file of ../shared, which CI must have.
#define VIDA_REQUIRE_SHARED(file)                                    \
  VIDA_REQUIRE(std::filesystem::exists(std::filesystem::path(file)), \
               std::filesystem::path(file).string() << " is absent")
