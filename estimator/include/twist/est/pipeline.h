// The whole estimator: radar front-end per scan, event front-end on the event stream, the
// fixed-lag smoother on both, in time order, with the outputs of DESIGN section 4
// (front_linear.csv, front_angular.csv, twist.csv, trajectory_tum.txt).
//
// Pipeline is the streaming form that a tool, a ROS node or Python bindings feed; run_estimator
// is the loop over a sequence folder that twist-estimate runs: it reads the files, feeds a
// Pipeline and writes the files.
//
// Time: every stream is merged on the body clock (stamp + the sensor's time_offset_ns); the
// smoother gets the sensor stamps and the offsets, so that it can estimate them.
#pragma once

#include <array>
#include <deque>
#include <cmath>
#include <filesystem>
#include <functional>
#include <iosfwd>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "twist/calibration.h"
#include "twist/est/event_frontend.h"
#include "twist/est/gyro_noise.h"
#include "twist/est/mount_yaw.h"
#include "twist/est/radar_ego.h"
#include "twist/est/smoother.h"
#include "twist/frames.h"
#include "twist/io/events.h"
#include "twist/io/sequence.h"
#include "twist/kinematics.h"

namespace twist::io {
template <class S>
class Fields;
}

namespace twist::est {

struct EstimatorOptions {
  bool use_radar = true;            // run the radar front-end on radar.csv when present
  bool use_events = true;           // run the event front-end on the events when present
  bool run_smoother = true;         // fuse into twist.csv (false: front-ends only)
  bool use_imu = true;              // fuse the gyroscope of imu.csv into the smoother when present
  double gyro_noise = 5e-3;         // rad/s/sqrt(Hz), a gyro's white noise where sequence.yaml
                                    // states none, until its own samples show it (GyroNoiseTracker)
  double min_gyro_sigma = 1e-4;     // rad/s per sample: floor of a gyro noise found (quantised
                                    // samples can show none)
  double gyro_range = 0.0;          // rad/s, full scale where sequence.yaml states none (0: none)
  bool use_accelerometer = false;   // fuse the accelerometer too (with use_imu; on trial: not yet
                                    // measured on the twins and the real data)
  double accel_noise = 4e-3;        // m/s^2/sqrt(Hz), where sequence.yaml states none
  bool radar_plain_lsq = false;     // baseline: plain least squares on every detection (no RANSAC)
  double min_doppler_sigma = 0.01;  // m/s; floor of a radar's Doppler noise, stated or found (a
                                    // noise-free simulation states 0, but gates and weights need a scale)
  int noise_memory_scans = 30;      // a radar of unknown noise: its last scans pooled into the scale
  double radar_velocity_error = 0.0;  // 1-sigma error of a radar's velocity relative to its speed
                                    // that persists over scans (Doppler scale, mount yaw): added to
                                    // the covariances of front_linear and of the twist's v; 0 for
                                    // simulated radars, whose model is exact
  bool calibrate_mount_yaw = false; // road vehicle: find each level 2-D radar's mount yaw from the
                                    // other radars and the no-slip rear axle (B's origin), and apply
                                    // it once determined (twist/est/mount_yaw.h); needs 2+ radars
  double mount_yaw_sigma_max = 0.1 * M_PI / 180.0;  // rad; a yaw is applied once its sigma is below
  MountYawOptions mount_yaw;        // its grouping and gates
  double radar_only_angular_prior = 0.5;  // rad/s; without a camera, w_B ~ N(0, this^2) over each
                                    // second (one radar cannot tell v_B from w_B through its lever
                                    // arm); 0: off
  std::size_t event_chunk = 1 << 18;  // events read per chunk (bounds memory)
  io::EventsFormat events_format = io::EventsFormat::kAuto;  // layout of events.h5: auto, twist, dsec, m3ed
  io::EventCamera events_camera = io::EventCamera::kLeft;    // M3ED: /prophesee/left or /prophesee/right
  std::uint64_t seed = 1;           // RANSAC seed; scan k uses seed + k
  bool progress = true;             // progress bar on stderr for long sequences (when stderr is a terminal)
  RadarEgoOptions radar;
  EventFrontEndOptions events;
  // The front-ends' outputs hold outliers (a slice whose flows mislead the solver), so the
  // pipeline runs the smoother with a Cauchy loss unless the config names a loss: on the 10 s
  // dji1 twin it moved back angular AVE from 0.391 to 0.353 rad/s at no loss of speed.
  SmootherOptions smoother = robust_smoother();
  static SmootherOptions robust_smoother() {
    SmootherOptions s;
    s.loss = SmootherLoss::kCauchy;
    return s;
  }

