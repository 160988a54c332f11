// LIBS: twist_pipeline twist_io
// LABELS: unit
// The whole estimator on real radars: nuScenes scene-0061, five Continental ARS408s whose
// Doppler noise no data sheet states (shared/data/nuscenes-scene0061-5radars, README there),
// read by io::read_nuscenes and fed to the Pipeline, against the vehicle's gt. Skipped when the
// folder is absent. Bounds are the targets.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>

#include "fixtures.h"
#include "test_util.h"
#include "twist/est/pipeline.h"
#include "twist/est/radar_multi.h"
#include "twist/io/nuscenes.h"

using namespace twist;
using namespace twist::est;
using twist::test::gt_at;

namespace {

double median(std::vector<double> x) {
  if (x.empty()) return nan();
  std::sort(x.begin(), x.end());
  return x[x.size() / 2];
}

struct RadarRun {
  std::vector<TwistEstimate> twist;
  std::vector<VectorEstimate> linear;
  EstimatorSummary summary;
};

// The radars named (all when empty), radar only (with the vehicle's IMU when `imu`), in time
// order through the Pipeline.
RadarRun run(const io::NuscenesRecording& rec, const std::vector<std::string>& names, const EstimatorOptions& opt,
             bool imu = false) {
  std::vector<RadarCalibration> radars;
  std::vector<int> index(rec.info.radars.size(), -1);
  for (std::size_t k = 0; k < rec.info.radars.size(); ++k) {
    if (!names.empty() && std::find(names.begin(), names.end(), rec.info.radars[k].name) == names.end()) continue;
    index[k] = static_cast<int>(radars.size());
    radars.push_back(rec.info.radars[k]);
  }
  Pipeline p(std::nullopt, radars, opt, imu ? rec.info.imu : std::nullopt);
  RadarRun out;
  auto take = [&] {
    for (auto& e : p.take_twist()) out.twist.push_back(e);
    for (auto& e : p.take_linear()) out.linear.push_back(e);
  };
  std::size_t next_imu = 0;
  for (RadarScan s : rec.scans) {
    for (; imu && next_imu < rec.imu.size() && rec.imu[next_imu].t <= s.t; ++next_imu) p.feed_imu(&rec.imu[next_imu], 1);
    if (index[static_cast<std::size_t>(s.radar)] < 0) continue;
    s.radar = index[static_cast<std::size_t>(s.radar)];
    p.feed_scan(s);
    take();
  }
  p.finish();
  take();
  out.summary = p.summary();
  return out;
}

io::NuscenesRecording load_or_skip() {
  const auto dir = twist::test::shared_data("nuscenes-scene0061-5radars");
  if (dir.empty()) return {};
  return io::read_nuscenes(dir);
}

constexpr const char* kSkip =
    "shared/data/nuscenes-scene0061-5radars is absent (set TWIST_SHARED_DATA_DIR to the folder holding it)";

}  // namespace

