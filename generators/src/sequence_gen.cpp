#include "twist/gen/sequence_gen.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iomanip>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <set>
#include <sstream>

#include "twist/error.h"
#include "twist/frames.h"
#include "twist/gen/trajectories.h"
#include "twist/io/events.h"
#include "twist/io/options.h"
#include "twist/io/sequence.h"
#include "twist/random.h"
#include "twist/sim/imu.h"
#include "twist/sim/renderer.h"
#include "twist/wall_clock.h"

namespace twist::gen {
namespace fs = std::filesystem;

namespace {

using Clock = WallClock;

// Preview images: the rendered frame, the events of the next 10 ms over it, radar points.
class Preview {
 public:
  Preview(const fs::path& dir, int count, TimeNs duration, const CameraCalibration& K)
      : dir_(dir), K_(K) {
    for (int i = 0; i < count; ++i) times_.push_back(duration * (2 * i + 1) / (2 * count));
    if (count > 0) fs::create_directories(dir_);
  }
  void frame(const sim::Frame& f) {
    if (next_ >= times_.size() || f.t < times_[next_] || active_) return;
    cv::Mat img(f.height, f.width, CV_8UC1);
    for (int i = 0; i < f.width * f.height; ++i) {
      img.data[i] = static_cast<std::uint8_t>(std::lround(255.0 * std::pow(std::clamp<double>(f.luminance[i], 0, 1), 1 / 2.2)));
    }
    cv::imwrite((dir_ / name("frame")).string(), img);
    cv::cvtColor(img, base_, cv::COLOR_GRAY2BGR);
    base_ *= 0.5;
    active_ = true;
    t0_ = f.t;
  }
  void events(const std::vector<Event>& ev) {
    if (!active_) return;
    for (const auto& e : ev) {
      if (e.t > t0_ + 10'000'000) {
        finish();
        return;
      }
      base_.at<cv::Vec3b>(e.y, e.x) = e.p > 0 ? cv::Vec3b(60, 60, 255) : cv::Vec3b(255, 120, 40);
    }
  }
  void radar(const RadarScan& s, const Pose& T_B_S) {
    if (!active_) return;
    const Pose T_C_S = K_.T_B_S.inverse() * T_B_S;
    for (const auto& p : s.points) {
      const Vec3 c = T_C_S * p;
      if (c.z() <= 0.05) continue;
      const cv::Point px(static_cast<int>(std::lround(K_.fx * c.x() / c.z() + K_.cx)),
                         static_cast<int>(std::lround(K_.fy * c.y() / c.z() + K_.cy)));
      cv::circle(base_, px, 2, cv::Scalar(40, 220, 40), -1);
    }
  }
  void finish() {
    if (!active_) return;
    cv::imwrite((dir_ / name("events")).string(), base_);
    active_ = false;
    ++next_;
  }

 private:
  std::string name(const char* what) const {
    std::ostringstream s;
    s << what << "_" << std::setw(2) << std::setfill('0') << next_ << ".png";
    return s.str();
  }
  fs::path dir_;
  CameraCalibration K_;
  std::vector<TimeNs> times_;
  std::size_t next_ = 0;
  bool active_ = false;
  TimeNs t0_ = 0;
  cv::Mat base_;
};

}  // namespace

std::string default_scene_dir() { return TWIST_SCENE_DIR; }

std::vector<std::string> scene_names(const std::string& scene_dir) {
  std::vector<std::string> out;
  const fs::path dir = scene_dir.empty() ? default_scene_dir() : scene_dir;
  if (!fs::is_directory(dir)) return out;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.path().extension() == ".xml") out.push_back(e.path().stem().string());
  }
  std::sort(out.begin(), out.end());
  return out;
}

namespace {
struct Start {
  Vec3 pos = Vec3::Zero();
  double yaw_deg = 0;
};
}  // namespace

