// Sensor descriptions as sequence.yaml holds them (DESIGN section 4).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "twist/types.h"

namespace twist {

// Lens distortion. model: "none", "radtan" (k1 k2 p1 p2 [k3], OpenCV order) or
// "equidistant" (k1 k2 k3 k4, the Kannala-Brandt / OpenCV fisheye model).
struct Distortion {
  std::string model = "none";
  std::vector<double> coeffs;
};

struct CameraCalibration {
  int width = 0;           // px
  int height = 0;          // px
  double fx = 0, fy = 0;   // px
  double cx = 0, cy = 0;   // px; (0,0) is the centre of the top-left pixel
  Distortion distortion;
  Pose T_B_S;              // pose of the camera (OpenCV axes) in B
  TimeNs time_offset_ns = 0;  // a sample stamped t happened at t + offset on the body clock
};

// 1-sigma measurement noise of one radar.
struct RadarNoise {
  double range = 0.0;      // m
  double azimuth = 0.0;    // rad
  double elevation = 0.0;  // rad
  double doppler = 0.0;    // m/s; NaN: unknown, estimated from the data (sequence.yaml without it)
};

struct RadarCalibration {
  std::string name;
  int dims = 3;            // 3: x, y, z; 2: automotive radar without elevation (z = 0)
  Pose T_B_S;              // pose of the radar in B
  TimeNs time_offset_ns = 0;
  RadarNoise noise;
};

struct ImuCalibration {
  Pose T_B_S;
  TimeNs time_offset_ns = 0;  // a sample stamped t happened at t + offset on the body clock
  double rate_hz = 200.0;
  double gyro_noise = 0.0;    // rad/s/sqrt(Hz); 0: not stated
  double acc_noise = 0.0;     // m/s^2/sqrt(Hz); 0: not stated
  double gyro_bias_rw = 0.0;  // rad/s^2/sqrt(Hz); 0: not stated
  double acc_bias_rw = 0.0;   // m/s^3/sqrt(Hz); 0: not stated
  double gyro_range = 0.0;    // rad/s: an axis at or beyond it is saturated (clipped); 0: none stated
  double acc_range = 0.0;     // m/s^2, the same for the accelerometer
};

// The contents of sequence.yaml.
struct SequenceInfo {
  std::string format = "twist-sequence/1";
  TimeNs duration_ns = 0;
  std::uint64_t seed = 0;
  std::string scene;
  std::string profile;
  std::optional<CameraCalibration> camera;
  std::vector<RadarCalibration> radars;
  std::optional<ImuCalibration> imu;
};

}  // namespace twist
