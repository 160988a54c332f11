// twist-eval: scores an estimate folder against a sequence's ground truth (DESIGN 2.4).
#include <CLI/CLI.hpp>

#include <fstream>
#include <iostream>

#include "twist/error.h"
#include "twist/io/text.h"
#include "twist/eval/metrics.h"
#include "twist/eval/plot.h"
#include "twist/io/sequence.h"

int main(int argc, char** argv) {
  CLI::App app{"twist-eval: linear / angular AVE, RMSE, coverage, NEES and trajectory error of an estimate"};
  std::string seq, est, json, plots;
  twist::eval::EvalOptions opt;
  app.add_option("--seq", seq, "sequence folder (holds groundtruth.csv)")->required();
  app.add_option("--est", est, "estimate folder (front_linear.csv, front_angular.csv, twist.csv, trajectory_tum.txt)")->required();
  app.add_option("--json", json, "also write the metrics as JSON to this file");
  app.add_option("--plots", plots,
                 "write plots (SVG and PNG, matplotlib through twist-plot) into this folder: velocity vs ground truth, "
                 "error over time, NEES");
  app.add_option("--window", opt.trajectory_window_s, "trajectory alignment window [s]")->capture_default_str();
  app.add_option("--still-rate", opt.still_rate, "|w_gt| below this (rad/s) is a still phase, reported apart")
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  try {
    const auto paths = twist::io::find_sequence(seq);
    if (paths.groundtruth.empty()) {
      throw twist::InputError((paths.dir / "groundtruth.csv").string(), "", "file does not exist: nothing to evaluate against");
    }
    const auto gt = twist::io::read_groundtruth_csv(paths.groundtruth);
    if (gt.empty()) throw twist::InputError(paths.groundtruth.string(), 2, "no ground-truth samples");
    const auto e = twist::io::read_estimate(est);
    const auto report = twist::eval::evaluate(gt, e, opt);
    std::cout << "twist-eval: " << seq << " vs " << est << " (" << gt.size() << " ground-truth samples)\n";
    twist::eval::print_report(std::cout, report);
    if (!json.empty()) {
      twist::io::write_file_atomic(json, twist::eval::to_json(report));
    }
    // Without twist-plot (or matplotlib) a warning: the metrics above stand.
    if (!plots.empty()) twist::eval::write_evaluation_plots(plots, seq, est, "twist-eval", std::cerr);
  } catch (const std::exception& ex) {
    std::cerr << "twist-eval: error: " << ex.what() << "\n";
    return 1;
  }
  return 0;
}
