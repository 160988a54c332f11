// Pipeline: the estimator as a stream (see pipeline.h for the order and batch contract).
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

}  // namespace

Pipeline::Pipeline(const std::optional<CameraCalibration>& camera, const std::vector<RadarCalibration>& radars,
                   const EstimatorOptions& options)
    : options_(options), radars_(radars), camera_(camera) {
  if (options_.event_chunk == 0) throw InputError("pipeline options", "event_chunk", "must be positive");
  for (auto& r : radars_) r.noise.doppler = std::max(r.noise.doppler, options_.min_doppler_sigma);
  if (options_.use_events && camera_) efe_.emplace(*camera_, options_.events);
  if (options_.run_smoother) {
    smoother_.emplace(options_.smoother);
    if (camera_) smoother_->set_camera_time_offset(camera_->time_offset_ns);
    for (std::size_t r = 0; r < radars_.size(); ++r)
      smoother_->set_radar_time_offset(static_cast<int>(r), radars_[r].time_offset_ns);
  }
  tight_ = smoother_ && options_.smoother.tightly_coupled;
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
    front_ang_.push_back(e);
    ++sum_.angular_estimates;
    w_latest_ = e.value;
    // Tightly coupled, the flows above carry this information already.
    if (smoother_ && !tight_) smoother_->add(efe_->angular_measurement(e));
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
    twist_.push_back(s.sample());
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
  const RadarCalibration& rc = radars_[static_cast<std::size_t>(scan.radar)];
  const TimeNs scan_t = scan.t + rc.time_offset_ns;
  const auto t0 = Clock::now();
  // Scan k (in feed order) draws its RANSAC samples from seed + k.
  const RadarEgoResult r = options_.radar_plain_lsq
                               ? estimate_radar_velocity_lsq(scan, rc, options_.radar)
                               : estimate_radar_velocity(scan, rc, options_.radar, options_.seed + sum_.scans);
  sum_.radar_seconds += seconds_since(t0);
  ++sum_.scans;
  if (r.ok) {
    ++sum_.scans_ok;
    const VectorEstimate vb = radar_to_body(scan_t, r.v_S, r.cov, rc.T_B_S, w_latest_);
    front_lin_.push_back(vb);
    if (efe_ && vb.value.allFinite()) efe_->set_linear_velocity(scan_t, vb.value);
    if (tight_) {
      const DopplerScanMeasurement dm = doppler_measurement(scan, r, rc);
      if (!dm.points.empty()) smoother_->add(dm);
    } else if (smoother_) {
      smoother_->add(velocity_measurement(scan, r, rc));
    }
  } else {
    sum_.last_scan_refusal = r.reason;
  }
  drain_smoother(false);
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
std::vector<TwistSample> Pipeline::take_twist() { return take(twist_); }

TwistSample Pipeline::twist_at(TimeNs t) const {
  if (!smoother_) throw std::logic_error("Pipeline::twist_at: no smoother runs (run_smoother is false)");
  return smoother_->twist_at(t);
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
  if (smoother_) s.smoother = smoother_->stats();
  return s;
}

}  // namespace twist::est