// Issue targets: v_B (x, y) median error <= 0.10 m/s (goal 0.06), yaw-rate median error <= 0.02.
TEST(PipelineNuscenes, FiveRadarsGiveVelocityAndYawRate) {
  const auto rec = load_or_skip();
  if (rec.scans.empty()) GTEST_SKIP() << kSkip;
  EstimatorOptions opt = EstimatorOptions::vehicle();
  opt.progress = false;
  const RadarRun r = run(rec, {}, opt);
  ASSERT_EQ(r.summary.doppler_noise.size(), 5u);
  std::vector<double> ev, ew;
  double nees = 0;
  int nan_w_xy = 0;
  for (const auto& e : r.twist) {
    Vec3 v, w;
    if (!gt_at(rec.gt, e.t, v, w)) continue;
    ASSERT_TRUE(e.v.head<2>().allFinite() && std::isfinite(e.w.z())) << e.t;
    // 2-D radars see neither v_z nor roll and pitch rates: NaN, never a made-up value.
    EXPECT_TRUE(std::isnan(e.v.z()));
    nan_w_xy += std::isnan(e.w.x()) && std::isnan(e.w.y());
    ev.push_back((e.v.head<2>() - v.head<2>()).norm());
    ew.push_back(std::abs(e.w.z() - w.z()));
    Eigen::Vector3d d(e.v.x() - v.x(), e.v.y() - v.y(), e.w.z() - w.z());
    Eigen::Matrix3d C;
    C << e.cov(0, 0), e.cov(0, 1), e.cov(0, 5), e.cov(1, 0), e.cov(1, 1), e.cov(1, 5), e.cov(5, 0), e.cov(5, 1), e.cov(5, 5);
    nees += d.dot(C.inverse() * d);
  }
  ASSERT_GT(ev.size(), 3000u);
  std::printf("[ metric ] scene-0061, 5 radars, smoother: NEES of (vx, vy, wz) %.2f (3 dof); v_B p99 error %.3f m/s, max %.3f\n",
              nees / static_cast<double>(ev.size()), [&] { auto x = ev; std::sort(x.begin(), x.end()); return x[x.size() * 99 / 100]; }(),
              *std::max_element(ev.begin(), ev.end()));
  EXPECT_EQ(nan_w_xy, static_cast<int>(ev.size()));
  std::printf("[ metric ] scene-0061, 5 radars, smoother: v_B (x, y) median error %.3f m/s, yaw rate median error %.4f rad/s (%zu samples)\n",
              median(ev), median(ew), ev.size());
  for (const auto& n : r.summary.doppler_noise) std::printf("[ metric ]   %s: Doppler noise found %.3f m/s\n", n.radar.c_str(), n.doppler);
  EXPECT_LE(median(ev), 0.10);
  EXPECT_LE(median(ew), 0.02);
  for (const auto& y : r.summary.mount_yaw) {
    std::printf("[ metric ]   %s: mount yaw found %+.2f +- %.2f deg\n", y.radar.c_str(), y.yaw * 180 / M_PI, y.sigma * 180 / M_PI);
    EXPECT_TRUE(y.applied) << y.radar;
  }
  // Without the gt and without the mount calibration: how far each radar's own velocity is from
  // what the joint twist predicts at its stated mount, relative to speed. Speed-proportional
  // errors (Doppler scale, mount yaw) show here; the vehicle preset's radar_velocity_error (2%)
  // rests on these numbers (0.5-2.3%).
  EstimatorOptions plain_opt = opt;
  plain_opt.calibrate_mount_yaw = false;
  const RadarRun plain = run(rec, {}, plain_opt);
  for (std::size_t k = 0; k < rec.info.radars.size(); ++k) {
    const auto& rc = rec.info.radars[k];
    Vec3 t = rc.T_B_S.t;
    t.z() = 0;
    double s2 = 0;
    int m = 0;
    std::vector<double> rel;
    for (const auto& scan : rec.scans) {
      if (scan.radar != static_cast<int>(k)) continue;
      auto it = std::lower_bound(plain.twist.begin(), plain.twist.end(), scan.t, [](const TwistEstimate& e, TimeNs tt) { return e.t < tt; });
      if (it == plain.twist.end() || it->t - scan.t > 5'000'000) continue;
      RadarCalibration unk = rc;
      const auto fe = estimate_radar_velocity(scan, unk, {}, 7);
      if (!fe.ok) continue;
      const Vec3 vp = rc.T_B_S.R().transpose() * (Vec3(it->v.x(), it->v.y(), 0) + Vec3(0, 0, it->w.z()).cross(t));
      const double sp = vp.head<2>().norm();
      if (sp < 1.0) continue;
      const Eigen::Vector2d d = fe.v_S.head<2>() - vp.head<2>();
      s2 += d.squaredNorm() / (sp * sp) / 2;
      rel.push_back(d.norm() / sp / 1.1774);  // a 2-D Gaussian's |d| has median 1.1774 sigma
      ++m;
    }
    std::printf("[ metric ]   %s: rms velocity disagreement with the joint twist %.2f%% of speed per axis, robust %.2f%% (%d scans)\n", rc.name.c_str(), 100 * std::sqrt(s2 / m), 100 * median(rel), m);
  }
}

