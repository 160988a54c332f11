// Kinematics on twist samples: rotation exponential and pose integration (DESIGN section 1
// twist convention: v_B and w_B expressed in the body).
#pragma once

#include <vector>

#include "twist/types.h"

namespace twist {

// Exp: so(3) -> SO(3), the rotation by |phi| about phi / |phi| (I + [phi]x near zero).
Mat3 exp_so3(const Vec3& phi);

// Pose by integrating the twist: R_{k+1} = R_k Exp(w dt), p_{k+1} = p_k + R_k Exp(w dt / 2) v dt
// (v, w the midpoint values of the interval); starts at the identity. A NaN component (not
// observed) counts as zero motion along or about it, each component on its own.
std::vector<StampedPose> integrate_twist(const std::vector<TwistSample>& twist);

// The same, one sample at a time (for a twist stream of any length).
class TwistIntegrator {
 public:
  // The pose at sample w (the identity at the first).
  StampedPose add(const TwistSample& w);

 private:
  bool started_ = false;
  TwistSample last_;
  Mat3 R_ = Mat3::Identity();
  Vec3 p_ = Vec3::Zero();
};

}  // namespace twist
