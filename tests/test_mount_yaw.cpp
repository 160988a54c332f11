// LIBS: twist_radar
// LABELS: unit
// MountYawCalibrator on its own: scans of three radars at the same instants (no group timing
// error), so that exact velocities give the mounts' yaw to numerical precision; bad input is
// ignored, never fatal. The pipeline's test runs it on a whole simulated drive.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "twist/est/mount_yaw.h"

using namespace twist;
using namespace twist::est;

namespace {

constexpr double kDeg = M_PI / 180.0;

RadarCalibration mount(const char* name, const Vec3& t, double yaw, int dims = 2) {
  RadarCalibration r;
  r.name = name;
  r.dims = dims;
  r.T_B_S.t = t;
  r.T_B_S.q = Quat(Eigen::AngleAxisd(yaw, Vec3::UnitZ()));
  return r;
}

// The velocity a radar whose true mount is its stated one turned by `err` measures on a car
// with forward speed s and yaw rate wz (B at the rear axle: no side slip).
Eigen::Vector2d measured(const RadarCalibration& r, double err, double s, double wz) {
  const Mat3 R = r.T_B_S.R() * Eigen::AngleAxisd(err, Vec3::UnitZ()).toRotationMatrix();
  const Vec3 u = Vec3(s, 0, 0) + Vec3(0, 0, wz).cross(r.T_B_S.t);
  return (R.transpose() * u).head<2>();
}

}  // namespace

TEST(MountYaw, ExactSimultaneousScansGiveTheYawsToPrecision) {
  const std::vector<RadarCalibration> radars = {mount("front", {3.4, 0, 0.5}, 0), mount("left", {2.4, 0.8, 0.8}, 90 * kDeg),
                                                mount("rear", {-0.6, -0.6, 0.5}, -170 * kDeg)};
  const double err[] = {0.5 * kDeg, -1.0 * kDeg, 0.8 * kDeg};
  MountYawOptions opt;
  opt.group_sigma = 0.01;
  opt.group_window_ns = 1'000'000;  // only the scans of the same instant: no timing error at all
  MountYawCalibrator c(radars, opt);
  const Eigen::Matrix2d cov = 1e-4 * Eigen::Matrix2d::Identity();
  for (int i = 0; i < 400; ++i) {
    const double t = 0.05 * i, s = 6 + 2 * std::sin(0.4 * t), wz = 0.15 * std::sin(0.3 * t);
    for (std::size_t k = 0; k < 3; ++k) c.add(k, static_cast<TimeNs>(i) * 50'000'000, measured(radars[k], err[k], s, wz), cov);
  }
  // Gauss-Newton relinearises every group at each solve: the first groups, gathered while the
  // yaws were 1 deg off, weigh right at the end.
  for (std::size_t k = 0; k < 3; ++k) {
    EXPECT_NEAR(c.yaw(k) / kDeg, err[k] / kDeg, 1e-6) << radars[k].name;
    EXPECT_GT(c.sigma(k), 0.0);
  }
  // Two groups per instant (radar 1 joins radar 0, radar 2 joins both), less those whose worst
  // member was 5 sigma off while the yaws were still unknown.
  EXPECT_GT(c.groups(), 400);
}

TEST(MountYaw, NoisyScansStayWithinTheirSigma) {
  const std::vector<RadarCalibration> radars = {mount("front", {3.4, 0, 0.5}, 0), mount("left", {2.4, 0.8, 0.8}, 90 * kDeg),
                                                mount("rear", {-0.6, -0.6, 0.5}, -170 * kDeg)};
  const double err[] = {0.5 * kDeg, -1.0 * kDeg, 0.8 * kDeg};
  MountYawOptions opt;
  opt.group_sigma = 0.03;  // the noise below: the group's weights are then right
  opt.group_window_ns = 1'000'000;
  MountYawCalibrator c(radars, opt);
  std::mt19937_64 rng(5);
  std::normal_distribution<double> g(0, 1);
  const Eigen::Matrix2d cov = 1e-8 * Eigen::Matrix2d::Identity();
  for (int i = 0; i < 400; ++i) {
    const double t = 0.05 * i, s = 6 + 2 * std::sin(0.4 * t), wz = 0.15 * std::sin(0.3 * t);
    for (std::size_t k = 0; k < 3; ++k)
      c.add(k, static_cast<TimeNs>(i) * 50'000'000, measured(radars[k], err[k], s, wz) + 0.03 * Eigen::Vector2d(g(rng), g(rng)), cov);
  }
  // Scans join up to three groups each, so the sigma is optimistic by up to sqrt(3): 5 sigma
  // of that.
  for (std::size_t k = 0; k < 3; ++k)
    EXPECT_NEAR(c.yaw(k), err[k], 5 * std::sqrt(3.0) * c.sigma(k)) << radars[k].name << " sigma " << c.sigma(k) / kDeg;
}

TEST(MountYaw, BadInputIsIgnoredAndOneRadarGivesNothing) {
  const std::vector<RadarCalibration> radars = {mount("front", {3.4, 0, 0.5}, 0), mount("left", {2.4, 0.8, 0.8}, 90 * kDeg),
                                                mount("tilted", {0, 0, 1}, 0, 3)};
  MountYawCalibrator c(radars);
  const Eigen::Matrix2d cov = 1e-4 * Eigen::Matrix2d::Identity();
  for (int i = 0; i < 200; ++i) {
    const TimeNs t = static_cast<TimeNs>(i) * 50'000'000;
    c.add(0, t, measured(radars[0], 0.01, 7, 0.1), cov);  // one radar alone: no group
    c.add(2, t, Eigen::Vector2d(7, 0), cov);               // a 3-D radar: not calibrated
    c.add(7, t, Eigen::Vector2d(7, 0), cov);               // no such radar
    c.add(1, t - 10 * kNsPerS, Eigen::Vector2d(nan(), 0), cov);  // NaN
  }
  EXPECT_EQ(c.groups(), 0);
  for (std::size_t k = 0; k < 3; ++k) {
    EXPECT_TRUE(std::isnan(c.yaw(k))) << k;
    EXPECT_TRUE(std::isnan(c.sigma(k))) << k;
  }
  EXPECT_TRUE(std::isnan(c.yaw(9)));
}
