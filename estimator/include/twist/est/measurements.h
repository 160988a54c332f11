// The measurements the front-ends hand to the back-end (DESIGN 2.3): the contract between the
// radar and event front-ends, which build them from their own data, and the fixed-lag smoother,
// which weighs them. Plain data, no behaviour: a front-end needs this header, not the smoother.
#pragma once

#include <vector>

#include "twist/types.h"

namespace twist::est {

// v_S of one radar at stamp t (front_linear.csv before the rotation to B). A NaN component is
// unobservable (vz of a 2-D radar): its row and column of cov are ignored.
struct RadarVelocityMeasurement {
  TimeNs t = 0;                   // stamp on the radar's clock
  int radar = 0;                  // which radar (selects its clock offset)
  Vec3 v_S = Vec3::Zero();        // m/s, the radar's velocity in its own frame S
  Mat3 cov = Mat3::Identity();    // (m/s)^2
  Pose T_B_S;                     // radar extrinsic
  // What a Doppler bias b does to v_S (the scan's least-squares fit of d_i = -h_i^T v + b gives
  // v_S - b g, g = (sum h h^T / s^2)^-1 sum h / s^2 over its inliers); 0: not known.
  Vec3 bias_gain = Vec3::Zero();
};

// w_C of the camera at stamp t. With R_BC = I it is w_B directly.
struct AngularVelocityMeasurement {
  TimeNs t = 0;                   // stamp on the camera's clock
  Vec3 w_C = Vec3::Zero();        // rad/s
  Mat3 cov = Mat3::Identity();    // (rad/s)^2
  Mat3 R_BC = Mat3::Identity();   // camera orientation in B
};

// One gyroscope sample w_S = R_SB w_B + b_g + noise at stamp t, b_g the gyro's slowly
// drifting bias (a state of the smoother). A NaN component is not measured (a saturated axis):
// its row and column of cov are ignored.
struct GyroMeasurement {
  TimeNs t = 0;                   // stamp on the IMU's clock
  Vec3 w_S = Vec3::Zero();        // rad/s, in the IMU frame S
  Mat3 cov = Mat3::Identity();    // (rad/s)^2 of the white noise of one sample
  Mat3 R_BS = Mat3::Identity();   // IMU orientation in B
};

// One accelerometer sample: the specific force at the IMU, in its frame S,
//   a_S = R_SB (dv_B/dt + w_B x v_B + dw_B/dt x t_BS + w_B x (w_B x t_BS) - g_B) + b_a + noise,
// g_B gravity in B, b_a the accelerometer's slowly drifting bias (a state of the smoother). It
// must follow the gyro sample of its instant (same t): that sample's w_B (bias removed) is taken
// as known in w_B x v_B, and carries the attitude that turns gravity into B. A NaN component is
// not measured (a saturated axis).
struct AccelMeasurement {
  TimeNs t = 0;                   // stamp on the IMU's clock
  Vec3 a_S = Vec3::Zero();        // m/s^2, in the IMU frame S
  Mat3 cov = Mat3::Identity();    // (m/s^2)^2 of the white noise of one sample
  Pose T_B_S;                     // IMU in B (the lever arm t_BS matters here)
};

// One radar scan, each detection a residual (tightly coupled). A static point at p gives the
// Doppler d = -p^T v_S / |p|.
struct DopplerScanMeasurement {
  TimeNs t = 0;                   // stamp on the radar's clock
  int radar = 0;
  Pose T_B_S;
  std::vector<Vec3> points;       // m, in S
  std::vector<double> doppler;    // m/s, positive receding
  std::vector<double> sigma;      // m/s: one per detection, or one value for all
};

// A normal flow in normalised (undistorted) camera coordinates.
struct NormalFlowObservation {
  Vec2 x = Vec2::Zero();          // normalised image point
  Vec2 n = Vec2(1.0, 0.0);        // unit normal direction
  double s = 0.0;                 // normal speed along n, 1/s (normalised units)
  double sigma = 1e-2;            // 1/s
};

// Normal flows of one patch (a static, locally planar piece of scene at one inverse depth),
// all taken at stamp t.
struct NormalFlowPatchMeasurement {
  TimeNs t = 0;                   // stamp on the camera's clock
  Pose T_B_C;                     // camera extrinsic (OpenCV axes)
  std::vector<NormalFlowObservation> flows;
};

}  // namespace twist::est
