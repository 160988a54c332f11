#include "twist/camera.h"

#include <cmath>
#include <sstream>

#include "twist/error.h"

namespace twist {

namespace {

[[noreturn]] void bad(const std::string& problem) {
  throw InputError("camera calibration", "", problem);
}

bool finite(double v) { return std::isfinite(v); }

}  // namespace

CameraModel::CameraModel(const CameraCalibration& calib) : calib_(calib) {
  if (calib.width <= 0 || calib.height <= 0) {
    std::ostringstream s;
    s << "image size must be positive (got " << calib.width << " x " << calib.height << ")";
    bad(s.str());
  }
  if (!finite(calib.fx) || !finite(calib.fy) || calib.fx <= 0 || calib.fy <= 0) {
    std::ostringstream s;
    s << "focal lengths must be finite and positive (got fx = " << calib.fx
      << ", fy = " << calib.fy << ")";
    bad(s.str());
  }
  if (!finite(calib.cx) || !finite(calib.cy)) bad("principal point is not finite");
  const auto& c = calib.distortion.coeffs;
  for (double v : c)
    if (!finite(v)) bad("distortion coefficient is not finite");
  const std::string& m = calib.distortion.model;
  if (m == "none" || m.empty()) {
    for (double v : c)
      if (v != 0.0) bad("distortion model \"none\" with non-zero coefficients");
    model_ = Model::kNone;
  } else if (m == "radtan") {
    if (c.size() != 4 && c.size() != 5) {
      bad("radtan distortion needs 4 or 5 coefficients (k1 k2 p1 p2 [k3]), got " +
          std::to_string(c.size()));
    }
    model_ = Model::kRadTan;
    for (std::size_t i = 0; i < c.size(); ++i) k_[i] = c[i];
  } else if (m == "equidistant") {
    if (c.size() != 4) {
      bad("equidistant distortion needs 4 coefficients (k1 k2 k3 k4), got " +
          std::to_string(c.size()));
    }
    model_ = Model::kEquidistant;
    for (std::size_t i = 0; i < 4; ++i) k_[i] = c[i];
  } else {
    bad("unknown distortion model \"" + m + "\" (expected none, radtan or equidistant)");
  }
}

Vec2 CameraModel::distort(const Vec2& xn) const {
  const double x = xn.x(), y = xn.y();
  switch (model_) {
    case Model::kNone:
      return xn;
    case Model::kRadTan: {
      const double k1 = k_[0], k2 = k_[1], p1 = k_[2], p2 = k_[3], k3 = k_[4];
      const double r2 = x * x + y * y;
      const double radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
      return {x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x),
              y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y};
    }
    case Model::kEquidistant: {
      const double r = std::sqrt(x * x + y * y);
      if (r < 1e-8) return xn * (1.0 + (k_[0] - 1.0 / 3.0) * r * r);
      const double th = std::atan(r), t2 = th * th;
      const double thd = th * (1.0 + t2 * (k_[0] + t2 * (k_[1] + t2 * (k_[2] + t2 * k_[3]))));
      return xn * (thd / r);
    }
  }
  return xn;
}

Mat2 CameraModel::distort_jacobian(const Vec2& xn) const {
  const double x = xn.x(), y = xn.y();
  Mat2 J = Mat2::Identity();
  switch (model_) {
    case Model::kNone:
      break;
    case Model::kRadTan: {
      const double k1 = k_[0], k2 = k_[1], p1 = k_[2], p2 = k_[3], k3 = k_[4];
      const double r2 = x * x + y * y;
      const double radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
      // d radial / d r2
      const double dr = k1 + r2 * (2.0 * k2 + 3.0 * k3 * r2);
      J(0, 0) = radial + 2.0 * x * x * dr + 2.0 * p1 * y + 6.0 * p2 * x;
      J(0, 1) = 2.0 * x * y * dr + 2.0 * p1 * x + 2.0 * p2 * y;
      J(1, 0) = 2.0 * x * y * dr + 2.0 * p1 * x + 2.0 * p2 * y;
      J(1, 1) = radial + 2.0 * y * y * dr + 6.0 * p1 * y + 2.0 * p2 * x;
      break;
    }
    case Model::kEquidistant: {
      // x_d = f(r) x_n with f = theta_d / r: J = f I + (f'(r) / r) x_n x_n^T.
      const double r = std::sqrt(x * x + y * y);
      double f, fp_over_r;
      if (r < 1e-8) {
        f = 1.0 + (k_[0] - 1.0 / 3.0) * r * r;
        fp_over_r = 2.0 * (k_[0] - 1.0 / 3.0);
      } else {
        const double th = std::atan(r), t2 = th * th;
        const double thd =
            th * (1.0 + t2 * (k_[0] + t2 * (k_[1] + t2 * (k_[2] + t2 * k_[3]))));
        const double dthd =
            1.0 + t2 * (3.0 * k_[0] + t2 * (5.0 * k_[1] + t2 * (7.0 * k_[2] + t2 * 9.0 * k_[3])));
        const double dth_dr = 1.0 / (1.0 + r * r);
        f = thd / r;
        fp_over_r = (dthd * dth_dr * r - thd) / (r * r * r);
      }
      J = f * Mat2::Identity() + fp_over_r * xn * xn.transpose();
      break;
    }
  }
  return J;
}

