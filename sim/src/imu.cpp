#include "twist/sim/imu.h"

#include <cmath>

#include "twist/error.h"
#include "twist/io/options.h"

namespace twist::sim {

ImuOptions ImuOptions::none() { return ImuOptions{}; }

ImuOptions ImuOptions::realistic() {
  ImuOptions o;
  o.gyroscope_noise_density = 3.394e-4;
  o.gyroscope_random_walk = 3.8785e-5;
  o.gyroscope_turn_on_bias = 8.7e-3;
  o.accelerometer_noise_density = 4.0e-3;
  o.accelerometer_random_walk = 6.0e-3;
  o.accelerometer_turn_on_bias = 0.196;
  o.gyroscope_range = 2000.0 * M_PI / 180.0;
  o.accelerometer_range = 16.0 * 9.80665;
  return o;
}

const io::Fields<ImuOptions>& ImuOptions::fields() {
  using S = ImuOptions;
  static const io::Fields<S> f = io::Fields<S>()
      .preset("preset", {{"none", &S::none}, {"realistic", &S::realistic}})
      .value("enabled", &S::enabled, "", "record an IMU stream at all")
      .value("rate_hz", &S::rate_hz, "Hz", "sample rate", io::gt(0))
      .rule("rate_hz", [](const S& o) {
              const double period = 1e9 / o.rate_hz;
              return !o.enabled || std::abs(period - std::round(period)) <= 1e-6;
            }, "period 1/rate must be a whole number of nanoseconds")
      .section("T_B_S", &S::T_B_S, io::pose_fields(), "IMU frame in B")
      .value("gyroscope_noise_density", &S::gyroscope_noise_density, "rad/s/sqrt(Hz)", "white noise", io::ge(0))
      .value("gyroscope_random_walk", &S::gyroscope_random_walk, "rad/s^2/sqrt(Hz)", "bias random walk", io::ge(0))
      .value("gyroscope_turn_on_bias", &S::gyroscope_turn_on_bias, "rad/s", "sigma of the initial bias", io::ge(0))
      .value<Vec3, io::ArrayCodec<Vec3, 3>>("gyroscope_bias", &S::gyroscope_bias, "rad/s", "known bias added to the drawn one")
      .rule("gyroscope_bias", [](const S& o) { return o.gyroscope_bias.allFinite(); }, "must be finite")
      .value("accelerometer_noise_density", &S::accelerometer_noise_density, "m/s^2/sqrt(Hz)", "white noise", io::ge(0))
      .value("accelerometer_random_walk", &S::accelerometer_random_walk, "m/s^3/sqrt(Hz)", "bias random walk", io::ge(0))
      .value("accelerometer_turn_on_bias", &S::accelerometer_turn_on_bias, "m/s^2", "sigma of the initial bias", io::ge(0))
      .value("gyroscope_range", &S::gyroscope_range, "rad/s", "full scale: each axis clips at +-it (0: none)", io::ge(0))
      .value("accelerometer_range", &S::accelerometer_range, "m/s^2", "full scale (0: none)", io::ge(0))
      .value("seed", &S::seed, "", "noise seed");
  return f;
}

ImuOptions ImuOptions::from_yaml(const YAML::Node& n, const std::string& file, const std::string& path) {
  return io::read_options(fields(), n, file, path);
}

std::string ImuOptions::to_yaml() const { return fields().flow(*this); }

ImuCalibration ImuOptions::calibration() const {
  ImuCalibration c;
  c.T_B_S = T_B_S;
  c.rate_hz = rate_hz;
  c.gyro_noise = gyroscope_noise_density;
  c.acc_noise = accelerometer_noise_density;
  c.gyro_bias_rw = gyroscope_random_walk;
  c.acc_bias_rw = accelerometer_random_walk;
  c.gyro_range = gyroscope_range;
  c.acc_range = accelerometer_range;
  return c;
}

ImuModel::ImuModel(const ImuOptions& o) : o_(o), rng_(o.seed) {
  if (!(o.rate_hz > 0)) throw InputError("ImuOptions", "rate_hz", "must be > 0");
  bg_ = o_.gyroscope_turn_on_bias * gauss() + o_.gyroscope_bias;
  ba_ = o_.accelerometer_turn_on_bias * gauss();
}

Vec3 ImuModel::gauss() { return Vec3(n01_(rng_), n01_(rng_), n01_(rng_)); }

ImuSample ImuModel::measure(TimeNs t, const Vec3& gyro_true, const Vec3& acc_true) {
  const double dt = 1.0 / o_.rate_hz;
  const double sq = std::sqrt(dt);
  ImuSample s;
  s.t = t;
  // Draw order is fixed (gyro white, acc white, gyro walk, acc walk) so a seed replays exactly.
  const Vec3 ng = gauss(), na = gauss(), wg = gauss(), wa = gauss();
  s.gyro = gyro_true + bg_ + (o_.gyroscope_noise_density / sq) * ng;
  s.acc = acc_true + ba_ + (o_.accelerometer_noise_density / sq) * na;
  // A saturated axis reads its full scale, whatever the rate (what an ADC at its limit gives).
  if (o_.gyroscope_range > 0) s.gyro = s.gyro.cwiseMax(-o_.gyroscope_range).cwiseMin(o_.gyroscope_range);
  if (o_.accelerometer_range > 0) s.acc = s.acc.cwiseMax(-o_.accelerometer_range).cwiseMin(o_.accelerometer_range);
  bg_ += (o_.gyroscope_random_walk * sq) * wg;
  ba_ += (o_.accelerometer_random_walk * sq) * wa;
  return s;
}

void ideal_imu(const Quat& q_WB, const Vec3& a_W, const Vec3& w_B, const Vec3& w_dot_B,
               const Pose& T_B_S, const Vec3& g_W, Vec3* gyro_S, Vec3* acc_S) {
  const Mat3 R_WB = q_WB.toRotationMatrix();
  const Mat3 R_BS = T_B_S.R();
  const Vec3& r = T_B_S.t;
  const Vec3 a_S_W = a_W + R_WB * (w_dot_B.cross(r) + w_B.cross(w_B.cross(r)));
  if (acc_S) *acc_S = R_BS.transpose() * (R_WB.transpose() * (a_S_W - g_W));
  if (gyro_S) *gyro_S = R_BS.transpose() * w_B;
}

}  // namespace twist::sim
