// Pinhole camera with lens distortion (DESIGN 2.2), and the per-pixel table the event
// front-end uses to carry pixel positions and SAE gradients into undistorted normalised
// coordinates.
//
// Coordinates: x_n = (X/Z, Y/Z) undistorted normalised; x_d = distort(x_n) distorted
// normalised; u = (fx x_d + cx, fy y_d + cy) pixels, (0,0) the centre of the top-left pixel.
//
// Models (CameraCalibration::distortion.model):
//   "none"         x_d = x_n
//   "radtan"       k1 k2 p1 p2 [k3] (OpenCV order), r^2 = x^2 + y^2,
//                  x_d = x (1 + k1 r^2 + k2 r^4 + k3 r^6) + 2 p1 x y + p2 (r^2 + 2 x^2)
//                  y_d = y (1 + k1 r^2 + k2 r^4 + k3 r^6) + p1 (r^2 + 2 y^2) + 2 p2 x y
//   "equidistant"  k1 k2 k3 k4 (Kannala-Brandt, OpenCV fisheye), theta = atan(r),
//                  theta_d = theta (1 + k1 theta^2 + k2 theta^4 + k3 theta^6 + k4 theta^8),
//                  x_d = (theta_d / r) x_n
#pragma once

#include <Eigen/Core>
#include <optional>
#include <vector>

#include "twist/calibration.h"
#include "twist/types.h"

namespace twist {

using Mat2 = Eigen::Matrix2d;

class CameraModel {
 public:
  enum class Model { kNone, kRadTan, kEquidistant };

  // Validates the calibration (size, focal lengths, model name, coefficient count, finite
  // values) and throws twist::InputError naming the problem.
  explicit CameraModel(const CameraCalibration& calib);

  const CameraCalibration& calibration() const { return calib_; }
  int width() const { return calib_.width; }
  int height() const { return calib_.height; }
  Model model() const { return model_; }

  // Undistorted normalised -> distorted normalised, and its Jacobian d x_d / d x_n.
  Vec2 distort(const Vec2& xn) const;
  Mat2 distort_jacobian(const Vec2& xn) const;

  // Distorted normalised -> undistorted normalised by Newton's method on distort(x) = x_d.
  // nullopt when it does not converge (outside the region where the model is invertible).
  std::optional<Vec2> undistort(const Vec2& xd) const;
  // True when the radial profile is increasing from the centre out to radius r (the model
  // is invertible there).
  bool monotone_up_to(double r) const;

  // u = K distort(x_n) and its Jacobian J = du/dx_n = diag(fx, fy) d x_d / d x_n.
  Vec2 normalised_to_pixel(const Vec2& xn) const;
  Mat2 pixel_jacobian(const Vec2& xn) const;
  std::optional<Vec2> pixel_to_normalised(const Vec2& u) const;

  // A 3-D point in C (OpenCV axes) to pixels; nullopt behind or on the image plane (Z <= 0).
  std::optional<Vec2> project(const Vec3& p_C) const;

 private:
  CameraCalibration calib_;
  Model model_ = Model::kNone;
  double k_[5] = {0, 0, 0, 0, 0};  // radtan: k1 k2 p1 p2 k3; equidistant: k1 k2 k3 k4
};

// Per pixel (integer pixel centres): the undistorted normalised position and J^T, with
// J = du/dx_n there. A time-surface gradient g = dt/du (s/px) becomes g_n = J^T g in
// normalised coordinates (chain rule: dt/dx_n = (du/dx_n)^T dt/du). Pixels where the model
// cannot be inverted are marked invalid.
class UndistortionTable {
 public:
  explicit UndistortionTable(const CameraModel& camera);

  int width() const { return width_; }
  int height() const { return height_; }
  bool valid(int x, int y) const { return valid_[index(x, y)] != 0; }
  // Undistorted normalised position of pixel (x, y).
  Vec2 normalised(int x, int y) const { return xn_[index(x, y)]; }
  // J^T at pixel (x, y).
  const Mat2& jacobian_transpose(int x, int y) const { return jt_[index(x, y)]; }
  // g_n = J^T g.
  Vec2 gradient_to_normalised(int x, int y, const Vec2& g_px) const {
    return jt_[index(x, y)] * g_px;
  }

 private:
  std::size_t index(int x, int y) const {
    return static_cast<std::size_t>(y) * static_cast<std::size_t>(width_) +
           static_cast<std::size_t>(x);
  }
  int width_ = 0;
  int height_ = 0;
  std::vector<Vec2, Eigen::aligned_allocator<Vec2>> xn_;
  std::vector<Mat2, Eigen::aligned_allocator<Mat2>> jt_;
  std::vector<std::uint8_t> valid_;
};

}  // namespace twist