  static const io::Fields<EstimatorOptions>& fields();  // sections pipeline, radar, events, smoother
  // The defaults with the YAML file read over them; InputError "file:line: key.path: problem".
  static EstimatorOptions from_yaml_file(const std::filesystem::path& file);
  // Presets (`preset: NAME` at the top of a config; the other keys override it).
  //   agile:   the defaults, for drones and hand-held rigs (angular jerk 1000 rad/s^3/sqrt(Hz)).
  //   vehicle: a road vehicle with automotive radars. Its yaw rate follows the steering, so the
  //            angular jerk noise is 10 rad/s^3/sqrt(Hz) (on nuScenes scene-0061, 5 radars: yaw
  //            rate median error 0.040 rad/s at 1000, 0.010 at 10; v_B unchanged); and its radars
  //            carry speed-proportional errors of 2% (radar_velocity_error): without the gt, the
  //            five ARS408s of that scene disagree with their joint twist by 0.5-2.3% of speed
  //            per axis (robust rms; mount yaw and Doppler scale). B is at the rear axle (ISO
  //            8855, nuScenes), which does not slip sideways: calibrate_mount_yaw finds each radar's
  //            mount yaw from the radars and it (on scene-0061: -1.1 to +1.0 deg; 5 radars' v_B
  //            median error 0.082 -> 0.034 m/s).
  static EstimatorOptions agile() { return {}; }
  static EstimatorOptions vehicle();
  void print(std::ostream& os) const;  // the full configuration with comments, read back the same
};

struct EstimatorSummary {
  std::size_t scans = 0, scans_ok = 0;          // radar front-end
  std::string last_scan_refusal;
  std::size_t events = 0, angular_estimates = 0;  // event front-end
  std::size_t fits_attempted = 0, fits_ok = 0;  // its plane fits
  std::size_t warm_starts_kept = 0;             // solves started from the warm start alone
  std::size_t still_estimates = 0;              // w = 0 written for a quiet view (EventStillOptions)
  std::size_t angular_priors = 0;               // radar only: prior w samples given to the smoother
  std::size_t imu_samples = 0;                  // validated and counted
  std::size_t gyro_fused = 0;                   // of them, gyro samples the smoother took
  std::size_t gyro_saturated = 0;               // gyro axes at full scale, left out
  std::size_t accel_fused = 0, accel_saturated = 0;  // use_accelerometer: the same
  Vec3 accel_bias = Vec3::Constant(nan());      // m/s^2 (NaN: not observed) and its 1-sigma
  Vec3 accel_bias_sigma = Vec3::Constant(nan());
  Vec3 gyro_bias = Vec3::Constant(nan());       // rad/s, the smoother's estimate at the end (NaN:
  Vec3 gyro_bias_sigma = Vec3::Constant(nan()); //   not observed), and its 1-sigma
  Vec3 gyro_noise_found = Vec3::Constant(nan()); // rad/s per sample, where sequence.yaml states none
  struct FoundNoise {
    std::string radar;
    double doppler = 0;  // m/s, the tracked scale at the end
    int scans = 0;       // it rests on
  };
  std::vector<FoundNoise> doppler_noise;        // radars whose sequence.yaml states no Doppler noise
  struct FoundOffset {
    std::string sensor;
    double offset_ns = 0, sigma_ns = 0;  // the smoother's estimate and its 1-sigma
  };
  std::vector<FoundOffset> time_offsets;        // clock offsets the smoother estimated
  struct FoundScale {
    std::string radar;
    double scale = 0, sigma = 0;  // its Doppler reads (1 + scale) d + bias; NaN scale: not
                                  //   observed (or not estimated); sigma 0: the reference (held)
    double bias = 0, bias_sigma = 0;  // m/s, the same (NaN: not estimated or not observed)
  };
  std::vector<FoundScale> doppler_scales;       // smoother.estimate_doppler_scales or _biases: per radar
  struct FoundYaw {
    std::string radar;
    double yaw = 0;      // rad: the mount's yaw error found (true = stated * Rz(yaw)); NaN: none
    double sigma = 0;    // rad, its 1-sigma
    bool applied = false;
  };
  std::vector<FoundYaw> mount_yaw;              // calibrate_mount_yaw: per level 2-D radar
  std::size_t twist_samples = 0;
  SmootherStats smoother;
  double wall_seconds = 0;
  double sequence_seconds = 0;
  double radar_seconds = 0, events_seconds = 0, smoother_seconds = 0;  // time in each part
  // What the run could not give though its inputs were there (an empty event file, a radar.csv
  // without detections, no twist); twist-estimate prints each as a warning and exits 0.
  std::vector<std::string> warnings;
  void print(std::ostream& os) const;
};

// The estimator as a stream. Feed it the sensors' data as they come, take its outputs as they
// are produced, query the smoother at any time up to the newest data.
//
// Order: feed the streams merged in body-clock order (stamp + time_offset_ns; a scan before the
// events of its own instant), as run_estimator does; each stream must be in time order. The
// outputs depend only on that merged stream and on the options, not on how the events are cut
// into feed_events calls: the events are processed in batches that end at a radar scan, every
// options.event_chunk events and, tightly coupled, every event front-end output period; the
// smoother updates (when due) after each batch and each scan. So outputs can lag the newest
// events by up to a batch; finish() ends the streams and hands out everything.
//
// IMU: with an IMU calibration, use_imu and a smoother, the gyro's samples are residuals on
// w_B with the gyro bias as a slow state (smoother.h); an axis at the full scale (gyro_range)
// is saturated and left out, so above it w_B follows the camera. Without a camera the gyro
// replaces the radar-only prior on w_B. With use_accelerometer each accelerometer sample follows
// its gyro sample into the smoother (its bias and gravity in B slow states); an axis at its full
// scale (acc_range) is left out the same way. Otherwise it is validated and counted, not fused.
//
// Bad input (an event going back in time or outside the sensor, a scan for an unknown radar, a
// NaN) throws twist::InputError naming the stream, the item and the problem.
class Pipeline {
 public:
  // camera: the event camera (nullopt: none); radars: the radars a scan may name (by index).
  // With use_events false no event front-end runs and events are ignored (without a camera,
  // events are an error); with use_radar false scans are ignored; with run_smoother false only
  // the front-ends run. Throws InputError for a bad camera calibration, bad event options or a
  // zero event_chunk, std::invalid_argument (the smoother's reason) for bad smoother options.
  // imu: the IMU (nullopt: none, and feed_imu only validates).
  Pipeline(const std::optional<CameraCalibration>& camera, const std::vector<RadarCalibration>& radars,
           const EstimatorOptions& options, const std::optional<ImuCalibration>& imu = std::nullopt);

