// LIBS: twist_radar
// LABELS: unit
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <cstdio>
#include <random>
#include <sstream>

#include "twist/error.h"
#include "twist/est/radar_multi.h"
#include "twist/frames.h"

using namespace twist;
using namespace twist::est;

namespace {

constexpr double kDeg = M_PI / 180.0;

Pose mount(double yaw, double pitch, const Vec3& t) {
  Pose T;
  T.q = Quat(Eigen::AngleAxisd(yaw, Vec3::UnitZ()) * Eigen::AngleAxisd(pitch, Vec3::UnitY()));
  T.t = t;
  return T;
}

Vec3 sensor_v(const Pose& T, const Vec3& v_B, const Vec3& w_B) { return sensor_velocity(T.R(), T.t, v_B, w_B); }

// Three radars not on one line (front, left corner, right rear), as on a car or a drone rig.
std::vector<Pose> three_mounts() {
  return {mount(0.0, 0.05, Vec3(1.2, 0.0, 0.3)), mount(80 * kDeg, 0.0, Vec3(0.4, 0.8, 0.1)),
          mount(-120 * kDeg, -0.1, Vec3(-0.9, -0.6, 0.5))};
}

Mat3 random_spd(std::mt19937_64& rng, double scale) {
  std::normal_distribution<double> g(0.0, 1.0);
  Mat3 A;
  for (int i = 0; i < 9; ++i) A(i / 3, i % 3) = g(rng);
  return scale * scale * (A * A.transpose() / 3.0 + 0.2 * Mat3::Identity());
}

std::vector<SensorVelocity> exact(const std::vector<Pose>& mounts, const Vec3& v_B,
                                  const Vec3& w_B, double sd = 0.01) {
  std::vector<SensorVelocity> out;
  for (const Pose& T : mounts) {
    SensorVelocity s;
    s.T_B_S = T;
    s.v_S = sensor_v(T, v_B, w_B);
    s.cov = sd * sd * Mat3::Identity();
    out.push_back(s);
  }
  return out;
}

}  // namespace

TEST(RadarMulti, ThreeRadarsRecoverTheTwistExactly) {
  const Vec3 v_B(6.0, -0.7, 0.4), w_B(0.3, -0.5, 1.2);
  const auto r = body_velocity_from_radars(exact(three_mounts(), v_B, w_B));
  ASSERT_TRUE(r.ok) << r.reason;
  EXPECT_EQ(r.rank, 6);
  EXPECT_LT((r.v_B - v_B).norm(), 1e-9);
  EXPECT_LT((r.w_B - w_B).norm(), 1e-9);
  for (bool o : r.observable) EXPECT_TRUE(o);
  EXPECT_EQ(r.dof, 3);
  EXPECT_LT(r.chi2, 1e-12);
  EXPECT_FALSE(r.w_assumed_zero);
  EXPECT_TRUE(r.cov.allFinite());
}

// Two radars: a rotation about the line through both moves neither, so rank 5. With the line
// along y through B's origin that is w_y alone; the rest is exact.
TEST(RadarMulti, TwoRadarsLeaveTheBaselineRotationUnobservable) {
  const std::vector<Pose> mounts = {mount(30 * kDeg, 0.0, Vec3(0.0, 1.0, 0.0)),
                                    mount(-40 * kDeg, 0.1, Vec3(0.0, -1.0, 0.0))};
  const Vec3 v_B(3.0, 1.0, -0.2), w_B(0.2, 0.7, -0.4);
  const auto r = body_velocity_from_radars(exact(mounts, v_B, w_B));
  ASSERT_TRUE(r.ok) << r.reason;
  EXPECT_EQ(r.rank, 5);
  const std::array<bool, 6> expect = {true, true, true, true, false, true};
  EXPECT_EQ(r.observable, expect);
  EXPECT_LT((r.v_B - v_B).norm(), 1e-9);
  EXPECT_NEAR(r.w_B.x(), w_B.x(), 1e-9);
  EXPECT_NEAR(r.w_B.z(), w_B.z(), 1e-9);
  EXPECT_TRUE(std::isnan(r.w_B.y()));
  EXPECT_TRUE(std::isnan(r.cov(4, 4)) && std::isnan(r.cov(0, 4)));
  EXPECT_TRUE(std::isfinite(r.cov(0, 0)) && std::isfinite(r.cov(3, 5)));
  EXPECT_FALSE(r.note.empty());
  // The same line moved to x = 0.5, z = 0.2: rotating about it also moves B's origin, so
  // v_x and v_z mix with w_y and are unobservable too; v_y, w_x, w_z stay exact.
  const std::vector<Pose> off = {mount(30 * kDeg, 0.0, Vec3(0.5, 1.0, 0.2)),
                                 mount(-40 * kDeg, 0.1, Vec3(0.5, -1.0, 0.2))};
  const auto r2 = body_velocity_from_radars(exact(off, v_B, w_B));
  ASSERT_TRUE(r2.ok) << r2.reason;
  EXPECT_EQ(r2.rank, 5);
  const std::array<bool, 6> expect2 = {false, true, false, true, false, true};
  EXPECT_EQ(r2.observable, expect2);
  EXPECT_NEAR(r2.v_B.y(), v_B.y(), 1e-9);
  EXPECT_NEAR(r2.w_B.x(), w_B.x(), 1e-9);
  EXPECT_NEAR(r2.w_B.z(), w_B.z(), 1e-9);
}

