// LIBS: twist_core opencv_calib3d
// LABELS: unit
// Camera models against OpenCV (an independent implementation of the same models), Newton
// undistortion round trips, analytic Jacobians against central differences, the per-pixel
// table and refusals of bad calibrations.
#include <gtest/gtest.h>

#include <opencv2/calib3d.hpp>
#include <random>

#include "twist/camera.h"
#include "twist/error.h"

using namespace twist;

namespace {

CameraCalibration davis(const std::string& model, std::vector<double> coeffs) {
  CameraCalibration c;
  c.width = 240;
  c.height = 180;
  // The Event Camera Dataset's DAVIS240C calibration (radtan), reused for every model.
  c.fx = 199.092366542;
  c.fy = 198.82882047;
  c.cx = 132.192071378;
  c.cy = 110.712660011;
  c.distortion.model = model;
  c.distortion.coeffs = std::move(coeffs);
  return c;
}

const std::vector<double> kRadTan = {-0.368436311798, 0.150947243557, -0.000296130534385,
                                     -0.000759431726241, 0.0};
const std::vector<double> kRadTanK3 = {-0.28, 0.07, 0.0012, -0.0009, 0.01};
const std::vector<double> kFisheye = {0.012, -0.004, 0.0021, -0.0007};

// OpenCV's projection of a normalised point (Z = 1).
Vec2 opencv_pixel(const CameraCalibration& c, const Vec2& xn) {
  std::vector<cv::Point3d> p = {{xn.x(), xn.y(), 1.0}};
  std::vector<cv::Point2d> out;
  cv::Matx33d K(c.fx, 0, c.cx, 0, c.fy, c.cy, 0, 0, 1);
  cv::Vec3d r(0, 0, 0), t(0, 0, 0);
  if (c.distortion.model == "equidistant") {
    cv::Vec4d d(c.distortion.coeffs[0], c.distortion.coeffs[1], c.distortion.coeffs[2],
                c.distortion.coeffs[3]);
    cv::fisheye::projectPoints(p, out, r, t, K, d);
  } else {
    std::vector<double> d = c.distortion.coeffs;
    if (d.empty()) d.assign(5, 0.0);
    cv::projectPoints(p, r, t, K, d, out);
  }
  return {out[0].x, out[0].y};
}

std::vector<Vec2> grid_in_view(const CameraModel& cam) {
  // Normalised points whose pixels lie in (or just around) the image.
  std::vector<Vec2> pts;
  for (int i = 0; i <= 12; ++i)
    for (int j = 0; j <= 10; ++j)
      pts.emplace_back(-0.62 + 1.2 * i / 12.0, -0.52 + 1.0 * j / 10.0);
  return pts;
}

}  // namespace

TEST(Camera, PinholeProjectsByTheFormula) {
  const CameraModel cam(davis("none", {}));
  const Vec3 p(0.4, -0.3, 2.0);
  const auto u = cam.project(p);
  ASSERT_TRUE(u);
  EXPECT_NEAR(u->x(), 199.092366542 * 0.2 + 132.192071378, 1e-12);
  EXPECT_NEAR(u->y(), 198.82882047 * -0.15 + 110.712660011, 1e-12);
  EXPECT_FALSE(cam.project(Vec3(0.1, 0.1, -1.0)));
  EXPECT_FALSE(cam.project(Vec3(0.1, 0.1, 0.0)));
}

TEST(Camera, DistortionMatchesOpenCV) {
  for (const auto& c : {davis("none", {}), davis("radtan", kRadTan), davis("radtan", kRadTanK3),
                        davis("radtan", {0.1, -0.02, 0.001, 0.002}),
                        davis("equidistant", kFisheye)}) {
    const CameraModel cam(c);
    double worst = 0;
    for (const Vec2& xn : grid_in_view(cam)) {
      const Vec2 ours = cam.normalised_to_pixel(xn);
      worst = std::max(worst, (ours - opencv_pixel(c, xn)).norm());
    }
    EXPECT_LT(worst, 1e-9) << c.distortion.model;
  }
}