  // Events in time order, across calls too (camera clock).
  void feed_events(const Event* events, std::size_t n);
  void feed_events(const std::vector<Event>& events) { feed_events(events.data(), events.size()); }
  // One radar scan: scan.radar indexes the constructor's radars; per radar in time order.
  void feed_scan(const RadarScan& scan);
  // IMU samples in time order (IMU clock): validated, and their gyro fused (see above).
  void feed_imu(const ImuSample* samples, std::size_t n);
  void feed_imu(const std::vector<ImuSample>& samples) { feed_imu(samples.data(), samples.size()); }
  // Ends the streams: solves what the front-ends hold, flushes the smoother. Feeding after it
  // throws; calling it again does nothing.
  void finish();

  // What was produced since the last call, oldest first: the rows of front_linear.csv (v_B of
  // each solved scan, v_B = R_BS v_S - w_B x t_BS: w_B is the event front-end's latest estimate
  // (zero before its first) or, radar only, the smoother's newest where the radars determine it
  // and 0 under radar_only_angular_prior where they do not; its covariance enters through the
  // lever arm, [t]x Sigma_w [t]x^T, as does radar_velocity_error), front_angular.csv (w_B of each event front-end solve) and twist.csv (the
  // smoother's fixed-lag samples at its output rate, with their 6x6 covariance of (v_B, w_B)).
  // Radar only: v_B rests on the prior radar_only_angular_prior where the radars' lever arms do
  // not determine w_B; the w_B components they do not determine are NaN, as are their rows and
  // columns of the covariance (the prior is not an observation of w_B).
  std::vector<VectorEstimate> take_linear();
  std::vector<VectorEstimate> take_angular();
  std::vector<TwistEstimate> take_twist();

