// twist-convert: a recording in another layout -> a twist sequence folder (DESIGN section 4).
// Input layouts: nuScenes radar exports (twist/io/nuscenes.h); ROS 1 bags both ways (X.bag ->
// sequence, sequence -> X.bag; twist/io/rosbag.h), picked by the .bag extension.
#include <CLI/CLI.hpp>

#include <filesystem>
#include <fstream>
#include <iostream>

#include "twist/error.h"
#include "twist/io/nuscenes.h"
#ifdef TWIST_HAVE_ROSBAG
#include "twist/io/rosbag.h"
#endif
#include "twist/io/sequence.h"

namespace fs = std::filesystem;

namespace {

std::vector<int> parse_states(const std::string& text, const std::string& what) {
  std::vector<int> out;
  if (text == "all") return out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    std::size_t used = 0;
    int v = 0;
    try {
      v = std::stoi(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != item.size()) throw twist::InputError("--" + what, "", "'" + item + "' is not an integer");
    out.push_back(v);
  }
  if (out.empty()) throw twist::InputError("--" + what, "", "empty list (write 'all' to keep every detection)");
  return out;
}

std::string join(const std::vector<int>& v) {
  if (v.empty()) return "all";
  std::string s;
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? "," : "") + std::to_string(v[i]);
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"twist-convert: a recording in another layout -> a twist sequence folder; ROS 1 bags both ways"};
  std::string from, to, format = "auto", ambig, valid, topics_file;
  bool radar_float32 = false;
  double doppler_noise = 0.0;
  twist::io::NuscenesOptions nopt;
  app.add_option("--from", from, "input folder, or X.bag")->required();
  app.add_option("--to", to, "sequence folder to write, or X.bag (must not exist)")->required();
  app.add_option("--topics", topics_file, "bags: YAML map of topic names, Doppler field and frames (README)")
      ->check(CLI::ExistingFile);
  app.add_flag("--radar-float32", radar_float32,
               "sequence -> bag: PointCloud2 fields as FLOAT32 (as RViz wants; the round trip is then not exact)");
  app.add_option("--format", format, "input layout: auto or nuscenes")->check(CLI::IsMember({"auto", "nuscenes"}));
  app.add_option("--ambig-states", ambig,
                 "nuscenes: ARS408 ambig_state values to keep, comma-separated, or 'all' (default " +
                     join(nopt.ambig_states) + ")");
  app.add_option("--valid-states", valid,
                 "nuscenes: ARS408 valid_state values to keep, or 'all' (default " + join(nopt.valid_states) + ")");
  app.add_option("--radars", nopt.radars, "nuscenes: radar folders to read (default: all; 'front' first)");
  app.add_option("--doppler-noise", doppler_noise,
                 "state this 1-sigma Doppler noise (m/s) for every radar (default: unstated, estimated from the data)")
      ->check(CLI::PositiveNumber);
  CLI11_PARSE(app, argc, argv);
  try {
    // A bag by its extension or, on input, by its first line (rosbag's "#ROSBAG V2.0").
    auto looks_like_bag = [](const std::string& p) {
      if (fs::path(p).extension() == ".bag") return true;
      std::ifstream in(p, std::ios::binary);
      char magic[12] = {};
      return fs::is_regular_file(p) && in.read(magic, sizeof(magic)) && std::string(magic, sizeof(magic)) == "#ROSBAG V2.0";
    };
    const bool bag_in = looks_like_bag(from), bag_out = fs::path(to).extension() == ".bag";
    if (bag_in || bag_out) {
#ifdef TWIST_HAVE_ROSBAG
      if (bag_in && bag_out) throw twist::InputError(to, "", "both sides are bags: one must be a sequence folder");
      if (fs::exists(to)) throw twist::InputError(to, "", "already exists (twist-convert writes a new one)");
      const twist::io::BagTopics topics = topics_file.empty() ? twist::io::BagTopics{} : twist::io::read_bag_topics(topics_file);
      twist::io::BagSummary s;
      if (bag_out) {
        twist::io::BagWriteOptions wopt;
        wopt.radar_float32 = radar_float32;
        s = twist::io::write_sequence_to_bag(from, to, topics, wopt);
      } else {
        // Written into TO.partial and renamed at the end: a folder named TO is always whole.
        const fs::path tmp = fs::path(to).string() + ".partial";
        fs::remove_all(tmp);
        fs::create_directories(tmp);
        try {
          s = twist::io::read_bag_to_sequence(from, tmp, topics);
        } catch (...) {
          fs::remove_all(tmp);
          throw;
        }
        fs::rename(tmp, to);
      }
      std::cout << "twist-convert: " << from << " -> " << to << ": " << s.events << " events in " << s.event_messages
                << " messages, " << s.radars << " radars, " << s.scans << " scans, " << s.detections << " detections, "
                << s.imu << " IMU and " << s.groundtruth << " ground-truth samples"
                << (bag_in ? (s.sequence_yaml ? "; sequence.yaml from the bag"
                                              : "; calibration from camera_info and tf_static, times from " +
                                                    std::to_string(s.time_origin_ns) + " ns (the earliest stamp)")
                           : "")
                << "\n";
      for (const auto& n : s.notes) std::cout << "  " << n << "\n";
      return 0;
#else
      throw twist::InputError(bag_in ? from : to, "", "this twist-convert was built without ROS bag support (install librosbag-storage-dev and rebuild)");
#endif
    }
    if (!topics_file.empty() || radar_float32)
      throw twist::InputError(topics_file.empty() ? "--radar-float32" : "--topics", "", "only for ROS bags (X.bag)");
    if (!ambig.empty()) nopt.ambig_states = parse_states(ambig, "ambig-states");
    if (!valid.empty()) nopt.valid_states = parse_states(valid, "valid-states");
    if (format == "auto" && !twist::io::is_nuscenes_layout(from))
      throw twist::InputError(from, "", "not a layout twist-convert knows (nuscenes: radar/<name>/ and radar/<name>_calib_extrinsic.csv)");
    if (fs::exists(to)) throw twist::InputError(to, "", "already exists (twist-convert writes a new folder)");
    twist::io::NuscenesRecording rec = twist::io::read_nuscenes(from, nopt);
    if (doppler_noise > 0)
      for (auto& r : rec.info.radars) r.noise.doppler = doppler_noise;
    // Written into TO.partial and renamed at the end: a folder named TO is always whole.
    const fs::path tmp = fs::path(to).string() + ".partial";
    fs::remove_all(tmp);
    fs::create_directories(tmp);
    twist::io::write_sequence_info(tmp / "sequence.yaml", rec.info);
    twist::io::write_radar_csv(tmp / "radar.csv", rec.scans);
    if (!rec.gt.empty()) twist::io::write_groundtruth_csv(tmp / "groundtruth.csv", rec.gt);
    if (!rec.imu.empty()) twist::io::write_imu_csv(tmp / "imu.csv", rec.imu);
    fs::rename(tmp, to);
    std::cout << "twist-convert: " << from << " -> " << to << ": " << rec.info.radars.size() << " radars, "
              << rec.scans.size() << " scans, " << rec.detections_kept << " of " << rec.detections_read
              << " detections kept (ambig_state " << join(nopt.ambig_states) << ", valid_state "
              << join(nopt.valid_states) << "), " << rec.gt.size() << " ground-truth and " << rec.imu.size()
              << " IMU samples\n";
  } catch (const std::exception& e) {
    std::cerr << "twist-convert: error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
