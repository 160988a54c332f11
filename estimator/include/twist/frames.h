// The frame formulas of DESIGN section 1 and the image motion field they give (2.2), each
// written once and used by the estimator, the simulator, the generators and the benchmarks. T_B_S is the pose of sensor S in the body B:
// p_B = R_BS p_S + t_BS. v_B, w_B: the body's twist (velocity of B's origin and angular velocity
// relative to W, both in B).
#pragma once

#include "twist/types.h"

namespace twist {

// The velocity of a sensor's origin, in the sensor's frame:
//   v_S = R_BS^T (v_B + w_B x t_BS)
inline Vec3 sensor_velocity(const Mat3& R_BS, const Vec3& t_BS, const Vec3& v_B, const Vec3& w_B) {
  return R_BS.transpose() * (v_B + w_B.cross(t_BS));
}

// A sensor's own twist from the body's:
//   v_S = R_BS^T (v_B + w_B x t_BS),   w_S = R_BS^T w_B
struct SensorTwist {
  Vec3 v = Vec3::Zero();  // m/s, velocity of S's origin relative to W, in S
  Vec3 w = Vec3::Zero();  // rad/s, in S
};
inline SensorTwist sensor_twist(const Vec3& v_B, const Vec3& w_B, const Pose& T_B_S) {
  const Mat3 R_BS = T_B_S.R();
  return {sensor_velocity(R_BS, T_B_S.t, v_B, w_B), R_BS.transpose() * w_B};
}

// The body's velocity from a sensor's (the inverse of sensor_velocity), with its covariance:
//   v_B = R_BS v_S - w_B x t_BS,   Sigma_B = R_BS Sigma_S R_BS^T
// A NaN (unobservable) component of v_S, e.g. vz of a 2-D radar, stays NaN wherever R_BS carries
// it into v_B (value, row and column of the covariance); the other components are kept.
VectorEstimate radar_to_body(TimeNs t, const Vec3& v_S, const Mat3& cov_S, const Pose& T_B_S, const Vec3& w_B);

// The motion field of a static point at inverse depth rho, for the camera's twist (v, w) in C,
// at normalised x = (x, y):  x_dot = rho A(x) v + B(x) w  with
//   A = [[-1, 0, x], [0, -1, y]],   B = [[x y, -(1 + x^2), y], [1 + y^2, -x y, -x]]
inline Eigen::Matrix<double, 2, 3> motion_A(const Vec2& x) {
  Eigen::Matrix<double, 2, 3> A;
  A << -1, 0, x.x(), 0, -1, x.y();
  return A;
}
inline Eigen::Matrix<double, 2, 3> motion_B(const Vec2& x) {
  Eigen::Matrix<double, 2, 3> B;
  B << x.x() * x.y(), -(1 + x.x() * x.x()), x.y(), 1 + x.y() * x.y(), -x.x() * x.y(), -x.x();
  return B;
}

}  // namespace twist
