// LIBS: twist_sim
// LABELS: unit
// Ground-truth optical flow from depth and twist, and the adaptive frame-time rule.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <random>
#include <sstream>

#include "twist/error.h"
#include "twist/camera.h"
#include "twist/sim/flow.h"

namespace twist::sim {
namespace {

CameraCalibration davis() {
  CameraCalibration K;
  K.width = 346;
  K.height = 260;
  K.fx = 280.0;
  K.fy = 281.5;  // not equal, so a swapped fx / fy shows
  K.cx = (K.width - 1) / 2.0 + 3.0;
  K.cy = (K.height - 1) / 2.0 - 2.0;
  return K;
}

// Pose of the camera at time t relative to its pose at 0 for a constant body twist (v, w):
// the SE(3) exponential, R = Exp(w t), p = V(w t) v t.
struct Motion {
  Vec3 v, w;
  Mat3 R(double t) const {
    const Vec3 phi = w * t;
    const double th = phi.norm();
    if (th < 1e-12) return Mat3::Identity();
    return Eigen::AngleAxisd(th, phi / th).toRotationMatrix();
  }
  Vec3 p(double t) const {
    const Vec3 phi = w * t;
    const double th = phi.norm();
    const Mat3 S = skew(phi);
    Mat3 V = Mat3::Identity();
    if (th > 1e-8) {
      V += (1 - std::cos(th)) / (th * th) * S + (th - std::sin(th)) / (th * th * th) * S * S;
    } else {
      V += 0.5 * S + S * S / 6.0;
    }
    return V * v * t;
  }
  // A static point (given in the camera frame at 0) seen from the camera at t.
  Vec3 in_camera(const Vec3& P0, double t) const { return R(t).transpose() * (P0 - p(t)); }
};

// A tilted plane n^T P = d (camera frame at 0): depth of pixel (x, y) seen from pose (R, p).
struct Plane {
  Vec3 n = Vec3(0.25, -0.15, -1.0).normalized();
  double d = -4.0;  // the plane is about 4 m ahead
  double depth(const CameraCalibration& K, const Mat3& R, const Vec3& p, double x, double y) const {
    const Vec3 ray_c((x - K.cx) / K.fx, (y - K.cy) / K.fy, 1.0);
    const double den = n.dot(R * ray_c);
    const double lam = (d - n.dot(p)) / den;
    return lam;  // the ray has z = 1 in C, so lambda is the depth z
  }
  std::vector<float> depth_map(const CameraCalibration& K, const Mat3& R, const Vec3& p) const {
    std::vector<float> z(static_cast<std::size_t>(K.width * K.height));
    for (int y = 0; y < K.height; ++y) {
      for (int x = 0; x < K.width; ++x) {
        z[static_cast<std::size_t>(y * K.width + x)] = static_cast<float>(depth(K, R, p, x, y));
      }
    }
    return z;
  }
};

Vec2 project(const CameraCalibration& K, const Vec3& P) {
  return {K.fx * P.x() / P.z() + K.cx, K.fy * P.y() / P.z() + K.cy};
}

// Exact input: the flow of every pixel equals the central finite difference of the projection
// of its 3-D point under the true rigid motion. Tolerance: the flow is stored as float
// (relative 2^-24 = 6e-8, allow 4e-7) plus the finite difference's truncation
// h^2 / 6 |u'''| (h = 1e-5 s: below 1e-6 px/s here) and round-off 1e-16 * 400 px / h.
TEST(SimFlow, MatchesFiniteDifferencesOfProjectedPoints) {
  const CameraCalibration K = davis();
  const Motion m{Vec3(0.8, -0.5, 1.7), Vec3(1.3, -2.1, 0.9)};
  const Plane plane;
  const std::vector<float> depth = plane.depth_map(K, Mat3::Identity(), Vec3::Zero());
  const FlowField f = ground_truth_flow(depth.data(), K, m.v, m.w);
  ASSERT_EQ(f.width, K.width);
  ASSERT_EQ(f.height, K.height);
  const double h = 1e-5;
  double worst = 0, mean_speed = 0;
  for (int y = 0; y < K.height; ++y) {
    for (int x = 0; x < K.width; ++x) {
      const double z = depth[f.index(x, y)];
      const Vec3 P0(z * (x - K.cx) / K.fx, z * (y - K.cy) / K.fy, z);
      const Vec2 fd = (project(K, m.in_camera(P0, h)) - project(K, m.in_camera(P0, -h))) / (2 * h);
      ASSERT_TRUE(f.valid(x, y));
      const double err = (f.at(x, y) - fd).norm();
      const double tol = 4e-7 * fd.norm() + 1e-5;
      ASSERT_LE(err, tol) << "pixel (" << x << ", " << y << "): flow " << f.at(x, y).transpose()
                          << ", finite differences " << fd.transpose();
      worst = std::max(worst, err);
      mean_speed += fd.norm();
    }
  }
  mean_speed /= double(K.width * K.height);
  EXPECT_GT(mean_speed, 100.0) << "the test must move pixels substantially";
  // The single-pixel form and the two max_flow forms agree with the field.
  const Vec2 one = pixel_flow(K, 17.0, 201.0, 1.0 / depth[f.index(17, 201)], m.v, m.w);
  EXPECT_LE((one - f.at(17, 201)).norm(), 1e-4);
  EXPECT_NEAR(max_flow(depth.data(), K, m.v, m.w), max_flow(f), 1e-3);
}

// With lens distortion (radtan and equidistant): the flow in distorted pixels equals the
// finite difference of the distorted projection of each pixel's 3-D point. Same tolerance
// as the pinhole case (float storage, h^2 truncation), plus 1e-4 px/s for the Newton
// inversion of the model in the table.
TEST(SimFlow, DistortedFlowMatchesFiniteDifferencesOfTheDistortedProjection) {
  const Motion m{Vec3(-0.6, 0.4, 1.2), Vec3(-0.9, 1.7, -0.6)};
  const Plane plane;
  for (const char* model : {"radtan", "equidistant"}) {
    CameraCalibration K = davis();
    K.distortion.model = model;
    K.distortion.coeffs = std::string(model) == "radtan"
                              ? std::vector<double>{-0.25, 0.06, 8e-4, -4e-4}
                              : std::vector<double>{0.02, -0.01, 0.004, -0.001};
    const CameraModel cam(K);
    const UndistortionTable table(cam);
    std::vector<float> depth(static_cast<std::size_t>(K.width * K.height), 0.0f);
    for (int y = 0; y < K.height; ++y) {
      for (int x = 0; x < K.width; ++x) {
        if (!table.valid(x, y)) continue;
        const Vec2 xn = table.normalised(x, y);
        const Vec3 ray(xn.x(), xn.y(), 1.0);
        depth[static_cast<std::size_t>(y * K.width + x)] = static_cast<float>(plane.d / plane.n.dot(ray));
      }
    }
    const FlowField f = ground_truth_flow(depth.data(), table, m.v, m.w);
    const double h = 1e-5;
    std::size_t checked = 0;
    for (int y = 0; y < K.height; ++y) {
      for (int x = 0; x < K.width; ++x) {
        if (!table.valid(x, y)) {
          ASSERT_FALSE(f.valid(x, y));
          continue;
        }
        const double z = depth[f.index(x, y)];
        const Vec2 xn = table.normalised(x, y);
        const Vec3 P0(z * xn.x(), z * xn.y(), z);
        const Vec2 fd = (*cam.project(m.in_camera(P0, h)) - *cam.project(m.in_camera(P0, -h))) / (2 * h);
        const double tol = 4e-7 * fd.norm() + 1e-4;
        ASSERT_LE((f.at(x, y) - fd).norm(), tol)
            << model << " pixel (" << x << ", " << y << "): " << f.at(x, y).transpose() << " vs "
            << fd.transpose();
        ++checked;
      }
    }
    EXPECT_GT(checked, std::size_t(K.width * K.height * 9 / 10)) << model;
    // The distortion matters: the pinhole formula is visibly wrong in the corners.
    const FlowField pin = ground_truth_flow(depth.data(), davis(), m.v, m.w);
    EXPECT_GT((pin.at(2, 2) - f.at(2, 2)).norm(), 10.0) << model;
  }
}

// Each term alone: pure rotation is independent of depth; pure translation along z is radial
// from the principal point and scales with 1 / z.
TEST(SimFlow, RotationAndTranslationTermsHaveTheirShapes) {
  const CameraCalibration K = davis();
  std::vector<float> near(static_cast<std::size_t>(K.width * K.height), 2.0f);
  std::vector<float> far(near.size(), 8.0f);
  const Vec3 w(0.3, -0.7, 1.1);
  const FlowField a = ground_truth_flow(near.data(), K, Vec3::Zero(), w);
  const FlowField b = ground_truth_flow(far.data(), K, Vec3::Zero(), w);
  for (std::size_t i = 0; i < a.u.size(); ++i) {
    ASSERT_EQ(a.u[i], b.u[i]);
    ASSERT_EQ(a.v[i], b.v[i]);
  }
  const Vec3 vz(0, 0, 2.0);  // forward: expansion, |flow| = fx * (2 / z) * |x_n|
  const FlowField e2 = ground_truth_flow(near.data(), K, vz, Vec3::Zero());
  const FlowField e8 = ground_truth_flow(far.data(), K, vz, Vec3::Zero());
  for (int y = 0; y < K.height; y += 7) {
    for (int x = 0; x < K.width; x += 7) {
      const Vec2 r(x - K.cx, y - K.cy);
      const Vec2 expect(r.x() * 2.0 / 2.0, r.y() * 2.0 / 2.0);  // fx x_n * vz / z = (u - cx) vz / z
      ASSERT_LE((e2.at(x, y) - expect).norm(), 1e-4 * (1 + expect.norm()));
      ASSERT_LE((e8.at(x, y) * 4.0 - e2.at(x, y)).norm(), 1e-4 * (1 + expect.norm()));
    }
  }
}

// Noisy input: depth with relative noise sigma. To first order the flow error is the
// translational flow times -dz/z, so (du / u_trans) / sigma is the (negated) unit normal noise:
// its RMS over N pixels is 1 within 5 / sqrt(2N) (sampling) + 3 sigma (second order).
TEST(SimFlow, DepthNoisePropagatesToFirstOrder) {
  const CameraCalibration K = davis();
  const Vec3 v(1.5, -0.4, 0.6), w(0.7, 0.2, -0.5);
  const Plane plane;
  const std::vector<float> depth = plane.depth_map(K, Mat3::Identity(), Vec3::Zero());
  const double sigma = 1e-3;
  std::mt19937 rng(7);
  std::normal_distribution<double> gauss;
  std::vector<float> noisy(depth.size());
  for (std::size_t i = 0; i < depth.size(); ++i) {
    noisy[i] = static_cast<float>(depth[i] * (1.0 + sigma * gauss(rng)));
  }
  const FlowField f0 = ground_truth_flow(depth.data(), K, v, w);
  const FlowField f1 = ground_truth_flow(noisy.data(), K, v, w);
  const FlowField ft = ground_truth_flow(depth.data(), K, v, Vec3::Zero());
  double s2 = 0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < depth.size(); ++i) {
    const Vec2 du(f1.u[i] - f0.u[i], f1.v[i] - f0.v[i]);
    const Vec2 ut(ft.u[i], ft.v[i]);
    if (ut.norm() < 50) continue;  // the ratio is ill-defined where translation is tiny
    s2 += std::pow(du.dot(ut) / ut.squaredNorm() / sigma, 2);
    ++n;
  }
  ASSERT_GT(n, 50000u);
  const double rms = std::sqrt(s2 / double(n));
  EXPECT_NEAR(rms, 1.0, 5.0 / std::sqrt(2.0 * double(n)) + 3 * sigma) << "n = " << n;
}

// Outlying depth: invalid pixels (0, negative, NaN) get NaN flow and drop out of max_flow;
// +inf (sky) is a valid point at infinity with the rotational flow only. Other pixels are
// untouched.
TEST(SimFlow, InvalidAndInfiniteDepth) {
  const CameraCalibration K = davis();
  const Vec3 v(0.5, 0.1, -0.3), w(0.2, 0.4, -0.1);
  std::vector<float> depth(static_cast<std::size_t>(K.width * K.height), 3.0f);
  const FlowField clean = ground_truth_flow(depth.data(), K, v, w);
  const std::size_t bad0 = 10, bad1 = 500, bad2 = 7000, sky = 12345;
  // The pixel with the largest flow becomes invalid: the max must come from the others.
  std::size_t arg = 0;
  double best = -1;
  for (std::size_t i = 0; i < clean.u.size(); ++i) {
    const double s = std::hypot(clean.u[i], clean.v[i]);
    if (s > best) {
      best = s;
      arg = i;
    }
  }
  depth[bad0] = 0.0f;
  depth[bad1] = -2.0f;
  depth[bad2] = std::numeric_limits<float>::quiet_NaN();
  depth[arg] = 0.0f;
  depth[sky] = std::numeric_limits<float>::infinity();
  const FlowField f = ground_truth_flow(depth.data(), K, v, w);
  const FlowField rot = ground_truth_flow(depth.data(), K, Vec3::Zero(), w);
  for (std::size_t i : {bad0, bad1, bad2, arg}) {
    EXPECT_TRUE(std::isnan(f.u[i]) && std::isnan(f.v[i])) << "pixel " << i;
  }
  EXPECT_FLOAT_EQ(f.u[sky], rot.u[sky]);
  EXPECT_FLOAT_EQ(f.v[sky], rot.v[sky]);
  double expect = 0;
  for (std::size_t i = 0; i < f.u.size(); ++i) {
    if (i == bad0 || i == bad1 || i == bad2 || i == arg || i == sky) continue;
    ASSERT_EQ(f.u[i], clean.u[i]);
    expect = std::max(expect, std::hypot(double(f.u[i]), double(f.v[i])));
  }
  expect = std::max(expect, std::hypot(double(f.u[sky]), double(f.v[sky])));
  EXPECT_NEAR(max_flow(f), expect, 1e-9 * expect);
  EXPECT_NEAR(max_flow(depth.data(), K, v, w), expect, 1e-5 * expect);
  EXPECT_LT(max_flow(f), best);
  // No valid pixel at all: zero flow, so the slowest frame rate.
  std::vector<float> none(depth.size(), 0.0f);
  EXPECT_EQ(max_flow(none.data(), K, v, w), 0.0);
}

TEST(SimFlow, BadInputIsRefusedWithAReason) {
  CameraCalibration K = davis();
  std::vector<float> depth(static_cast<std::size_t>(K.width * K.height), 1.0f);
  const Vec3 v(1, 0, 0), w(0, 0, 1);
  auto msg = [](auto&& f) {
    try {
      f();
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(msg([&] { ground_truth_flow(nullptr, K, v, w); }).find("null"), std::string::npos);
  EXPECT_NE(msg([&] { max_flow(nullptr, K, v, w); }).find("null"), std::string::npos);
  EXPECT_NE(msg([&] { ground_truth_flow(depth.data(), K, Vec3(NAN, 0, 0), w); }).find("v_C"),
            std::string::npos);
  EXPECT_NE(msg([&] { ground_truth_flow(depth.data(), K, v, Vec3(0, INFINITY, 0)); }).find("w_C"),
            std::string::npos);
  CameraCalibration bad = K;
  bad.fx = 0;
  EXPECT_NE(msg([&] { ground_truth_flow(depth.data(), bad, v, w); }).find("focal"), std::string::npos);
  bad = K;
  bad.width = 0;
  EXPECT_NE(msg([&] { ground_truth_flow(depth.data(), bad, v, w); }).find("size"), std::string::npos);
  bad = K;
  bad.cy = NAN;
  EXPECT_NE(msg([&] { ground_truth_flow(depth.data(), bad, v, w); }).find("principal"),
            std::string::npos);
  EXPECT_NE(msg([&] { next_frame_interval(NAN, AdaptiveSamplingOptions{}); }).find("NaN"),
            std::string::npos);
  AdaptiveSamplingOptions o;
  o.lambda_px = 0;
  EXPECT_NE(msg([&] { validate(o); }).find("lambda_px"), std::string::npos);
  o = {};
  o.dt_max_ns = o.dt_min_ns - 1;
  EXPECT_NE(msg([&] { validate(o); }).find("dt_max_ns"), std::string::npos);
  o = {};
  o.dt_min_ns = 0;
  EXPECT_NE(msg([&] { validate(o); }).find("dt_min_ns"), std::string::npos);
}

TEST(SimFlow, NextFrameIntervalIsLambdaOverFlowClamped) {
  AdaptiveSamplingOptions o;
  o.lambda_px = 0.5;
  o.dt_min_ns = 50'000;
  o.dt_max_ns = 4'000'000;
  EXPECT_EQ(next_frame_interval(1000.0, o), 500'000);   // 0.5 px / 1000 px/s
  EXPECT_EQ(next_frame_interval(3000.0, o), 166'666);   // floored: never above lambda
  EXPECT_EQ(next_frame_interval(1e6, o), o.dt_min_ns);  // clamped below
  EXPECT_EQ(next_frame_interval(1.0, o), o.dt_max_ns);  // clamped above
  EXPECT_EQ(next_frame_interval(0.0, o), o.dt_max_ns);  // static scene
  EXPECT_EQ(next_frame_interval(INFINITY, o), o.dt_min_ns);
  EXPECT_LE(next_frame_interval(3000.0, o) * 1e-9 * 3000.0, o.lambda_px);
}

// Adaptive sampling on a flight past a tilted plane with a constant twist: frame k+1 comes
// lambda / max|flow_k| after frame k. Every pixel's 3-D point, re-projected at frame k+1,
// moved by at most lambda plus the second-order term (1/2) dt^2 |flow'|, with flow' from the
// point's predicted flow at both frames (with a factor 2 of margin on that small term).
TEST(SimFlow, AdaptiveSamplingKeepsEveryPixelWithinLambda) {
  const CameraCalibration K = davis();
  const Motion m{Vec3(1.0, 0.3, 2.5), Vec3(0.8, -1.5, 2.0)};
  const Plane plane;
  AdaptiveSamplingOptions o;
  o.lambda_px = 0.5;
  o.dt_min_ns = 1'000;  // no clamping in this test: the rule itself is checked
  double t = 0, worst_ratio = 0;
  int frames = 0;
  for (; frames < 40; ++frames) {
    const Mat3 R0 = m.R(t);
    const Vec3 p0 = m.p(t);
    const std::vector<float> depth = plane.depth_map(K, R0, p0);
    const double fmax = max_flow(depth.data(), K, m.v, m.w);
    const TimeNs dt_ns = next_frame_interval(fmax, o);
    ASSERT_LT(dt_ns, o.dt_max_ns);
    const double dt = dt_ns * 1e-9, t1 = t + dt;
    const Mat3 R1 = m.R(t1);
    const Vec3 p1 = m.p(t1);
    for (int y = 0; y < K.height; y += 3) {
      for (int x = 0; x < K.width; x += 3) {
        const double z = depth[static_cast<std::size_t>(y * K.width + x)];
        const Vec3 Pc(z * (x - K.cx) / K.fx, z * (y - K.cy) / K.fy, z);
        const Vec3 X = R0 * Pc + p0;  // in the frame of the camera at 0
        const Vec3 P1 = R1.transpose() * (X - p1);
        const Vec2 u1 = project(K, P1);
        const double disp = (u1 - Vec2(x, y)).norm();
        const Vec2 f0 = pixel_flow(K, x, y, 1.0 / z, m.v, m.w);
        const Vec2 f1 = pixel_flow(K, u1.x(), u1.y(), 1.0 / P1.z(), m.v, m.w);
        const double bound = o.lambda_px + 2 * 0.5 * dt * (f1 - f0).norm() + 1e-9;
        ASSERT_LE(disp, bound) << "frame " << frames << " pixel (" << x << ", " << y << ")";
        worst_ratio = std::max(worst_ratio, disp / o.lambda_px);
      }
    }
    t = t1;
  }
  EXPECT_GT(worst_ratio, 0.9) << "the fastest pixel should move about lambda";
}

TEST(SimFlow, OptionsFromYamlRoundTripAndErrors) {
  AdaptiveSamplingOptions o;
  o.lambda_px = 0.25;
  o.dt_min_ns = 5'000;
  o.dt_max_ns = 2'000'000;
  const AdaptiveSamplingOptions r = AdaptiveSamplingOptions::from_yaml(YAML::Load(to_yaml(o)));
  EXPECT_EQ(r.lambda_px, o.lambda_px);
  EXPECT_EQ(r.dt_min_ns, o.dt_min_ns);
  EXPECT_EQ(r.dt_max_ns, o.dt_max_ns);
  std::ostringstream s;
  s << o;
  EXPECT_NE(s.str().find("lambda_px: 0.25"), std::string::npos);
  const AdaptiveSamplingOptions d = AdaptiveSamplingOptions::from_yaml(YAML::Load(""));
  EXPECT_EQ(d.lambda_px, AdaptiveSamplingOptions{}.lambda_px);

  auto err = [](const std::string& text) {
    try {
      AdaptiveSamplingOptions::from_yaml(YAML::Load(text), "sim.yaml");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(err("lambda_px: 0.5\nlamda: 2\n").rfind("sim.yaml:2: sampling.lamda: unknown key (known: lambda_px, dt_min_ns, dt_max_ns)", 0), 0u)
      << err("lambda_px: 0.5\nlamda: 2\n");
  EXPECT_EQ(err("lambda_px: fast\n").rfind("sim.yaml:1: sampling.lambda_px: expected a number, read 'fast'", 0), 0u)
      << err("lambda_px: fast\n");
  EXPECT_EQ(err("dt_min_ns: 100\ndt_max_ns: 10\n").rfind("sim.yaml:2: sampling.dt_max_ns: must be >=", 0), 0u)
      << err("dt_min_ns: 100\ndt_max_ns: 10\n");
  EXPECT_NE(err("[1, 2]").find("expected a map"), std::string::npos);
}

}  // namespace
}  // namespace twist::sim