TEST(Camera, UndistortInvertsDistort) {
  for (const auto& c : {davis("radtan", kRadTan), davis("radtan", kRadTanK3),
                        davis("equidistant", kFisheye)}) {
    const CameraModel cam(c);
    for (const Vec2& xn : grid_in_view(cam)) {
      const auto back = cam.undistort(cam.distort(xn));
      ASSERT_TRUE(back) << c.distortion.model << " at " << xn.transpose();
      EXPECT_LT((*back - xn).norm(), 1e-12) << c.distortion.model;
      const auto from_px = cam.pixel_to_normalised(cam.normalised_to_pixel(xn));
      ASSERT_TRUE(from_px);
      EXPECT_LT((*from_px - xn).norm(), 1e-12);
    }
  }
}

TEST(Camera, UndistortAgreesWithOpenCVUndistortPoints) {
  const auto c = davis("radtan", kRadTan);
  const CameraModel cam(c);
  cv::Matx33d K(c.fx, 0, c.cx, 0, c.fy, c.cy, 0, 0, 1);
  std::vector<cv::Point2d> px, und;
  for (int y = 0; y < c.height; y += 20)
    for (int x = 0; x < c.width; x += 20) px.emplace_back(x, y);
  // OpenCV's fixed-point iteration is approximate; ask for many iterations.
  cv::undistortPoints(px, und, K, c.distortion.coeffs, cv::noArray(), cv::noArray(),
                      cv::TermCriteria(cv::TermCriteria::COUNT, 200, 0));
  for (std::size_t i = 0; i < px.size(); ++i) {
    const auto xn = cam.pixel_to_normalised(Vec2(px[i].x, px[i].y));
    ASSERT_TRUE(xn);
    EXPECT_NEAR(xn->x(), und[i].x, 1e-7);
    EXPECT_NEAR(xn->y(), und[i].y, 1e-7);
  }
}

TEST(Camera, JacobianMatchesCentralDifferences) {
  for (const auto& c : {davis("none", {}), davis("radtan", kRadTan), davis("radtan", kRadTanK3),
                        davis("equidistant", kFisheye)}) {
    const CameraModel cam(c);
    auto pts = grid_in_view(cam);
    pts.emplace_back(0.0, 0.0);  // the equidistant model's series branch
    pts.emplace_back(1e-9, -2e-9);
    for (const Vec2& xn : pts) {
      const Mat2 J = cam.pixel_jacobian(xn);
      Mat2 Jn;
      const double h = 1e-6;
      for (int k = 0; k < 2; ++k) {
        Vec2 d = Vec2::Zero();
        d[k] = h;
        Jn.col(k) = (cam.normalised_to_pixel(xn + d) - cam.normalised_to_pixel(xn - d)) / (2 * h);
      }
      EXPECT_LT((J - Jn).norm(), 1e-6 * J.norm()) << c.distortion.model << " " << xn.transpose();
    }
  }
}

TEST(Camera, TableHoldsUndistortedPositionsAndTransfersGradients) {
  const CameraModel cam(davis("radtan", kRadTan));
  const UndistortionTable table(cam);
  ASSERT_EQ(table.width(), 240);
  ASSERT_EQ(table.height(), 180);
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> ux(0, 239), uy(0, 179);
  std::normal_distribution<double> n01;
  for (int k = 0; k < 200; ++k) {
    const int x = ux(rng), y = uy(rng);
    ASSERT_TRUE(table.valid(x, y));
    const Vec2 xn = table.normalised(x, y);
    EXPECT_LT((cam.normalised_to_pixel(xn) - Vec2(x, y)).norm(), 1e-9);
    // A time surface t(x_n) = c^T x_n seen in pixels has gradient g = J^{-T} c;
    // the table must give back c.
    const Vec2 c(n01(rng), n01(rng));
    const Mat2 J = cam.pixel_jacobian(xn);
    const Vec2 g_px = J.transpose().inverse() * c;
    EXPECT_LT((table.gradient_to_normalised(x, y, g_px) - c).norm(), 1e-9 * c.norm());
  }
}

