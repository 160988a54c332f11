// IMU model: true angular velocity and specific force plus white noise and a bias random walk,
// in the continuous-time parameters Kalibr and most visual-inertial tools use.
#pragma once

#include <cstdint>
#include <random>
#include <string>

#include "twist/calibration.h"
#include "twist/types.h"
#include "twist/io/options_fwd.h"


namespace twist::sim {

// Discrete model at rate f = 1 / dt (Kalibr's "IMU noise model"):
//   y_k = x_k + b_k + sigma / sqrt(dt) * n_k,   b_{k+1} = b_k + sigma_b * sqrt(dt) * m_k,
// n, m ~ N(0, I), b_0 ~ N(0, sigma_0^2 I).
struct ImuOptions {
  bool enabled = true;                      // record an IMU stream at all
  double rate_hz = 200.0;                   // sample rate
  Pose T_B_S;                               // IMU (sensor) frame in B; identity = at the radar
  double gyroscope_noise_density = 0.0;     // rad/s/sqrt(Hz)
  double gyroscope_random_walk = 0.0;       // rad/s^2/sqrt(Hz)
  double gyroscope_turn_on_bias = 0.0;      // rad/s, sigma of the initial bias
  Vec3 gyroscope_bias = Vec3::Zero();       // rad/s, a known bias added to that draw (tests)
  double accelerometer_noise_density = 0.0; // m/s^2/sqrt(Hz)
  double accelerometer_random_walk = 0.0;   // m/s^3/sqrt(Hz)
  double accelerometer_turn_on_bias = 0.0;  // m/s^2, sigma of the initial bias
  double gyroscope_range = 0.0;             // rad/s full scale: each axis clips at +-it; 0: none
  double accelerometer_range = 0.0;         // m/s^2 full scale, the same; 0: none
  std::uint64_t seed = 1;                   // noise seed (deterministic per seed)

  // No noise at all.
  static ImuOptions none();
  // An ADIS16448-class MEMS IMU with the numbers of the RotorS simulator's IMU plugin
  // (ethz-asl/rotors_simulator, gazebo_imu_plugin.h defaults): gyro 3.394e-4 rad/s/sqrt(Hz),
  // 3.8785e-5 rad/s^2/sqrt(Hz), turn-on 8.7e-3 rad/s; accel 4.0e-3 m/s^2/sqrt(Hz),
  // 6.0e-3 m/s^3/sqrt(Hz), turn-on 0.196 m/s^2; and the full scales of a common drone MEMS
  // IMU, +-2000 deg/s (34.9 rad/s, the clip a 40 rad/s stress run meets) and +-16 g.
  static ImuOptions realistic();
  static const io::Fields<ImuOptions>& fields();  // YAML keys, units, comments, checks
  // Keys as above; "preset: none|realistic" first, then any field overrides it.
  static ImuOptions from_yaml(const YAML::Node& n, const std::string& file = "<yaml>",
                              const std::string& path = "imu");
  std::string to_yaml() const;  // one-line flow map, read back the same
  // The sequence.yaml description of this IMU.
  ImuCalibration calibration() const;
};

// Real state: the current biases and the random generator.
class ImuModel {
 public:
  explicit ImuModel(const ImuOptions& o);
  // One sample from the true gyro (rad/s) and specific force (m/s^2), both in the IMU frame;
  // advances the bias random walk by one period 1 / rate_hz.
  ImuSample measure(TimeNs t, const Vec3& gyro_true, const Vec3& acc_true);
  const Vec3& gyro_bias() const { return bg_; }
  const Vec3& acc_bias() const { return ba_; }
  const ImuOptions& options() const { return o_; }

 private:
  Vec3 gauss();
  ImuOptions o_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> n01_{0.0, 1.0};
  Vec3 bg_ = Vec3::Zero();
  Vec3 ba_ = Vec3::Zero();
};

// Specific force and angular velocity, in the IMU frame S, of a rigid body B with
// R_WB, body angular velocity w_B and acceleration w_dot_B, origin acceleration a_W, IMU at T_B_S:
//   a_S = a_W + R_WB (w_dot_B x t + w_B x (w_B x t)),  f_S = R_BS^T R_WB^T (a_S - g_W),
//   gyro_S = R_BS^T w_B.
void ideal_imu(const Quat& q_WB, const Vec3& a_W, const Vec3& w_B, const Vec3& w_dot_B,
               const Pose& T_B_S, const Vec3& g_W, Vec3* gyro_S, Vec3* acc_S);

}  // namespace twist::sim