Pose scene_start(const std::string& scene_dir, const std::string& scene, const std::string& profile) {
  static const io::Fields<Start> table = io::Fields<Start>()
      .value<Vec3, io::ArrayCodec<Vec3, 3>>("pos", &Start::pos, "m", "position of B in the world", io::Check{})
      .value("yaw_deg", &Start::yaw_deg, "deg", "heading about +z", io::finite());
  const fs::path file = fs::path(scene_dir.empty() ? default_scene_dir() : scene_dir) / "starts.yaml";
  const YAML::Node root = io::load_yaml_file(file);
  if (!root.IsMap()) io::fail(file.string(), root, "<root>", "expected a map of scenes");
  const YAML::Node s = root[scene];
  if (!s) io::fail(file.string(), root, scene, "no start pose for scene '" + scene + "'");
  if (!s.IsMap()) io::fail(file.string(), s, scene, "expected a map of profiles");
  const std::string key = s[profile] ? profile : "default";
  if (!s[key]) io::fail(file.string(), s, scene, "no start for '" + profile + "' and no default");
  const Start st = io::read_options(table, s[key], file.string(), scene + "." + key);
  if (!st.pos.allFinite()) io::fail(file.string(), s[key]["pos"], scene + "." + key + ".pos", "must be finite");
  return {Quat(Eigen::AngleAxisd(st.yaw_deg * M_PI / 180, Vec3::UnitZ())), st.pos};
}

// The sub-options the config gave, else the preset of the noise level.
template <class T>
T given_or_preset(const std::optional<T>& given, const std::string& noise) {
  return given ? *given : noise == "realistic" ? T::realistic() : T::none();
}

sim::EventConverterOptions event_options(const GenOptions& o) {
  sim::EventConverterOptions e = given_or_preset(o.event_converter, o.noise);
  e.seed = o.seed;
  return e;
}

sim::RadarSimOptions radar_options(const GenOptions& o) {
  sim::RadarSimOptions r = given_or_preset(o.radar_sim, o.noise);
  r.seed = o.seed;
  r.threads = 0;  // both cores; the scan does not depend on the thread count
  return r;
}

std::vector<GenRadar> radar_mounts(const GenOptions& o) {
  if (!o.radars.empty()) return o.radars;
  GenRadar r;
  r.name = "front";
  r.T_B_S = sim::WorldOptions::default_radar().T_B_S;
  return {r};
}

sim::RadarSimOptions radar_options(const GenOptions& o, int i) {
  const std::vector<GenRadar> mounts = radar_mounts(o);
  if (i < 0 || i >= static_cast<int>(mounts.size()))
    throw std::out_of_range("radar_options: no radar " + std::to_string(i) + " (" + std::to_string(mounts.size()) + ")");
  sim::RadarSimOptions r = radar_options(o);
  r.index = i;
  // Radar 0 keeps the sequence's seed (one radar gives what it gave before); the others draw
  // their own rays and noise, or two radars with one field of view would share their errors.
  if (i > 0) r.seed = splitmix64(o.seed ^ splitmix64(static_cast<std::uint64_t>(i)));
  r.doppler_scale += mounts[static_cast<std::size_t>(i)].doppler_scale;
  r.doppler_bias += mounts[static_cast<std::size_t>(i)].doppler_bias;
  return r;
}

std::string radars_problem(const GenOptions& o) {
  std::set<std::string> names;
  for (std::size_t i = 0; i < o.radars.size(); ++i) {
    const std::string at = "radars[" + std::to_string(i) + "].name";
    if (o.radars[i].name.empty()) return at + ": a radar needs a name";
    if (!names.insert(o.radars[i].name).second) return at + ": duplicate radar name '" + o.radars[i].name + "'";
  }
  return "";
}

sim::ImuOptions imu_options(const GenOptions& o) {
  sim::ImuOptions i = given_or_preset(o.imu_model, o.noise);
  i.enabled = o.imu;
  i.seed = o.seed;
  return i;
}

