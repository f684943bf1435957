// Running the built `myolive` CLI from a test (MYOLIVE_BIN, set by tests/CMakeLists.txt).
#pragma once

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <sys/wait.h>

namespace myolive::testing {

inline std::string ReadAll(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Runs the CLI; returns its exit status, its output in *out.
inline int RunCli(const std::string& args, std::string* out = nullptr) {
  // One log per call: ctest runs the tests of a file in parallel processes.
  static int calls = 0;
  namespace fs = std::filesystem;
  const std::string log = (fs::temp_directory_path() / ("myolive_cli_" + std::to_string(getpid()) + "_" +
                                                        std::to_string(calls++) + ".log")).string();
  const int rc = std::system((std::string(MYOLIVE_BIN) + " " + args + " > " + log + " 2>&1").c_str());
  if (out) *out = ReadAll(log);
  fs::remove(log);
  return WEXITSTATUS(rc);
}

}  // namespace myolive::testing
