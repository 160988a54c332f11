// twist-gen's engine: flies the rig along a reference trajectory in a scene, renders, converts
// the frames to events, ray-casts the radar and writes a complete sequence (DESIGN section 4).
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <iosfwd>
#include <string>
#include <vector>

#include "twist/sim/event_converter.h"
#include "twist/sim/flow.h"
#include "twist/sim/radar_sim.h"
#include "twist/sim/renderer.h"
#include "twist/sim/world.h"

namespace twist::io {
template <class S>
class Fields;
}

namespace twist::gen {

// One radar of the rig, when the rig has several (GenOptions::radars). The Doppler scale and
// bias are the simulator's truth: sequence.yaml does not state them (an estimator finds them).
struct GenRadar {
  std::string name;            // its name in sequence.yaml (unique)
  Pose T_B_S;                  // mount: radar frame in B, {q_xyzw, t} as in sequence.yaml
  double doppler_scale = 0.0;  // added to radar_sim.doppler_scale for this radar
  double doppler_bias = 0.0;   // m/s, added to radar_sim.doppler_bias for this radar

  static const io::Fields<GenRadar>& fields();  // YAML keys, units, comments, checks
};

struct GenOptions {
  std::string scene = "room";         // MJCF scene name in scene_dir
  std::string scene_dir;              // empty: the scenes of this source tree
  std::string profile = "flip";       // trajectory profile (see trajectories.h)
  TimeNs duration_ns = 2'000'000'000; // length of the sequence
  std::uint64_t seed = 1;             // one seed drives trajectory, events, radar and IMU
  double peak_rate_rad_s = 0.0;       // agile profiles: peak |w_B| (0: profile default)
  double rest_s = 0.0;                // agile profiles: s still at both ends (0: none)
  std::string noise = "none";         // "none" or "realistic": presets of events, radar and IMU
  bool events = true;                 // render and write events.h5
  bool radar = true;                  // ray-cast and write radar.csv
  bool imu = true;                    // write imu.csv
  int preview_frames = 0;             // PNGs of frames, event frames and radar points (0: none)
  sim::AdaptiveSamplingOptions sampling;  // frame times from the predicted flow
  sim::RendererOptions renderer;          // shadows, HDR radiance, an 8-bit camera's exposure
  // Sections of a --config file that replace the `noise` presets (each with its own keys and
  // `preset:`), parsed when the file is read; empty: the preset.
  std::optional<sim::EventConverterOptions> event_converter;
  std::optional<sim::RadarSimOptions> radar_sim;
  std::optional<sim::ImuOptions> imu_model;
  // The rig's radars, each simulated with radar_sim's options but its own index, seed, mount
  // and Doppler error; empty: one radar "front" at the origin of B (B is the radar frame).
  std::vector<GenRadar> radars;

  static const io::Fields<GenOptions>& fields();  // YAML keys, units, comments, checks
  // The keys of a --config file read over `base`; InputError "file:line: key.path: problem".
  static GenOptions from_yaml_file(const std::filesystem::path& file, GenOptions base);
  // The full configuration (presets resolved) with comments; from_yaml_file reads it back the same.
  void print(std::ostream& os) const;
};

// The options of each part that generate_sequence uses (presets resolved, the seed applied).
sim::EventConverterOptions event_options(const GenOptions& o);
sim::RadarSimOptions radar_options(const GenOptions& o);
// The radars generate_sequence simulates: o.radars, or the one default radar when it is empty.
std::vector<GenRadar> radar_mounts(const GenOptions& o);
// Radar i's options: radar_options(o) with index i, its own seed (o.seed for radar 0, one
// derived from (o.seed, i) for the others) and its Doppler scale and bias added.
sim::RadarSimOptions radar_options(const GenOptions& o, int i);
// Empty when o.radars is usable, else "radars...: problem" (names unique and not empty).
std::string radars_problem(const GenOptions& o);
sim::ImuOptions imu_options(const GenOptions& o);

// What was simulated for one radar, with the Doppler error that sequence.yaml leaves out.
struct GenRadarSummary {
  std::string name;
  std::size_t scans = 0, detections = 0;
  double doppler_scale = 0, doppler_bias = 0;  // as simulated (radar_options(o, i))
};

struct GenSummary {
  std::size_t frames = 0, events = 0, scans = 0, detections = 0, gt_samples = 0, imu_samples = 0;
  std::vector<GenRadarSummary> radars;  // in index order (empty when the radar is off)
  double wall_s = 0, render_s = 0, convert_s = 0, radar_s = 0, physics_s = 0;
  double peak_rate = 0;  // of the ground truth, rad/s
  // Rendered luminance over all frames and pixels: the 0.1 % and 99.9 % quantiles of the lit
  // pixels (within 1/16 octave), whose ratio 20 log10(hi / lo) is the dynamic range reported
  // (the extremes are single anti-aliased pixels), and the extremes themselves.
  double lum_lo = 0, lum_hi = 0, lum_min = 0, lum_max = 0;
  double dynamic_range_db() const;  // 0 before any lit pixel
  sim::ReadoutStats readout;  // the event readout's delays and losses (zero when it is off)
  void print(std::ostream& os) const;
};

// Start pose of a profile in a scene, from <scene_dir>/starts.yaml.
Pose scene_start(const std::string& scene_dir, const std::string& scene, const std::string& profile);
std::string default_scene_dir();
std::vector<std::string> scene_names(const std::string& scene_dir);

// Writes the sequence into out_dir (created; files appear only when complete). progress(f) gets
// the fraction done. Throws twist::InputError / std::invalid_argument with a clear message.
GenSummary generate_sequence(const GenOptions& options, const std::filesystem::path& out_dir,
                             const std::function<void(double)>& progress = {});

// --- batch generation ------------------------------------------------------------------------
// A manifest lists sequences to generate; an entry is a name and any key of a --config file
// (GenOptions::fields()), over the command line's options:
//   out: DIR                         (relative to the manifest's folder unless absolute)
//   sequences:
//     - {name: dji1, scene: urban, profile: dji, duration_ns: 10s, seed: 1, noise: realistic}
//     - {name: flip20, scene: room, profile: flip, duration_ns: 2s, seed: 4, peak_rate: 20}
struct ManifestEntry {
  std::string name;
  GenOptions options;
};
struct Manifest {
  std::filesystem::path out;
  std::vector<ManifestEntry> entries;
};
Manifest read_manifest(const std::filesystem::path& file, const GenOptions& base = {});
// Entries of shard `index` of `count` (0 <= index < count): entry k goes to shard k mod count,
// so shards never overlap and together hold every entry.
std::vector<ManifestEntry> shard_entries(const Manifest& m, int index, int count);

}  // namespace twist::gen
