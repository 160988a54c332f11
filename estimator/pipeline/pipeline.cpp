#include "twist/est/pipeline.h"

#include <yaml-cpp/yaml.h>

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iomanip>
#include <iostream>
#include <optional>

#include "twist/error.h"
#include "twist/io/events.h"
#include "twist/io/options.h"
#include "twist/wall_clock.h"

namespace twist::est {
namespace fs = std::filesystem;

namespace {

using Clock = WallClock;

// A bar on stderr for sequences longer than 2 s, redrawn in place with carriage returns: only
// when stderr is a terminal, so that a log (stderr to a file or a pipe) gets none of its 100
// updates.
class Progress {
 public:
  Progress(bool on, TimeNs t0, TimeNs t1)
      : on_(on && t1 - t0 > 2 * kNsPerS && isatty(fileno(stderr))), t0_(t0), t1_(t1) {}
  void show(TimeNs t) {
    if (!on_) return;
    const int pct = static_cast<int>(100.0 * static_cast<double>(t - t0_) / std::max<TimeNs>(1, t1_ - t0_));
    if (pct == last_) return;
    last_ = pct;
    const int bar = std::clamp(pct / 4, 0, 25);
    std::cerr << "\r[" << std::string(bar, '#') << std::string(25 - bar, ' ') << "] " << std::setw(3) << pct << "%"
              << std::flush;
  }
  void done() {
    if (on_ && last_ >= 0) std::cerr << "\r" << std::string(40, ' ') << "\r";
  }