TEST(RadarMulti, OneRadarNeedsTheAngularVelocity) {
  const Pose T = mount(0.2, 0.0, Vec3(3.4, 0.0, 0.5));
  const Vec3 v_B(8.0, 0.0, 0.0), w_B(0.0, 0.0, 0.3);
  const auto one = exact({T}, v_B, w_B);
  // Without w_B: w_B = 0 is assumed, which misses the lever arm w x t exactly.
  const auto r0 = body_velocity_from_radars(one);
  ASSERT_TRUE(r0.ok) << r0.reason;
  EXPECT_TRUE(r0.w_assumed_zero);
  EXPECT_NE(r0.note.find("w_B = 0"), std::string::npos);
  EXPECT_LT((r0.v_B - (v_B + w_B.cross(T.t))).norm(), 1e-9);
  EXPECT_TRUE(std::isnan(r0.w_B.x()));
  EXPECT_FALSE(r0.observable[5]);
  EXPECT_EQ(r0.rank, 3);
  // With w_B given: exact.
  const auto r1 = body_velocity_from_radars(one, KnownAngularVelocity{w_B, Mat3::Zero()});
  ASSERT_TRUE(r1.ok) << r1.reason;
  EXPECT_TRUE(r1.w_given);
  EXPECT_FALSE(r1.w_assumed_zero);
  EXPECT_LT((r1.v_B - v_B).norm(), 1e-9);
  EXPECT_EQ(r1.w_B, w_B);
  // And with w_B = 0 truly, the assumption is exact.
  const auto r2 = body_velocity_from_radars(exact({T}, v_B, Vec3::Zero()));
  EXPECT_LT((r2.v_B - v_B).norm(), 1e-9);
}

// 2-D radars in the plane z = 0 of B: each sees (vx, vy) of its mount, so two of them at
// different places give vx, vy and the yaw rate; vz, roll and pitch rates stay unobservable.
TEST(RadarMulti, TwoPlanarRadarsGivePlanarMotion) {
  std::vector<SensorVelocity> in;
  const Vec3 v_B(7.0, 0.3, 0.0), w_B(0.0, 0.0, 0.25);
  for (const Pose& T : {mount(0.0, 0.0, Vec3(3.4, 0.0, 0.0)), mount(1.5, 0.0, Vec3(-0.5, 0.9, 0.0))}) {
    SensorVelocity s;
    s.T_B_S = T;
    s.v_S = sensor_v(T, v_B, w_B);
    s.v_S.z() = nan();
    s.cov = Mat3::Identity() * 1e-4;
    s.cov.row(2).setConstant(nan());
    s.cov.col(2).setConstant(nan());
    s.vz_observable = false;
    in.push_back(s);
  }
  const auto r = body_velocity_from_radars(in);
  ASSERT_TRUE(r.ok) << r.reason;
  EXPECT_EQ(r.rank, 3);
  const std::array<bool, 6> expect = {true, true, false, false, false, true};
  EXPECT_EQ(r.observable, expect);
  EXPECT_NEAR(r.v_B.x(), v_B.x(), 1e-9);
  EXPECT_NEAR(r.v_B.y(), v_B.y(), 1e-9);
  EXPECT_NEAR(r.w_B.z(), w_B.z(), 1e-9);
  EXPECT_TRUE(std::isnan(r.v_B.z()));
  EXPECT_EQ(r.dof, 1);
}

