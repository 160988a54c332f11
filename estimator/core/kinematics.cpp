#include "twist/kinematics.h"

#include <Eigen/SVD>
#include <cmath>

namespace twist {

Mat3 exp_so3(const Vec3& phi) {
  const double a = phi.norm();
  if (a < 1e-12) return Mat3::Identity() + skew(phi);
  return Eigen::AngleAxisd(a, phi / a).toRotationMatrix();
}

StampedPose TwistIntegrator::add(const TwistSample& w) {
  if (started_) {
    const double dt = ns_to_s(w.t - last_.t);
    Vec3 v = 0.5 * (w.v + last_.v), wm = 0.5 * (w.w + last_.w);
    // An unobserved component (NaN) counts as zero, each on its own: a car's 2-D radars leave
    // v_z, w_x and w_y unobserved, and its planar path must still integrate.
    v = v.unaryExpr([](double x) { return std::isfinite(x) ? x : 0.0; });
    wm = wm.unaryExpr([](double x) { return std::isfinite(x) ? x : 0.0; });
    const Mat3 dR = exp_so3(wm * dt);
    // Midpoint rule on the rotation: the velocity acts at the mid-interval orientation.
    p_ += R_ * exp_so3(0.5 * wm * dt) * v * dt;
    R_ = R_ * dR;
    Eigen::JacobiSVD<Mat3> svd(R_, Eigen::ComputeFullU | Eigen::ComputeFullV);
    R_ = svd.matrixU() * svd.matrixV().transpose();
  }
  const bool first = !started_;
  started_ = true;
  last_ = w;
  return {w.t, {first ? Quat(R_) : Quat(R_).normalized(), p_}};
}

std::vector<StampedPose> integrate_twist(const std::vector<TwistSample>& twist) {
  std::vector<StampedPose> out;
  TwistIntegrator integrator;
  for (const auto& w : twist) out.push_back(integrator.add(w));
  return out;
}

}  // namespace twist
