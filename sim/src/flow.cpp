#include "twist/sim/flow.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <ostream>
#include <sstream>

#include "twist/error.h"
#include "twist/camera.h"
#include "twist/frames.h"
#include "twist/io/options.h"

namespace twist::sim {
namespace {

const char* const kCalib = "camera calibration";

void check_calibration(const CameraCalibration& K) {
  if (K.width <= 0 || K.height <= 0) {
    throw InputError(kCalib, "width/height",
                     "image size " + std::to_string(K.width) + "x" + std::to_string(K.height) +
                         " is not positive");
  }
  if (!(std::isfinite(K.fx) && K.fx > 0) || !(std::isfinite(K.fy) && K.fy > 0)) {
    throw InputError(kCalib, "fx/fy", "focal lengths must be finite and > 0");
  }
  if (!std::isfinite(K.cx) || !std::isfinite(K.cy)) {
    throw InputError(kCalib, "cx/cy", "principal point is not finite");
  }
}

void check_twist(const Vec3& v_C, const Vec3& w_C) {
  if (!v_C.allFinite()) throw InputError("camera twist", "v_C", "linear velocity is not finite");
  if (!w_C.allFinite()) throw InputError("camera twist", "w_C", "angular velocity is not finite");
}

// Visits every pixel with its flow (NaN for invalid depth). Normalised coordinates of the
// columns are computed once; per pixel it is the motion field, a few multiply-adds.
template <typename F>
void for_each_flow(const float* depth, const CameraCalibration& K, const Vec3& v, const Vec3& w,
                   F&& f) {
  if (depth == nullptr) throw InputError("depth map", "", "null pointer");
  check_calibration(K);
  check_twist(v, w);
  std::vector<double> xs(static_cast<std::size_t>(K.width));
  for (int x = 0; x < K.width; ++x) xs[static_cast<std::size_t>(x)] = (x - K.cx) / K.fx;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::size_t i = 0;
  for (int y = 0; y < K.height; ++y) {
    const double yn = (y - K.cy) / K.fy;
    for (int x = 0; x < K.width; ++x, ++i) {
      const double z = depth[i];
      if (!(z > 0)) {
        f(i, nan, nan);
        continue;
      }
      const double xn = xs[static_cast<std::size_t>(x)];
      const double rho = 1.0 / z;  // 0 for z = +inf
      const double xd = rho * (-v.x() + xn * v.z()) + xn * yn * w.x() - (1 + xn * xn) * w.y() +
                        yn * w.z();
      const double yd = rho * (-v.y() + yn * v.z()) + (1 + yn * yn) * w.x() - xn * yn * w.y() -
                        xn * w.z();
      f(i, K.fx * xd, K.fy * yd);
    }
  }
}

}  // namespace

Vec2 pixel_flow(const CameraCalibration& K, double px, double py, double rho, const Vec3& v,
                const Vec3& w) {
  const double x = (px - K.cx) / K.fx, y = (py - K.cy) / K.fy;
  const Vec2 xn(x, y);
  const Vec2 xd = rho * motion_A(xn) * v + motion_B(xn) * w;
  return {K.fx * xd.x(), K.fy * xd.y()};
}

FlowField ground_truth_flow(const float* depth, const CameraCalibration& K, const Vec3& v_C,
                            const Vec3& w_C) {
  FlowField out;
  check_calibration(K);
  out.width = K.width;
  out.height = K.height;
  const std::size_t n = static_cast<std::size_t>(K.width) * static_cast<std::size_t>(K.height);
  out.u.resize(n);
  out.v.resize(n);
  for_each_flow(depth, K, v_C, w_C, [&](std::size_t i, double u, double v) {
    out.u[i] = static_cast<float>(u);
    out.v[i] = static_cast<float>(v);
  });
  return out;
}

FlowField ground_truth_flow(const float* depth, const UndistortionTable& table,
                            const Vec3& v, const Vec3& w) {
  if (depth == nullptr) throw InputError("depth map", "", "null pointer");
  check_twist(v, w);
  FlowField out;
  out.width = table.width();
  out.height = table.height();
  const std::size_t n = static_cast<std::size_t>(out.width) * static_cast<std::size_t>(out.height);
  out.u.assign(n, std::numeric_limits<float>::quiet_NaN());
  out.v.assign(n, std::numeric_limits<float>::quiet_NaN());
  std::size_t i = 0;
  for (int y = 0; y < out.height; ++y) {
    for (int x = 0; x < out.width; ++x, ++i) {
      const double z = depth[i];
      if (!(z > 0) || !table.valid(x, y)) continue;
      const Vec2 xn = table.normalised(x, y);
      const Vec2 xd = (1.0 / z) * motion_A(xn) * v + motion_B(xn) * w;
      const Vec2 ud = table.jacobian_transpose(x, y).transpose() * xd;  // J x_dot
      out.u[i] = static_cast<float>(ud.x());
      out.v[i] = static_cast<float>(ud.y());
    }
  }
  return out;
}

double max_flow(const float* depth, const CameraCalibration& K, const Vec3& v_C,
                const Vec3& w_C) {
  double m2 = 0;
  for_each_flow(depth, K, v_C, w_C, [&](std::size_t, double u, double v) {
    const double s = u * u + v * v;
    if (s > m2) m2 = s;  // NaN compares false: invalid pixels drop out
  });
  return std::sqrt(m2);
}

double max_flow(const FlowField& flow) {
  double m2 = 0;
  for (std::size_t i = 0; i < flow.u.size(); ++i) {
    const double s = double(flow.u[i]) * flow.u[i] + double(flow.v[i]) * flow.v[i];
    if (s > m2) m2 = s;
  }
  return std::sqrt(m2);
}

const io::Fields<AdaptiveSamplingOptions>& AdaptiveSamplingOptions::fields() {
  using S = AdaptiveSamplingOptions;
  static const io::Fields<S> f = io::Fields<S>()
      .value("lambda_px", &S::lambda_px, "px", "largest predicted displacement between frames (ESIM: 0.5)", io::gt(0))
      .time("dt_min_ns", &S::dt_min_ns, "shortest interval: bounds the cost of a flow spike", io::gt(0))
      .time("dt_max_ns", &S::dt_max_ns, "longest interval: still samples slow light changes")
      .rule("dt_max_ns", [](const S& o) { return o.dt_max_ns >= o.dt_min_ns; }, "must be >= dt_min_ns");
  return f;
}

void validate(const AdaptiveSamplingOptions& o) { io::check_options(AdaptiveSamplingOptions::fields(), o, "sampling"); }

AdaptiveSamplingOptions AdaptiveSamplingOptions::from_yaml(const YAML::Node& node, const std::string& source,
                                                           const std::string& path) {
  return io::read_options(fields(), node, source, path);
}

std::string to_yaml(const AdaptiveSamplingOptions& o) {
  std::ostringstream s;
  AdaptiveSamplingOptions::fields().print(s, o);
  return s.str();
}

std::ostream& operator<<(std::ostream& os, const AdaptiveSamplingOptions& o) {
  return os << to_yaml(o);
}

// dt = lambda / max|u_dot|, clamped to [dt_min, dt_max].
TimeNs next_frame_interval(double max_flow_px_s, const AdaptiveSamplingOptions& o) {
  if (std::isnan(max_flow_px_s)) {
    throw InputError("adaptive sampling", "max_flow", "predicted flow is NaN");
  }
  if (max_flow_px_s <= 0) return o.dt_max_ns;
  const double dt_ns = o.lambda_px / max_flow_px_s * 1e9;
  if (dt_ns >= static_cast<double>(o.dt_max_ns)) return o.dt_max_ns;
  // Round down so that the predicted displacement stays <= lambda.
  const auto dt = static_cast<TimeNs>(std::floor(dt_ns));
  return std::max(dt, o.dt_min_ns);
}

}  // namespace twist::sim
