// Pipeline: the estimator as a stream (see pipeline.h for the order and batch contract).
#include <Eigen/SVD>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "twist/error.h"
#include "twist/est/pipeline.h"
#include "twist/wall_clock.h"

namespace twist::est {

namespace {

using Clock = WallClock;

std::string at_ns(TimeNs t) { return "t_ns " + std::to_string(t); }

// The radar front-end's refusals cover a bad scan's contents; these are the caller's mistakes
// that it cannot see: a radar the calibration does not have, ragged or non-finite data.
void check_scan(const RadarScan& s, std::size_t radars) {
  if (s.radar < 0 || static_cast<std::size_t>(s.radar) >= radars) {
    throw InputError("radar scan", at_ns(s.t),
                     "radar " + std::to_string(s.radar) + " is not one of the " + std::to_string(radars) +
                         " radars of the calibration");
  }
  if (s.doppler.size() != s.points.size() || (!s.snr_db.empty() && s.snr_db.size() != s.points.size())) {
    throw InputError("radar scan", at_ns(s.t),
                     std::to_string(s.points.size()) + " points but " + std::to_string(s.doppler.size()) +
                         " Doppler values and " + std::to_string(s.snr_db.size()) + " SNR values");
  }
  for (std::size_t i = 0; i < s.points.size(); ++i) {
    if (!s.points[i].allFinite() || !std::isfinite(s.doppler[i])) {
      throw InputError("radar scan", at_ns(s.t), "detection " + std::to_string(i) + " is not finite (NaN or inf)");
    }
  }
}

// Radar only: the components of w_B that the radars' lever arms determine at one instant. Each
// radar k observes rows of v_Sk = R_k^T v_B - R_k^T [t_k]x w_B (x, y of a 2-D radar, whose
// mounting height is dropped when it is level, as feed_scan does); w_i is determined when e_i
// (in the w block) is orthogonal to the null space of the stacked rows.
std::array<bool, 3> radar_observed_rotation(const std::vector<RadarCalibration>& radars) {
  Eigen::Matrix<double, Eigen::Dynamic, 6> M(0, 6);
  for (const auto& r : radars) {
    const Mat3 R = r.T_B_S.R();
    Vec3 t = r.T_B_S.t;
    if (level_2d(r)) t.z() = 0.0;
    Eigen::Matrix<double, 3, 6> A;
    A << R.transpose(), -R.transpose() * skew(t);
    const int rows = r.dims == 2 ? 2 : 3;
    M.conservativeResize(M.rows() + rows, Eigen::NoChange);
    M.bottomRows(rows) = A.topRows(rows);
  }
  std::array<bool, 3> obs{false, false, false};
  if (M.rows() == 0) return obs;
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(M, Eigen::ComputeFullV);
  const auto& sv = svd.singularValues();
  const double tol = 1e-9 * std::max(1.0, sv(0));
  const Eigen::MatrixXd& V = svd.matrixV();
  for (int i = 0; i < 3; ++i) {
    double in_null = 0.0;
    for (int c = 0; c < 6; ++c)
      if (c >= sv.size() || sv(c) <= tol) in_null += V(3 + i, c) * V(3 + i, c);
    obs[static_cast<std::size_t>(i)] = in_null < 1e-12;
  }
  return obs;
}

}  // namespace

Pipeline::Pipeline(const std::optional<CameraCalibration>& camera, const std::vector<RadarCalibration>& radars,
                   const EstimatorOptions& options, const std::optional<ImuCalibration>& imu)
    : options_(options), radars_(radars), camera_(camera) {
  if (options_.event_chunk == 0) throw InputError("pipeline options", "event_chunk", "must be positive");
  for (auto& r : radars_) {
    noise_unknown_.push_back(std::isnan(r.noise.doppler));
    if (!noise_unknown_.back()) r.noise.doppler = std::max(r.noise.doppler, options_.min_doppler_sigma);
  }
  noise_.assign(radars_.size(), DopplerNoiseTracker(options_.noise_memory_scans));
  if (options_.use_events && camera_) efe_.emplace(*camera_, options_.events);
  if (imu && options_.use_imu && options_.run_smoother) {
    imu_ = imu;
    // The stated sensor wins over the defaults; what is not stated falls back to the options.
    if (imu->gyro_bias_rw > 0) options_.smoother.gyro_bias_random_walk = imu->gyro_bias_rw;
    if (!(imu_->gyro_range > 0)) imu_->gyro_range = options_.gyro_range;
    const double density = imu->gyro_noise > 0 ? imu->gyro_noise : options_.gyro_noise;
    gyro_sigma_ = density * std::sqrt(imu->rate_hz);
    if (!(imu->gyro_noise > 0)) gyro_noise_.emplace();
    if (imu->acc_bias_rw > 0) options_.smoother.accel_bias_random_walk = imu->acc_bias_rw;
    accel_sigma_ = (imu->acc_noise > 0 ? imu->acc_noise : options_.accel_noise) * std::sqrt(imu->rate_hz);
  }
  if (options_.run_smoother) {
    smoother_.emplace(options_.smoother);
    if (camera_) smoother_->set_camera_time_offset(camera_->time_offset_ns);
    if (imu_) smoother_->set_imu_time_offset(imu_->time_offset_ns);
    for (std::size_t r = 0; r < radars_.size(); ++r)
      smoother_->set_radar_time_offset(static_cast<int>(r), radars_[r].time_offset_ns);
  }
  tight_ = smoother_ && options_.smoother.tightly_coupled;
  if (smoother_ && !efe_ && !imu_) {
    w_observed_ = radar_observed_rotation(radars_);
    const bool any3d = std::any_of(radars_.begin(), radars_.end(), [](const RadarCalibration& r) { return r.dims == 3; });
    prior_w_ = any3d ? Vec3::Zero() : Vec3(nan(), nan(), 0.0);
  }
  if (options_.calibrate_mount_yaw) mount_yaw_.emplace(radars_, options_.mount_yaw);
  cam_offset_ = camera_ ? camera_->time_offset_ns : 0;
  efe_period_ = s_to_ns(1.0 / std::max(options_.events.output_rate_hz, 1.0));
  last_scan_t_.assign(radars_.size(), std::numeric_limits<TimeNs>::min());
}

void Pipeline::check_feed(const char* what) const {
  if (finished_) throw std::logic_error(std::string("Pipeline: ") + what + " after finish()");
}

void Pipeline::feed_events(const Event* ev, std::size_t n) {
  check_feed("feed_events");
  if (!options_.use_events || n == 0) return;
  if (!efe_) throw InputError("events", "", "events fed to a pipeline whose calibration has no camera");
  std::size_t i = 0;
  while (i < n) {
    if (!batch_open_) {
      batch_open_ = true;
      // Tightly coupled, a batch spans one output period, so that every solve's flows reach the
      // smoother (the front-end hands over the latest solve's only).
      batch_end_ = tight_ ? ev[i].t + cam_offset_ + efe_period_ : std::numeric_limits<TimeNs>::max();
    }
    const std::size_t room = options_.event_chunk - since_chunk_;
    std::size_t end = i;
    while (end < n && end - i < room && ev[end].t + cam_offset_ < batch_end_) ++end;
    feed_event_batch(ev + i, end - i);
    i = end;
    if (since_chunk_ == options_.event_chunk) {
      since_chunk_ = 0;
      end_event_batch();
    } else if (i < n) {
      end_event_batch();  // the next event is past the period
    }
  }
}

void Pipeline::feed_event_batch(const Event* ev, std::size_t n) {
  if (n == 0) return;
  const auto t0 = Clock::now();
  efe_->add_events(ev, n);
  sum_.events += n;
  since_chunk_ += n;
  sum_.events_seconds += seconds_since(t0);
}

void Pipeline::end_event_batch() {
  if (!batch_open_) return;
  batch_open_ = false;
  const auto t0 = Clock::now();
  collect_angular();
  sum_.events_seconds += seconds_since(t0);
  drain_smoother(false);
}

void Pipeline::collect_angular() {
  if (tight_) {
    for (const auto& pm : efe_->take_flow_patches()) smoother_->add(pm);
  }
  for (const auto& e : efe_->take_estimates()) {
    if (!camera_started_) release_held(e.t + cam_offset_);
    front_ang_.push_back(e);
    ++sum_.angular_estimates;
    w_latest_ = e.value;
    w_latest_cov_ = e.cov;
    // Tightly coupled, the flows above carry this information already.
    if (smoother_ && !tight_) smoother_->add(efe_->angular_measurement(e));
    camera_started_ = true;
  }
  if (camera_started_) release_held(std::numeric_limits<TimeNs>::max());
}

// A radar measurement's stamp on the body clock: its stamp plus its radar's time_offset_ns, as
// the smoother places it.
TimeNs Pipeline::body_time(const RadarVelocityMeasurement& m) const {
  return m.t + radars_.at(static_cast<std::size_t>(m.radar)).time_offset_ns;
}

bool Pipeline::holding() const { return efe_ && !camera_started_ && options_.events.still.enabled; }

// Held at most as long as the front-end keeps quiet slices for its first estimates.
TimeNs Pipeline::hold_span() const {
  return s_to_ns(options_.events.still.backfill_slices / options_.events.output_rate_hz);
}

void Pipeline::add_radar(RadarVelocityMeasurement m) {
  if (!holding()) {
    smoother_->add(m);
    return;
  }
  held_radar_.push_back(std::move(m));
  release_held(body_time(held_radar_.back()) - hold_span());
}

// An IMU axis at its full scale `range` (> 0) is clipped: its value is a bound, not a
// measurement, so it becomes NaN (left out). Returns how many axes were.
static std::size_t leave_out_clipped(Vec3* x, double range) {
  std::size_t n = 0;
  for (int i = 0; i < 3; ++i) {
    if (range > 0 && std::abs((*x)[i]) >= range * (1.0 - 1e-9)) {
      (*x)[i] = nan();
      ++n;
    }
  }
  return n;
}

// A gyro sample as the smoother takes it: an axis at the full scale is left out, so w_B there
// comes from the camera.
void Pipeline::add_gyro(const ImuSample& s) {
  GyroMeasurement m;
  m.t = s.t;
  m.w_S = s.gyro;
  m.R_BS = imu_->T_B_S.R();
  sum_.gyro_saturated += leave_out_clipped(&m.w_S, imu_->gyro_range);
  m.cov = Mat3::Identity() * gyro_sigma_ * gyro_sigma_;
  if (gyro_noise_) {
    gyro_noise_->add(m.w_S);
    for (int i = 0; i < 3; ++i) {
      const double found = gyro_noise_->sigma(i);
      if (std::isfinite(found)) m.cov(i, i) = std::pow(std::max(found, options_.min_gyro_sigma), 2);
    }
  }
  if (!m.w_S.array().isFinite().any()) return;  // every axis clipped: nothing measured
  HeldImu h{m, std::nullopt};
  if (options_.use_accelerometer) {
    AccelMeasurement a;
    a.t = s.t;
    a.a_S = s.acc;
    a.T_B_S = imu_->T_B_S;
    a.cov = Mat3::Identity() * accel_sigma_ * accel_sigma_;
    sum_.accel_saturated += leave_out_clipped(&a.a_S, imu_->acc_range);
    // With an axis of the gyro clipped, w_B and the attitude the smoother carries are unknown:
    // the smoother would refuse the sample, so it is not given.
    if (a.a_S.array().isFinite().any() && m.w_S.allFinite()) h.accel = a;
  }
  if (!holding()) {
    add_imu(h);
    return;
  }
  held_gyro_.push_back(h);
  release_held(held_gyro_.back().gyro.t + imu_->time_offset_ns - hold_span());
}

void Pipeline::add_imu(const HeldImu& h) {
  if (smoother_->add(h.gyro)) ++sum_.gyro_fused;
  if (h.accel && smoother_->add(*h.accel)) ++sum_.accel_fused;
}

// Hands the held radar measurements and gyro samples at or before body time up_to to the
// smoother, oldest first.
void Pipeline::release_held(TimeNs up_to) {
  while (!held_radar_.empty() && body_time(held_radar_.front()) <= up_to) {
    smoother_->add(held_radar_.front());
    held_radar_.pop_front();
  }
  while (!held_gyro_.empty() && held_gyro_.front().gyro.t + imu_->time_offset_ns <= up_to) {
    add_imu(held_gyro_.front());
    held_gyro_.pop_front();
  }
}

void Pipeline::drain_smoother(bool final_flush) {
  if (!smoother_) return;
  const auto t0 = Clock::now();
  if (final_flush) {
    smoother_->flush();
  } else if (smoother_->update_due()) {
    smoother_->update();
  }
  for (const auto& s : smoother_->take_output()) {
    twist_.push_back(output_sample(s));
    ++sum_.twist_samples;
  }
  sum_.smoother_seconds += seconds_since(t0);
}

void Pipeline::feed_scan(const RadarScan& scan) {
  check_feed("feed_scan");
  if (!options_.use_radar) return;
  check_scan(scan, radars_.size());
  TimeNs& last = last_scan_t_[static_cast<std::size_t>(scan.radar)];
  if (scan.t < last) {
    throw InputError("radar scan", at_ns(scan.t),
                     "time goes back (radar " + std::to_string(scan.radar) + "'s previous scan at " +
                         std::to_string(last) + " ns)");
  }
  last = scan.t;
  // The events before the scan (body clock) end their batch first.
  end_event_batch();
  const std::size_t k = static_cast<std::size_t>(scan.radar);
  RadarCalibration rc = radars_[k];
  const TimeNs scan_t = scan.t + rc.time_offset_ns;
  const auto t0 = Clock::now();
  // A radar of unknown noise: its scans are gated with the scale its earlier scans showed (the
  // first one finds its own), and weighted with the scale that includes this scan.
  DopplerNoiseTracker& noise = noise_[k];
  if (noise_unknown_[k] && noise.has_estimate()) rc.noise.doppler = std::max(noise.sigma(), options_.min_doppler_sigma);
  // Scan k (in feed order) draws its RANSAC samples from seed + k.
  RadarEgoResult r = options_.radar_plain_lsq
                         ? estimate_radar_velocity_lsq(scan, rc, options_.radar)
                         : estimate_radar_velocity(scan, rc, options_.radar, options_.seed + sum_.scans);
  if (r.ok && noise_unknown_[k]) {
    noise.add(r.doppler_sigma * r.residual_scale, r.num_inliers);
    rc.noise.doppler = std::max(noise.sigma(), options_.min_doppler_sigma);
    // Without position noise every s_i is the Doppler noise, so the covariance scales with it.
    r.cov *= (rc.noise.doppler / r.doppler_sigma) * (rc.noise.doppler / r.doppler_sigma);
    r.doppler_sigma = rc.noise.doppler;
  }
  sum_.radar_seconds += seconds_since(t0);
  ++sum_.scans;
  if (r.ok) {
    ++sum_.scans_ok;
    if (mount_yaw_) {
      // A road vehicle's radars: their mounts' yaw found from each other (mount_yaw.h), applied
      // once determined well enough.
      mount_yaw_->add(k, scan_t, r.v_S.head<2>(), r.cov.topLeftCorner<2, 2>());
      if (mount_yaw_->sigma(k) <= options_.mount_yaw_sigma_max)
        rc.T_B_S.q = rc.T_B_S.q * Quat(Eigen::AngleAxisd(mount_yaw_->yaw(k), Vec3::UnitZ()));
    }
    // Radar only, a 2-D radar level in B: its mounting height is the one lever arm through
    // which roll and pitch rates move it in its plane, far too short against the extrinsics'
    // errors to measure them (on nuScenes it turned 0.1 m/s of mount error into 0.5 rad/s of
    // roll). Drop it: w_x, w_y stay unobserved (NaN), at an error of |w_xy| t_z in v_B.
    if (!efe_ && level_2d(rc)) rc.T_B_S.t.z() = 0.0;
    // front_linear: v_B = R v_S - w x t with the best w at hand and its covariance through the
    // lever arm, [t]x Sigma_w [t]x^T (see lever_arm_rate).
    Vec3 w;
    Mat3 Sw;
    lever_arm_rate(w, Sw);
    VectorEstimate vb = radar_to_body(scan_t, r.v_S, r.cov, rc.T_B_S, w);
    const Mat3 T = skew(rc.T_B_S.t);
    vb.cov += T * Sw * T.transpose();
    add_velocity_error(vb.value, vb.cov);
    front_lin_.push_back(vb);
    if (efe_ && vb.value.allFinite()) efe_->set_linear_velocity(scan_t, vb.value);
    if (smoother_ && !efe_) add_angular_prior(scan_t);
    if (tight_) {
      const DopplerScanMeasurement dm = doppler_measurement(scan, r, rc);
      if (!dm.points.empty()) smoother_->add(dm);
    } else if (smoother_) {
      add_radar(velocity_measurement(scan, r, rc));
    }
  } else {
    sum_.last_scan_refusal = r.reason;
  }
  drain_smoother(false);
}

// The angular rate for a scan's lever arm in front_linear, and its covariance: with a camera
// the event front-end's latest estimate (zero before the first); radar only, the smoother's
// newest estimate where the radars determine w_B, else 0 under the prior radar_only_angular_prior.
void Pipeline::lever_arm_rate(Vec3& w, Mat3& Sw) const {
  if (efe_) {
    w = w_latest_;
    Sw = w_latest_cov_.allFinite() ? w_latest_cov_ : Mat3::Zero();
    return;
  }
  const double sd = options_.radar_only_angular_prior;
  w.setZero();
  Sw = Mat3::Identity() * sd * sd;
  if (!smoother_ || !smoother_->has_estimate()) return;
  const TwistEstimate e = smoother_->estimate_at(smoother_->query_end_ns());
  for (int i = 0; i < 3; ++i) {
    const double var = e.cov(3 + i, 3 + i);
    if (w_observed_[static_cast<std::size_t>(i)] && std::isfinite(e.w[i]) && std::isfinite(var)) {
      w[i] = e.w[i];
      Sw(i, i) = var;
    }
  }
}

// Radar only, nothing measures w_B but the radars' lever arms: one radar cannot separate v_B
// from w_B at all. A zero-mean prior w ~ N(0, sigma^2) at every knot time keeps v_B finite with
// a covariance that carries the lever arm's share of the unknown rotation; where several radars
// do measure w_B it is the weaker by far. On the components the radars can move: w_z for 2-D
// radars (level in B), all three once one radar is 3-D.
void Pipeline::add_angular_prior(TimeNs t) {
  if (!(options_.radar_only_angular_prior > 0.0) || imu_) return;  // the gyro measures w_B
  const TimeNs dt = options_.smoother.knot_spacing_ns;
  // One prior per knot, each sqrt(1 s / dt) wider: the spline is smooth over many knots, so
  // together they hold w_B to the stated sigma over a second of data, not to sigma / sqrt(knots).
  const double sd = options_.radar_only_angular_prior * std::sqrt(1e9 / static_cast<double>(dt));
  const TimeNs first = (t / dt) * dt;
  if (next_prior_t_ < first - options_.smoother.window_knots * dt) next_prior_t_ = first;  // start, or after a gap
  for (; next_prior_t_ <= t; next_prior_t_ += dt) {
    AngularVelocityMeasurement m;
    m.t = next_prior_t_;
    m.w_C = prior_w_;
    m.cov = Mat3::Identity() * sd * sd;
    if (smoother_->add(m)) ++sum_.angular_priors;
  }
}

void Pipeline::feed_imu(const ImuSample* s, std::size_t n) {
  check_feed("feed_imu");
  for (std::size_t i = 0; i < n; ++i) {
    if (!s[i].gyro.allFinite() || !s[i].acc.allFinite())
      throw InputError("imu", at_ns(s[i].t), "sample is not finite (NaN or inf)");
    if (last_imu_t_ && s[i].t < *last_imu_t_) {
      throw InputError("imu", at_ns(s[i].t),
                       "time goes back (previous sample at " + std::to_string(*last_imu_t_) + " ns)");
    }
    last_imu_t_ = s[i].t;
    ++sum_.imu_samples;
    if (imu_) add_gyro(s[i]);
  }
}

void Pipeline::finish() {
  if (finished_) return;
  finished_ = true;
  end_event_batch();
  if (efe_) {
    const auto t0 = Clock::now();
    efe_->flush();
    collect_angular();
    sum_.events_seconds += seconds_since(t0);
  }
  if (smoother_) release_held(std::numeric_limits<TimeNs>::max());
  drain_smoother(true);
}

template <typename T>
static std::vector<T> take(std::vector<T>& v) {
  std::vector<T> out;
  out.swap(v);
  return out;
}

std::vector<VectorEstimate> Pipeline::take_linear() { return take(front_lin_); }
std::vector<VectorEstimate> Pipeline::take_angular() { return take(front_ang_); }
std::vector<TwistEstimate> Pipeline::take_twist() { return take(twist_); }

TwistSample Pipeline::twist_at(TimeNs t) const {
  if (!smoother_) throw std::logic_error("Pipeline::twist_at: no smoother runs (run_smoother is false)");
  TwistSample s = smoother_->twist_at(t);
  for (int i = 0; i < 3; ++i)
    if (!w_observed_[static_cast<std::size_t>(i)]) s.w[i] = nan();
  return s;
}

// Errors of a radar's velocity that scale with speed (its Doppler scale, its mount's yaw) persist
// from scan to scan: the smoother cannot average them away as it does the scans' noise, so they
// are not in its weights but are added to what it outputs, cov += (e |v|)^2 on each finite
// component of v (conservative with several radars, whose errors partly cancel).
void Pipeline::add_velocity_error(const Vec3& v, Mat3& cov) const {
  const double e = options_.radar_velocity_error;
  if (!(e > 0.0) || radars_.empty()) return;
  double speed2 = 0.0;
  for (int i = 0; i < 3; ++i)
    if (std::isfinite(v[i])) speed2 += v[i] * v[i];
  for (int i = 0; i < 3; ++i)
    if (std::isfinite(v[i])) cov(i, i) += e * e * speed2;
}

TwistEstimate Pipeline::output_sample(TwistEstimate e) const {
  Mat3 cv = e.cov.topLeftCorner<3, 3>();
  add_velocity_error(e.v, cv);
  e.cov.topLeftCorner<3, 3>() = cv;
  for (int i = 0; i < 3; ++i) {
    if (w_observed_[static_cast<std::size_t>(i)]) continue;
    e.w[i] = nan();
    e.cov.row(3 + i).setConstant(nan());
    e.cov.col(3 + i).setConstant(nan());
  }
  return e;
}

TimeNs Pipeline::query_begin_ns() const {
  if (!smoother_) throw std::logic_error("Pipeline::query_begin_ns: no smoother runs (run_smoother is false)");
  return smoother_->query_begin_ns();
}

TimeNs Pipeline::query_end_ns() const {
  if (!smoother_) throw std::logic_error("Pipeline::query_end_ns: no smoother runs (run_smoother is false)");
  return smoother_->query_end_ns();
}

EstimatorSummary Pipeline::summary() const {
  EstimatorSummary s = sum_;
  s.mount_yaw.clear();
  for (std::size_t k = 0; mount_yaw_ && k < radars_.size(); ++k) {
    if (!level_2d(radars_[k])) continue;
    const double sd = mount_yaw_->sigma(k);
    s.mount_yaw.push_back({radars_[k].name, mount_yaw_->yaw(k), sd, sd <= options_.mount_yaw_sigma_max});
  }
  s.doppler_noise.clear();
  for (std::size_t k = 0; k < radars_.size(); ++k)
    if (noise_unknown_[k]) s.doppler_noise.push_back({radars_[k].name, noise_[k].sigma(), noise_[k].scans()});
  if (efe_) {
    s.fits_attempted = efe_->stats().fits_attempted;
    s.fits_ok = efe_->stats().fits_ok;
    s.warm_starts_kept = efe_->stats().warm_starts_kept;
    s.still_estimates = efe_->stats().still_estimates;
  }
  if (smoother_) {
    s.smoother = smoother_->stats();
    if (imu_) {
      s.gyro_bias = smoother_->gyro_bias();
      s.gyro_bias_sigma = smoother_->gyro_bias_sigma();
      if (options_.use_accelerometer) {
        s.accel_bias = smoother_->accel_bias();
        s.accel_bias_sigma = smoother_->accel_bias_sigma();
      }
    }
    if (gyro_noise_)
      for (int i = 0; i < 3; ++i) s.gyro_noise_found[i] = gyro_noise_->sigma(i);
    const SmootherOptions& so = options_.smoother;
    if (so.estimate_time_offsets && camera_)
      s.time_offsets.push_back({"camera", smoother_->camera_time_offset_ns(), smoother_->camera_time_offset_sigma_ns()});
    if (so.estimate_imu_time_offset && imu_)
      s.time_offsets.push_back({"imu", smoother_->imu_time_offset_ns(), smoother_->imu_time_offset_sigma_ns()});
    if (so.estimate_doppler_scales || so.estimate_doppler_biases)
      for (std::size_t k = 0; k < radars_.size(); ++k) {
        const int i = static_cast<int>(k);
        s.doppler_scales.push_back({radars_[k].name, smoother_->doppler_scale(i), smoother_->doppler_scale_sigma(i),
                                    smoother_->doppler_bias(i), smoother_->doppler_bias_sigma(i)});
      }
    if (so.estimate_radar_time_offsets)
      for (std::size_t k = 0; k < radars_.size(); ++k)
        if (static_cast<int>(k) != so.reference_radar)
          s.time_offsets.push_back({"radar " + radars_[k].name, smoother_->radar_time_offset_ns(static_cast<int>(k)),
                                    smoother_->radar_time_offset_sigma_ns(static_cast<int>(k))});
  }
  return s;
}

}  // namespace twist::est
