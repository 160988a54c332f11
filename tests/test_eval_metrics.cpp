// LIBS: twist_eval
// LABELS: unit
// The evaluator against hand-computed values (DESIGN 2.4).
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <random>

#include "test_util.h"
#include "twist/eval/metrics.h"
#include "twist/io/sequence.h"

using namespace twist;
using namespace twist::eval;

namespace {

std::vector<GroundTruthSample> gt_line(int n, TimeNs dt, const std::function<Vec3(double)>& v,
                                       const std::function<Vec3(double)>& w) {
  std::vector<GroundTruthSample> gt(n);
  for (int i = 0; i < n; ++i) {
    gt[i].t = i * dt;
    const double t = ns_to_s(gt[i].t);
    gt[i].v_B = v(t);
    gt[i].w_B = w(t);
    gt[i].T_W_B.t = Vec3(t, std::sin(t), 0.1 * t * t);
    gt[i].T_W_B.q = Quat(Eigen::AngleAxisd(0.2 * t, Vec3::UnitZ()));
  }
  return gt;
}

}  // namespace

TEST(EvalMetrics, ConstantOffsetGivesExactAve) {
  const auto gt = gt_line(1001, 5000000, [](double t) { return Vec3(std::sin(t), 2, -1); },
                          [](double t) { return Vec3(0, t, 0); });
  io::Estimate est;
  est.twist.emplace();
  for (const auto& g : gt) est.twist->push_back({g.t, g.v_B + Vec3(0.3, 0.4, 0), g.w_B});
  const Report r = evaluate(gt, est);
  ASSERT_TRUE(r.back && r.back->lin && r.back->ang);
  EXPECT_NEAR(r.back->lin->ave, 0.5, 1e-12);
  EXPECT_NEAR(r.back->lin->rmse, 0.5, 1e-12);
  EXPECT_NEAR(r.back->lin->mean_error.x(), 0.3, 1e-12);
  EXPECT_NEAR(r.back->lin->mean_error.y(), 0.4, 1e-12);
  EXPECT_NEAR(r.back->ang->ave, 0.0, 1e-15);
  EXPECT_DOUBLE_EQ(r.back->coverage, 1.0);
  EXPECT_FALSE(r.front);
}

// gt v_x = A sin(w t), estimate A sin(w (t - tau)): the error is 2 A sin(w tau / 2) cos(w t - w tau / 2),
// whose mean magnitude over whole periods is (2 / pi) 2 A |sin(w tau / 2)| and RMS 2 A |sin(w tau/2)| / sqrt(2).
TEST(EvalMetrics, TimeShiftedSinusoidMatchesAnalyticAve) {
  const double A = 2.0, w = 2 * M_PI * 1.5, tau = 0.03;
  const int n = 200000;               // 10 periods of 1/1.5 s: 6.6667 s
  const TimeNs dt = s_to_ns(10.0 / 1.5 / n);
  auto gt = gt_line(n, dt, [&](double t) { return Vec3(A * std::sin(w * t), 0, 0); }, [](double) { return Vec3::Zero(); });
  io::Estimate est;
  est.front_linear.emplace();
  for (const auto& g : gt) {
    VectorEstimate e;
    e.t = g.t;
    e.value = Vec3(A * std::sin(w * (ns_to_s(g.t) - tau)), 0, 0);
    e.cov = Mat3::Identity();
    est.front_linear->push_back(e);
  }
  const Report r = evaluate(gt, est);
  ASSERT_TRUE(r.front && r.front->lin);
  const double amp = 2 * A * std::abs(std::sin(w * tau / 2));
  EXPECT_NEAR(r.front->lin->ave, 2.0 / M_PI * amp, 1e-4 * amp);
  EXPECT_NEAR(r.front->lin->rmse, amp / std::sqrt(2.0), 1e-4 * amp);
  EXPECT_FALSE(r.front->ang);
}

TEST(EvalMetrics, InterpolationAndCoverage) {
  // Estimate sampled at 20 Hz on half of the gt span; linear gt is reproduced exactly by
  // linear interpolation, so AVE is zero and the coverage one half.
  const auto gt = gt_line(2001, 1000000, [](double t) { return Vec3(3 * t - 1, 0.5, -t); },
                          [](double) { return Vec3::Zero(); });
  Series est;
  for (TimeNs t = 0; t <= 1000000000; t += 50000000) {
    est.t.push_back(t);
    const double s = ns_to_s(t);
    est.v.push_back(Vec3(3 * s - 1, 0.5, -s));
  }
  const ErrorStats s = compare(est, linear_of(gt));
  EXPECT_NEAR(s.ave, 0.0, 1e-12);
  EXPECT_NEAR(s.coverage, 1001.0 / 2001.0, 1e-12);
  // A gap far longer than the usual spacing is not bridged.
  Series gappy = est;
  gappy.t.erase(gappy.t.begin() + 5, gappy.t.begin() + 15);
  gappy.v.erase(gappy.v.begin() + 5, gappy.v.begin() + 15);
  EXPECT_LT(compare(gappy, linear_of(gt)).coverage, s.coverage - 0.2);
}