namespace {

// The trajectory of o in its scene and the world options that fly it.
Trajectory flight(const GenOptions& o, const std::string& scene_dir, sim::WorldOptions* wo) {
  wo->scene = o.scene;
  wo->scene_dir = scene_dir;
  wo->imu = imu_options(o);
  TrajectoryOptions to;
  to.profile = o.profile;
  to.duration_s = o.duration_ns / 1e9;
  to.seed = o.seed;
  to.peak_rate_rad_s = o.peak_rate_rad_s;
  to.rest_s = o.rest_s;
  to.start = scene_start(scene_dir, o.scene, o.profile);
  Trajectory traj = make_trajectory(to);
  wo->initial_T_W_B = to.start;
  return traj;
}

// The sequence's tables, written into tmp (DIR.partial) as the simulation produces them; then
// sequence.yaml, and tmp renamed to out_dir, so that a folder under the final name is whole.
struct SequenceFiles {
  SequenceFiles(const fs::path& tmp, bool radar, bool imu) : gt(tmp / "groundtruth.csv"), tum(tmp / "groundtruth_tum.txt") {
    if (radar) scans.emplace(tmp / "radar.csv");
    if (imu) imus.emplace(tmp / "imu.csv");
  }
  void write(const RadarScan& s) { scans->write(s); }
  void write(const std::vector<GroundTruthSample>& g, const std::vector<ImuSample>& m, GenSummary& sum) {
    for (const auto& x : g) {
      gt.write(x);
      tum.write({x.t, x.T_W_B});
      sum.peak_rate = std::max(sum.peak_rate, x.w_B.norm());
    }
    if (imus)
      for (const auto& x : m) imus->write(x);
    sum.gt_samples += g.size();
    sum.imu_samples += m.size();
  }
  void finish(const GenOptions& o, const fs::path& tmp, const fs::path& out_dir, const std::optional<CameraCalibration>& camera,
              const std::vector<RadarCalibration>& radars, const sim::ImuOptions& imu_opt, std::size_t imu_samples) {
    SequenceInfo info;
    info.duration_ns = o.duration_ns;
    info.seed = o.seed;
    info.scene = o.scene;
    info.profile = o.profile;
    info.camera = camera;
    info.radars = radars;
    if (scans) scans->close();
    if (imus && imu_samples > 0) {
      info.imu = imu_opt.calibration();
      imus->close();
    }
    gt.close();
    tum.close();
    io::write_sequence_info(tmp / "sequence.yaml", info);
    fs::remove_all(out_dir);
    if (out_dir.has_parent_path()) fs::create_directories(out_dir.parent_path());
    fs::rename(tmp, out_dir);
  }

  std::optional<io::TableWriter<RadarScan>> scans;
  std::optional<io::TableWriter<ImuSample>> imus;
  io::TableWriter<GroundTruthSample> gt;
  io::TableWriter<StampedPose> tum;
};


}  // namespace

const io::Fields<GenRadar>& GenRadar::fields() {
  using R = GenRadar;
  static const io::Fields<R> f = io::Fields<R>()
      .value("name", &R::name, "", "name in sequence.yaml (unique)")
      .rule("name", [](const R& r) { return !r.name.empty(); }, "a radar needs a name")
      .section("T_B_S", &R::T_B_S, io::pose_fields(), "mount: radar frame in B")
      .value("doppler_scale", &R::doppler_scale, "", "added to radar_sim.doppler_scale (not in sequence.yaml)", io::gt(-1))
      .value("doppler_bias", &R::doppler_bias, "m/s", "added to radar_sim.doppler_bias (not in sequence.yaml)", io::finite());
  return f;
}

