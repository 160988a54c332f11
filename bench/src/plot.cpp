#include "twist/eval/plot.h"

#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <iostream>

extern char** environ;

#ifndef TWIST_PLOT_SCRIPT
#define TWIST_PLOT_SCRIPT ""
#endif

namespace twist::eval {

std::string plot_script() {
  if (const char* env = std::getenv("TWIST_PLOT"); env && *env) return env;
  return TWIST_PLOT_SCRIPT;
}

bool run_plot(const std::vector<std::string>& args, const std::string& tool, std::ostream& warn) {
  const std::string script = plot_script();
  const std::string no = tool + ": warning: no plots written: ";
  if (script.empty()) {
    warn << no << "twist-plot was not configured (no python3 with matplotlib and numpy when CMake ran: install "
         << "python3-matplotlib python3-numpy and configure again, or set TWIST_PLOT)\n";
    return false;
  }
  if (::access(script.c_str(), X_OK) != 0) {
    warn << no << script << ": " << std::strerror(errno) << " (build the target twist-plot, or set TWIST_PLOT)\n";
    return false;
  }
  std::vector<std::string> all{script};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  std::cout.flush();  // the script's lines after ours
  pid_t pid = 0;
  const int err = posix_spawn(&pid, script.c_str(), nullptr, nullptr, argv.data(), environ);
  if (err != 0) {
    warn << no << script << ": cannot run it: " << std::strerror(err) << "\n";
    return false;
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (WIFEXITED(status) && WEXITSTATUS(status) == 0) return true;
  warn << no << script << " "
       << (WIFEXITED(status) ? "exited with status " + std::to_string(WEXITSTATUS(status)) +
                                   (WEXITSTATUS(status) == 3 ? " (its python3 lacks matplotlib or numpy)" : "")
                             : std::string("was killed by a signal"))
       << "\n";
  return false;
}

bool write_evaluation_plots(const std::filesystem::path& dir, const std::filesystem::path& sequence,
                            const std::filesystem::path& estimate, const std::string& tool, std::ostream& warn) {
  return run_plot({"eval", "--seq", sequence.string(), "--est", estimate.string(), "--out", dir.string()}, tool, warn);
}

bool write_stress_plot(const std::filesystem::path& dir, const std::filesystem::path& stress_csv, const std::string& tool,
                       std::ostream& warn) {
  return run_plot({"stress", "--csv", stress_csv.string(), "--out", dir.string()}, tool, warn);
}

}  // namespace twist::eval