 private:
  bool on_;
  TimeNs t0_, t1_;
  int last_ = -1;
};

}  // namespace

namespace {

const io::Fields<MountYawOptions>& mount_yaw_fields() {
  using M = MountYawOptions;
  static const io::Fields<M> f = io::Fields<M>()
      .time("group_window_ns", &M::group_window_ns, "scans of other radars at most this older join a group", io::gt(0))
      .value("group_sigma", &M::group_sigma, "m/s", "a group's timing and model error per axis", io::gt(0))
      .value("gate", &M::gate, "", "a scan beyond this whitened residual leaves its group", io::gt(0))
      .value("min_speed", &M::min_speed, "m/s", "slower groups are not used", io::ge(0))
      .value("max_groups", &M::max_groups, "", "newest groups kept (bounded memory and time)", io::ge(1))
      .value("solve_every", &M::solve_every, "", "groups between two solves", io::ge(1));
  return f;
}

}  // namespace

const io::Fields<EstimatorOptions>& EstimatorOptions::fields() {
  using S = EstimatorOptions;
  static const io::Fields<S> pipeline = io::Fields<S>()
      .value("use_radar", &S::use_radar, "", "run the radar front-end on radar.csv when present")
      .value("use_events", &S::use_events, "", "run the event front-end on the events when present")
      .value("run_smoother", &S::run_smoother, "", "fuse into twist.csv (false: front-ends only)")
      .value("use_imu", &S::use_imu, "", "fuse the gyroscope of imu.csv when present")
      .value("gyro_noise", &S::gyro_noise, "rad/s/sqrt(Hz)", "gyro white noise where sequence.yaml states none", io::gt(0))
      .value("min_gyro_sigma", &S::min_gyro_sigma, "rad/s", "floor of a gyro noise found from the samples", io::gt(0))
      .value("gyro_range", &S::gyro_range, "rad/s", "gyro full scale where sequence.yaml states none (0: none)", io::ge(0))
      .value("use_accelerometer", &S::use_accelerometer, "", "fuse the accelerometer too (with use_imu; on trial)")
      .value("accel_noise", &S::accel_noise, "m/s^2/sqrt(Hz)", "accelerometer white noise where sequence.yaml states none", io::gt(0))
      .value("radar_plain_lsq", &S::radar_plain_lsq, "", "baseline: plain least squares on every detection")
      .value("min_doppler_sigma", &S::min_doppler_sigma, "m/s", "floor of a radar's Doppler noise, stated or found", io::ge(0))
      .value("noise_memory_scans", &S::noise_memory_scans, "", "unknown noise: last scans pooled into a radar's scale", io::ge(1))
      .value("radar_velocity_error", &S::radar_velocity_error, "",
             "radar velocity error relative to speed, added to the covariance", io::ge(0))
      .value("calibrate_mount_yaw", &S::calibrate_mount_yaw, "",
             "road vehicle: estimate and apply each level 2-D radar's mount yaw (no side slip at B)")
      .value("mount_yaw_sigma_max", &S::mount_yaw_sigma_max, "rad", "a mount's yaw is applied once its sigma is below", io::gt(0))
      .value("radar_only_angular_prior", &S::radar_only_angular_prior, "rad/s",
             "without a camera: prior sigma of w_B over each second (0: off)", io::ge(0))
      .value("event_chunk", &S::event_chunk, "", "events read per chunk (bounds memory)", io::ge(1))
      .choice("events_format", &S::events_format,
              {{"auto", io::EventsFormat::kAuto}, {"twist", io::EventsFormat::kTwist}, {"dsec", io::EventsFormat::kDsec},
               {"m3ed", io::EventsFormat::kM3ed}},
              "layout of events.h5 (auto: found from its datasets)")
      .choice("events_camera", &S::events_camera, {{"left", io::EventCamera::kLeft}, {"right", io::EventCamera::kRight}},
              "M3ED: the camera group /prophesee/<name>")
      .value("seed", &S::seed, "", "RANSAC seed; scan k uses seed + k")
      .value("progress", &S::progress, "", "progress bar on stderr (when a terminal) for sequences over 2 s");
  static const io::Fields<S> f = io::Fields<S>()
      .section("pipeline", pipeline, "what runs")
      .section("radar", &S::radar, RadarEgoOptions::fields(), "radar front-end (per scan)")
      .section("events", &S::events, EventFrontEndOptions::fields(), "event front-end")
      .section("smoother", &S::smoother, SmootherOptions::fields(), "continuous-time fixed-lag smoother")
      .section("mount_yaw", &S::mount_yaw, mount_yaw_fields(), "radar mount yaw calibration (pipeline.calibrate_mount_yaw)")
      .preset("preset", {{"agile", &S::agile}, {"vehicle", &S::vehicle}});
  return f;
}

EstimatorOptions EstimatorOptions::vehicle() {
  EstimatorOptions o;
  o.smoother.jerk_noise_angular = 10.0;
  o.radar_velocity_error = 0.02;
  o.calibrate_mount_yaw = true;
  return o;
}

EstimatorOptions EstimatorOptions::from_yaml_file(const fs::path& file) {
  EstimatorOptions o;
  io::read_options_file(fields(), file, o);
  return o;
}

void EstimatorOptions::print(std::ostream& os) const { fields().print(os, *this); }

void EstimatorSummary::print(std::ostream& os) const {
  os << "summary:\n";
  os << "  radar scans: " << scans << " (" << scans_ok << " used, " << scans - scans_ok << " refused"
     << (last_scan_refusal.empty() ? "" : "; last refusal: " + last_scan_refusal) << ")\n";
  os << "  events: " << events << " -> " << fits_ok << " normal flows (" << fits_attempted << " fits tried) -> "
     << angular_estimates << " angular estimates (" << warm_starts_kept << " from the warm start alone, "
     << still_estimates << " still: w = 0 in a quiet view)\n";
  if (imu_samples) {
    os << "  imu: " << imu_samples << " samples, " << gyro_fused << " gyro samples fused";
    if (gyro_saturated) os << " (" << gyro_saturated << " axes at full scale left out)";
    if (accel_fused) {
      os << ", " << accel_fused << " accelerometer samples fused";
      if (accel_saturated) os << " (" << accel_saturated << " axes at full scale left out)";
      if (accel_bias_sigma.allFinite())
        os << "; accelerometer bias " << std::setprecision(3) << accel_bias.x() << " / " << accel_bias.y() << " / "
           << accel_bias.z() << " +- " << accel_bias_sigma.norm() / std::sqrt(3.0) << " m/s^2 (x / y / z; NaN: unobserved)";
    }
    if (gyro_noise_found.allFinite())
      os << "; gyro noise unstated, found " << std::setprecision(3) << gyro_noise_found.x() << " / "
         << gyro_noise_found.y() << " / " << gyro_noise_found.z() << " rad/s per sample (x / y / z)";
    if (gyro_bias_sigma.allFinite()) {
      os << "; gyro bias";
      for (int i = 0; i < 3; ++i) {
        os << " " << "xyz"[i] << " " << std::setprecision(3);
        if (std::isfinite(gyro_bias[i])) {
          os << gyro_bias[i] << " +- " << gyro_bias_sigma[i];
        } else {
          os << "unobserved";
        }
      }
      os << " rad/s";
    }
    os << "\n";
  }
  for (const auto& n : doppler_noise)
    os << "  radar " << n.radar << ": Doppler noise unstated, found " << std::setprecision(3) << n.doppler
       << " m/s (median of its last scans; " << n.scans << " scans)\n";
  os << "  twist samples: " << twist_samples << "\n";
  for (const auto& y : mount_yaw)
    os << "  radar " << y.radar << ": mount yaw error found " << std::setprecision(3) << y.yaw * 180.0 / M_PI
       << " deg +- " << y.sigma * 180.0 / M_PI << " deg (" << (y.applied ? "applied" : "not determined well enough to apply")
       << ")\n";
  for (const auto& d : doppler_scales) {
    os << "  radar " << d.radar << ":" << std::setprecision(3);
    if (d.sigma == 0.0) {
      os << " Doppler scale error 0 (the reference)";
    } else if (std::isfinite(d.scale)) {
      os << " Doppler scale error found " << 100.0 * d.scale << " % +- " << 100.0 * d.sigma << " %";
    } else if (std::isfinite(d.sigma)) {
      os << " Doppler scale error not observed (sigma " << 100.0 * d.sigma << " %, the prior's)";
    }
    if (std::isfinite(d.bias)) {
      os << (std::isnan(d.sigma) ? "" : ";") << " Doppler bias found " << d.bias << " +- " << d.bias_sigma << " m/s";
    } else if (std::isfinite(d.bias_sigma)) {
      os << (std::isnan(d.sigma) ? "" : ";") << " Doppler bias not observed (sigma " << d.bias_sigma << " m/s)";
    }
    os << "\n";
  }
  for (const auto& o : time_offsets)
    os << "  " << o.sensor << ": clock offset estimated " << std::setprecision(4) << 1e-6 * o.offset_ns << " ms +- "
       << 1e-6 * o.sigma_ns << " ms\n";
  if (smoother.updates) {
    os << "  smoother: " << smoother.updates << " updates, mean " << std::setprecision(3)
       << 1e3 * smoother.update_seconds_total / smoother.updates << " ms, max " << 1e3 * smoother.update_seconds_max
       << " ms; measurements " << smoother.radar_velocities << " radar + " << smoother.angular_velocities
       << " angular" << (angular_priors ? " (" + std::to_string(angular_priors) + " of them the radar-only prior on w)" : "")
       << " used, " << smoother.rejected_old + smoother.rejected_invalid << " rejected\n";
  }
  os << "  time: radar " << std::setprecision(3) << radar_seconds << " s, events " << events_seconds << " s, smoother "
     << smoother_seconds << " s, wall " << wall_seconds << " s";
  if (wall_seconds > 0) os << " (" << std::setprecision(3) << sequence_seconds / wall_seconds << "x real time)";
  os << "\n";
}

namespace {

// Events read from the file at a time (see feed_sequence).
constexpr std::size_t kReadEvents = 1 << 14;

// The body-clock merge of the sequence's streams, as the Pipeline contract asks: the events
// before each scan, then the scan (a scan goes before the events of its own instant). Both
// streams are read as they are fed; drain() takes the outputs after every feed.
template <class Drain>
void feed_sequence(Pipeline& pipe, const SequenceStreams& in, bool radar, bool events, const SequenceInfo& info,
                   const EstimatorOptions& opt, Progress& progress, Drain drain) {
  const TimeNs cam_offset = info.camera ? info.camera->time_offset_ns : 0;
  const TimeNs imu_offset = info.imu ? info.imu->time_offset_ns : 0;
  std::vector<Event> buf;
  std::size_t buf_pos = 0;
  bool events_done = !events;
  RadarScan scan;
  bool have_scan = radar && in.scans(scan);
  ImuSample imu;
  bool have_imu = in.imu && in.imu(imu);
  while (true) {
    if (!events_done && buf_pos == buf.size()) {
      buf_pos = 0;
      // Read in pieces that stay in the cache until the front-end takes them (a quarter-million
      // events are 4 MB, beyond a core's L2); the pipeline's batches still end every event_chunk.
      if (!in.events(buf, std::min<std::size_t>(opt.event_chunk, kReadEvents))) {
        events_done = true;
        buf.clear();
      }
    }
    const bool have_event = !events_done && buf_pos < buf.size();
    if (!have_event && !have_scan && !have_imu) break;
    const TimeNs scan_t = have_scan ? scan.t + info.radars[scan.radar].time_offset_ns : INT64_MAX;
    const TimeNs imu_t = have_imu ? imu.t + imu_offset : INT64_MAX;
    const TimeNs event_t = have_event ? buf[buf_pos].t + cam_offset : INT64_MAX;
    if (have_imu && imu_t <= scan_t && imu_t <= event_t) {
      pipe.feed_imu(&imu, 1);  // an IMU sample before the scan and the events of its instant
      have_imu = in.imu(imu);
    } else if (have_event && event_t < scan_t) {
      const TimeNs until = std::min(scan_t, imu_t);
      std::size_t end = buf_pos;
      while (end < buf.size() && buf[end].t + cam_offset < until) ++end;
      pipe.feed_events(buf.data() + buf_pos, end - buf_pos);
      buf_pos = end;
      progress.show(buf[end - 1].t + cam_offset);
    } else {
      pipe.feed_scan(scan);
      have_scan = in.scans(scan);
      progress.show(scan_t);
    }
    drain();
  }
  pipe.finish();
  drain();
}

// The estimate's files, written as the outputs come (each FILE.partial until commit()); a file
// that is not committed (no data for it, or an error) is removed.
struct EstimateFiles {
  std::optional<io::TableWriter<VectorEstimate>> linear, angular;
  std::optional<io::TableWriter<TwistSample>> twist;
  std::optional<io::TableWriter<StampedPose>> trajectory;
  TwistIntegrator integrator;
  std::size_t linear_rows = 0, twist_rows = 0;