TEST(EvalMetrics, NanComponentsAreLeftOut) {
  // A 2-D radar's vz is NaN: the error counts x and y only; w all NaN means no angular part.
  const auto gt = gt_line(101, 10000000, [](double) { return Vec3(1, 2, 3); }, [](double) { return Vec3(0, 0, 1); });
  io::Estimate est;
  est.twist.emplace();
  for (const auto& g : gt) est.twist->push_back({g.t, Vec3(1.3, 2.4, nan()), Vec3(nan(), nan(), nan())});
  const Report r = evaluate(gt, est);
  ASSERT_TRUE(r.back && r.back->lin);
  EXPECT_NEAR(r.back->lin->ave, 0.5, 1e-12);
  EXPECT_TRUE(std::isnan(r.back->lin->mean_error.z()));
  EXPECT_FALSE(r.back->ang);
  const std::string j = to_json(r);
  EXPECT_NE(j.find("\"back\""), std::string::npos);
  EXPECT_EQ(j.find("ang_ave"), std::string::npos) << j;
  EXPECT_EQ(j.find("\"front\""), std::string::npos) << j;
}

TEST(EvalMetrics, NeesOfConsistentCovarianceIsItsDimension) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> n01;
  const auto gt = gt_line(4001, 1000000, [](double t) { return Vec3(t, 0, 0); }, [](double) { return Vec3::Zero(); });
  Mat3 P;
  P << 0.04, 0.01, 0, 0.01, 0.02, 0.005, 0, 0.005, 0.09;
  const Mat3 L = P.llt().matrixL();
  std::vector<VectorEstimate> est;
  for (int i = 0; i < 4000; ++i) {
    VectorEstimate e;
    e.t = static_cast<TimeNs>(i) * 1000000;
    e.value = Vec3(ns_to_s(e.t), 0, 0) + L * Vec3(n01(rng), n01(rng), n01(rng));
    e.cov = P;
    est.push_back(e);
  }
  const NeesStats s = nees(est, linear_of(gt));
  EXPECT_EQ(s.samples, 4000u);
  EXPECT_DOUBLE_EQ(s.dof, 3.0);
  EXPECT_GT(s.mean, s.lo95);
  EXPECT_LT(s.mean, s.hi95);
  // A covariance 4x too small is flagged.
  for (auto& e : est) e.cov /= 4;
  EXPECT_GT(nees(est, linear_of(gt)).mean, 10.0);
}

// The back-end's NEES from twist.csv's 6x6 covariance: its v and w blocks, each against an
// independent e^T P^-1 e; components whose rows are NaN (unobservable) are left out, and rows
// without a covariance (an older twist.csv) give no NEES at all.
TEST(EvalMetrics, BackEndNeesFromTheTwistCovariance) {
  const auto gt = gt_line(201, 5000000, [](double t) { return Vec3(t, 1, 0); }, [](double t) { return Vec3(0, 0, t); });
  Mat6 P = Mat6::Zero();
  P.diagonal() << 0.04, 0.09, 0.01, 0.0004, 0.0009, 0.0016;
  P(0, 1) = P(1, 0) = 0.006;
  P(0, 4) = P(4, 0) = 0.001;  // a v-w cross term: not part of either block's NEES
  P(3, 5) = P(5, 3) = 0.0002;
  const Vec3 ev(0.1, -0.2, 0.05), ew(0.01, 0.02, -0.03);
  io::Estimate est;
  est.twist.emplace();
  for (const auto& g : gt) est.twist->push_back({g.t, g.v_B + ev, g.w_B + ew, P});
  Report r = evaluate(gt, est);
  ASSERT_TRUE(r.back && r.back->lin_nees && r.back->ang_nees);
  const Mat3 Pv = P.topLeftCorner<3, 3>(), Pw = P.bottomRightCorner<3, 3>();
  EXPECT_NEAR(r.back->lin_nees->mean, ev.dot(Pv.inverse() * ev), 1e-9);
  EXPECT_NEAR(r.back->ang_nees->mean, ew.dot(Pw.inverse() * ew), 1e-9);
  EXPECT_EQ(r.back->lin_nees->samples, gt.size());
  EXPECT_DOUBLE_EQ(r.back->ang_nees->dof, 3.0);
  const std::string j = to_json(r);
  EXPECT_NE(j.find("\"back\": {"), std::string::npos) << j;
  EXPECT_NE(j.substr(j.find("\"back\"")).find("\"ang_nees\""), std::string::npos) << j;

  // w_z unobservable: NaN value, NaN row and column.
  for (auto& x : *est.twist) {
    x.w.z() = nan();
    x.cov.row(5).setConstant(nan());
    x.cov.col(5).setConstant(nan());
  }
  r = evaluate(gt, est);
  const Eigen::Matrix2d Pxy = P.block<2, 2>(3, 3);
  EXPECT_NEAR(r.back->ang_nees->mean, ew.head<2>().dot(Pxy.inverse() * ew.head<2>()), 1e-9);
  EXPECT_DOUBLE_EQ(r.back->ang_nees->dof, 2.0);

  // No covariance (twist.csv before it had the columns): errors, but no NEES.
  for (auto& x : *est.twist) x.cov.setConstant(nan());
  r = evaluate(gt, est);
  ASSERT_TRUE(r.back && r.back->lin);
  EXPECT_FALSE(r.back->lin_nees);
  EXPECT_FALSE(r.back->ang_nees);
}

