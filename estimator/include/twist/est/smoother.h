// Continuous-time back-end (DESIGN 2.3): a fixed-lag smoother over two uniform cubic B-splines,
// v_B(t) and w_B(t) in R^3, that fuses the front-ends' measurements.
//
// Loosely coupled residuals (a measurement stamped t on a sensor clock is taken at t + delta):
//   radar velocity  r = v_S^ - R_SB (v_B(t + delta_r) + w_B(t + delta_r) x t_BS)
//   angular         r = w_C^ - R_CB w_B(t + delta_c)
//   gyroscope       r = w_S^ - R_SB w_B(t + delta_i) - b_g        (b_g: a slow state, below)
//   accelerometer   r = a_S^ - b_a - R_SB (v_B' + w^ x v_B + w_B' x t_BS + w^ x (w^ x t_BS)
//                        - R_rB^T g_r)        (w^, R_rB from the gyro; b_a, g_r slow states)
// weighted by the front-end covariances (or the paper's fixed weights). Tightly coupled:
//   Doppler         r = d_i + h_i^T R_SB (v_B + w_B x t_BS)                 (d = -h^T v_S)
//   normal flow     r = n^T B(x) w_C + rho_k n^T A(x) v_C - s              (rho_k per patch)
// A white-noise-jerk prior  int |d^2 v_B / dt^2|^2 dt / q_v  (and the same for w_B) keeps the
// splines well posed where the data are sparser than the knots.
//
// With clock offsets fixed, no robust loss and no tight coupling the problem is linear in the
// knots: the smoother then keeps the dense normal equations of the window, solves them directly
// and marginalises leaving knots by the Schur complement, which is exact (the result equals a
// batch solve of all the data). Otherwise the window is solved with Ceres (clock offsets as slow
// states, per-patch inverse depths, robust losses) and leaving knots are marginalised into a
// linear prior at the current estimate.
//
// Gyro bias. b_g is one 3-vector over the window, with the prior N(b_0, gyro_bias_prior_sigma^2)
// when the first gyro sample arrives, and a random walk between windows: each knot that leaves
// adds q_b^2 dt to its variance (q_b = gyro_bias_random_walk), an exact step of the Gaussian in
// information form (diffuse_block). The data observe it where something else measures w_B (the
// camera, or radars through their lever arms).
//
// Doppler scales. With estimate_doppler_scales each radar but the reference one has a scale
// state kappa = 1 / (1 + s) in its velocity (or Doppler) residuals, r = L (kappa v_S^ - ...)
// (both stay affine in the states, so the linear solver stays exact), with the prior
// N(1, doppler_scale_prior_sigma^2) and the walk like the bias's. Two radars that see the same
// v_B observe the ratio of their scales; a lever arm in rotation observes each absolutely. With
// estimate_doppler_biases each radar has beta = kappa b too, b its Doppler bias: a scan's fit
// then reads v_S^ = (1 + s) v_S - b g (g = bias_gain, mostly along the boresight), a Doppler
// (1 + s) d + b; two radars with different boresights tell b from v_B.
//
// Streaming: add measurements (in time order per stream; anything older than the window is
// refused), call update() when update_due(), take_output() for samples at the output rate once
// they leave the window (fixed-lag smoothed), twist_at() for any time up to the newest data.
// Memory and time per update are bounded by the window, for any sequence length.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <iosfwd>
#include <memory>
#include <string>
#include <vector>

#include "twist/est/loss.h"
#include "twist/est/measurements.h"
#include "twist/types.h"
#include "twist/io/options_fwd.h"


