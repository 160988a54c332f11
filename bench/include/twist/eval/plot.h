// Plots through twist-plot (python/twist/plots.py, matplotlib): the bench tools run the script
// and carry on without plots, with a warning, where it or matplotlib is missing.
//
// The script: $TWIST_PLOT when set, else the build tree's bin/twist-plot that CMake configured
// (python/plots.cmake; empty when no python3 with matplotlib and numpy was found).
#pragma once

#include <filesystem>
#include <ostream>
#include <string>
#include <vector>

namespace twist::eval {

// The twist-plot to run, "" when there is none.
std::string plot_script();

// Runs twist-plot with `args` (no shell: each argument as it is), its output to this process's
// stdout and stderr. True when it exited 0; otherwise a warning "<tool>: warning: ..." on `warn`
// saying why no plots were written.
bool run_plot(const std::vector<std::string>& args, const std::string& tool, std::ostream& warn);

// linear, angular, error and nees (.svg and .png) of an estimate folder against a sequence's
// ground truth, into `dir`.
bool write_evaluation_plots(const std::filesystem::path& dir, const std::filesystem::path& sequence,
                            const std::filesystem::path& estimate, const std::string& tool, std::ostream& warn);

// stress.svg and stress.png from twist-bench's stress.csv, into `dir`.
bool write_stress_plot(const std::filesystem::path& dir, const std::filesystem::path& stress_csv, const std::string& tool,
                       std::ostream& warn);

}  // namespace twist::eval