// Still phases (|w_gt| < 0.05 rad/s): t < 0.5 s and t > 1.5 s of a rate w_z = 4 sin(pi (t - 0.5))
// in between. The estimate is NaN for t < 0.25 s, off by (0.01, 0, 0) in the first still phase
// and by (0, 0.03, 0) in the last; samples every 5 ms from 0 to 2 s.
TEST(EvalMetrics, StillPhasesAreCountedApart) {
  auto w_of = [](double t) { return Vec3(0, 0, t > 0.5 && t < 1.5 ? 4 * std::sin(M_PI * (t - 0.5)) : 0.0); };
  const auto gt = gt_line(401, 5000000, [](double) { return Vec3(1, 0, 0); }, w_of);
  io::Estimate est;
  est.twist.emplace();
  std::size_t still = 0, nan_still = 0;
  for (const auto& g : gt) {
    const double t = ns_to_s(g.t);
    Vec3 w = g.w_B + (t < 1.0 ? Vec3(0.01, 0, 0) : Vec3(0, 0.03, 0));
    if (t < 0.25 - 1e-9) w = Vec3::Constant(nan());
    est.twist->push_back({g.t, g.v_B, w});
    if (g.w_B.norm() < 0.05) {
      ++still;
      nan_still += t < 0.25 - 1e-9;
    }
  }
  const Report r = evaluate(gt, est);
  ASSERT_TRUE(r.back && r.back->still);
  const StillStats& s = *r.back->still;
  EXPECT_EQ(s.samples, still);
  EXPECT_NEAR(s.finite, 1.0 - static_cast<double>(nan_still) / still, 1e-12);
  // Finite still samples: those in [0.25, 1) are off by 0.01, those after 1 s by 0.03.
  std::size_t a = 0, b = 0;
  for (const auto& g : gt) {
    const double t = ns_to_s(g.t);
    if (g.w_B.norm() >= 0.05 || t < 0.25 - 1e-9) continue;
    (t < 1.0 ? a : b)++;
  }
  EXPECT_NEAR(s.ave, (0.01 * a + 0.03 * b) / (a + b), 1e-12);
  EXPECT_NEAR(s.max, 0.03, 1e-12);
  EXPECT_NE(to_json(r).find("\"still_finite\""), std::string::npos);
  // A sequence that never rests has no still report; a wider still rate finds more samples.
  const auto moving = gt_line(401, 5000000, [](double) { return Vec3(1, 0, 0); }, [](double) { return Vec3(0, 0, 1); });
  io::Estimate em;
  em.twist.emplace();
  for (const auto& g : moving) em.twist->push_back({g.t, g.v_B, g.w_B});
  EXPECT_FALSE(evaluate(moving, em).back->still);
  EvalOptions wide;
  wide.still_rate = 1.5;
  EXPECT_EQ(evaluate(moving, em, wide).back->still->samples, moving.size());
}

TEST(EvalMetrics, UmeyamaRecoversRigidTransform) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-5, 5);
  const Mat3 R = Eigen::AngleAxisd(2.1, Vec3(0.3, -0.5, 0.8).normalized()).toRotationMatrix();
  const Vec3 t(1.5, -7.25, 0.125);
  std::vector<Vec3> src, dst;
  for (int i = 0; i < 50; ++i) {
    src.push_back(Vec3(u(rng), u(rng), u(rng)));
    dst.push_back(R * src.back() + t);
  }
  const Rigid r = umeyama(src, dst);
  EXPECT_LT((r.R - R).norm(), 1e-9);
  EXPECT_LT((r.t - t).norm(), 1e-9);
  EXPECT_NEAR(r.R.determinant(), 1.0, 1e-12);
}

TEST(EvalMetrics, TrajectoryErrorOfRigidlyMovedTrajectoryIsZero) {
  const auto gt = gt_line(1001, 10000000, [](double) { return Vec3::Zero(); }, [](double) { return Vec3::Zero(); });
  const Pose T{Quat(Eigen::AngleAxisd(0.7, Vec3::UnitZ())), Vec3(3, 2, 1)};
  std::vector<StampedPose> est;
  for (const auto& g : gt) est.push_back({g.t, T * g.T_W_B});
  const TrajectoryError te = trajectory_error(gt, est);
  EXPECT_EQ(te.windows, 2u);  // 0..10 s: windows at 0 and 5 s; the one at 10 s holds a single sample
  EXPECT_LT(te.max_rmse, 1e-9);
  // A drifting estimate has an error.
  for (std::size_t i = 0; i < est.size(); ++i) est[i].T.t += Vec3(0.01 * i * i * 1e-3, 0, 0);
  EXPECT_GT(trajectory_error(gt, est).mean_rmse, 1e-3);
}