namespace twist::est {

enum class SmootherWeights { kCovariance, kFixed };
using SmootherLoss = RobustLoss;

struct SmootherOptions {
  TimeNs knot_spacing_ns = 20'000'000;   // dt of both splines; knot times are multiples of it
  int window_knots = 20;                 // active knots per spline; older ones are marginalised
  int history_knots = 200;               // marginalised knots kept for queries behind the window
  double update_rate_hz = 20.0;          // update_due() cadence in data time (0: always due)
  double output_rate_hz = 200.0;         // rate of take_output() samples (0: none)
  bool output_covariance = true;         // compute the 6x6 covariance of output samples
  SmootherWeights weights = SmootherWeights::kCovariance;  // front-end covariances or fixed
  double radar_weight = 400.0;           // kFixed: multiplies each radar velocity residual (then
  double angular_weight = 800.0;         //   output covariances are relative only); ditto angular
  double jerk_noise_linear = 3.0;        // sqrt PSD of white jerk on v_B, m/s^3/sqrt(Hz); 0: off
                                         // (3: the twins and agile profiles translate gently; on
                                         // simulated 1 s road data 3 / 10 / 30 gave 0.0082 / 0.0094 /
                                         // 0.0100 m/s linear AVE against 0.0091 of the front-end)
  double jerk_noise_angular = 1000.0;    // same for w_B, rad/s^3/sqrt(Hz); 0: off (at 100 the
                                         // spline could not follow a 30-40 rad/s random tumble
                                         // and the robust loss then dropped the measurements:
                                         // 8 / 22 rad/s AVE against 0.28 / 0.52 at 1000; the 10 s
                                         // twins moved by less than 0.001 rad/s)
  bool estimate_time_offsets = false;    // estimate the camera clock offset (radar clock = base);
                                         //   held until observable: 2 radar mounts, or flows + radar
  bool estimate_radar_time_offsets = false;  // also those of the radars but the reference one
  bool estimate_imu_time_offset = false; // also the IMU's: held until observable, against the
                                         //   camera on a held clock or two radar mounts
  int reference_radar = 0;               // its clock is the time base when offsets are estimated
  TimeNs time_offset_prior_sigma_ns = 10'000'000;  // prior on an estimated offset around its initial value
  bool tightly_coupled = false;          // accept Doppler and normal-flow residuals
  double inverse_depth_init = 0.2;       // 1/m, when a patch's depth cannot be solved for
  double inverse_depth_prior_sigma = 0.0;// 1/m, prior around the initial inverse depth; 0: none
  SmootherLoss loss = SmootherLoss::kNone;  // robust loss on the measurement residuals
  double loss_scale = 3.0;               // loss knee, in units of the whitened residual
  TimeNs max_gap_ns = 1'000'000'000;     // a longer silence restarts the smoother
  bool robust_irls = true;               // loosely coupled with a robust loss and the offsets
                                         // held: IRLS on the affine window instead of Ceres
                                         // (the same minimum; 1.6x less smoother work)
  int max_iterations = 20;               // Ceres (or IRLS) iterations per update (nonlinear cases)
  double function_tolerance = 1e-12;     // Ceres relative cost change to stop
  double observability_eps = 1e-10;      // eigenvalue of the scaled information deemed zero
  double max_sigma_angular = 1.0;        // rad/s: an output component with a larger standard
                                         //   deviation is NaN: the spline extrapolated it past
                                         //   its data (0: no limit; outputs with covariance)
  double max_sigma_linear = 10.0;        // m/s, the same for v_B; wide, since one radar alone
                                         //   gives v_y through the prior on w and its lever arm
                                         //   (nuScenes front radar: 1.5 to 2.5 m/s, and wanted)
  double gyro_bias_prior_sigma = 0.1;    // rad/s, prior on each gyro bias component at its first
                                         //   sample (and after a restart); 0: none, then a gyro
                                         //   alone leaves w_B and the bias unobserved
  double gyro_bias_random_walk = 1e-4;   // rad/s^2/sqrt(Hz), the bias's drift between windows
                                         //   (the pipeline takes the IMU calibration's, if stated)
  double accel_bias_prior_sigma = 0.2;   // m/s^2, prior on each accelerometer bias component at
                                         //   its first sample (the realistic MEMS turn-on 0.196)
  double accel_bias_random_walk = 6e-3;  // m/s^3/sqrt(Hz), its drift (the calibration's, if stated)
  double gravity_prior_sigma = 3.0;      // m/s^2, prior on gravity in B around -a_S of the first
                                         //   sample (still: exactly; moving: off by the motion)
  double gravity_random_walk = 0.01;     // m/s^2/sqrt(s): the integrated attitude's drift
  bool estimate_doppler_scales = false;  // estimate each radar's Doppler scale error: relative
                                         //   to the reference radar from any second radar;
                                         //   absolute from lever arms in rotation
  int doppler_scale_reference = 0;       // radar whose Doppler is the speed standard (scale held
                                         //   at 0); -1: none, every scale free within its prior
                                         //   (then the jerk prior, which a slower v_B lowers,
                                         //   pulls the common scale up: +14.6% on nuScenes)
  double doppler_scale_prior_sigma = 0.02;   // prior on each scale error around 0 (2%); 0: none
  double doppler_scale_random_walk = 0.0;    // 1/sqrt(s), the scales' drift; 0: constants
  bool estimate_doppler_biases = false;  // estimate each radar's Doppler bias (every radar: with
                                         //   two boresights the biases are told from v_B)
  double doppler_bias_prior_sigma = 0.1;     // m/s, prior on each bias around 0; 0: none
  double doppler_bias_random_walk = 0.0;     // m/s/sqrt(s), the biases' drift; 0: constants

