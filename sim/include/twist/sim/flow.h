// Ground-truth optical flow from a depth map and the camera's twist (DESIGN 2.2), and the
// simulator's adaptive frame times (DESIGN 3).
//
// Motion field of a static point at normalised x = (x, y) with inverse depth rho = 1 / z,
// for the camera twist (v, w) in C (OpenCV axes):
//   x_dot = rho A(x) v + B(x) w,
//   A = [[-1, 0, x], [0, -1, y]],  B = [[x y, -(1 + x^2), y], [1 + y^2, -x y, -x]],
// and in pixels (pinhole part of the calibration) u_dot = fx x_dot, v_dot = fy y_dot.
// Depth is the metric z along the optical axis (not the range along the ray); +inf is a point
// at infinity (rho = 0, rotation only); depth <= 0 or NaN is invalid (NaN flow).
#pragma once

#include <iosfwd>
#include <string>
#include <vector>

#include "twist/calibration.h"
#include "twist/types.h"
#include "twist/io/options_fwd.h"

namespace twist {
class UndistortionTable;
}

namespace twist::io {
template <class S>
class Fields;
}

namespace twist::sim {

struct FlowField {
  int width = 0;
  int height = 0;
  std::vector<float> u;  // px/s along +x (right), row-major, top row first; NaN where invalid
  std::vector<float> v;  // px/s along +y (down)
  bool valid(int x, int y) const { return u[index(x, y)] == u[index(x, y)]; }
  Vec2 at(int x, int y) const { return {u[index(x, y)], v[index(x, y)]}; }
  std::size_t index(int x, int y) const {
    return static_cast<std::size_t>(y) * static_cast<std::size_t>(width) +
           static_cast<std::size_t>(x);
  }
};

// The motion field at pixel (px, py) (any real position) for inverse depth rho, in px/s.
Vec2 pixel_flow(const CameraCalibration& K, double px, double py, double inverse_depth,
                const Vec3& v_C, const Vec3& w_C);

// Per pixel of K.width x K.height; depth is row-major, top row first. Throws
// twist::InputError on a null depth, a bad calibration or a non-finite twist.
FlowField ground_truth_flow(const float* depth, const CameraCalibration& K, const Vec3& v_C,
                            const Vec3& w_C);

// With lens distortion: depth per pixel of the distorted camera (z of the pixel's ray), the
// pixel's undistorted x_n and J^T (J = du/dx_n) from the table, and u_dot = J x_dot. Pixels
// the model cannot invert are invalid (NaN).
FlowField ground_truth_flow(const float* depth, const UndistortionTable& table,
                            const Vec3& v_C, const Vec3& w_C);

// Largest |flow| (px/s) over the valid pixels, 0 when none is valid. The first form does not
// store the field (what the simulator calls before each frame).
double max_flow(const float* depth, const CameraCalibration& K, const Vec3& v_C,
                const Vec3& w_C);
double max_flow(const FlowField& flow);

// Next frame after dt = lambda / max_flow, clamped to [dt_min, dt_max]: no pixel moves more
// than about lambda between frames, so the per-pixel linear interpolation of the log
// intensity holds (ESIM's optic-flow rule).
struct AdaptiveSamplingOptions {
  double lambda_px = 0.5;          // largest predicted displacement between frames (ESIM: 0.5)
  TimeNs dt_min_ns = 20'000;       // shortest interval (50 kHz): bounds the cost of a flow spike
  TimeNs dt_max_ns = 10'000'000;   // longest interval (100 Hz): still samples slow light changes

  static const io::Fields<AdaptiveSamplingOptions>& fields();  // YAML keys, units, comments, checks
  // Missing keys keep their defaults; InputError "source:line: sampling.key: problem".
  static AdaptiveSamplingOptions from_yaml(const YAML::Node& node,
                                           const std::string& source = "adaptive sampling options",
                                           const std::string& path = "sampling");
};

// Throws twist::InputError("options", "", "sampling.key: problem") on an invalid value.
void validate(const AdaptiveSamplingOptions& options);
std::string to_yaml(const AdaptiveSamplingOptions& options);
std::ostream& operator<<(std::ostream& os, const AdaptiveSamplingOptions& options);

// dt in ns for a predicted max flow in px/s (0 or less: dt_max). Throws twist::InputError on
// NaN.
TimeNs next_frame_interval(double max_flow_px_s, const AdaptiveSamplingOptions& options);

}  // namespace twist::sim