// Issue 20's target on real data: the vehicle's IMU and the 5 radars give a yaw-rate median
// error <= 0.01 rad/s and a v_B no worse than the radars alone. nuScenes states no gyro noise:
// the pipeline's gyro_noise (5e-3 rad/s/sqrt(Hz)) stands in.
TEST(PipelineNuscenes, ImuAndFiveRadarsGiveTheYawRateWithinOneHundredth) {
  const auto rec = load_or_skip();
  if (rec.scans.empty()) GTEST_SKIP() << kSkip;
  ASSERT_TRUE(rec.info.imu.has_value());
  ASSERT_GT(rec.imu.size(), 1000u);
  EstimatorOptions opt = EstimatorOptions::vehicle();
  opt.progress = false;
  auto errors = [&](const RadarRun& r, std::vector<double>* ev, std::vector<double>* ew) {
    for (const auto& e : r.twist) {
      Vec3 v, w;
      if (!gt_at(rec.gt, e.t, v, w)) continue;
      ev->push_back((e.v.head<2>() - v.head<2>()).norm());
      ew->push_back(std::abs(e.w.z() - w.z()));
    }
  };
  const RadarRun radar = run(rec, {}, opt);
  const RadarRun fused = run(rec, {}, opt, true);
  std::vector<double> ev0, ew0, ev, ew;
  errors(radar, &ev0, &ew0);
  errors(fused, &ev, &ew);
  ASSERT_GT(ev.size(), 3000u);
  EXPECT_EQ(fused.summary.gyro_fused, rec.imu.size());
  std::printf("[ metric ] scene-0061, IMU + 5 radars: v_B (x, y) median error %.3f m/s (radars alone %.3f), yaw rate "
              "median error %.4f rad/s (radars alone %.4f); gyro bias z %.4f +- %.4f rad/s\n",
              median(ev), median(ev0), median(ew), median(ew0), fused.summary.gyro_bias.z(),
              fused.summary.gyro_bias_sigma.z());
  EXPECT_LE(median(ew), 0.01);
  EXPECT_LE(median(ev), median(ev0));
  // The radars' lever arms observe the bias about z; roll and pitch rates only through the gyro.
  EXPECT_TRUE(std::isfinite(fused.summary.gyro_bias.z()));
}

