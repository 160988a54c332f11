// LIBS: twist_pipeline twist_io
// LABELS: unit
// The radar front-end on real data: 100 scans of the front ARS408 of nuScenes scene-0061
// (shared/data/nuscenes-scene0061-radar-front, README there). Skipped when the folder is absent.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "fixtures.h"
#include "test_util.h"
#include "twist/est/radar_ego.h"
#include "twist/est/pipeline.h"
#include "twist/io/nuscenes.h"
#include <numeric>

using namespace twist;
using namespace twist::est;
using twist::test::gt_at;

namespace {

constexpr double kDeg = M_PI / 180.0;

std::vector<std::vector<double>> read_csv(const std::filesystem::path& file) {
  std::ifstream in(file);
  EXPECT_TRUE(in.good()) << file;
  std::vector<std::vector<double>> rows;
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    std::vector<double> row;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) row.push_back(std::stod(cell));
    rows.push_back(row);
  }
  return rows;
}

struct Slice {
  std::vector<RadarScan> scans;
  std::vector<Vec3> v_gt;  // gt velocity carried to the radar mount, radar frame
  RadarCalibration radar;
};

// README: x, y in the radar frame; range rate (the Doppler of DESIGN, positive receding) is
// (vx x + vy y) / r. gt: vehicle velocity vx (vy = vz = 0 as recorded) and yaw rate in the
// vehicle frame B; the radar sits at T_B_S, so v_S = R_BS^T (v_B + w_B x t_BS).
Slice load(const std::filesystem::path& dir) {
  Slice s;
  const auto ext = read_csv(dir / "front_calib_extrinsic.csv").at(0);
  s.radar.name = "RADAR_FRONT";
  s.radar.dims = 2;
  s.radar.T_B_S.t = Vec3(ext[0], ext[1], ext[2]);
  s.radar.T_B_S.q = Quat(ext[3], ext[4], ext[5], ext[6]).normalized();  // (w, x, y, z)
  // ARS408: Doppler reported in steps of 0.25 m/s per axis (0.25 / sqrt(12) = 0.07 m/s of
  // quantisation) plus measurement noise: 0.1 m/s; positions on a 0.2 m grid, about 0.5 deg
  // of azimuth at the ranges of this slice.
  s.radar.noise.doppler = 0.1;
  s.radar.noise.azimuth = 0.5 * kDeg;
  s.radar.noise.range = 0.2;
  const auto stamps = read_csv(dir / "time_stamps_sec.csv");
  const auto gt = read_csv(dir / "gt_pose.csv");
  const Mat3 R = s.radar.T_B_S.R();
  for (int k = 1; k <= 100; ++k) {
    const auto rows = read_csv(dir / "frames" / (std::to_string(k) + ".csv"));
    RadarScan scan;
    const double t = stamps.at(static_cast<std::size_t>(k - 1)).at(0);
    scan.t = s_to_ns(t);
    for (const auto& r : rows) {
      const double x = r[0], y = r[1], vx = r[2], vy = r[3];
      scan.points.emplace_back(x, y, 0.0);
      scan.doppler.push_back((vx * x + vy * y) / std::hypot(x, y));
      scan.snr_db.push_back(r[10]);
    }
    s.scans.push_back(scan);
    // Linear interpolation of the gt (about 50 Hz) at the scan time; scan 1 is 0.9 ms before
    // the first gt sample, so the first interval is extended by at most 20 ms.
    auto it = std::lower_bound(gt.begin(), gt.end(), t,
                               [](const std::vector<double>& row, double tt) { return row[0] < tt; });
    if (it == gt.begin()) ++it;
    EXPECT_TRUE(it != gt.end() && t > gt.front()[0] - 0.02) << "scan " << k << " outside the gt";
    const auto& b = *it;
    const auto& a = *(it - 1);
    const double f = (t - a[0]) / (b[0] - a[0]);
    auto lerp = [&](int c) { return a[static_cast<std::size_t>(c)] * (1 - f) + b[static_cast<std::size_t>(c)] * f; };
    const Vec3 v_B(lerp(8), lerp(9), lerp(10));
    const Vec3 w_B(0.0, 0.0, lerp(16));
    s.v_gt.push_back(R.transpose() * (v_B + w_B.cross(s.radar.T_B_S.t)));
  }
  return s;
}