// Gaussian noise on each v_S with its own covariance: the error covariance is the returned
// one (NEES chi-square(6) in its 95% interval; eigenvalues of the whitened sample covariance
// within 10%, > 4 sampling sigmas of sqrt(2 / M) = 2.2% for M = 4000).
TEST(RadarMulti, MonteCarloCovarianceIsConsistent) {
  std::mt19937_64 rng(5);
  std::normal_distribution<double> g(0.0, 1.0);
  const auto mounts = three_mounts();
  const Vec3 v_B(5.0, 1.0, -0.3), w_B(-0.4, 0.2, 0.9);
  std::vector<Mat3> C;
  for (int k = 0; k < 3; ++k) C.push_back(random_spd(rng, 0.05));
  const int M = 4000;
  double nees = 0.0;
  Mat6 S = Mat6::Zero();
  Mat6 P = Mat6::Zero();
  for (int m = 0; m < M; ++m) {
    auto in = exact(mounts, v_B, w_B);
    for (int k = 0; k < 3; ++k) {
      const Eigen::LLT<Mat3> llt(C[static_cast<std::size_t>(k)]);
      in[static_cast<std::size_t>(k)].v_S += llt.matrixL() * Vec3(g(rng), g(rng), g(rng));
      in[static_cast<std::size_t>(k)].cov = C[static_cast<std::size_t>(k)];
    }
    const auto r = body_velocity_from_radars(in);
    ASSERT_TRUE(r.ok) << r.reason;
    Vec6 e;
    e << r.v_B - v_B, r.w_B - w_B;
    nees += e.dot(r.cov.inverse() * e);
    S += e * e.transpose();
    P = r.cov;
  }
  nees /= M;
  S /= M;
  const double lo = 6.0 - 1.96 * std::sqrt(12.0 / M), hi = 6.0 + 1.96 * std::sqrt(12.0 / M);
  std::printf("[ metric ] 3 radars MC (M=%d): NEES %.4f in [%.4f, %.4f]\n", M, nees, lo, hi);
  EXPECT_GT(nees, lo);
  EXPECT_LT(nees, hi);
  const Eigen::GeneralizedSelfAdjointEigenSolver<Mat6> es(S, P);
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(es.eigenvalues()[i], 1.0, 0.10);
}

// A known w_B with an uncertainty: its covariance reaches v_B through the lever arm.
TEST(RadarMulti, GivenAngularVelocityUncertaintyIsPropagated) {
  std::mt19937_64 rng(6);
  std::normal_distribution<double> g(0.0, 1.0);
  const Pose T = mount(0.1, 0.0, Vec3(3.0, 0.5, 0.4));
  const Vec3 v_B(6.0, -0.5, 0.1), w_B(0.1, -0.2, 0.4);
  const Mat3 Cw = random_spd(rng, 0.05), Cv = random_spd(rng, 0.03);
  const int M = 4000;
  double nees = 0.0;
  for (int m = 0; m < M; ++m) {
    auto in = exact({T}, v_B, w_B);
    in[0].v_S += Eigen::LLT<Mat3>(Cv).matrixL() * Vec3(g(rng), g(rng), g(rng));
    in[0].cov = Cv;
    const Vec3 w_meas = w_B + Eigen::LLT<Mat3>(Cw).matrixL() * Vec3(g(rng), g(rng), g(rng));
    const auto r = body_velocity_from_radars(in, KnownAngularVelocity{w_meas, Cw});
    ASSERT_TRUE(r.ok) << r.reason;
    const Vec3 e = r.v_B - v_B;
    nees += e.dot(r.cov.topLeftCorner<3, 3>().inverse() * e);
  }
  nees /= M;
  const double lo = 3.0 - 1.96 * std::sqrt(6.0 / M), hi = 3.0 + 1.96 * std::sqrt(6.0 / M);
  std::printf("[ metric ] 1 radar + noisy w_B MC (M=%d): NEES %.4f in [%.4f, %.4f]\n", M, nees,
              lo, hi);
  EXPECT_GT(nees, lo);
  EXPECT_LT(nees, hi);
}

// End to end with the per-scan front-end: three radars scan a static world from one body
// twist; ego-velocity per radar, then the body twist, within its covariance.
TEST(RadarMulti, FromScansOfThreeRadars) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0), ur(3.0, 60.0);
  std::normal_distribution<double> g(0.0, 1.0);
  const auto mounts = three_mounts();
  const Vec3 v_B(4.0, -1.0, 0.5), w_B(0.3, -0.2, 0.6);
  RadarCalibration cal;
  cal.noise.doppler = 0.05;
  int trials = 200;
  double nees = 0.0;
  for (int t = 0; t < trials; ++t) {
    std::vector<SensorVelocity> in;
    for (std::size_t k = 0; k < mounts.size(); ++k) {
      cal.T_B_S = mounts[k];
      const Vec3 v_S = sensor_v(mounts[k], v_B, w_B);
      RadarScan scan;
      for (int i = 0; i < 150; ++i) {
        const double az = 60 * kDeg * u(rng), el = 15 * kDeg * u(rng), r = ur(rng);
        const Vec3 p(r * std::cos(el) * std::cos(az), r * std::cos(el) * std::sin(az),
                     r * std::sin(el));
        scan.points.push_back(p);
        // 25% movers / clutter
        scan.doppler.push_back(i % 4 == 0 ? 10.0 * u(rng)
                                          : -p.normalized().dot(v_S) + cal.noise.doppler * g(rng));
      }
      const auto ego = estimate_radar_velocity(scan, cal, {}, static_cast<std::uint64_t>(t));
      ASSERT_TRUE(ego.ok) << ego.reason;
      in.push_back(sensor_velocity(ego, cal));
    }
    const auto r = body_velocity_from_radars(in);
    ASSERT_TRUE(r.ok) << r.reason;
    Vec6 e;
    e << r.v_B - v_B, r.w_B - w_B;
    nees += e.dot(r.cov.inverse() * e);
  }
  nees /= trials;
  // 95% interval of the mean of 200 chi-square(6) draws.
  const double lo = 6.0 - 1.96 * std::sqrt(12.0 / trials), hi = 6.0 + 1.96 * std::sqrt(12.0 / trials);
  std::printf("[ metric ] scans -> 3 radars -> twist (%d trials): NEES %.3f in [%.3f, %.3f]\n",
              trials, nees, lo, hi);
  EXPECT_GT(nees, lo);
  EXPECT_LT(nees, hi);
}

