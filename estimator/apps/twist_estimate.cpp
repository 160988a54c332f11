// twist-estimate: runs the front-ends and the smoother on a sequence folder and writes the
// estimate files of DESIGN section 4.
#include <CLI/CLI.hpp>

#include <iostream>

#include "twist/est/pipeline.h"

int main(int argc, char** argv) {
  CLI::App app{"twist-estimate: radar + event-camera twist estimation"};
  std::string seq, out, config;
  bool quiet = false, no_smoother = false, print_config = false;
  app.add_option("--seq", seq, "sequence folder");
  app.add_option("--out", out, "estimate folder to write");
  app.add_option("--config", config, "YAML options (sections pipeline, radar, events, smoother)");
  app.add_flag("--print-config", print_config,
               "print the full configuration (defaults with --config read over them), with comments, and exit");
  app.add_flag("--front-only", no_smoother, "run the front-ends only (no twist.csv)");
  app.add_flag("-q,--quiet", quiet, "print only errors");
  std::string events_format, events_camera;
  app.add_option("--events-format", events_format,
                 "layout of events.h5: auto (found from its datasets), twist, dsec or m3ed (over pipeline.events_format)")
      ->check(CLI::IsMember({"auto", "twist", "dsec", "m3ed"}));
  app.add_option("--events-camera", events_camera, "M3ED: the camera group read, left or right (over pipeline.events_camera)")
      ->check(CLI::IsMember({"left", "right"}));
  CLI11_PARSE(app, argc, argv);
  try {
    twist::est::EstimatorOptions opt;
    if (!config.empty()) opt = twist::est::EstimatorOptions::from_yaml_file(config);
    if (no_smoother) opt.run_smoother = false;
    using twist::io::EventsFormat;
    if (!events_format.empty())
      opt.events_format = events_format == "twist" ? EventsFormat::kTwist
                          : events_format == "dsec" ? EventsFormat::kDsec
                          : events_format == "m3ed" ? EventsFormat::kM3ed
                                                    : EventsFormat::kAuto;
    if (!events_camera.empty())
      opt.events_camera = events_camera == "right" ? twist::io::EventCamera::kRight : twist::io::EventCamera::kLeft;
    if (print_config) {
      opt.print(std::cout);
      return 0;
    }
    if (seq.empty() || out.empty()) {
      std::cerr << "twist-estimate: --seq and --out are required (or --print-config)\n";
      return 2;
    }
    if (!quiet) {
      std::cout << "twist-estimate: " << seq << " -> " << out << "\n--- configuration ---\n";
      opt.print(std::cout);
      std::cout << "---\n";
    }
    const auto summary = twist::est::run_estimator(seq, out, opt, quiet ? nullptr : &std::cout);
    if (!quiet) summary.print(std::cout);
    for (const auto& w : summary.warnings) std::cerr << "twist-estimate: warning: " << w << "\n";
  } catch (const std::exception& e) {
    std::cerr << "twist-estimate: error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