TEST(Camera, PinholeGradientTransferIsScaling) {
  const CameraModel cam(davis("none", {}));
  const UndistortionTable table(cam);
  const Vec2 g(0.002, -0.001);
  const Vec2 gn = table.gradient_to_normalised(17, 93, g);
  EXPECT_NEAR(gn.x(), 0.002 * 199.092366542, 1e-15);
  EXPECT_NEAR(gn.y(), -0.001 * 198.82882047, 1e-15);
}

TEST(Camera, NoisyPixelsUndistortWithThePropagatedCovariance) {
  // Pixel noise du ~ N(0, sigma^2 I) maps to dx_n ~ J^-1 du to first order, so the sample
  // covariance of undistorted noisy pixels must match sigma^2 J^-1 J^-T. With N samples a
  // variance estimate has relative spread sqrt(2 / N); allow 5 of those.
  const CameraModel cam(davis("radtan", kRadTan));
  std::mt19937 rng(3);
  const double sigma = 0.3;
  std::normal_distribution<double> n(0.0, sigma);
  const int N = 4000;
  for (const Vec2& xn : {Vec2(0.0, 0.0), Vec2(-0.55, -0.45), Vec2(0.5, 0.3)}) {
    const Vec2 u = cam.normalised_to_pixel(xn);
    Mat2 S = Mat2::Zero();
    for (int k = 0; k < N; ++k) {
      const auto xq = cam.pixel_to_normalised(u + Vec2(n(rng), n(rng)));
      ASSERT_TRUE(xq);
      S += (*xq - xn) * (*xq - xn).transpose();
    }
    S /= N;
    const Mat2 Jinv = cam.pixel_jacobian(xn).inverse();
    const Mat2 P = sigma * sigma * Jinv * Jinv.transpose();
    const double tol = 5.0 * std::sqrt(2.0 / N);
    EXPECT_NEAR(S(0, 0) / P(0, 0), 1.0, tol) << xn.transpose();
    EXPECT_NEAR(S(1, 1) / P(1, 1), 1.0, tol) << xn.transpose();
    EXPECT_NEAR(S(0, 1), P(0, 1), tol * std::sqrt(P(0, 0) * P(1, 1)));
  }
}

TEST(Camera, OutlierStrengthDistortionIsRefusedNotInverted) {
  // k1 = -2 folds the radtan model back on itself past r ~ 0.41: far pixels cannot be
  // undistorted and the table marks them invalid instead of returning a wrong point.
  const CameraModel cam(davis("radtan", {-2.0, 0.0, 0.0, 0.0}));
  EXPECT_FALSE(cam.undistort(Vec2(0.8, 0.6)));
  const UndistortionTable table(cam);
  EXPECT_TRUE(table.valid(132, 110));
  EXPECT_FALSE(table.valid(0, 0));
  EXPECT_FALSE(cam.undistort(Vec2(nan(), 0.0)));
}

TEST(Camera, BadCalibrationsAreRefusedWithTheReason) {
  auto expect_error = [](CameraCalibration c, const std::string& what) {
    try {
      CameraModel cam(c);
      FAIL() << "accepted: " << what;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  auto c = davis("radtan", kRadTan);
  c.width = 0;
  expect_error(c, "image size");
  c = davis("radtan", kRadTan);
  c.fx = -1;
  expect_error(c, "focal");
  c = davis("radtan", kRadTan);
  c.fy = nan();
  expect_error(c, "focal");
  c = davis("radtan", kRadTan);
  c.cx = nan();
  expect_error(c, "principal point");
  expect_error(davis("radtan", {0.1, 0.2}), "4 or 5");
  expect_error(davis("equidistant", {0.1, 0.2, 0.3}), "4 coefficients");
  expect_error(davis("fisheye62", {}), "unknown distortion model");
  expect_error(davis("radtan", {0.1, nan(), 0, 0}), "not finite");
  expect_error(davis("none", {0.1}), "non-zero");
}
