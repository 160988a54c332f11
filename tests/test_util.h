// Small helpers shared by the tests (not a unit under test).
#pragma once

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cctype>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "twist/error.h"

namespace twist::test {

// The folder with the real data slices, or an empty path when it is absent.
inline std::filesystem::path shared_data(const std::string& sub) {
  const char* env = std::getenv("TWIST_SHARED_DATA_DIR");
  std::filesystem::path root = env ? env : TWIST_SHARED_DATA_DIR;
  std::filesystem::path p = root / sub;
  return std::filesystem::exists(p) ? p : std::filesystem::path();
}

// A fresh, empty temporary folder for one test. Named after the running test and the process:
// ctest -j runs the cases of one file side by side, and a folder shared by two of them was
// removed under the other's feet.
inline std::filesystem::path temp_dir(const std::string& name) {
  std::string tag = "twist_test_" + name;
  if (const auto* info = ::testing::UnitTest::GetInstance()->current_test_info())
    tag += std::string("_") + info->test_suite_name() + "_" + info->name();
  tag += "_" + std::to_string(::getpid());
  for (char& c : tag)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-')) c = '_';
  auto p = std::filesystem::temp_directory_path() / tag;
  std::filesystem::remove_all(p);
  std::filesystem::create_directories(p);
  return p;
}

// The ":line: key.path: problem" part of the error that read(file) throws for a config holding
// `yaml`, or "no error".
template <class Read>
std::string config_error(const std::string& yaml, Read read) {
  const auto file = temp_dir("config_error") / "config.yaml";
  std::ofstream(file) << yaml;
  try {
    read(file);
  } catch (const twist::InputError& e) {
    const std::string w = e.what();
    return w.substr(w.find(".yaml:") + 5);
  }
  return "no error";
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
