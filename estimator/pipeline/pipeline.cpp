#include "twist/est/pipeline.h"

#include <yaml-cpp/yaml.h>

#include <chrono>
#include <cmath>
#include <iomanip>
#include <iostream>
#include <map>

#include "twist/error.h"
#include "twist/io/events.h"
#include "twist/io/options.h"

namespace twist::est {
namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

Mat3 exp_so3(const Vec3& phi) {
  const double a = phi.norm();
  if (a < 1e-12) return Mat3::Identity() + skew(phi);
  return Eigen::AngleAxisd(a, phi / a).toRotationMatrix();
}

class Progress {
 public:
  Progress(bool on, TimeNs t0, TimeNs t1) : on_(on && t1 - t0 > 2 * kNsPerS), t0_(t0), t1_(t1) {}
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

const io::Fields<EstimatorOptions>& EstimatorOptions::fields() {
  using S = EstimatorOptions;
  static const io::Fields<S> pipeline = io::Fields<S>()
      .value("use_radar", &S::use_radar, "", "run the radar front-end on radar.csv when present")
      .value("use_events", &S::use_events, "", "run the event front-end on the events when present")
      .value("run_smoother", &S::run_smoother, "", "fuse into twist.csv (false: front-ends only)")
      .value("radar_plain_lsq", &S::radar_plain_lsq, "", "baseline: plain least squares on every detection")
      .value("min_doppler_sigma", &S::min_doppler_sigma, "m/s", "floor of a radar's stated Doppler noise", io::ge(0))
      .value("event_chunk", &S::event_chunk, "", "events read per chunk (bounds memory)", io::ge(1))
      .value("seed", &S::seed, "", "RANSAC seed; scan k uses seed + k")
      .value("progress", &S::progress, "", "progress bar on stderr for long sequences");
  static const io::Fields<S> f = io::Fields<S>()
      .section("pipeline", pipeline, "what runs")
      .section("radar", &S::radar, RadarEgoOptions::fields(), "radar front-end (per scan)")
      .section("events", &S::events, EventFrontEndOptions::fields(), "event front-end")
      .section("smoother", &S::smoother, SmootherOptions::fields(), "continuous-time fixed-lag smoother");
  return f;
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
  os << "  events: " << events << " -> " << angular_estimates << " angular estimates\n";
  os << "  twist samples: " << twist_samples << "\n";
  if (smoother.updates) {
    os << "  smoother: " << smoother.updates << " updates, mean " << std::setprecision(3)
       << 1e3 * smoother.update_seconds_total / smoother.updates << " ms, max " << 1e3 * smoother.update_seconds_max
       << " ms; measurements " << smoother.radar_velocities << " radar + " << smoother.angular_velocities
       << " angular used, " << smoother.rejected_old + smoother.rejected_invalid << " rejected\n";
  }
  os << "  time: radar " << std::setprecision(3) << radar_seconds << " s, events " << events_seconds << " s, smoother "
     << smoother_seconds << " s, wall " << wall_seconds << " s";
  if (wall_seconds > 0) os << " (" << std::setprecision(3) << sequence_seconds / wall_seconds << "x real time)";
  os << "\n";
}

VectorEstimate radar_to_body(TimeNs t, const Vec3& v_S, const Mat3& cov_S, const Pose& T_B_S, const Vec3& w_B) {
  const Mat3 R = T_B_S.R();
  Vec3 v0 = v_S;
  Mat3 c0 = cov_S;
  bool unobs[3];
  for (int i = 0; i < 3; ++i) {
    unobs[i] = !std::isfinite(v_S[i]);
    if (unobs[i]) {
      v0[i] = 0;
      c0.row(i).setZero();
      c0.col(i).setZero();
    }
  }
  VectorEstimate e;
  e.t = t;
  e.value = R * v0 - w_B.cross(T_B_S.t);
  e.cov = R * c0 * R.transpose();
  for (int i = 0; i < 3; ++i) {
    for (int k = 0; k < 3; ++k) {
      if (unobs[k] && std::abs(R(i, k)) > 1e-12) {
        e.value[i] = nan();
        e.cov.row(i).setConstant(nan());
        e.cov.col(i).setConstant(nan());
      }
    }
  }
  return e;
}

std::vector<NormalFlowPatchMeasurement> flow_patches(const std::vector<FlowMeasurement>& flows, const Pose& T_B_C,
                                                     const std::vector<std::uint8_t>* inlier, double sigma_scale,
                                                     TimeNs after) {
  std::map<int, NormalFlowPatchMeasurement> by_patch;
  std::map<int, double> t_sum;
  for (std::size_t i = 0; i < flows.size(); ++i) {
    const auto& f = flows[i];
    if (f.t <= after || (inlier && (i >= inlier->size() || !(*inlier)[i]))) continue;
    const double g2 = f.g.squaredNorm();
    if (!(g2 > 0) || !std::isfinite(g2)) continue;
    NormalFlowObservation o;
    o.x = f.x;
    o.n = f.g / std::sqrt(g2);
    o.s = 1.0 / std::sqrt(g2);
    const double var = o.n.dot(f.cov_g * o.n) / (g2 * g2);
    o.sigma = sigma_scale * std::sqrt(std::max(var, 1e-12) / std::max(f.weight, 1e-6));
    auto& m = by_patch[f.patch];
    m.T_B_C = T_B_C;
    m.flows.push_back(o);
    t_sum[f.patch] += static_cast<double>(f.t);
  }
  std::vector<NormalFlowPatchMeasurement> out;
  for (auto& [patch, m] : by_patch) {
    m.t = static_cast<TimeNs>(t_sum[patch] / m.flows.size());
    out.push_back(std::move(m));
  }
  return out;
}

std::vector<StampedPose> integrate_twist(const std::vector<TwistSample>& twist) {
  std::vector<StampedPose> out;
  if (twist.empty()) return out;
  Mat3 R = Mat3::Identity();
  Vec3 p = Vec3::Zero();
  out.push_back({twist[0].t, {Quat(R), p}});
  for (std::size_t k = 1; k < twist.size(); ++k) {
    const double dt = ns_to_s(twist[k].t - twist[k - 1].t);
    Vec3 v = 0.5 * (twist[k].v + twist[k - 1].v), w = 0.5 * (twist[k].w + twist[k - 1].w);
    if (!v.allFinite()) v.setZero();
    if (!w.allFinite()) w.setZero();
    const Mat3 dR = exp_so3(w * dt);
    // Midpoint rule on the rotation: the velocity acts at the mid-interval orientation.
    p += R * exp_so3(0.5 * w * dt) * v * dt;
    R = R * dR;
    Eigen::JacobiSVD<Mat3> svd(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
    R = svd.matrixU() * svd.matrixV().transpose();
    out.push_back({twist[k].t, {Quat(R).normalized(), p}});
  }
  return out;
}

EstimatorSummary run_estimator(const fs::path& sequence_dir, const fs::path& out_dir, const EstimatorOptions& opt,
                               std::ostream* log) {
  const auto wall0 = Clock::now();
  EstimatorSummary sum;
  const io::SequencePaths paths = io::find_sequence(sequence_dir);
  SequenceInfo info = io::read_sequence_info(paths.yaml);
  for (auto& r : info.radars) r.noise.doppler = std::max(r.noise.doppler, opt.min_doppler_sigma);

  // --- inputs ---
  std::vector<RadarScan> scans;
  if (opt.use_radar && !paths.radar.empty()) {
    if (info.radars.empty()) throw InputError(paths.yaml.string(), "", "radar.csv exists but sequence.yaml defines no radars");
    scans = io::read_radar_csv(paths.radar, info.radars);
  }
  std::optional<io::EventReader> events;
  std::optional<EventFrontEnd> efe;
  if (opt.use_events && !paths.events.empty()) {
    if (!info.camera) throw InputError(paths.yaml.string(), "", "an event file exists but sequence.yaml has no camera");
    events.emplace(paths.events, info.camera->width, info.camera->height);
    efe.emplace(*info.camera, opt.events);
  }
  if (scans.empty() && !events) {
    throw InputError(paths.dir.string(), "", "nothing to estimate from: no radar.csv and no events (or both disabled)");
  }
  const bool smooth = opt.run_smoother;
  std::optional<FixedLagSmoother> smoother;
  if (smooth) {
    smoother.emplace(opt.smoother);
    if (info.camera) smoother->set_camera_time_offset(info.camera->time_offset_ns);
    for (std::size_t r = 0; r < info.radars.size(); ++r) smoother->set_radar_time_offset(static_cast<int>(r), info.radars[r].time_offset_ns);
  }
  const TimeNs cam_offset = info.camera ? info.camera->time_offset_ns : 0;
  const TimeNs efe_period = s_to_ns(1.0 / std::max(opt.events.output_rate_hz, 1.0));

  std::vector<VectorEstimate> front_lin, front_ang;
  std::vector<TwistSample> twist;
  Vec3 w_latest = Vec3::Zero();  // lever-arm term of a single radar: the latest angular estimate

  auto drain_smoother = [&](bool final_flush) {
    if (!smoother) return;
    const auto t0 = Clock::now();
    if (final_flush) {
      smoother->flush();
    } else if (smoother->update_due()) {
      smoother->update();
    }
    for (const auto& s : smoother->take_output()) twist.push_back(s.sample());
    sum.smoother_seconds += since(t0);
  };
  const bool tight = smoother && opt.smoother.tightly_coupled;
  std::uint64_t solves_seen = 0;
  TimeNs flows_until = std::numeric_limits<TimeNs>::min();
  auto take_angular = [&] {
    if (tight && efe->stats().estimates > solves_seen) {
      // The inlier flows of the latest solve become residuals of their own, each once: a solve's
      // window repeats the flows of the slices before its newest.
      solves_seen = efe->stats().estimates;
      const auto& flows = efe->last_flows();
      const auto& res = efe->last_result();
      const bool per_flow = res.inlier.size() == flows.size();
      for (const auto& pm : flow_patches(flows, info.camera->T_B_S, per_flow ? &res.inlier : nullptr,
                                         std::max(res.sigma0, 1.0), flows_until))
        smoother->add(pm);
      for (const auto& f : flows) flows_until = std::max(flows_until, f.t);
    }
    for (const auto& e : efe->take_estimates()) {
      front_ang.push_back(e);
      w_latest = e.value;
      // Tightly coupled, the flows above carry this information already.
      if (smoother && !tight) {
        AngularVelocityMeasurement m;
        m.t = e.t - cam_offset;  // the smoother applies the camera's offset itself
        m.R_BC = info.camera->T_B_S.R();
        m.w_C = m.R_BC.transpose() * e.value;
        // Each flow enters solve_slices consecutive solves (a sliding window), so consecutive
        // estimates share their data: the smoother gets each one's share of the information.
        m.cov = static_cast<double>(efe->options().solve_slices) * (m.R_BC.transpose() * e.cov * m.R_BC);
        smoother->add(m);
      }
    }
  };

  const TimeNs t_begin = std::min(scans.empty() ? INT64_MAX : scans.front().t, INT64_MAX);
  Progress progress(opt.progress && log, 0, std::max<TimeNs>(info.duration_ns, 1));
  (void)t_begin;

  std::vector<Event> buf;
  std::size_t buf_pos = 0;
  bool events_done = !events;
  std::size_t next_scan = 0;
  auto refill = [&] {
    if (events_done || buf_pos < buf.size()) return;
    buf_pos = 0;
    if (!events->read(buf, opt.event_chunk)) {
      events_done = true;
      buf.clear();
    }
  };

  while (true) {
    refill();
    const bool have_event = !events_done && buf_pos < buf.size();
    const bool have_scan = next_scan < scans.size();
    if (!have_event && !have_scan) break;
    const TimeNs scan_t = have_scan ? scans[next_scan].t + info.radars[scans[next_scan].radar].time_offset_ns : INT64_MAX;
    if (have_event && buf[buf_pos].t + cam_offset < scan_t) {
      // Feed the events up to the next scan (body clock); tightly coupled, one output period at
      // a time, so that every solve's flows reach the smoother.
      const TimeNs limit = tight ? std::min(scan_t, buf[buf_pos].t + cam_offset + efe_period) : scan_t;
      std::size_t end = buf_pos;
      while (end < buf.size() && buf[end].t + cam_offset < limit) ++end;
      const auto t0 = Clock::now();
      efe->add_events(buf.data() + buf_pos, end - buf_pos);
      sum.events += end - buf_pos;
      const TimeNs t_last = buf[end - 1].t + cam_offset;
      buf_pos = end;
      take_angular();
      sum.events_seconds += since(t0);
      progress.show(t_last);
      drain_smoother(false);
      continue;
    }
    // The scan.
    const RadarScan& scan = scans[next_scan];
    const RadarCalibration& rc = info.radars[scan.radar];
    const auto t0 = Clock::now();
    const RadarEgoResult r = opt.radar_plain_lsq ? estimate_radar_velocity_lsq(scan, rc, opt.radar)
                                                 : estimate_radar_velocity(scan, rc, opt.radar, opt.seed + next_scan);
    sum.radar_seconds += since(t0);
    ++sum.scans;
    if (r.ok) {
      ++sum.scans_ok;
      const VectorEstimate vb = radar_to_body(scan_t, r.v_S, r.cov, rc.T_B_S, w_latest);
      front_lin.push_back(vb);
      if (efe && vb.value.allFinite()) efe->set_linear_velocity(scan_t, vb.value);
      if (smoother) {
        RadarVelocityMeasurement m;
        m.t = scan.t;
        m.radar = scan.radar;
        m.v_S = r.v_S;
        m.cov = r.cov;
        m.T_B_S = rc.T_B_S;
        if (tight) {
          // Each inlier detection is a residual: d_i = -h_i^T v_S, sigma from DESIGN 2.1.
          DopplerScanMeasurement dm;
          dm.t = scan.t;
          dm.radar = scan.radar;
          dm.T_B_S = rc.T_B_S;
          const Vec3 v0 = r.v_S.allFinite() ? r.v_S : Vec3(r.v_S.x(), r.v_S.y(), 0.0);
          for (std::size_t i = 0; i < scan.size(); ++i) {
            if (i < r.inlier.size() && !r.inlier[i]) continue;
            dm.points.push_back(scan.points[i]);
            dm.doppler.push_back(scan.doppler[i]);
            dm.sigma.push_back(radar_residual_sigma(scan.points[i], v0, rc.noise));
          }
          if (!dm.points.empty()) smoother->add(dm);
        } else {
          smoother->add(m);
        }
      }
    } else {
      sum.last_scan_refusal = r.reason;
    }
    ++next_scan;
    progress.show(scan_t);
    drain_smoother(false);
  }
  if (efe) {
    const auto t0 = Clock::now();
    efe->flush();
    take_angular();
    sum.events_seconds += since(t0);
  }
  drain_smoother(true);
  progress.done();
  sum.angular_estimates = front_ang.size();
  sum.twist_samples = twist.size();
  if (smoother) sum.smoother = smoother->stats();

  // --- outputs: only complete files, only what the sequence can give ---
  fs::create_directories(out_dir);
  if (!scans.empty()) io::write_vector_estimates(out_dir / "front_linear.csv", front_lin);
  if (efe) io::write_vector_estimates(out_dir / "front_angular.csv", front_ang);
  if (smoother && !twist.empty()) {
    io::write_twist_csv(out_dir / "twist.csv", twist);
    io::write_tum(out_dir / "trajectory_tum.txt", integrate_twist(twist));
  }
  sum.wall_seconds = since(wall0);
  sum.sequence_seconds = ns_to_s(info.duration_ns);
  return sum;
}

}  // namespace twist::est