  // The smoother's twist at t in [query_begin_ns(), query_end_ns()] (up to the newest data);
  // throws std::out_of_range outside, std::logic_error without a smoother.
  TwistSample twist_at(TimeNs t) const;
  TimeNs query_begin_ns() const;
  TimeNs query_end_ns() const;

  bool runs_radar() const { return options_.use_radar && !radars_.empty(); }
  bool runs_events() const { return efe_.has_value(); }
  bool runs_smoother() const { return smoother_.has_value(); }
  bool fuses_gyro() const { return imu_.has_value(); }
  // Radar only: which components of w_B the radars' lever arms determine (all true otherwise).
  const std::array<bool, 3>& w_observed() const { return w_observed_; }
  // Counts and time spent so far (wall_seconds and sequence_seconds are the caller's).
  EstimatorSummary summary() const;

 private:
  void feed_event_batch(const Event* events, std::size_t n);
  void end_event_batch();
  void collect_angular();
  void drain_smoother(bool final_flush);
  void check_feed(const char* what) const;
  void add_angular_prior(TimeNs t);
  // The smoother's output as the pipeline gives it: NaN on the w components only the prior
  // holds, the radars' speed-proportional error added to the covariance of v.
  TwistEstimate output_sample(TwistEstimate e) const;
  void add_velocity_error(const Vec3& v, Mat3& cov) const;
  void lever_arm_rate(Vec3& w, Mat3& Sw) const;
  // A start at rest: the event front-end writes its first still estimates only once it has seen
  // texture, up to a second later. The radar's measurements wait for them (held_radar_), so that
  // the smoother's window has not moved past them; they go in, in time order, with the front-end's
  // first estimates, or once they are older than that second.
  void add_radar(RadarVelocityMeasurement m);
  void add_gyro(const ImuSample& s);  // the gyro samples wait the same way
  bool holding() const;
  void release_held(TimeNs up_to);  // up_to on the body clock; the radar's and the gyro's
  TimeNs body_time(const RadarVelocityMeasurement& m) const;
  TimeNs hold_span() const;


  EstimatorOptions options_;
  std::vector<RadarCalibration> radars_;  // Doppler noise floored at min_doppler_sigma
  std::optional<CameraCalibration> camera_;
  std::optional<EventFrontEnd> efe_;
  std::optional<FixedLagSmoother> smoother_;
  bool tight_ = false;
  TimeNs cam_offset_ = 0;
  TimeNs efe_period_ = 0;
  bool finished_ = false;

  // The open event batch: whether one is open, the events since the last event_chunk boundary
  // and, tightly coupled, the body time at which the batch ends.
  bool batch_open_ = false;
  std::size_t since_chunk_ = 0;
  TimeNs batch_end_ = 0;

