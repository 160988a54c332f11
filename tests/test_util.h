// Small helpers shared by the tests (not a unit under test).
#pragma once

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cctype>
#include <cerrno>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <system_error>
#include <vector>

#include "twist/error.h"

namespace twist::test {

// The folder with the real data slices, or an empty path when it is absent.
inline std::filesystem::path shared_data(const std::string& sub) {
  const char* env = std::getenv("TWIST_SHARED_DATA_DIR");
  std::filesystem::path root = env ? env : TWIST_SHARED_DATA_DIR;
  std::filesystem::path p = root / sub;
  return std::filesystem::exists(p) ? p : std::filesystem::path();
}

// The folders temp_dir() made inside each running test, removed when that test passes (a
// failed test's folder stays for a look). A sequence of the end-to-end tests is 0.6 to 0.9 GB:
// kept after every run they filled the disk.
inline std::vector<std::filesystem::path>& temp_dirs_of_this_test() {
  static std::vector<std::filesystem::path> dirs;
  return dirs;
}
class TempDirCleaner : public ::testing::EmptyTestEventListener {
  void OnTestStart(const ::testing::TestInfo&) override { temp_dirs_of_this_test().clear(); }
  void OnTestEnd(const ::testing::TestInfo& info) override {
    if (info.result() && info.result()->Passed()) {
      std::error_code ec;
      for (const auto& d : temp_dirs_of_this_test()) std::filesystem::remove_all(d, ec);
    }
    temp_dirs_of_this_test().clear();
  }
};
inline const bool kTempDirCleanerInstalled = [] {
  ::testing::UnitTest::GetInstance()->listeners().Append(new TempDirCleaner);  // gtest owns it
  return true;
}();

// A fresh, empty temporary folder for one test. Named after the running test and the process:
// ctest -j runs the cases of one file side by side, and a folder shared by two of them was
// removed under the other's feet. The folders of earlier runs of the same test whose process
// has ended (a failure's, or one killed) are removed first, so at most one stays behind.
inline std::filesystem::path temp_dir(const std::string& name) {
  std::string tag = "twist_test_" + name;
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  if (info) tag += std::string("_") + info->test_suite_name() + "_" + info->name();
  for (char& c : tag)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-')) c = '_';
  const auto root = std::filesystem::temp_directory_path();
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(root, ec)) {
    const std::string n = entry.path().filename().string();
    if (n.size() <= tag.size() + 1 || n.compare(0, tag.size() + 1, tag + "_") != 0) continue;
    const std::string pid = n.substr(tag.size() + 1);
    if (pid.empty() || pid.find_first_not_of("0123456789") != std::string::npos) continue;
    const long p = std::strtol(pid.c_str(), nullptr, 10);
    if (p != ::getpid() && ::kill(static_cast<pid_t>(p), 0) != 0 && errno == ESRCH) std::filesystem::remove_all(entry.path(), ec);
  }
  auto p = root / (tag + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(p);
  std::filesystem::create_directories(p);
  if (info) temp_dirs_of_this_test().push_back(p);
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
