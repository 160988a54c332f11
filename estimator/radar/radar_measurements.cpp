#include "twist/est/radar_ego.h"

#include <Eigen/Cholesky>
#include <cmath>

namespace twist::est {

// The bias gain of the fit: d_i = -h_i^T v + b gives v_S - b g, g = A^-1 sum h_i / s_i^2 with
// A = sum h_i h_i^T / s_i^2 over the inliers (in the plane for a 2-D radar).
RadarVelocityMeasurement velocity_measurement(const RadarScan& scan, const RadarEgoResult& result,
                                              const RadarCalibration& radar) {
  RadarVelocityMeasurement m{scan.t, scan.radar, result.v_S, result.cov, radar.T_B_S};
  if (!result.ok) return m;
  const bool planar = !std::isfinite(result.v_S.z());
  const Vec3 v0 = planar ? Vec3(result.v_S.x(), result.v_S.y(), 0.0) : result.v_S;
  if (!v0.allFinite()) return m;
  Mat3 A = Mat3::Zero();
  Vec3 sum_h = Vec3::Zero();
  for (std::size_t i = 0; i < scan.size(); ++i) {
    if (i < result.inlier.size() && !result.inlier[i]) continue;
    Vec3 h = scan.points[i].normalized();
    if (planar) h.z() = 0.0;
    const double s = radar_residual_sigma(scan.points[i], v0, radar.noise);
    if (!(s > 0.0) || !h.allFinite()) continue;
    A += h * h.transpose() / (s * s);
    sum_h += h / (s * s);
  }
  const int n = planar ? 2 : 3;
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(A.topLeftCorner(n, n));
  if (ldlt.info() != Eigen::Success || !(ldlt.rcond() > 1e-12)) return m;
  m.bias_gain.head(n) = ldlt.solve(sum_h.head(n));
  if (!m.bias_gain.allFinite()) m.bias_gain.setZero();
  return m;
}

DopplerScanMeasurement doppler_measurement(const RadarScan& scan, const RadarEgoResult& result,
                                           const RadarCalibration& radar) {
  DopplerScanMeasurement dm;
  dm.t = scan.t;
  dm.radar = scan.radar;
  dm.T_B_S = radar.T_B_S;
  const Vec3 v0 = result.v_S.allFinite() ? result.v_S : Vec3(result.v_S.x(), result.v_S.y(), 0.0);
  for (std::size_t i = 0; i < scan.size(); ++i) {
    if (i < result.inlier.size() && !result.inlier[i]) continue;
    dm.points.push_back(scan.points[i]);
    double d = scan.doppler[i];
    if (result.doppler_max > 0 && v0.allFinite()) {
      const double w = 2.0 * result.doppler_max;
      d -= w * std::round((d + scan.points[i].normalized().dot(v0)) / w);
    }
    dm.doppler.push_back(d);
    dm.sigma.push_back(radar_residual_sigma(scan.points[i], v0, radar.noise));
  }
  return dm;
}

}  // namespace twist::est
