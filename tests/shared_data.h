// Real recordings in ../shared/data (MYOLIVE_SHARED_DATA overrides). A test that needs them
// skips with a message where they are absent, and fails where CI=true.
#pragma once

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <string>

namespace myolive::testing {

inline std::string SharedDataPath(const std::string& relative) {
  const char* env = std::getenv("MYOLIVE_SHARED_DATA");
  const std::filesystem::path root = env && *env ? env : MYOLIVE_DEFAULT_SHARED_DATA;
  return (root / relative).string();
}

}  // namespace myolive::testing

// Declares `path` for a shared-data file, or skips (fails under CI=true) when it is absent.
#define MYOLIVE_REQUIRE_SHARED_DATA(path, relative)                                        \
  const std::string path = ::myolive::testing::SharedDataPath(relative);                  \
  if (!std::filesystem::exists(path)) {                                                     \
    const char* ci = std::getenv("CI");                                                     \
    if (ci && std::string(ci) == "true") FAIL() << "shared data missing under CI: " << path; \
    GTEST_SKIP() << "shared data not found: " << path << " (set MYOLIVE_SHARED_DATA)";      \
  }