  void take(Pipeline& pipe) {
    for (const auto& e : pipe.take_linear()) linear->write(e), ++linear_rows;
    for (const auto& e : pipe.take_angular()) angular->write(e);
    for (const auto& e : pipe.take_twist()) {
      const TwistSample w = e.sample();
      twist->write(w);
      trajectory->write(integrator.add(w));
      ++twist_rows;
    }
  }
};

}  // namespace

EstimatorSummary run_estimator(const SequenceInfo& info, const SequenceStreams& in, const EstimatorOptions& opt,
                               const std::function<void(Pipeline&)>& take, std::ostream* log) {
  const auto wall0 = Clock::now();
  const bool radar = opt.use_radar && static_cast<bool>(in.scans);
  const bool events = opt.use_events && static_cast<bool>(in.events);
  if (radar && info.radars.empty()) throw InputError(in.radar_name, "", "radar data but the sequence defines no radars");
  if (events && !info.camera) throw InputError(in.events_name, "", "events but the sequence has no camera");
  if (!radar && !events) {
    throw InputError(in.name, "", "nothing to estimate from: no radar.csv and no events (or both disabled)");
  }
  EstimatorOptions run = opt;
  run.use_events = events;  // no event front-end without events (the camera's offset still counts)
  const bool imu = opt.use_imu && static_cast<bool>(in.imu);
  if (imu && !info.imu) throw InputError(in.imu_name, "", "IMU data but the sequence defines no imu");
  Pipeline pipe(info.camera, info.radars, run, imu ? info.imu : std::nullopt);
  Progress progress(opt.progress && log, 0, std::max<TimeNs>(info.duration_ns, 1));
  SequenceStreams fed = in;
  if (!imu) fed.imu = nullptr;  // use_imu false: the IMU-free path, as if there were no imu.csv
  feed_sequence(pipe, fed, radar, events, info, opt, progress, [&] { take(pipe); });
  progress.done();
  const std::size_t scans = pipe.summary().scans;
  if (scans == 0 && pipe.summary().events == 0)
    throw InputError(in.name, "", "nothing to estimate from: " +
                                      (radar ? std::string("radar.csv holds no detection") : "no radar.csv") +
                                      " and " + (events ? fs::path(in.events_name).filename().string() + " no event" : "no events"));
  EstimatorSummary sum = pipe.summary();
  if (radar && scans == 0)
    sum.warnings.push_back(in.radar_name + ": no radar detections: no linear velocity from the radar");
  if (events && sum.events == 0)
    sum.warnings.push_back(in.events_name + ": no events: no angular velocity from the camera");
  if (pipe.runs_smoother() && sum.twist_samples < 2)
    sum.warnings.push_back("only " + std::to_string(sum.twist_samples) + " twist sample(s) from " +
                           std::to_string(sum.smoother.updates) +
                           " smoother update(s): the data span less than one knot spacing (" +
                           io::number_text(static_cast<std::int64_t>(opt.smoother.knot_spacing_ns)) +
                           " ns) or gave no usable measurement");
  if (pipe.fuses_gyro() && sum.gyro_fused > 0) {
    std::string unobserved;
    for (int i = 0; i < 3; ++i)
      if (!std::isfinite(sum.gyro_bias[i])) unobserved += std::string(unobserved.empty() ? "" : ", ") + "w" + "xyz"[i];
    if (!unobserved.empty())
      sum.warnings.push_back("imu: nothing but the gyro measures " + unobserved +
                             " (the data do not observe its bias about them): they rest on the gyro bias prior, sigma " +
                             io::number_text(opt.smoother.gyro_bias_prior_sigma) +
                             " rad/s (smoother.gyro_bias_prior_sigma), and their covariance says so");
  }
  if (pipe.runs_smoother() && !pipe.runs_events() && pipe.runs_radar() && !pipe.fuses_gyro()) {
    std::string unobserved;
    for (int i = 0; i < 3; ++i)
      if (!pipe.w_observed()[static_cast<std::size_t>(i)]) unobserved += std::string(unobserved.empty() ? "" : ", ") + "w" + "xyz"[i];
    if (!unobserved.empty()) {
      const double sd = opt.radar_only_angular_prior;
      sum.warnings.push_back(
          "radar only: the radars' lever arms do not determine " + unobserved + " (NaN in twist.csv); " +
          (sd > 0 ? "where a lever arm needs them, v_B rests on the prior w ~ N(0, (" + io::number_text(sd) +
                        " rad/s)^2) (pipeline.radar_only_angular_prior) and its covariance says so"
                  : std::string("with pipeline.radar_only_angular_prior 0, v_B is NaN where a lever arm needs them")) +
          "; a level 2-D radar's mounting height is left out of its lever arm");
    }
  }
  sum.wall_seconds = seconds_since(wall0);
  sum.sequence_seconds = ns_to_s(info.duration_ns);
  return sum;
}

EstimatorSummary run_estimator(const fs::path& sequence_dir, const EstimatorOptions& opt,
                               const std::function<void(Pipeline&)>& take, std::ostream* log) {
  const io::SequencePaths paths = io::find_sequence(sequence_dir);
  const SequenceInfo info = io::read_sequence_info(paths.yaml);

  // --- inputs: read as they are fed ---
  std::optional<io::RadarReader> radar;
  if (opt.use_radar && !paths.radar.empty()) {
    if (info.radars.empty()) throw InputError(paths.yaml.string(), "", "radar.csv exists but sequence.yaml defines no radars");
    radar.emplace(paths.radar, info.radars);
  }
  std::optional<io::EventReader> events;
  if (opt.use_events && !paths.events.empty()) {
    if (!info.camera) throw InputError(paths.yaml.string(), "", "an event file exists but sequence.yaml has no camera");
    events.emplace(paths.events, info.camera->width, info.camera->height,
                   io::EventFileOptions{opt.events_format, opt.events_camera});
  }
  // Streamed like the radar: the first sample read ahead, so that a header-only imu.csv is no IMU.
  std::optional<io::ImuReader> imu;
  ImuSample imu_first;
  bool imu_pending = false;
  if (opt.use_imu && !paths.imu.empty()) {
    if (!info.imu) throw InputError(paths.yaml.string(), "", "imu.csv exists but sequence.yaml defines no imu");
    imu.emplace(paths.imu);
    imu_pending = imu->read(imu_first);
  }
  SequenceStreams in;
  in.name = paths.dir.string();
  if (imu_pending) {
    in.imu = [&](ImuSample& s) {
      if (imu_pending) {
        s = imu_first;
        imu_pending = false;
        return true;
      }
      return imu->read(s);
    };
    in.imu_name = paths.imu.string();
  }
  if (radar) {
    in.scans = [&](RadarScan& s) { return radar->read(s); };
    in.radar_name = paths.radar.string();
  }
  if (events) {
    in.events = [&](std::vector<Event>& out, std::size_t max) { return events->read(out, max); };
    in.events_name = paths.events.string();
  }
  return run_estimator(info, in, opt, take, log);
}

EstimatorSummary run_estimator(const fs::path& sequence_dir, const fs::path& out_dir, const EstimatorOptions& opt,
                               std::ostream* log) {
  // --- outputs: written as produced (opened once the inputs are, so that bad input writes
  // nothing); only complete files, only what the sequence can give ---
  EstimateFiles files;
  bool events = false;
  const EstimatorSummary sum = run_estimator(sequence_dir, opt, [&](Pipeline& pipe) {
    if (!files.linear) {
      files.linear.emplace(out_dir / "front_linear.csv");
      files.angular.emplace(out_dir / "front_angular.csv", io::VectorKind::kAngular);
      files.twist.emplace(out_dir / "twist.csv");
      files.trajectory.emplace(out_dir / "trajectory_tum.txt");
    }
    files.take(pipe);
    events = pipe.runs_events();
  }, log);
  if (sum.scans > 0) files.linear->close();
  if (events) files.angular->close();
  if (files.twist_rows > 0) {
    files.twist->close();
    files.trajectory->close();
  }
  return sum;
}

}  // namespace twist::est