std::optional<Vec2> CameraModel::undistort(const Vec2& xd) const {
  if (!xd.allFinite()) return std::nullopt;
  if (model_ == Model::kNone) return xd;
  // Newton on F(x) = distort(x) - x_d, started at x_d (the distortion is a perturbation).
  Vec2 x = xd;
  for (int it = 0; it < 50; ++it) {
    const Vec2 f = distort(x) - xd;
    if (f.norm() < 1e-15 * (1.0 + xd.norm())) break;
    const Mat2 J = distort_jacobian(x);
    const double det = J.determinant();
    if (!std::isfinite(det) || std::abs(det) < 1e-12) return std::nullopt;
    const Vec2 dx = J.inverse() * f;
    x -= dx;
    if (!x.allFinite()) return std::nullopt;
    if (dx.norm() < 1e-15 * (1.0 + x.norm())) break;
  }
  if ((distort(x) - xd).norm() > 1e-10 * (1.0 + xd.norm())) return std::nullopt;
  if (!monotone_up_to(x.norm())) return std::nullopt;
  return x;
}

bool CameraModel::monotone_up_to(double r) const {
  // A root past a fold of the radial profile also solves distort(x) = x_d (with both
  // Jacobian eigenvalues negative, so det J > 0 does not reveal it): require the radial
  // map r -> r_d to be increasing on [0, r].
  if (model_ == Model::kNone) return true;
  constexpr int kSteps = 32;
  for (int i = 1; i <= kSteps; ++i) {
    const double s = r * i / kSteps;
    double slope;
    if (model_ == Model::kRadTan) {
      // d/dr [r (1 + k1 r^2 + k2 r^4 + k3 r^6)]
      const double s2 = s * s;
      slope = 1.0 + s2 * (3.0 * k_[0] + s2 * (5.0 * k_[1] + s2 * 7.0 * k_[4]));
    } else {
      // d theta_d / d theta at theta = atan(s)
      const double t2 = std::atan(s) * std::atan(s);
      slope = 1.0 + t2 * (3.0 * k_[0] + t2 * (5.0 * k_[1] + t2 * (7.0 * k_[2] + t2 * 9.0 * k_[3])));
    }
    if (!(slope > 0.0)) return false;
  }
  return true;
}

Vec2 CameraModel::normalised_to_pixel(const Vec2& xn) const {
  const Vec2 d = distort(xn);
  return {calib_.fx * d.x() + calib_.cx, calib_.fy * d.y() + calib_.cy};
}

Mat2 CameraModel::pixel_jacobian(const Vec2& xn) const {
  Mat2 J = distort_jacobian(xn);
  J.row(0) *= calib_.fx;
  J.row(1) *= calib_.fy;
  return J;
}

std::optional<Vec2> CameraModel::pixel_to_normalised(const Vec2& u) const {
  const Vec2 xd((u.x() - calib_.cx) / calib_.fx, (u.y() - calib_.cy) / calib_.fy);
  return undistort(xd);
}

std::optional<Vec2> CameraModel::project(const Vec3& p_C) const {
  if (!p_C.allFinite() || p_C.z() <= 0.0) return std::nullopt;
  return normalised_to_pixel(Vec2(p_C.x() / p_C.z(), p_C.y() / p_C.z()));
}

UndistortionTable::UndistortionTable(const CameraModel& camera)
    : width_(camera.width()), height_(camera.height()) {
  const std::size_t n = static_cast<std::size_t>(width_) * static_cast<std::size_t>(height_);
  xn_.assign(n, Vec2::Zero());
  jt_.assign(n, Mat2::Zero());
  valid_.assign(n, 0);
  for (int y = 0; y < height_; ++y) {
    for (int x = 0; x < width_; ++x) {
      const auto xn = camera.pixel_to_normalised(Vec2(x, y));
      if (!xn) continue;
      const Mat2 J = camera.pixel_jacobian(*xn);
      // A fold of the distortion (J singular) would map gradients nowhere sensible.
      if (!(J.determinant() > 0.0)) continue;
      const std::size_t i = index(x, y);
      xn_[i] = *xn;
      jt_[i] = J.transpose();
      valid_[i] = 1;
    }
  }
}

}  // namespace twist