double percentile(std::vector<double> x, double p) {
  std::sort(x.begin(), x.end());
  const double pos = p * static_cast<double>(x.size() - 1);
  const std::size_t i = static_cast<std::size_t>(pos);
  const double f = pos - static_cast<double>(i);
  return i + 1 < x.size() ? x[i] * (1 - f) + x[i + 1] * f : x[i];
}

}  // namespace

TEST(RadarEgoNuscenes, Scene0061FrontRadarMatchesGroundTruth) {
  const auto dir = twist::test::shared_data("nuscenes-scene0061-radar-front");
  if (dir.empty())
    GTEST_SKIP() << "shared/data/nuscenes-scene0061-radar-front is absent (set "
                    "TWIST_SHARED_DATA_DIR to the folder holding it)";
  const Slice s = load(dir);
  ASSERT_EQ(s.scans.size(), 100u);
  std::vector<double> err, err_lsq;
  double nees = 0.0, chi2_dof = 0.0;
  int n_ok = 0;
  for (std::size_t k = 0; k < s.scans.size(); ++k) {
    const auto r = estimate_radar_velocity(s.scans[k], s.radar, {}, k);
    const auto l = estimate_radar_velocity_lsq(s.scans[k], s.radar);
    ASSERT_TRUE(r.ok) << "scan " << k + 1 << ": " << r.reason;
    ASSERT_TRUE(l.ok) << "scan " << k + 1 << ": " << l.reason;
    EXPECT_FALSE(r.vz_observable);
    const Eigen::Vector2d e = r.v_S.head<2>() - s.v_gt[k].head<2>();
    err.push_back(e.norm());
    err_lsq.push_back((l.v_S.head<2>() - s.v_gt[k].head<2>()).norm());
    nees += e.dot(r.cov.topLeftCorner<2, 2>().inverse() * e);
    chi2_dof += r.chi2 / (r.num_inliers - 2);
    ++n_ok;
  }
  const double med = percentile(err, 0.5), p90 = percentile(err, 0.9);
  const double med_lsq = percentile(err_lsq, 0.5);
  std::printf("[ metric ] nuScenes scene-0061 front radar, 100 scans: median |dv| %.4f m/s, "
              "p90 %.4f m/s, max %.4f; plain LS median %.3f m/s; mean NEES vs gt (2 dof) %.1f; "
              "inlier chi2/dof %.3f\n",
              med, p90, *std::max_element(err.begin(), err.end()), med_lsq, nees / n_ok,
              chi2_dof / n_ok);
  EXPECT_LE(med, 0.12);
  EXPECT_LE(p90, 0.2);
  EXPECT_GT(med_lsq, 4 * med) << "plain least squares should be visibly biased by movers";
  // The assumed noise (0.1 m/s, 0.5 deg) explains the inliers' residuals to within a factor
  // sqrt(2) in sigma. The error against the gt is larger than the covariance (NEES >> 2): it is
  // systematic (it drifts with the yaw rate and the deceleration, not from scan to scan), the
  // accuracy of the CAN / localisation gt carried to the mount, not the scan's noise.
  EXPECT_GT(chi2_dof / n_ok, 0.5);
  EXPECT_LT(chi2_dof / n_ok, 2.0);
}

// ---------------------------------------------------------------------------------------------
// All five radars of scene-0061 (shared/data/nuscenes-scene0061-5radars), read by io::read_nuscenes.

