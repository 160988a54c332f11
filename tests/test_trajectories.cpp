// LIBS: twist_gen
// LABELS: unit
// Reference trajectories: consistent derivatives, paper statistics, exact peak rates, seeds.
#include <gtest/gtest.h>

#include "twist/gen/trajectories.h"

using namespace twist;
using namespace twist::gen;

namespace {
Trajectory make(const std::string& p, double dur, std::uint64_t seed, double peak = 0, double rest = 0) {
  TrajectoryOptions o;
  o.rest_s = rest;
  o.profile = p;
  o.duration_s = dur;
  o.seed = seed;
  o.peak_rate_rad_s = peak;
  o.start.t = Vec3(1, 2, 3);
  o.start.q = Quat(Eigen::AngleAxisd(0.4, Vec3::UnitZ()));
  return make_trajectory(o);
}
// v, a and w of the reference at t against central differences of p, v and q; w_dot too when
// `angular_acceleration` (the ease of a rest phase is C2 in attitude, its w_dot only piecewise).
void expect_consistent_derivatives(const Trajectory& tr, double t, const std::string& what,
                                   bool angular_acceleration = true) {
  const double h = 1e-5;
  const auto s = tr.reference(t), a = tr.reference(t - h), b = tr.reference(t + h);
  EXPECT_LT(((b.p_W - a.p_W) / (2 * h) - s.v_W).norm(), 1e-6 * (1 + s.v_W.norm())) << what << " t=" << t;
  EXPECT_LT(((b.v_W - a.v_W) / (2 * h) - s.a_W).norm(), 1e-4 * (1 + s.a_W.norm())) << what << " t=" << t;
  // d/dt q = q * (0, w/2): compare w with the rotation between neighbours.
  const Eigen::AngleAxisd aa(Mat3(a.q_WB.toRotationMatrix().transpose() * b.q_WB.toRotationMatrix()));
  EXPECT_LT((aa.axis() * aa.angle() / (2 * h) - s.w_B).norm(), 1e-5 * (1 + s.w_B.norm())) << what << " t=" << t;
  if (angular_acceleration) {
    EXPECT_LT(((b.w_B - a.w_B) / (2 * h) - s.w_dot_B).norm(), 2e-3 * (1 + s.w_dot_B.norm())) << what << " t=" << t;
  }
}

}  // namespace

// The reference's derivatives are those of its own position and attitude.
TEST(Trajectories, DerivativesAreConsistent) {
  for (const auto& p : profile_names()) {
    const auto tr = make(p, 4.0, 3, is_agile(p) ? 12.0 : 0.0);
    for (double t = 0.37; t < 3.9; t += 0.61) expect_consistent_derivatives(tr, t, p);
  }
}

TEST(Trajectories, StartsAtTheStartPose) {
  for (const auto& p : {"dji", "hand", "road", "flip", "spin"}) {
    const auto s = make(p, 3.0, 1).reference(0.0);
    EXPECT_LT((s.p_W - Vec3(1, 2, 3)).norm(), 1e-9) << p;
  }
}

// The paper twins' reference statistics fall in the ranges of the paper's recordings.
TEST(Trajectories, PaperTwinStatistics) {
  for (const auto& p : {"dji", "hand", "road"}) {
    for (std::uint64_t seed : {1u, 2u, 3u}) {
      const auto tr = make(p, 10.0, seed);
      const auto r = paper_range(p);
      EXPECT_TRUE(r.contains(tr.stats)) << p << " seed " << seed << ": lin max " << tr.stats.lin_max << " mean "
                                        << tr.stats.lin_mean << ", ang max " << tr.stats.ang_max << " mean "
                                        << tr.stats.ang_mean;
    }
  }
}

TEST(Trajectories, PeakRateIsExact) {
  for (const auto& p : {"flip", "spin", "lissajous", "random"}) {
    for (double W : {1.0, 20.0, 40.0}) {
      const auto tr = make(p, 3.0, 5, W);
      EXPECT_NEAR(motion_stats(tr.reference, 3.0, 1e-3).ang_max, W, 2e-3 * W) << p << " W=" << W;
    }
  }
}

// A manoeuvre with rest phases is still (exactly) at both ends, eases in and out with
// consistent derivatives, and keeps its peak rate.
TEST(Trajectories, RestPhasesHoldStillAndKeepThePeak) {
  const double D = 2.0, rest = 0.4;
  for (const auto& p : {"flip", "spin", "lissajous", "random"}) {
    for (double W : {2.0, 10.0, 40.0}) {
      const auto tr = make(p, D, 3, W, rest);
      for (double t = 0.0; t <= D + 1e-9; t += 0.01) {
        if (t > rest && t < D - rest) continue;
        const auto s = tr.reference(t);
        EXPECT_EQ(s.v_W.norm(), 0.0) << p << " W=" << W << " t=" << t;
        EXPECT_EQ(s.w_B.norm(), 0.0) << p << " W=" << W << " t=" << t;
      }
      EXPECT_LT((tr.reference(0.0).p_W - Vec3(1, 2, 3)).norm(), 1e-9) << p;
      EXPECT_NEAR(motion_stats(tr.reference, D, 1e-3).ang_max, W, 2e-3 * W) << p << " W=" << W;
      // Through the ease in and out (0.4 to 0.6 s, 1.4 to 1.6 s): the reference's derivatives.
      for (double t : {0.43, 0.52, 0.58, 1.45, 1.53}) expect_consistent_derivatives(tr, t, p, false);
    }
  }
  // Rest 0 is the profile itself.
  const auto a = make("random", D, 3, 10.0, 0.0).reference(1.1), b = make("random", D, 3, 10.0).reference(1.1);
  EXPECT_EQ(a.q_WB.coeffs(), b.q_WB.coeffs());
}

TEST(Trajectories, SeedsAreDeterministicAndDistinct) {
  for (const auto& p : profile_names()) {
    const auto a = make(p, 2.0, 7).reference(1.3), b = make(p, 2.0, 7).reference(1.3);
    EXPECT_EQ(a.p_W, b.p_W) << p;
    EXPECT_EQ(a.q_WB.coeffs(), b.q_WB.coeffs()) << p;
    const auto c = make(p, 2.0, 8).reference(1.3);
    EXPECT_GT((a.p_W - c.p_W).norm() + (a.q_WB.coeffs() - c.q_WB.coeffs()).norm(), 1e-6) << p;
  }
}

TEST(Trajectories, BadOptionsAreRefused) {
  EXPECT_THROW(make("tumble", 1.0, 1), std::invalid_argument);
  EXPECT_THROW(make("flip", -1.0, 1), std::invalid_argument);
  EXPECT_THROW(make("dji", 1.0, 1, 5.0), std::invalid_argument);
  EXPECT_THROW(make("flip", 1.0, 1, 5.0, 0.5), std::invalid_argument);   // no time left to move
  EXPECT_THROW(make("flip", 2.0, 1, 5.0, -0.1), std::invalid_argument);
  EXPECT_THROW(make("road", 2.0, 1, 0.0, 0.3), std::invalid_argument);   // twins have no rest

}
