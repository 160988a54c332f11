#include "twist/kinematics.h"

#include <Eigen/SVD>

namespace twist {

Mat3 exp_so3(const Vec3& phi) {
  const double a = phi.norm();
  if (a < 1e-12) return Mat3::Identity() + skew(phi);
  return Eigen::AngleAxisd(a, phi / a).toRotationMatrix();
}

std::vector<StampedPose> integrate_twist(const std::vector<TwistSample>& twist) {
  std::vector<StampedPose> out;
  if (twist.empty()) return out;
  Mat3 R = Mat3::Identity();
  Vec3 p = Vec3::Zero();
  out.push_back({twist[0].t, {Quat(R), p}});
  for (std::size_t k = 1; k < twist.size(); ++k) {
    const double dt = ns_to_s(twist[k].t - twist[k - 1].t);
    Vec3 v = 0.5 * (twist[k].v + twist[k - 1].v), w = 0.5 * (twist[k].w + twist[k - 1].w);
    if (!v.allFinite()) v.setZero();
    if (!w.allFinite()) w.setZero();
    const Mat3 dR = exp_so3(w * dt);
    // Midpoint rule on the rotation: the velocity acts at the mid-interval orientation.
    p += R * exp_so3(0.5 * w * dt) * v * dt;
    R = R * dR;
    Eigen::JacobiSVD<Mat3> svd(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
    R = svd.matrixU() * svd.matrixV().transpose();
    out.push_back({twist[k].t, {Quat(R).normalized(), p}});
  }
  return out;
}

}  // namespace twist