  // True when the problem is linear in the knots (direct solve, exact marginalisation).
  bool linear() const {
    return !estimate_time_offsets && !estimate_radar_time_offsets && !estimate_imu_time_offset && !tightly_coupled &&
           loss == SmootherLoss::kNone;  // the Doppler scales keep it linear (kappa form)
  }
  static const io::Fields<SmootherOptions>& fields();  // YAML keys, units, comments, checks
  // Reads the keys present over the defaults; InputError "file:line: smoother.key: problem".
  static SmootherOptions from_yaml(const YAML::Node& node, const std::string& file = "options",
                                   const std::string& path = "smoother");
  void print(std::ostream& os, int indent = 0) const;  // YAML with comments, read back the same
  // Empty when usable, otherwise what is wrong ("smoother.key: problem").
  std::string validate() const;
};

// v_B and w_B at t with their joint covariance (order v, w). NaN where unobservable.
struct TwistEstimate {
  TimeNs t = 0;
  Vec3 v = Vec3::Constant(nan());
  Vec3 w = Vec3::Constant(nan());
  Mat6 cov = Mat6::Constant(nan());
  TwistSample sample() const { return {t, v, w, cov}; }
};

// Whether add() took a measurement, and why not.
struct Admission {
  bool accepted = true;
  std::string reason;
  explicit operator bool() const { return accepted; }
};

struct SmootherStats {
  long radar_velocities = 0;     // accepted, per kind
  long angular_velocities = 0;
  long doppler_detections = 0;
  long gyro_samples = 0;
  long accel_samples = 0;
  long normal_flows = 0;
  long rejected_old = 0;         // older than the window
  long rejected_invalid = 0;     // NaN, bad covariance, empty, ...
  long updates = 0;
  long marginalised_knots = 0;
  long restarts = 0;             // after a gap longer than max_gap_ns
  double update_seconds_total = 0.0;
  double update_seconds_max = 0.0;
  long solver_iterations = 0;    // Ceres or IRLS iterations (the nonlinear and robust windows)
  void print(std::ostream& os) const;
};

class FixedLagSmoother {
 public:
  // Throws std::invalid_argument with SmootherOptions::validate()'s reason.
  explicit FixedLagSmoother(const SmootherOptions& options);
  ~FixedLagSmoother();
  FixedLagSmoother(FixedLagSmoother&&) noexcept;
  FixedLagSmoother& operator=(FixedLagSmoother&&) noexcept;

  // Known clock offsets (a sample stamped t happened at t + offset on the body clock), e.g.
  // time_offset_ns of sequence.yaml; with estimate_time_offsets they are initial values. Set
  // them before the first add().
  void set_camera_time_offset(TimeNs offset_ns);
  void set_radar_time_offset(int radar, TimeNs offset_ns);
  void set_imu_time_offset(TimeNs offset_ns);
  double camera_time_offset_ns() const;          // current estimate
  double radar_time_offset_ns(int radar) const;
  double camera_time_offset_sigma_ns() const;    // NaN when not estimated
  double radar_time_offset_sigma_ns(int radar) const;
  double imu_time_offset_ns() const;
  double imu_time_offset_sigma_ns() const;

  Admission add(const RadarVelocityMeasurement& m);
  Admission add(const AngularVelocityMeasurement& m);
  Admission add(const GyroMeasurement& m);
  Admission add(const AccelMeasurement& m);  // after the gyro sample of its instant
  Admission add(const DopplerScanMeasurement& m);      // needs tightly_coupled
  Admission add(const NormalFlowPatchMeasurement& m);  // needs tightly_coupled

  // New data and 1 / update_rate_hz of data time since the last update.
  bool update_due() const;
  // Solves the window, emits the samples of leaving segments, marginalises leaving knots.
  void update();
  // update(), then emits every remaining sample up to the newest data (end of a sequence).
  void flush();
  // Samples at the output rate that are final (have left the window, or flush()).
  std::vector<TwistEstimate> take_output();

  bool has_estimate() const;
  // twist_at / estimate_at accept [query_begin_ns, query_end_ns]; both throw
  // std::out_of_range (saying the span) outside it or before the first update().
  TimeNs query_begin_ns() const;
  TimeNs query_end_ns() const;
  TwistSample twist_at(TimeNs t) const;
  TwistEstimate estimate_at(TimeNs t) const;  // covariance inside the active window, else NaN

  // The gyro bias estimate (rad/s) and its 1-sigma from the last solve; NaN before any gyro
  // sample, and on a component whose sigma the data have not brought below half the prior's
  // (then it is the prior's value, not an estimate).
  Vec3 gyro_bias() const;
  Vec3 gyro_bias_sigma() const;
  // The accelerometer bias (m/s^2) and gravity in B now (m/s^2, at the newest gyro sample), with
  // their 1-sigmas; NaN likewise (before any accelerometer sample, or not below half the prior).
  Vec3 accel_bias() const;
  Vec3 accel_bias_sigma() const;
  Vec3 gravity_body() const;
  // Radar `radar`'s Doppler scale error s (its Doppler reads (1 + s) times the range rate) and
  // its 1-sigma, from the last solve; NaN when not estimated, and s NaN while its sigma is not
  // below half the prior's. The reference radar's is 0 with sigma 0 (held).
  double doppler_scale(int radar) const;
  double doppler_scale_sigma(int radar) const;
  // Its Doppler bias b (m/s: it reads (1 + s) d + b) and 1-sigma, NaN likewise (no reference).
  double doppler_bias(int radar) const;
  double doppler_bias_sigma(int radar) const;

  const SmootherOptions& options() const;
  const SmootherStats& stats() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace twist::est