// A radar whose velocity is wrong (a scan dominated by a moving truck, a bad extrinsic): the
// solution's chi2 flags the disagreement far beyond its chi-square(dof) quantile.
TEST(RadarMulti, InconsistentRadarShowsInChi2) {
  auto mounts = three_mounts();
  mounts.push_back(mount(180 * kDeg, 0.0, Vec3(-1.5, 0.0, 0.2)));
  const Vec3 v_B(5.0, 0.0, 0.0), w_B(0.0, 0.0, 0.2);
  auto in = exact(mounts, v_B, w_B, 0.05);
  std::mt19937_64 rng(8);
  std::normal_distribution<double> g(0.0, 0.05);
  for (auto& s : in) s.v_S += Vec3(g(rng), g(rng), g(rng));
  const auto good = body_velocity_from_radars(in);
  ASSERT_TRUE(good.ok);
  EXPECT_EQ(good.dof, 6);
  // chi-square(6) 0.999 quantile: 22.46
  EXPECT_LT(good.chi2, 22.46);
  in[3].v_S += Vec3(1.5, -0.8, 0.0);
  const auto bad = body_velocity_from_radars(in);
  ASSERT_TRUE(bad.ok);
  EXPECT_GT(bad.chi2, 22.46 * 10);
}

TEST(RadarMulti, BadInputIsRefused) {
  auto in = exact(three_mounts(), Vec3(1, 0, 0), Vec3::Zero());
  auto expect_refusal = [](const BodyVelocityResult& r, const std::string& what) {
    EXPECT_FALSE(r.ok);
    EXPECT_NE(r.reason.find(what), std::string::npos) << r.reason;
  };
  expect_refusal(body_velocity_from_radars({}), "no radar");
  auto a = in;
  a[1].v_S.x() = nan();
  expect_refusal(body_velocity_from_radars(a), "radar 1: non-finite");
  a = in;
  a[2].cov(1, 1) = -1.0;
  expect_refusal(body_velocity_from_radars(a), "radar 2: covariance is not symmetric positive");
  a = in;
  a[0].cov(0, 1) = 1e-3;  // not symmetric
  expect_refusal(body_velocity_from_radars(a), "radar 0: covariance");
  a = in;
  a[0].T_B_S.q.coeffs() << 0.0, 0.0, 0.0, 2.0;
  expect_refusal(body_velocity_from_radars(a), "radar 0: T_B_S");
  expect_refusal(body_velocity_from_radars(in, KnownAngularVelocity{Vec3(nan(), 0, 0), Mat3::Zero()}),
                 "not finite");
  expect_refusal(body_velocity_from_radars(in, KnownAngularVelocity{Vec3::Zero(), -Mat3::Identity()}),
                 "positive semi-definite");
  BodyVelocityOptions o;
  o.rank_tolerance = 0.0;
  expect_refusal(body_velocity_from_radars(in, {}, o), "rank_tolerance");
}

TEST(RadarMulti, OptionsYaml) {
  BodyVelocityOptions o;
  o.rank_tolerance = 1e-7;
  std::ostringstream a;
  o.print(a);
  const auto back = BodyVelocityOptions::from_yaml(YAML::Load(a.str()));
  EXPECT_EQ(back.rank_tolerance, 1e-7);
  EXPECT_THROW(BodyVelocityOptions::from_yaml(YAML::Load("rank_tol: 1")), InputError);
  EXPECT_THROW(BodyVelocityOptions::from_yaml(YAML::Load("rank_tolerance: x")), InputError);
  EXPECT_THROW(BodyVelocityOptions::from_yaml(YAML::Load("rank_tolerance: 2")), InputError);
}
