// A fresh database file name in the test's temporary directory (with its WAL files removed).
#pragma once

#include <gtest/gtest.h>

#include <cstdio>
#include <string>

namespace myolive::testing {

inline std::string TempDb(const std::string& name) {
  const std::string f = ::testing::TempDir() + "/" + name;
  for (const char* ext : {"", "-wal", "-shm"}) std::remove((f + ext).c_str());
  return f;
}

}  // namespace myolive::testing
