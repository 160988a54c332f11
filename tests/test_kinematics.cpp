// LIBS: twist_core
// LABELS: unit
#include <gtest/gtest.h>

#include <cmath>

#include "twist/kinematics.h"

using namespace twist;

// A car on a circle with 2-D radars only: v_z, w_x, w_y are NaN (unobserved). Each NaN component
// counts as zero on its own, so the planar path still integrates: constant v = 1 m/s forward and
// yaw rate 0.5 rad/s give p(t) = (sin(wt), 1 - cos(wt)) / w. The midpoint rule takes each step's
// chord as v dt instead of 2 sin(w dt / 2) / w: a relative (w dt)^2 / 24 per step, so the
// position is off by at most t v (w dt)^2 / 24 (2.1e-6 m at 2 s); the heading is exact.
TEST(Kinematics, UnobservedComponentsCountAsZeroEachOnItsOwn) {
  const double w = 0.5;
  std::vector<TwistSample> tw;
  for (int k = 0; k <= 200; ++k) {
    TwistSample s;
    s.t = k * 10'000'000;
    s.v = Vec3(1.0, 0.0, nan());
    s.w = Vec3(nan(), nan(), w);
    tw.push_back(s);
  }
  const auto poses = integrate_twist(tw);
  ASSERT_EQ(poses.size(), tw.size());
  for (const auto& p : poses) {
    const double t = ns_to_s(p.t);
    const double bound = 1e-12 + 1.01 * t * (w * 0.01) * (w * 0.01) / 24;
    EXPECT_NEAR(p.T.t.x(), std::sin(w * t) / w, bound) << t;
    EXPECT_NEAR(p.T.t.y(), (1 - std::cos(w * t)) / w, bound) << t;
    EXPECT_EQ(p.T.t.z(), 0.0);
    EXPECT_NEAR(p.T.q.angularDistance(Quat(Eigen::AngleAxisd(w * t, Vec3::UnitZ()))), 0.0, 1e-9) << t;
  }
}
