// The vocabulary every part of twist speaks (DESIGN section 1).
// Time is int64 nanoseconds everywhere; seconds as double only inside math.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace twist {

using TimeNs = std::int64_t;
using Vec2 = Eigen::Vector2d;
using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Mat6 = Eigen::Matrix<double, 6, 6>;  // a twist's covariance, order (v, w)
using Quat = Eigen::Quaterniond;

constexpr TimeNs kNsPerS = 1000000000;
inline double ns_to_s(TimeNs t) { return static_cast<double>(t) * 1e-9; }
// Largest |t| in seconds whose nanosecond count fits an int64 (about 292 years); a reader
// refuses a time beyond it (converting it would be undefined behaviour).
constexpr double kMaxTimeSeconds = 9.2e9;
// Rounds to the nearest nanosecond (truncation would turn 0.1 s into 99999999 ns).
inline TimeNs s_to_ns(double s) { return static_cast<TimeNs>(s * 1e9 + (s >= 0 ? 0.5 : -0.5)); }

inline double nan() { return std::numeric_limits<double>::quiet_NaN(); }

// [w]x, so that skew(a) * b = a x b.
inline Mat3 skew(const Vec3& w) {
  Mat3 m;
  m << 0, -w.z(), w.y(), w.z(), 0, -w.x(), -w.y(), w.x(), 0;
  return m;
}

// T_A_B: pose of frame B in frame A, p_A = q * p_B + t.
struct Pose {
  Quat q = Quat::Identity();
  Vec3 t = Vec3::Zero();

  Vec3 operator*(const Vec3& p) const { return q * p + t; }
  Pose operator*(const Pose& o) const { return {q * o.q, q * o.t + t}; }
  Pose inverse() const {
    const Quat qi = q.conjugate();
    return {qi, -(qi * t)};
  }
  Mat3 R() const { return q.toRotationMatrix(); }
};

// One event. Polarity is +1 (brighter) or -1 (darker) in code; files store 1 / 0.
struct Event {
  TimeNs t = 0;
  std::uint16_t x = 0;
  std::uint16_t y = 0;
  std::int8_t p = 1;
};

// One radar scan: detections in the radar frame R (x forward, y left, z up) that share t.
// Doppler is the range rate, positive receding: a static point gives d = -p_hat^T v_S.
struct RadarScan {
  TimeNs t = 0;
  int radar = 0;               // index into the sequence's radars
  std::vector<Vec3> points;    // m, in R
  std::vector<double> doppler; // m/s
  std::vector<double> snr_db;  // dB, NaN when unknown
  std::size_t size() const { return points.size(); }
};

struct ImuSample {
  TimeNs t = 0;
  Vec3 gyro = Vec3::Zero();  // rad/s, in B
  Vec3 acc = Vec3::Zero();   // m/s^2, specific force in B
};

// Ground truth at one instant: T_W_B, v_B and w_B (DESIGN section 1).
struct GroundTruthSample {
  TimeNs t = 0;
  Pose T_W_B;
  Vec3 v_B = Vec3::Zero();
  Vec3 w_B = Vec3::Zero();
};

// A 3-vector estimate with its covariance: a row of front_linear.csv / front_angular.csv.
struct VectorEstimate {
  TimeNs t = 0;
  Vec3 value = Vec3::Zero();
  Mat3 cov = Mat3::Zero();
};

// A row of twist.csv: the smoother's v_B and w_B, NaN where unobservable, with their joint
// covariance (order v, w; NaN where unknown: a file written before it had the columns, or the
// rows and columns of an unobservable component).
struct TwistSample {
  TimeNs t = 0;
  Vec3 v = Vec3::Zero();
  Vec3 w = Vec3::Zero();
  Mat6 cov = Mat6::Constant(std::numeric_limits<double>::quiet_NaN());
};

// A row of a TUM trajectory file (T_W_B).
struct StampedPose {
  TimeNs t = 0;
  Pose T;
};

}  // namespace twist
