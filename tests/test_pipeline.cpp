// LIBS: twist_pipeline
// LABELS: unit
// The estimator over a sequence folder (radar-only synthetic sequences; events are exercised by
// the e2e tests on simulated sequences), the radar-to-body conversion and twist integration.
#include <gtest/gtest.h>

#include <fstream>
#include <random>

#include "test_util.h"
#include "twist/error.h"
#include "twist/est/event_frontend.h"
#include "twist/est/pipeline.h"
#include "twist/frames.h"
#include "twist/io/sequence.h"
#include "twist/kinematics.h"

using namespace twist;
using namespace twist::est;
namespace fs = std::filesystem;

namespace {

// v_B(t) of the synthetic radar-only sequence.
Vec3 truth_v(double t) { return Vec3(2.0 + 0.5 * std::sin(t), -0.3 * std::cos(2 * t), 0.1 * t); }

// A radar-only sequence: static points around a radar at B's origin, d = -p_hat^T v_S, exact.
fs::path make_radar_sequence(const std::string& name, int dims, double outlier_fraction = 0.0) {
  const auto dir = test::temp_dir(name) / "seq";
  SequenceInfo info;
  info.duration_ns = 2 * kNsPerS;
  RadarCalibration rc;
  rc.name = "front";
  rc.dims = dims;
  rc.noise.doppler = 0.05;
  rc.noise.range = 0.05;
  rc.noise.azimuth = 0.005;
  rc.noise.elevation = 0.005;
  info.radars = {rc};
  io::write_sequence_info(dir / "sequence.yaml", info);
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> u(-1, 1), r(3, 40), z(0, 1);
  std::vector<RadarScan> scans;
  std::vector<GroundTruthSample> gt;
  for (TimeNs t = 0; t <= info.duration_ns; t += 50'000'000) {
    RadarScan s;
    s.t = t;
    const Vec3 v = truth_v(ns_to_s(t));
    for (int i = 0; i < 200; ++i) {
      const double az = 1.0 * u(rng), el = dims == 3 ? 0.25 * u(rng) : 0.0, range = r(rng);
      const Vec3 p = range * Vec3(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
      double d = -p.normalized().dot(dims == 3 ? v : Vec3(v.x(), v.y(), 0));
      // Outliers (moving objects, clutter): off by 1 to 4 m/s, far outside the inlier gate.
      if (z(rng) < outlier_fraction) d += (u(rng) > 0 ? 1 : -1) * (1.0 + 3.0 * z(rng));
      s.points.push_back(p);
      s.doppler.push_back(d);
      s.snr_db.push_back(20);
    }
    scans.push_back(s);
  }
  for (TimeNs t = 0; t <= info.duration_ns; t += 5'000'000) {
    GroundTruthSample g;
    g.t = t;
    g.v_B = truth_v(ns_to_s(t));
    gt.push_back(g);
  }
  io::write_radar_csv(dir / "radar.csv", scans);
  io::write_groundtruth_csv(dir / "groundtruth.csv", gt);
  return dir;
}

}  // namespace

TEST(Pipeline, RadarOnlyExactScansGiveExactFrontEnd) {
  const auto seq = make_radar_sequence("pipe_exact", 3);
  const auto out = seq.parent_path() / "est";
  EstimatorOptions opt;
  opt.progress = false;
  const auto sum = run_estimator(seq, out, opt);
  EXPECT_EQ(sum.scans, 41u);
  EXPECT_EQ(sum.scans_ok, 41u);
  const auto lin = io::read_vector_estimates(out / "front_linear.csv");
  ASSERT_EQ(lin.size(), 41u);
  for (const auto& e : lin) EXPECT_LT((e.value - truth_v(ns_to_s(e.t))).norm(), 1e-9) << e.t;
  EXPECT_FALSE(fs::exists(out / "front_angular.csv"));  // no events: no file, not an empty one
  // One radar cannot observe w_B: the smoother writes NaN for it, never a made-up zero.
  const auto tw = io::read_twist_csv(out / "twist.csv");
  ASSERT_GT(tw.size(), 300u);
  for (const auto& s : tw) {
    EXPECT_TRUE(std::isnan(s.w.x()) && std::isnan(s.w.y()) && std::isnan(s.w.z())) << s.t;
  }
  // The smoothed v_B follows the truth (a smooth signal sampled at 20 Hz, 20 ms knots).
  double worst = 0;
  for (const auto& s : tw) worst = std::max(worst, (s.v - truth_v(ns_to_s(s.t))).norm());
  EXPECT_LT(worst, 5e-3);
  EXPECT_TRUE(fs::exists(out / "trajectory_tum.txt"));
}

TEST(Pipeline, TwoDimensionalRadarMarksVzUnobservable) {
  const auto seq = make_radar_sequence("pipe_2d", 2);
  const auto out = seq.parent_path() / "est";
  EstimatorOptions opt;
  opt.progress = false;
  opt.run_smoother = false;
  run_estimator(seq, out, opt);
  const auto lin = io::read_vector_estimates(out / "front_linear.csv");
  ASSERT_EQ(lin.size(), 41u);
  for (const auto& e : lin) {
    const Vec3 v = truth_v(ns_to_s(e.t));
    EXPECT_NEAR(e.value.x(), v.x(), 1e-9);
    EXPECT_NEAR(e.value.y(), v.y(), 1e-9);
    EXPECT_TRUE(std::isnan(e.value.z()));
  }
  EXPECT_FALSE(fs::exists(out / "twist.csv"));
}

TEST(Pipeline, OutliersDoNotMoveTheFrontEnd) {
  const auto seq = make_radar_sequence("pipe_outliers", 3, 0.3);
  const auto out = seq.parent_path() / "est";
  EstimatorOptions opt;
  opt.progress = false;
  opt.run_smoother = false;
  run_estimator(seq, out, opt);
  for (const auto& e : io::read_vector_estimates(out / "front_linear.csv")) {
    EXPECT_LT((e.value - truth_v(ns_to_s(e.t))).norm(), 1e-9) << e.t;
  }
}

TEST(Pipeline, BadInputNamesTheFileAndWritesNothing) {
  const auto seq = make_radar_sequence("pipe_bad", 3);
  const auto out = seq.parent_path() / "est";
  std::ofstream(seq / "radar.csv", std::ios::app) << "1,0,1,2,3\n";
  EstimatorOptions opt;
  opt.progress = false;
  try {
    run_estimator(seq, out, opt);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find((seq / "radar.csv").string() + ":"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(out / "front_linear.csv"));
  fs::remove(seq / "radar.csv");
  EXPECT_THROW(run_estimator(seq, out, opt), InputError);  // nothing to estimate from
  EXPECT_THROW(run_estimator(seq.parent_path() / "missing", out, opt), InputError);
}

TEST(Pipeline, ConfigFileErrorsNameTheFile) {
  const auto dir = test::temp_dir("pipe_cfg");
  std::ofstream(dir / "c.yaml") << "pipeline:\n  use_radar: false\nradr:\n  x: 1\n";
  try {
    EstimatorOptions::from_yaml_file(dir / "c.yaml");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("c.yaml:3: unknown section 'radr'"), std::string::npos) << e.what();
  }
  std::ofstream(dir / "d.yaml") << "pipeline:\n  use_radar: false\n  run_smoother: false\n";
  const auto o = EstimatorOptions::from_yaml_file(dir / "d.yaml");
  EXPECT_FALSE(o.use_radar);
  EXPECT_FALSE(o.run_smoother);
  EXPECT_TRUE(o.use_events);
}

TEST(Pipeline, RadarToBodyWithLeverArm) {
  const Pose T_B_S{Quat(Eigen::AngleAxisd(0.3, Vec3::UnitZ())), Vec3(1.0, 0.5, 0.2)};
  const Vec3 v_B(3, -1, 0.5), w_B(0.1, -0.2, 0.7);
  // v_S = R_BS^T (v_B + w_B x t_BS) inverted.
  const Vec3 v_S = T_B_S.R().transpose() * (v_B + w_B.cross(T_B_S.t));
  const VectorEstimate e = radar_to_body(5, v_S, Mat3::Identity() * 0.01, T_B_S, w_B);
  EXPECT_LT((e.value - v_B).norm(), 1e-12);
  EXPECT_LT((e.cov - Mat3::Identity() * 0.01).norm(), 1e-15);
  // A 2-D radar mounted with yaw only: vz NaN stays in z alone.
  Vec3 v2 = v_S;
  v2.z() = nan();
  Mat3 c2 = Mat3::Identity() * 0.01;
  c2(2, 2) = nan();
  const VectorEstimate f = radar_to_body(5, v2, c2, T_B_S, w_B);
  EXPECT_TRUE(std::isnan(f.value.z()));
  EXPECT_TRUE(std::isfinite(f.value.x()) && std::isfinite(f.value.y()));
  EXPECT_TRUE(std::isfinite(f.cov(0, 1)));
}

// A solve's flows as smoother residuals: grouped by patch, stamped at their mean time, sigma the
// normal speed's (var(s) = n^T cov_g n / |g|^4) times the solve's sigma0, and only the inliers
// stamped after what an earlier window handed over.
TEST(Pipeline, FlowPatchesKeepNewInliersOnceWithScaledSigmas) {
  std::vector<FlowMeasurement> flows;
  for (int i = 0; i < 6; ++i) {
    FlowMeasurement f;
    f.t = 100 * (i + 1);
    f.x = Vec2(0.01 * i, -0.02 * i);
    f.g = Vec2(0.3, 0.4);  // |g| = 0.5: s = 2, n = (0.6, 0.8)
    f.cov_g = 1e-4 * Mat2::Identity();
    f.patch = i < 3 ? 7 : 9;
    flows.push_back(f);
  }
  const Pose T_B_C{Quat(Eigen::AngleAxisd(0.2, Vec3::UnitX())), Vec3(0.1, 0, 0)};
  const auto all = flow_patches(flows, T_B_C);
  ASSERT_EQ(all.size(), 2u);
  EXPECT_EQ(all[0].flows.size(), 3u);
  EXPECT_EQ(all[0].t, 200);  // mean of 100, 200, 300
  EXPECT_NEAR(all[0].flows[0].s, 2.0, 1e-12);
  EXPECT_LT((all[0].flows[0].n - Vec2(0.6, 0.8)).norm(), 1e-12);
  EXPECT_NEAR(all[0].flows[0].sigma, std::sqrt(1e-4 / std::pow(0.25, 2)), 1e-12);
  EXPECT_LT((all[1].T_B_C.t - T_B_C.t).norm(), 1e-15);
  // Flow 4 an outlier, everything up to t = 200 handed over before, sigma0 = 3.
  std::vector<std::uint8_t> inlier = {1, 1, 1, 1, 0, 1};
  const auto fresh = flow_patches(flows, T_B_C, &inlier, 3.0, 200);
  ASSERT_EQ(fresh.size(), 2u);
  EXPECT_EQ(fresh[0].flows.size(), 1u);  // flow 2 (t = 300)
  EXPECT_EQ(fresh[0].t, 300);
  EXPECT_EQ(fresh[1].flows.size(), 2u);  // flows 3 and 5
  EXPECT_EQ(fresh[1].t, 500);
  EXPECT_NEAR(fresh[1].flows[0].sigma, 3.0 * all[1].flows[0].sigma, 1e-12);
  // Nothing new: no patches at all.
  EXPECT_TRUE(flow_patches(flows, T_B_C, &inlier, 1.0, 600).empty());
}

TEST(Pipeline, IntegrateConstantTwistIsAHelix) {
  // Constant v_B, w_B = w e_z: a helix of radius |v_xy| / w about z.
  std::vector<TwistSample> tw;
  const Vec3 v(1.0, 0, 0.2), w(0, 0, 0.5);
  for (int i = 0; i <= 2000; ++i) tw.push_back({static_cast<TimeNs>(i) * 1'000'000, v, w});
  const auto poses = integrate_twist(tw);
  ASSERT_EQ(poses.size(), tw.size());
  const double T = 2.0, R = 1.0 / 0.5;
  const Vec3 expected(R * std::sin(0.5 * T), R * (1 - std::cos(0.5 * T)), 0.2 * T);
  EXPECT_LT((poses.back().T.t - expected).norm(), 1e-6);
  EXPECT_NEAR(Eigen::AngleAxisd(poses.back().T.q).angle(), 1.0, 1e-9);
}
