// ../shared (real records, hazard tables) is not part of the repository. A test that needs it
// skips on a developer's machine without it, but fails in CI (the CI variable set, as GitHub
// Actions, GitLab CI and most runners do; CI=false or CI=0 count as unset): there a skip would
// silently drop the only checks against real data, and nobody reads skip counts.
#pragma once

#include <cstdlib>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>

namespace vida::testing {

inline bool InCi() {
  const char* ci = std::getenv("CI");
  return ci != nullptr && *ci != '\0' && std::string(ci) != "false" && std::string(ci) != "0";
}

}  // namespace vida::testing

// Skips (locally) or fails (in CI) the current test when `file` does not exist.
#define VIDA_REQUIRE_SHARED(file)                                                              \
  do {                                                                                         \
    const std::filesystem::path vida_shared_path_(file);                                       \
    if (!std::filesystem::exists(vida_shared_path_)) {                                         \
      if (::vida::testing::InCi())                                                             \
        FAIL() << vida_shared_path_.string() << " is absent and CI is set: ../shared must be " \
               << "present in CI (a skipped check is a missing check)";                       \
      GTEST_SKIP() << vida_shared_path_.string() << " is absent (../shared): not checked";    \
    }                                                                                          \
  } while (0)