const io::Fields<GenOptions>& GenOptions::fields() {
  using S = GenOptions;
  static const io::Fields<S> f = io::Fields<S>()
      .value("scene", &S::scene, "", "MJCF scene name in scene_dir")
      .value("scene_dir", &S::scene_dir, "", "scenes folder; empty: those of this source tree")
      .value("profile", &S::profile, "", "trajectory profile")
      .time("duration_ns", &S::duration_ns, "length of the sequence", io::gt(0))
      .renamed("duration", "use duration_ns (nanoseconds, or e.g. 2s)")
      .value("seed", &S::seed, "", "one seed drives trajectory, events, radar and IMU")
      .value("peak_rate", &S::peak_rate_rad_s, "rad/s", "agile profiles: peak |w_B| (0: profile default)", io::ge(0))
      .value("rest", &S::rest_s, "s", "agile profiles: still at both ends (0: none)", io::ge(0))
      .value("noise", &S::noise, "", "presets of events, radar and IMU: none or realistic")
      .rule("noise", [](const S& o) { return o.noise == "none" || o.noise == "realistic"; }, "must be none or realistic")
      .value("events", &S::events, "", "render and write events.h5")
      .value("radar", &S::radar, "", "ray-cast and write radar.csv")
      .value("imu", &S::imu, "", "write imu.csv")
      .value("preview_frames", &S::preview_frames, "", "PNGs of frames, events and radar points (0: none)", io::ge(0))
      .section("sampling", &S::sampling, sim::AdaptiveSamplingOptions::fields(), "frame times from the predicted flow")
      .section("renderer", &S::renderer, sim::RendererOptions::fields(), "shadows, HDR radiance, 8-bit exposure")
      .optional_section("event_converter", &S::event_converter, sim::EventConverterOptions::fields(), &event_options,
                        "frames to events (replaces the noise preset)")
      .optional_section("radar_sim", &S::radar_sim, sim::RadarSimOptions::fields(), &radar_options,
                        "radar ray casting (replaces the noise preset)")
      .optional_section("imu_model", &S::imu_model, sim::ImuOptions::fields(), &imu_options,
                        "IMU noise model (replaces the noise preset)")
      .list<GenRadar>("radars", &S::radars, GenRadar::fields(), [] { return GenRadar{}; },
                      "radars {name, T_B_S, doppler_scale, doppler_bias}; empty: one radar 'front' at B")
      .rule("radars", [](const S& o) { return radars_problem(o).empty(); }, "radar names must be unique");
  return f;
}

GenOptions GenOptions::from_yaml_file(const fs::path& file, GenOptions o) {
  io::read_options_file(fields(), file, o);
  return o;
}

void GenOptions::print(std::ostream& os) const {
  GenOptions o = *this;
  if (o.scene_dir.empty()) o.scene_dir = default_scene_dir();
  fields().print(os, o);
}

void GenSummary::print(std::ostream& os) const {
  os << "summary: " << frames << " frames rendered, " << events << " events, " << scans << " radar scans with "
     << detections << " detections, " << gt_samples << " ground-truth samples, " << imu_samples << " IMU samples\n"
     << "  peak |w_B| " << std::setprecision(4) << peak_rate << " rad/s; wall " << std::setprecision(3) << wall_s
     << " s (render " << render_s << ", events " << convert_s << ", radar " << radar_s << ", physics " << physics_s
     << ")";
  if (render_s > 0) os << "; " << std::setprecision(4) << frames / std::max(render_s, 1e-9) << " frames/s rendered";
  os << "\n";
  for (std::size_t i = 0; i < radars.size(); ++i)
    os << "  radar " << i << " '" << radars[i].name << "': " << radars[i].scans << " scans, " << radars[i].detections
       << " detections; Doppler scale " << io::number_text(radars[i].doppler_scale) << ", bias "
       << io::number_text(radars[i].doppler_bias) << " m/s (simulated, not in sequence.yaml)\n";
  if (lum_hi > 0)
    os << "  luminance " << std::setprecision(3) << lum_lo << " .. " << lum_hi << " (0.1 .. 99.9 %): dynamic range "
       << dynamic_range_db() << " dB; extremes " << lum_min << " .. " << lum_max << "\n";
  if (readout.delayed > 0 || readout.dropped > 0 || readout.pixel_busy > 0 || readout.pending > 0) {
    os << "  event readout: " << readout.delayed << " events delayed (max " << std::setprecision(4)
       << double(readout.max_delay_ns) * 1e-6 << " ms), lost " << readout.dropped << " to a full FIFO and "
       << readout.pixel_busy << " to a pixel still waiting, " << readout.pending << " still queued at the end\n";
  }
}

double GenSummary::dynamic_range_db() const { return lum_hi > 0 && lum_lo > 0 ? 20 * std::log10(lum_hi / lum_lo) : 0; }

