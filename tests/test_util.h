// Small helpers shared by the tests (not a unit under test).
#pragma once

#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace twist::test {

// The folder with the real data slices, or an empty path when it is absent.
inline std::filesystem::path shared_data(const std::string& sub) {
  const char* env = std::getenv("TWIST_SHARED_DATA_DIR");
  std::filesystem::path root = env ? env : TWIST_SHARED_DATA_DIR;
  std::filesystem::path p = root / sub;
  return std::filesystem::exists(p) ? p : std::filesystem::path();
}

// A fresh, empty temporary folder for one test.
inline std::filesystem::path temp_dir(const std::string& name) {
  auto p = std::filesystem::temp_directory_path() / ("twist_test_" + name);
  std::filesystem::remove_all(p);
  std::filesystem::create_directories(p);
  return p;
}

// The whole text of a file (empty when it cannot be read).
inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream f(p);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

// Runs one of the project's tools (`args` starts with its name) with stdout and stderr to `log`;
// returns its exit status (-1 when it did not exit normally).
inline int run_tool(const std::string& args, const std::filesystem::path& log) {
  const std::string cmd = std::string(TWIST_BIN_DIR) + "/" + args + " > " + log.string() + " 2>&1";
  const int rc = std::system(cmd.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

}  // namespace twist::test