  Vec3 w_latest_ = Vec3::Zero();  // lever-arm term of a radar: the latest angular estimate
  Mat3 w_latest_cov_ = Mat3::Zero();
  std::vector<TimeNs> last_scan_t_;  // per radar, for the time order
  std::vector<bool> noise_unknown_;  // per radar: sequence.yaml states no Doppler noise
  std::vector<DopplerNoiseTracker> noise_;  // per radar: its Doppler noise found so far
  TimeNs next_prior_t_ = std::numeric_limits<TimeNs>::min();  // radar only: the next knot's w prior
  std::array<bool, 3> w_observed_{true, true, true};  // radar only: what the lever arms determine
  Vec3 prior_w_ = Vec3::Zero();  // radar only: the prior's w (NaN: a component it leaves out)
  std::optional<MountYawCalibrator> mount_yaw_;  // calibrate_mount_yaw
  std::optional<TimeNs> last_imu_t_;
  std::optional<ImuCalibration> imu_;  // the IMU whose gyro is fused (use_imu, a smoother)
  double gyro_sigma_ = 0.0;            // rad/s per sample and axis (stated, or until found)
  std::optional<GyroNoiseTracker> gyro_noise_;  // the noise is unstated: found from the samples
  struct HeldImu {
    GyroMeasurement gyro;
    std::optional<AccelMeasurement> accel;  // its instant's accelerometer sample, to follow it
  };
  std::deque<HeldImu> held_gyro_;
  double accel_sigma_ = 0.0;           // m/s^2 per sample and axis (use_accelerometer)
  void add_imu(const HeldImu& s);      // both samples to the smoother, counted
  std::vector<VectorEstimate> front_lin_, front_ang_;
  std::deque<RadarVelocityMeasurement> held_radar_;
  bool camera_started_ = false;  // the event front-end has written an estimate
  std::vector<TwistEstimate> twist_;
  EstimatorSummary sum_;
};

// A sequence's streams as run_estimator feeds them: its files' readers, or data in memory (the
// Python bindings). An empty function is a stream the sequence does not have.
struct SequenceStreams {
  // Replaces `out` with the next up to `max` events (camera clock, time order); false at the end.
  std::function<bool(std::vector<Event>& out, std::size_t max)> events;
  // The next radar scan (each radar's in time order, as radar.csv); false at the end.
  std::function<bool(RadarScan& out)> scans;
  // The next IMU sample (IMU clock, time order, as imu.csv); false at the end.
  std::function<bool(ImuSample& out)> imu;
  std::string name = "sequence";      // the sequence in messages (its folder)
  std::string events_name = "events";  // the event stream in messages (its file)
  std::string radar_name = "radar";    // the radar stream in messages (its file)
  std::string imu_name = "imu";        // the IMU stream in messages (its file)
};

// run_estimator without the files: merges the streams in body-clock order into a Pipeline (the
// order its contract asks) and calls take(pipeline) after every feed and after finish(), to take
// its outputs as they come. The checks, warnings and summary of run_estimator.
EstimatorSummary run_estimator(const SequenceInfo& info, const SequenceStreams& streams, const EstimatorOptions& options,
                               const std::function<void(Pipeline&)>& take, std::ostream* log = nullptr);

// The same on a sequence folder, its files read as they are fed (what twist-estimate runs).
EstimatorSummary run_estimator(const std::filesystem::path& sequence_dir, const EstimatorOptions& options,
                               const std::function<void(Pipeline&)>& take, std::ostream* log = nullptr);

// Runs the estimator on the sequence folder and writes the estimate files into out_dir.
// Throws twist::InputError for bad input (naming file and line); writes no file then.
EstimatorSummary run_estimator(const std::filesystem::path& sequence_dir, const std::filesystem::path& out_dir,
                               const EstimatorOptions& options, std::ostream* log = nullptr);

}  // namespace twist::est