GenSummary generate_sequence(const GenOptions& o, const fs::path& out_dir, const std::function<void(double)>& progress) {
  const auto wall0 = Clock::now();
  if (o.noise != "none" && o.noise != "realistic") throw std::invalid_argument("noise must be 'none' or 'realistic', not '" + o.noise + "'");
  if (!(o.duration_ns > 0)) throw std::invalid_argument("duration must be positive");
  if (!o.events && !o.radar) throw std::invalid_argument("nothing to simulate: events and radar both off");
  if (const std::string p = radars_problem(o); !p.empty()) throw std::invalid_argument(p);
  GenSummary sum;
  const std::string scene_dir = o.scene_dir.empty() ? default_scene_dir() : o.scene_dir;
  const TimeNs duration = o.duration_ns;

  // --- the world, flying the trajectory ---
  sim::WorldOptions wo;
  const Trajectory traj = flight(o, scene_dir, &wo);
  const sim::RadarSimOptions ro = radar_options(o);
  const std::vector<GenRadar> mounts = radar_mounts(o);
  // A list replaces the world's one default radar (whose site the world makes otherwise).
  if (!o.radars.empty()) {
    wo.radars.clear();
    for (const GenRadar& r : o.radars) {
      RadarCalibration c;
      c.name = r.name;
      c.dims = ro.dims;
      c.T_B_S = r.T_B_S;
      wo.radars.push_back(c);
    }
  }
  sim::World world(wo, traj.reference);
  const CameraCalibration K = world.camera_calibration();
  const int n_radars = static_cast<int>(mounts.size());

  // --- the sequence folder: written as DIR.partial, renamed when complete ---
  fs::path tmp = out_dir;
  tmp += ".partial";
  fs::remove_all(tmp);
  fs::create_directories(tmp);

  std::optional<sim::Renderer> renderer;
  std::optional<sim::EventConverter> converter;
  std::optional<io::EventWriter> writer;
  if (o.events) {
    renderer.emplace(world, o.renderer);
    converter.emplace(K.width, K.height, event_options(o));
    writer.emplace(tmp / "events.h5");
  }
  // Every radar scans at the same instants (one rate): one world state per instant, and radar
  // 0's scans are those of a single-radar sequence. Ties in radar.csv go by radar index.
  std::vector<sim::RadarSimulator> radars;
  std::vector<RadarCalibration> radar_cals;
  std::vector<TimeNs> scan_times;
  if (o.radar) {
    for (int i = 0; i < n_radars; ++i) {
      const sim::RadarSimOptions ri = radar_options(o, i);
      radars.emplace_back(ri);
      radar_cals.push_back(sim::radar_calibration(ri, mounts[static_cast<std::size_t>(i)].name,
                                                  world.radar_calibrations().at(static_cast<std::size_t>(i)).T_B_S));
      sum.radars.push_back({mounts[static_cast<std::size_t>(i)].name, 0, 0, ri.doppler_scale, ri.doppler_bias});
    }
    scan_times = sim::radar_scan_times(ro, 0, duration + 1);
  }
  Preview preview(tmp / "preview", o.events ? o.preview_frames : 0, duration, K);

  SequenceFiles files(tmp, o.radar, o.imu);
  sim::LuminanceHistogram histogram;
  std::vector<Event> ev;
  sim::Frame frame;
  std::size_t next_scan = 0;
  TimeNs next_frame = 0;

  auto render = [&](TimeNs t) {
    auto t0 = Clock::now();
    renderer->render(world, &frame);
    frame.t = t;
    histogram.add(frame.luminance.data(), frame.luminance.size());
    sum.render_s += seconds_since(t0);
    ++sum.frames;
    t0 = Clock::now();
    ev.clear();
    converter->add_frame(t, frame.luminance.data(), &ev);
    writer->write(ev);
    sum.events += ev.size();
    preview.events(ev);
    preview.frame(frame);
    // Next frame: no pixel should move more than lambda (the flow from depth and twist).
    const GroundTruthSample g = world.ground_truth();
    const SensorTwist c = sensor_twist(g.v_B, g.w_B, K.T_B_S);
    next_frame = t + sim::next_frame_interval(sim::max_flow(frame.depth.data(), K, c.v, c.w), o.sampling);
    sum.convert_s += seconds_since(t0);
  };

  while (true) {
    const TimeNs ts = next_scan < scan_times.size() ? scan_times[next_scan] : INT64_MAX;
    const TimeNs tf = o.events ? next_frame : INT64_MAX;
    const TimeNs t = std::min(ts, tf);
    if (t > duration) break;
    auto t0 = Clock::now();
    world.step_to(t);
    sum.physics_s += seconds_since(t0);
    if (t == tf) render(t);
    if (t == ts) {
      t0 = Clock::now();
      const GroundTruthSample g = world.ground_truth();
      for (int i = 0; i < n_radars; ++i) {
        const Pose& T_B_R = radar_cals[static_cast<std::size_t>(i)].T_B_S;
        const SensorTwist st = sensor_twist(g.v_B, g.w_B, T_B_R);
        RadarScan s = radars[static_cast<std::size_t>(i)].scan(world.model(), world.data(), t, world.radar_pose_W(i), st.v,
                                                               st.w, world.rig_body_id(), world.body_velocity_fn());
        sum.detections += s.size();
        sum.radars[static_cast<std::size_t>(i)].detections += s.size();
        ++sum.radars[static_cast<std::size_t>(i)].scans;
        preview.radar(s, T_B_R);
        files.write(s);
        ++sum.scans;
      }
      ++next_scan;
      sum.radar_s += seconds_since(t0);
    }
    files.write(world.take_ground_truth(), world.take_imu(), sum);
    if (progress) progress(static_cast<double>(t) / static_cast<double>(duration));
  }
  world.step_to(duration);
  files.write(world.take_ground_truth(), world.take_imu(), sum);
  preview.finish();
  if (histogram.count() > 0) {
    sum.lum_min = histogram.min();
    sum.lum_max = histogram.max();
    sum.lum_lo = histogram.quantile(0.001);
    sum.lum_hi = histogram.quantile(0.999);
  }

  // --- files ---
  if (o.events) {
    sum.readout = converter->readout_stats();
    writer->close();
  }
  files.finish(o, tmp, out_dir, o.events ? std::optional<CameraCalibration>(K) : std::nullopt, radar_cals, wo.imu,
               sum.imu_samples);
  sum.wall_s = seconds_since(wall0);
  return sum;
}