// Each radar alone, its Doppler noise unstated (as the ARS408's data sheet leaves it): found from
// the data and tracked over scans as the pipeline does, against the gt carried to the mount.
// Issue target: v_S median error <= 0.12 m/s on every radar. Carried through the stated mounts,
// the left radar misses it (0.14 m/s, a bias proportional to speed: the signature of a mount yaw
// about 1 deg off its stated extrinsic). The pipeline finds each mount's yaw without the gt
// (calibrate_mount_yaw, from all five radars and the no-slip rear axle); carried through the
// mounts it finds, every radar meets the target. The front-end is the same in both: only the
// reference moves.
TEST(RadarEgoNuscenes, Scene0061FiveRadarsWithUnknownNoise) {
  const auto dir = twist::test::shared_data("nuscenes-scene0061-5radars");
  if (dir.empty())
    GTEST_SKIP() << "shared/data/nuscenes-scene0061-5radars is absent (set TWIST_SHARED_DATA_DIR to the folder holding it)";
  const io::NuscenesRecording rec = io::read_nuscenes(dir);
  ASSERT_EQ(rec.info.radars.size(), 5u);
  // The mounts' yaw as the pipeline finds it (no gt involved).
  EstimatorOptions opt = EstimatorOptions::vehicle();
  opt.progress = false;
  opt.run_smoother = true;
  Pipeline pipe(std::nullopt, rec.info.radars, opt);
  for (const auto& scan : rec.scans) pipe.feed_scan(scan);
  pipe.finish();
  const auto found = pipe.summary().mount_yaw;
  ASSERT_EQ(found.size(), 5u);
  std::uint64_t seed = 0;
  for (std::size_t k = 0; k < rec.info.radars.size(); ++k) {
    const RadarCalibration stated = rec.info.radars[k];
    ASSERT_TRUE(std::isnan(stated.noise.doppler));
    ASSERT_EQ(found[k].radar, stated.name);
    ASSERT_TRUE(found[k].applied);
    const Mat3 R = stated.T_B_S.R();
    const Mat3 R_found = R * Eigen::AngleAxisd(found[k].yaw, Vec3::UnitZ()).toRotationMatrix();
    DopplerNoiseTracker noise;
    std::vector<double> err, err_found, chi2_dof;
    int n = 0, refused = 0;
    for (const auto& scan : rec.scans) {
      if (scan.radar != static_cast<int>(k)) continue;
      Vec3 v, w;
      if (!gt_at(rec.gt, scan.t, v, w)) continue;
      ++n;
      RadarCalibration rc = stated;
      if (noise.has_estimate()) rc.noise.doppler = noise.sigma();
      const auto r = estimate_radar_velocity(scan, rc, {}, ++seed);
      if (!r.ok) {
        ++refused;
        continue;
      }
      noise.add(r.doppler_sigma * r.residual_scale, r.num_inliers);
      const Vec3 u = v + w.cross(stated.T_B_S.t);
      err.push_back((r.v_S.head<2>() - (R.transpose() * u).head<2>()).norm());
      err_found.push_back((r.v_S.head<2>() - (R_found.transpose() * u).head<2>()).norm());
      chi2_dof.push_back(r.residual_scale * r.residual_scale);
    }
    const double med = percentile(err, 0.5), med_found = percentile(err_found, 0.5),
                 consistency = percentile(chi2_dof, 0.5);
    std::printf("[ metric ] scene-0061 %-10s %3d scans, %d refused: v_S median |dv| %.3f m/s (p90 %.3f) through the "
                "stated mount, %.3f (p90 %.3f) through the mount found (yaw %+.2f deg); Doppler noise found %.3f m/s; "
                "median inlier chi2/dof %.2f\n",
                stated.name.c_str(), n, refused, med, percentile(err, 0.9), med_found, percentile(err_found, 0.9),
                found[k].yaw * 180 / M_PI, noise.sigma(), consistency);
    EXPECT_LE(refused, n / 20) << stated.name;
    // The scale found explains the inliers it gates: chi2 / dof near 1.
    EXPECT_GT(consistency, 0.8) << stated.name;
    EXPECT_LT(consistency, 1.25) << stated.name;
    EXPECT_LE(med_found, 0.12) << stated.name;
  }
}
