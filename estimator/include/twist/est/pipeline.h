// The whole estimator over one sequence: radar front-end per scan, event front-end on the
// event stream, the fixed-lag smoother on both, in time order, with the outputs of DESIGN
// section 4 (front_linear.csv, front_angular.csv, twist.csv, trajectory_tum.txt).
//
// Time: every stream is merged on the body clock (stamp + the sensor's time_offset_ns); the
// smoother gets the sensor stamps and the offsets, so that it can estimate them.
#pragma once

#include <filesystem>
#include <functional>
#include <iosfwd>
#include <string>

#include "twist/calibration.h"
#include "twist/est/event_frontend.h"
#include "twist/est/radar_ego.h"
#include "twist/est/smoother.h"
#include "twist/io/sequence.h"

namespace twist::io {
template <class S>
class Fields;
}

namespace twist::est {

struct EstimatorOptions {
  bool use_radar = true;            // run the radar front-end on radar.csv when present
  bool use_events = true;           // run the event front-end on the events when present
  bool run_smoother = true;         // fuse into twist.csv (false: front-ends only)
  bool radar_plain_lsq = false;     // baseline: plain least squares on every detection (no RANSAC)
  double min_doppler_sigma = 0.01;  // m/s; floor of a radar's stated Doppler noise (a noise-free
                                    // simulation states 0, but gates and weights need a scale)
  std::size_t event_chunk = 1 << 18;  // events read per chunk (bounds memory)
  std::uint64_t seed = 1;           // RANSAC seed; scan k uses seed + k
  bool progress = true;             // progress bar on stderr for long sequences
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
  void print(std::ostream& os) const;  // the full configuration with comments, read back the same
};

struct EstimatorSummary {
  std::size_t scans = 0, scans_ok = 0;          // radar front-end
  std::string last_scan_refusal;
  std::size_t events = 0, angular_estimates = 0;  // event front-end
  std::size_t twist_samples = 0;
  SmootherStats smoother;
  double wall_seconds = 0;
  double sequence_seconds = 0;
  double radar_seconds = 0, events_seconds = 0, smoother_seconds = 0;  // time in each part
  void print(std::ostream& os) const;
};

// Runs the estimator on the sequence folder and writes the estimate files into out_dir.
// Throws twist::InputError for bad input (naming file and line); writes no file then.
EstimatorSummary run_estimator(const std::filesystem::path& sequence_dir, const std::filesystem::path& out_dir,
                               const EstimatorOptions& options, std::ostream* log = nullptr);

// v_B = R_BS v_S - w_B x t_BS and its covariance R_BS Sigma R_BS^T, with NaN (unobservable)
// components of v_S kept NaN wherever they reach v_B.
VectorEstimate radar_to_body(TimeNs t, const Vec3& v_S, const Mat3& cov_S, const Pose& T_B_S, const Vec3& w_B);

// The normal flows of one front-end solve as the smoother's patch measurements: n = g / |g|,
// s = 1 / |g| and var(s) = sigma_scale^2 n^T cov_g n / |g|^4 (normalised coordinates), one per
// patch index. Only flows stamped after `after` (those a previous solve's window did not hand
// over already) and, with `inlier` (one flag per flow), the solve's inliers. sigma_scale is the
// solve's a-posteriori sigma0: the plane fits' covariances alone are too confident.
std::vector<NormalFlowPatchMeasurement> flow_patches(const std::vector<FlowMeasurement>& flows, const Pose& T_B_C,
                                                     const std::vector<std::uint8_t>* inlier = nullptr,
                                                     double sigma_scale = 1.0,
                                                     TimeNs after = std::numeric_limits<TimeNs>::min());

// Pose by integrating the twist: R_{k+1} = R_k Exp(w dt), p_{k+1} = p_k + R_k v dt (midpoint
// values); starts at the identity. Samples with NaN are held over (zero motion).
std::vector<StampedPose> integrate_twist(const std::vector<TwistSample>& twist);

}  // namespace twist::est