namespace {

// One manifest entry: a name beside the generator's own keys (scene, profile, duration_ns, ...).
const io::Fields<ManifestEntry>& entry_fields() {
  using E = ManifestEntry;
  static const io::Fields<E> f = io::Fields<E>()
      .value("name", &E::name, "", "folder under out (no '/')")
      .rule("name", [](const E& e) { return !e.name.empty(); }, "a sequence needs a name")
      .rule("name", [](const E& e) { return e.name.find('/') == std::string::npos; }, "must not contain '/'")
      .include(&E::options, GenOptions::fields());
  return f;
}

struct ManifestFile {
  std::string out = "sequences";
  std::vector<ManifestEntry> sequences;
};

}  // namespace

Manifest read_manifest(const fs::path& file, const GenOptions& base) {
  // Built per call: each entry starts from `base` (the command line's options).
  const io::Fields<ManifestFile> table = io::Fields<ManifestFile>()
      .value("out", &ManifestFile::out, "", "output folder, relative to the manifest's folder unless absolute")
      .list<ManifestEntry>("sequences", &ManifestFile::sequences, entry_fields(),
                           [&base] { return ManifestEntry{"", base}; }, "the sequences");
  const YAML::Node root = io::load_yaml_file(file);
  ManifestFile mf;
  table.read(root, mf, file.string(), "");
  if (!root["sequences"]) io::fail(file.string(), root, "sequences", "a manifest needs a list 'sequences'");
  Manifest m;
  m.out = mf.out;
  if (m.out.is_relative()) m.out = file.parent_path() / m.out;
  std::set<std::string> names;
  for (std::size_t i = 0; i < mf.sequences.size(); ++i) {
    if (!names.insert(mf.sequences[i].name).second)
      io::fail(file.string(), root["sequences"][i]["name"], "sequences[" + std::to_string(i) + "].name",
               "duplicate name '" + mf.sequences[i].name + "'");
  }
  m.entries = std::move(mf.sequences);
  return m;
}

std::vector<ManifestEntry> shard_entries(const Manifest& m, int index, int count) {
  if (count < 1 || index < 0 || index >= count) {
    throw std::invalid_argument("shard must be I/N with 0 <= I < N (got " + std::to_string(index) + "/" + std::to_string(count) + ")");
  }
  std::vector<ManifestEntry> out;
  for (std::size_t k = 0; k < m.entries.size(); ++k) {
    if (static_cast<int>(k % count) == index) out.push_back(m.entries[k]);
  }
  return out;
}

}  // namespace twist::gen
