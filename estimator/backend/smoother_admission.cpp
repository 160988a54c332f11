#include "smoother_admission.h"

#include <cmath>
#include <utility>

#include "smoother_knots.h"
#include "twist/est/smoother_costs.h"

namespace twist::est::detail {
namespace {

std::string radar_index_problem(int radar) {
  return "radar index " + std::to_string(radar) + " out of range";
}

std::string pose_problem(const Pose& T) {
  if (!T.t.allFinite() || !T.q.coeffs().allFinite()) return "extrinsic has NaN or infinite values";
  if (std::abs(T.q.norm() - 1.0) > 1e-6) return "extrinsic quaternion is not unit";
  return "";
}
std::string rotation_problem(const Mat3& R, const char* name) {
  if (!R.allFinite()) return "rotation has NaN or infinite values";
  if ((R.transpose() * R - Mat3::Identity()).norm() > 1e-6 || R.determinant() < 0.0)
    return std::string(name) + " is not a rotation matrix";
  return "";
}

// kFixed keeps the finite components only: a NaN one is unobservable (vz of a 2-D radar), an
// infinite one is an error.
std::string fixed_weights(const Vec3& value, double weight, Whitening* L) {
  int m = 0;
  for (int i = 0; i < 3; ++i) {
    if (std::isfinite(value[i])) ++m;
    else if (!std::isnan(value[i])) return "infinite component";
  }
  if (m == 0) return "no finite component";
  L->setZero(m, 3);
  for (int i = 0, r = 0; i < 3; ++i)
    if (std::isfinite(value[i])) (*L)(r++, i) = weight;
  return "";
}

std::string weights_for(const SmootherOptions& opt, const Vec3& value, const Mat3& cov,
                        double fixed_weight, Whitening* L) {
  if (opt.weights == SmootherWeights::kFixed) return fixed_weights(value, fixed_weight, L);
  return whitening_3d(value, cov, L);
}

std::string at(TimeNs t) { return " at t=" + std::to_string(t) + " ns"; }

// Messages are built on refusal only: admission is on the hot path of every measurement.
std::string doppler_problem(const DopplerScanMeasurement& m) {
  const std::size_t n = m.points.size();
  if (n == 0) return "Doppler scan" + at(m.t) + " has no detections";
  if (m.doppler.size() != n)
    return "Doppler scan: " + std::to_string(n) + " points but " + std::to_string(m.doppler.size()) +
           " Doppler values";
  if (m.sigma.size() != 1 && m.sigma.size() != n)
    return "Doppler scan: sigma must hold 1 or " + std::to_string(n) + " values";
  for (std::size_t i = 0; i < n; ++i) {
    const double s = m.sigma.size() == 1 ? m.sigma[0] : m.sigma[i];
    const char* bad = !m.points[i].allFinite() || !std::isfinite(m.doppler[i]) ? " has NaN or infinite values"
                      : m.points[i].norm() < 1e-6                              ? " is at range 0"
                                                                               : nullptr;
    if (bad) return "Doppler scan: detection " + std::to_string(i) + bad;
    if (!(s > 0.0 && std::isfinite(s)))
      return "Doppler scan: sigma of detection " + std::to_string(i) + " must be > 0";
  }
  return "";
}

std::string flows_problem(const NormalFlowPatchMeasurement& m) {
  if (m.flows.empty()) return "normal flow patch" + at(m.t) + " is empty";
  for (std::size_t i = 0; i < m.flows.size(); ++i) {
    const auto& f = m.flows[i];
    const char* bad = !f.x.allFinite() || !f.n.allFinite() || !std::isfinite(f.s) ? " has NaN or infinite values"
                      : std::abs(f.n.norm() - 1.0) > 1e-6 ? ": direction n is not a unit vector"
                      : !(f.sigma > 0.0 && std::isfinite(f.sigma)) ? ": sigma must be > 0"
                                                                   : nullptr;
    if (bad) return "normal flow " + std::to_string(i) + bad;
  }
  return "";
}

Item item_of(Kind kind, TimeNs t, int clock) {
  Item it;
  it.kind = kind;
  it.t = t;
  it.clock = clock;
  return it;
}

}  // namespace

std::string check(const RadarVelocityMeasurement& m, const SmootherOptions& opt, Whitening* L, long* count) {
  if (!radar_index_ok(m.radar)) return radar_index_problem(m.radar);
  if (auto p = pose_problem(m.T_B_S); !p.empty()) return "radar velocity: " + p;
  if (auto why = weights_for(opt, m.v_S, m.cov, opt.radar_weight, L); !why.empty())
    return "radar velocity" + at(m.t) + ": " + why;
  *count = 1;
  return "";
}

std::string check(const AngularVelocityMeasurement& m, const SmootherOptions& opt, Whitening* L, long* count) {
  if (auto p = rotation_problem(m.R_BC, "R_BC"); !p.empty()) return "angular velocity: " + p;
  if (auto why = weights_for(opt, m.w_C, m.cov, opt.angular_weight, L); !why.empty())
    return "angular velocity" + at(m.t) + ": " + why;
  *count = 1;
  return "";
}

std::string check(const GyroMeasurement& m, const SmootherOptions&, Whitening* L, long* count) {
  if (auto p = rotation_problem(m.R_BS, "R_BS"); !p.empty()) return "gyro: " + p;
  // Never fixed weights: the bias prior and its walk are in rad/s, so the gyro's noise must be too.
  if (auto why = whitening_3d(m.w_S, m.cov, L); !why.empty()) return "gyro" + at(m.t) + ": " + why;
  *count = 1;
  return "";
}

std::string check(const AccelMeasurement& m, const SmootherOptions&, Whitening* L, long* count) {
  if (auto p = pose_problem(m.T_B_S); !p.empty()) return "accelerometer: " + p;
  if (auto why = whitening_3d(m.a_S, m.cov, L); !why.empty()) return "accelerometer" + at(m.t) + ": " + why;
  *count = 1;
  return "";
}

std::string check(const DopplerScanMeasurement& m, const SmootherOptions& opt, Whitening*, long* count) {
  if (!opt.tightly_coupled) return "Doppler detections are residuals only with tightly_coupled: true";
  if (!radar_index_ok(m.radar)) return radar_index_problem(m.radar);
  if (auto p = pose_problem(m.T_B_S); !p.empty()) return "Doppler scan: " + p;
  if (auto p = doppler_problem(m); !p.empty()) return p;
  *count = static_cast<long>(m.points.size());
  return "";
}

std::string check(const NormalFlowPatchMeasurement& m, const SmootherOptions& opt, Whitening*, long* count) {
  if (!opt.tightly_coupled) return "normal flows are residuals only with tightly_coupled: true";
  if (auto p = pose_problem(m.T_B_C); !p.empty()) return "normal flow patch: " + p;
  if (auto p = flows_problem(m); !p.empty()) return p;
  *count = static_cast<long>(m.flows.size());
  return "";
}

int clock_of(const RadarVelocityMeasurement& m) { return radar_clock(m.radar); }
int clock_of(const AngularVelocityMeasurement&) { return kCameraClock; }
int clock_of(const GyroMeasurement&) { return kImuClock; }
int clock_of(const AccelMeasurement&) { return kImuClock; }
int clock_of(const DopplerScanMeasurement& m) { return radar_clock(m.radar); }
int clock_of(const NormalFlowPatchMeasurement&) { return kCameraClock; }

Item make_item(const RadarVelocityMeasurement& m, Whitening&& L) {
  Item it = item_of(Kind::kRadar, m.t, clock_of(m));
  it.radar = m;
  it.L = std::move(L);
  return it;
}
Item make_item(const AngularVelocityMeasurement& m, Whitening&& L) {
  Item it = item_of(Kind::kAngular, m.t, clock_of(m));
  it.angular = m;
  it.L = std::move(L);
  return it;
}
Item make_item(const GyroMeasurement& m, Whitening&& L) {
  Item it = item_of(Kind::kGyro, m.t, clock_of(m));
  it.angular.t = m.t;
  it.angular.w_C = m.w_S;
  it.angular.cov = m.cov;
  it.angular.R_BC = m.R_BS;
  it.L = std::move(L);
  return it;
}
Item make_item(const AccelMeasurement& m, Whitening&& L) {
  Item it = item_of(Kind::kAccel, m.t, clock_of(m));
  it.accel = m;
  it.L = std::move(L);
  return it;
}
Item make_item(const DopplerScanMeasurement& m, Whitening&&) {
  Item it = item_of(Kind::kDoppler, m.t, clock_of(m));
  it.doppler = m;
  return it;
}
Item make_item(const NormalFlowPatchMeasurement& m, Whitening&&) {
  Item it = item_of(Kind::kFlow, m.t, clock_of(m));
  it.flow = m;
  return it;
}

long& accepted_count(SmootherStats& stats, Kind kind) {
  switch (kind) {
    case Kind::kRadar: return stats.radar_velocities;
    case Kind::kAngular: return stats.angular_velocities;
    case Kind::kGyro: return stats.gyro_samples;
    case Kind::kAccel: return stats.accel_samples;
    case Kind::kDoppler: return stats.doppler_detections;
    case Kind::kFlow: break;
  }
  return stats.normal_flows;
}

}  // namespace twist::est::detail