// The alternative to the smoother: a joint multi-radar front-end (radar_multi) on the
// latest scan of every radar within 60 ms (each radar's noise found as the pipeline does, level
// mounts as the pipeline takes them). The smoother fuses the same scans with their times and a
// motion model; it must do at least as well on v_B and on the yaw rate.
TEST(PipelineNuscenes, SmootherBeatsTheJointMultiRadarFrontEnd) {
  const auto rec = load_or_skip();
  if (rec.scans.empty()) GTEST_SKIP() << kSkip;
  const std::size_t K = rec.info.radars.size();
  std::vector<DopplerNoiseTracker> noise(K);
  std::vector<std::optional<std::pair<TimeNs, SensorVelocity>>> latest(K);
  std::vector<double> ev_joint, ew_joint;
  std::uint64_t seed = 1;
  for (const auto& scan : rec.scans) {
    const std::size_t k = static_cast<std::size_t>(scan.radar);
    RadarCalibration rc = rec.info.radars[k];
    if (noise[k].has_estimate()) rc.noise.doppler = noise[k].sigma();
    RadarEgoResult r = estimate_radar_velocity(scan, rc, {}, seed++);
    if (!r.ok) continue;
    noise[k].add(r.doppler_sigma * r.residual_scale, r.num_inliers);
    rc.T_B_S.t.z() = 0.0;
    latest[k] = std::make_pair(scan.t, sensor_velocity(r, rc));
    std::vector<SensorVelocity> group;
    for (const auto& l : latest)
      if (l && scan.t - l->first <= 60'000'000) group.push_back(l->second);
    if (group.size() < 3) continue;
    const BodyVelocityResult b = body_velocity_from_radars(group);
    Vec3 v, w;
    if (!b.ok || !gt_at(rec.gt, scan.t, v, w)) continue;
    ev_joint.push_back((b.v_B.head<2>() - v.head<2>()).norm());
    ew_joint.push_back(std::abs(b.w_B.z() - w.z()));
  }
  EstimatorOptions opt = EstimatorOptions::vehicle();
  opt.progress = false;
  const RadarRun r = run(rec, {}, opt);
  std::vector<double> ev, ew;
  for (const auto& e : r.twist) {
    Vec3 v, w;
    if (!gt_at(rec.gt, e.t, v, w)) continue;
    ev.push_back((e.v.head<2>() - v.head<2>()).norm());
    ew.push_back(std::abs(e.w.z() - w.z()));
  }
  ASSERT_GT(ev_joint.size(), 1000u);
  std::printf("[ metric ] scene-0061, 5 radars: joint front-end (%zu solves) v_B median error %.3f m/s, yaw rate "
              "%.4f rad/s; smoother v_B %.3f m/s, yaw rate %.4f rad/s\n",
              ev_joint.size(), median(ev_joint), median(ew_joint), median(ev), median(ew));
  EXPECT_LE(median(ev), median(ev_joint));
  EXPECT_LE(median(ew), median(ew_joint));
}

// One radar alone cannot tell v_B from w_B through its lever arm: v_B rests on the documented
// prior on w and must come with a covariance that says so (issue target: NEES of the 2-D v_B
// within 0.5x to 2x its 2 degrees of freedom on the front radar alone); w_B stays NaN. Each
// radar alone is run: before, a side radar alone gave NaN in every row.
TEST(PipelineNuscenes, EachRadarAloneGivesFiniteVelocityWithItsCovariance) {
  const auto rec = load_or_skip();
  if (rec.scans.empty()) GTEST_SKIP() << kSkip;
  EstimatorOptions opt = EstimatorOptions::vehicle();
  opt.progress = false;
  for (const auto& radar : rec.info.radars) {
    const RadarRun r = run(rec, {radar.name}, opt);
    std::vector<double> ev;
    double nees = 0, nx = 0, ny = 0;
    int n = 0;
    for (const auto& e : r.twist) {
      Vec3 v, w;
      if (!gt_at(rec.gt, e.t, v, w)) continue;
      ASSERT_TRUE(e.v.head<2>().allFinite()) << radar.name << " " << e.t;
      ASSERT_TRUE(std::isnan(e.w.x()) && std::isnan(e.w.y()) && std::isnan(e.w.z())) << radar.name << " " << e.t;
      const Eigen::Vector2d d = e.v.head<2>() - v.head<2>();
      const Eigen::Matrix2d C = e.cov.topLeftCorner<2, 2>();
      ASSERT_TRUE(C.allFinite()) << radar.name << " " << e.t << "\n" << e.cov << "\n v " << e.v.transpose() << " w " << e.w.transpose();
      nees += d.dot(C.inverse() * d);
      nx += d.x() * d.x() / C(0, 0);
      ny += d.y() * d.y() / C(1, 1);
      ev.push_back(d.norm());
      ++n;
    }
    ASSERT_GT(n, 3000) << radar.name;
    std::printf("[ metric ] scene-0061, %-10s alone, smoother: v_B (x, y) median error %.3f m/s, NEES %.2f (2 dof, %d "
                "samples; x %.2f, y %.2f)\n",
                radar.name.c_str(), median(ev), nees / n, n, nx / n, ny / n);
    if (radar.name == "front") {
      EXPECT_GT(nees / n, 1.0);
      EXPECT_LT(nees / n, 4.0);
    }
  }
}
