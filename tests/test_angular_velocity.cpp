// LIBS: twist_events
// LABELS: unit
// Angular velocity from normal flows: exact flows of the motion field of random scenes (known
// w, v and inverse depths), noise against the reported covariance, 30% outliers, refusals.
#include <gtest/gtest.h>

#include <numeric>
#include <random>

#include "fixtures.h"
#include "twist/est/angular_velocity.h"
#include "twist/frames.h"

using namespace twist;
using namespace twist::est;

namespace {

struct Scene {
  std::vector<FlowMeasurement> flows;
  std::vector<double> rho;  // per patch
};

// K fronto-parallel patches (one inverse depth each) of M normal flows. `colocated` puts a
// patch's flows at one point (a corner: the paper's route is then exact); otherwise they
// spread over about 6 px. Each flow: a random normal n, x_dot = rho A v + B w, g = n / (n.x_dot)
// so that g.x_dot = 1. sigma_rel: Gaussian noise on g, sigma = sigma_rel |g|, with that
// covariance reported; outliers: that fraction of flows gets a random, outlying gradient.
Scene make_scene(std::mt19937& rng, const Vec3& w, const Vec3& v, int K, int M, bool colocated,
                 double sigma_rel = 0.0, double outliers = 0.0) {
  std::uniform_real_distribution<double> ux(-0.6, 0.6), uy(-0.45, 0.45), urho(0.2, 2.0),
      du(-0.03, 0.03), uang(0, 2 * M_PI), u01(0, 1), umag(0.1, 3.0);
  std::normal_distribution<double> n01;
  Scene s;
  for (int k = 0; k < K; ++k) {
    const Vec2 c(ux(rng), uy(rng));
    const double rho = urho(rng);
    s.rho.push_back(rho);
    for (int j = 0; j < M; ++j) {
      FlowMeasurement f;
      f.patch = 1000 + 7 * k;  // ids need not be dense
      f.x = colocated ? c : Vec2(c + Vec2(du(rng), du(rng)));
      const Vec2 xdot = rho * motion_A(f.x) * v + motion_B(f.x) * w;
      Vec2 n;
      do {
        const double a = uang(rng);
        n = Vec2(std::cos(a), std::sin(a));
      } while (std::abs(n.dot(xdot)) < 0.3 * xdot.norm());  // keep clear of the aperture limit
      f.g = n / n.dot(xdot);
      const double sg = sigma_rel * f.g.norm();
      f.cov_g = (sigma_rel > 0 ? sg * sg : 1e-6 * f.g.squaredNorm()) * Mat2::Identity();
      if (sigma_rel > 0) f.g += sg * Vec2(n01(rng), n01(rng));
      if (u01(rng) < outliers) {
        // A random gradient, drawn until it is outlying: more than 5 sigma off the truth
        // (closer ones are indistinguishable from noise by any estimator).
        // Its covariance follows the same model as the inliers' (sigma_rel |g|), as a fit
        // would report it.
        double sx;
        do {
          const double a = uang(rng);
          f.g = umag(rng) * Vec2(std::cos(a), std::sin(a));
          const double so = sigma_rel * f.g.norm();
          f.cov_g = so * so * Mat2::Identity();
          sx = std::sqrt(xdot.dot(f.cov_g * xdot));
        } while (std::abs(f.g.dot(xdot) - 1.0) < 5.0 * sx);
      }
      f.t = 1000 * j;
      s.flows.push_back(f);
    }
  }
  return s;
}

Vec3 random_vec(std::mt19937& rng, double scale) {
  std::normal_distribution<double> n01;
  return scale * Vec3(n01(rng), n01(rng), n01(rng));
}

double nees(const AngularSolveResult& r, const Vec3& w) {
  const Vec3 e = r.w - w;
  return e.dot(r.cov.inverse() * e);
}

// Consistency of T trials' NEES with chi2(3): the mean within k standard errors of 3
// (variance 6), and the share beyond the 99% quantile 11.34 within 1% plus 4 standard errors.
void expect_consistent(const std::vector<double>& q, double k, const std::string& what) {
  const double T = static_cast<double>(q.size());
  double mean = 0, tail = 0;
  for (double x : q) {
    mean += x / T;
    tail += (x > 11.34) / T;
  }
  EXPECT_NEAR(mean, 3.0, k * std::sqrt(6.0 / T)) << what;
  EXPECT_LT(tail, 0.01 + 4.0 * std::sqrt(0.01 * 0.99 / T)) << what;
}

}  // namespace

// The exact model: no prior on the inverse depths (the default prior N(0, 1) pulls them, and
// with them w, off exact data whose depths are near; see the ambiguity test below).
AngularSolveOptions exact_model() {
  AngularSolveOptions o;
  o.inverse_depth_prior_sigma = 0.0;
  return o;
}

TEST(AngularVelocity, GeneralRouteIsExactWithTranslation) {
  std::mt19937 rng(1);
  for (int trial = 0; trial < 20; ++trial) {
    const Vec3 w = random_vec(rng, 2.0), v = random_vec(rng, 1.5);
    const Scene s = make_scene(rng, w, v, 30, 6, false);
    const auto r = solve_rotation_normal_flow(s.flows, v, exact_model());
    ASSERT_TRUE(r.ok) << r.reason;
    EXPECT_LT((r.w - w).norm(), 1e-9) << "trial " << trial;
    // Ignoring the translation (v = 0) is not an option here: far off.
    const auto r0 = solve_rotation_normal_flow(s.flows, Vec3::Zero(), AngularSolveOptions());
    ASSERT_TRUE(r0.ok);
    EXPECT_GT((r0.w - w).norm(), 1e-3);
  }
}

// A fast turn about the camera's y axis seen with a small sideways velocity (the lever arm's
// w x t_BC: 10 rad/s at 3 cm), over edges that run mostly vertically (normals within 30 deg of
// the image x axis, as a spin past walls and shelves gives): per patch x_dot has the
// horizontal part -rho v_x - (1 + x^2) w_y + ..., and the turn differs from a translation only
// by the small change of 1 + x^2 across a patch. With free depths, a patch a few cm away
// explains the turn about as well as the turn does, and the noise picks the mix; the prior
// (rho ~ N(0, 1): points beyond about a metre) rules those depths out. 30 px patches of a
// 225 px focal length (+-0.067), scenes at 2-5 m, 5% noise on the gradients.
TEST(AngularVelocity, InverseDepthPriorResolvesTheTurnAlongTheLeverArm) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> ux(-0.6, 0.6), uy(-0.45, 0.45), urho(0.2, 0.5),
      du(-0.067, 0.067), uang(-M_PI / 6, M_PI / 6);
  std::normal_distribution<double> n01;
  const Vec3 w(0.3, -10.0, 0.2), v(0.3, 0.0, 0.0);
  double err_free = 0, err_prior = 0;
  const int trials = 10;
  for (int trial = 0; trial < trials; ++trial) {
    std::vector<FlowMeasurement> flows;
    for (int k = 0; k < 60; ++k) {
      const Vec2 c(ux(rng), uy(rng));
      const double rho = urho(rng);
      for (int j = 0; j < 20; ++j) {
        FlowMeasurement f;
        f.patch = k;
        f.x = c + Vec2(du(rng), du(rng));
        const Vec2 xdot = rho * motion_A(f.x) * v + motion_B(f.x) * w;
        const double a = uang(rng) + (j % 2 ? M_PI : 0.0);
        const Vec2 n(std::cos(a), std::sin(a));
        f.g = n / n.dot(xdot);
        const double sg = 0.05 * f.g.norm();
        f.cov_g = sg * sg * Mat2::Identity();
        f.g += sg * Vec2(n01(rng), n01(rng));
        flows.push_back(f);
      }
    }
    const auto free_depth = solve_rotation_normal_flow(flows, v, exact_model());
    const auto prior = solve_rotation_normal_flow(flows, v, AngularSolveOptions());
    ASSERT_TRUE(free_depth.ok && prior.ok);
    err_free += (free_depth.w - w).norm() / trials;
    err_prior += (prior.w - w).norm() / trials;
  }
  std::printf("turn along the lever arm: mean |error| free depths %.3f, with the prior %.3f rad/s\n",
              err_free, err_prior);
  EXPECT_LT(err_prior, 0.02 * w.norm());
  EXPECT_GT(err_free, 2.0 * err_prior);  // measured: 0.379 against 0.158
}

TEST(AngularVelocity, GeneralRouteIsExactInPureRotationAndTheEpipolarRouteRefuses) {
  std::mt19937 rng(2);
  for (int trial = 0; trial < 20; ++trial) {
    const Vec3 w = random_vec(rng, 2.0);
    const Scene s = make_scene(rng, w, Vec3::Zero(), 30, 4, trial % 2 == 0);
    const auto r = solve_rotation_normal_flow(s.flows, Vec3::Zero(), AngularSolveOptions());
    ASSERT_TRUE(r.ok) << r.reason;
    EXPECT_LT((r.w - w).norm(), 1e-9);
    const auto e = solve_rotation_epipolar(s.flows, Vec3::Zero(), AngularSolveOptions());
    EXPECT_FALSE(e.ok);
    EXPECT_NE(e.reason.find("min_speed"), std::string::npos) << e.reason;
    const auto e2 = solve_rotation_epipolar(s.flows, Vec3(1e-5, 0, 0), AngularSolveOptions());
    EXPECT_FALSE(e2.ok);
  }
}

TEST(AngularVelocity, EpipolarRouteIsExactWithTranslation) {
  std::mt19937 rng(3);
  for (int trial = 0; trial < 20; ++trial) {
    const Vec3 w = random_vec(rng, 2.0), v = random_vec(rng, 1.5);
    const Scene s = make_scene(rng, w, v, 40, 3, true);
    const auto r = solve_rotation_epipolar(s.flows, v, AngularSolveOptions());
    ASSERT_TRUE(r.ok) << r.reason;
    EXPECT_LT((r.w - w).norm(), 1e-9) << "trial " << trial;
    EXPECT_GE(r.used, 30);  // patches whose normals are nearly parallel give no full flow
    // The general route agrees on the same flows.
    const auto g = solve_rotation_normal_flow(s.flows, v, exact_model());
    ASSERT_TRUE(g.ok);
    EXPECT_LT((g.w - w).norm(), 1e-9);
  }
}

TEST(AngularVelocity, NoiseStaysWithinTheReportedCovariance) {
  // 2% Gaussian noise on every gradient, with that covariance given. The error must be
  // consistent with the reported covariance: NEES ~ chi2(3) over trials (the scale sigma0 is
  // estimated, which fattens the tail a little). The noise also sits in the regressors
  // (b = B^T g), which biases LS by O(sigma^2) = 4e-4 relative: negligible at this noise.
  std::mt19937 rng(4);
  const int T = 150;
  for (int route = 0; route < 2; ++route) {
    std::vector<double> q;
    double s0 = 0;
    for (int trial = 0; trial < T; ++trial) {
      const Vec3 w = random_vec(rng, 2.0), v = random_vec(rng, 1.5);
      const Scene s = make_scene(rng, w, v, 40, route == 0 ? 6 : 3, route == 1, 0.02);
      const auto r = route == 0 ? solve_rotation_normal_flow(s.flows, v, AngularSolveOptions())
                                : solve_rotation_epipolar(s.flows, v, AngularSolveOptions());
      ASSERT_TRUE(r.ok) << r.reason;
      q.push_back(nees(r, w));
      s0 += r.sigma0 / T;
    }
    expect_consistent(q, 4.0, "route " + std::to_string(route));
    EXPECT_NEAR(s0, 1.0, 0.1) << "route " << route;  // the noise model is the truth
  }
}

TEST(AngularVelocity, ThirtyPercentOutliersAreRejected) {
  // 30% of the flows replaced by random, outlying gradients on top of 2% noise, with and
  // without translation: the robust solve stays consistent with its covariance (as above),
  // while plain least squares on the same flows is far outside it.
  std::mt19937 rng(5);
  const int T = 100;
  std::vector<double> q;
  int ls_worse = 0;
  for (int trial = 0; trial < T; ++trial) {
    const Vec3 w = random_vec(rng, 2.0);
    const Vec3 v = trial % 2 ? random_vec(rng, 1.5) : Vec3::Zero();
    const Scene s = make_scene(rng, w, v, 50, 6, false, 0.02, 0.3);
    const auto r = solve_rotation_normal_flow(s.flows, v, AngularSolveOptions());
    ASSERT_TRUE(r.ok) << r.reason;
    q.push_back(nees(r, w));
    AngularSolveOptions ls;
    ls.loss = AngularSolveOptions::Loss::kNone;
    const auto p = solve_rotation_normal_flow(s.flows, v, ls);
    ASSERT_TRUE(p.ok);
    if ((p.w - w).dot(r.cov.inverse() * (p.w - w)) > 21.1) ++ls_worse;
  }
  expect_consistent(q, 4.0, "30% outliers");
  EXPECT_GT(ls_worse, 0.9 * T);
}

TEST(AngularVelocity, EpipolarRouteRejectsOutlyingPatches) {
  // Whole patches corrupted (a moving object): 30% of the patches take a random full flow
  // (its normals' covariances follow the same noise model).
  std::mt19937 rng(6);
  const int T = 100;
  std::vector<double> q;
  for (int trial = 0; trial < T; ++trial) {
    const Vec3 w = random_vec(rng, 2.0), v = random_vec(rng, 1.5);
    Scene s = make_scene(rng, w, v, 60, 3, true, 0.02);
    std::uniform_real_distribution<double> u(-3, 3);
    for (int k = 0; k < 18; ++k) {
      // The object's own full flow, outlying in the constraint: its component across the
      // epipolar line off by more than 0.5 (25 sigma of a row here). Along the line it would
      // be a static point at another depth, which no estimator can tell apart.
      const Vec2 x = s.flows[3 * k].x;
      const Vec2 xdot = s.rho[k] * motion_A(x) * v + motion_B(x) * w;
      const Vec2 across = Vec3(x.x(), x.y(), 1.0).cross(v).head<2>().normalized();
      Vec2 fake;
      do {
        fake = Vec2(u(rng), u(rng));
      } while (std::abs(across.dot(fake - xdot)) < 0.5);
      for (int j = 0; j < 3; ++j) {
        FlowMeasurement& f = s.flows[3 * k + j];
        f.g = f.g.normalized() / f.g.normalized().dot(fake);
        const double so = 0.02 * f.g.norm();
        f.cov_g = so * so * Mat2::Identity();
      }
    }
    const auto r = solve_rotation_epipolar(s.flows, v, AngularSolveOptions());
    ASSERT_TRUE(r.ok) << r.reason;
    q.push_back(nees(r, w));
  }
  expect_consistent(q, 5.0, "outlying patches");
}

TEST(AngularVelocity, WarmStartAndPatchOrderDoNotChangeTheAnswer) {
  // Iterated to convergence (|dw| < 1e-7 rad/s, no relative stop), the fixed point is the same.
  std::mt19937 rng(7);
  const Vec3 w = random_vec(rng, 2.0), v = random_vec(rng, 1.0);
  Scene s = make_scene(rng, w, v, 30, 5, false, 0.01);
  AngularSolveOptions o;
  o.relative_tolerance = 0.0;
  o.max_iterations = 200;
  const auto a = solve_rotation_normal_flow(s.flows, v, o);
  std::shuffle(s.flows.begin(), s.flows.end(), rng);
  const Vec3 init = w + Vec3(0.3, -0.2, 0.1);
  const auto b = solve_rotation_normal_flow(s.flows.data(), s.flows.size(), v, o, &init);
  ASSERT_TRUE(a.ok && b.ok);
  EXPECT_LT((a.w - b.w).norm(), 1e-8);
}

TEST(AngularVelocity, RelativeToleranceKeepsTheAccuracy) {
  // IRLS converges linearly; polishing w far below its own standard deviation is wasted work.
  // Stopped once a step is below relative_tolerance standard deviations, the solve stays
  // consistent with its covariance (30% outliers, as above) and its error against the truth is
  // that of the solve iterated to 1e-12 rad/s: mean squared Mahalanobis errors within 10%.
  // (Not "close to the converged w": with the scale re-estimated each iteration, IRLS from other
  // stopping points can settle up to a sigma apart; against the truth both are as good.)
  std::mt19937 rng(11);
  const int T = 100;
  std::vector<double> q_fast, q_full;
  int fewer = 0;
  for (int trial = 0; trial < T; ++trial) {
    const Vec3 w = random_vec(rng, 2.0);
    const Vec3 v = trial % 2 ? random_vec(rng, 1.5) : Vec3::Zero();
    const Scene s = make_scene(rng, w, v, 50, 6, false, 0.02, 0.3);
    AngularSolveOptions full;
    full.relative_tolerance = 0.0;
    full.tolerance = 1e-12;
    full.max_iterations = 200;
    const AngularSolveOptions fast;  // relative_tolerance 0.05
    const auto a = solve_rotation_normal_flow(s.flows, v, full);
    const auto b = solve_rotation_normal_flow(s.flows, v, fast);
    ASSERT_TRUE(a.ok && b.ok) << a.reason << b.reason;
    q_full.push_back(nees(a, w));
    q_fast.push_back(nees(b, w));
    fewer += b.iterations < a.iterations;
  }
  expect_consistent(q_fast, 4.0, "relative tolerance");
  const double m_fast = std::accumulate(q_fast.begin(), q_fast.end(), 0.0) / T;
  const double m_full = std::accumulate(q_full.begin(), q_full.end(), 0.0) / T;
  EXPECT_LT(m_fast, 1.1 * m_full) << "full " << m_full;
  EXPECT_GT(fewer, 0.9 * T);
}

TEST(AngularVelocity, WarmStartSkipsTheSearchOnlyWhileItFits) {
  // Consecutive solves of a stream: the scene moves on a little (w changes by 0.01 rad/s, the
  // flows are new), 30% outliers. The previous answer, scoring within ransac_skip_ratio of the
  // previous solve's score, starts the next solve alone, and the answers stay consistent with
  // their covariance. The score is a median of 300 rows with a sampling spread of several
  // percent; at the default ratio 1.0 a good warm start passes about as often as the new
  // median falls below the old one, about half the time (the search runs otherwise): at least
  // 30% (3 binomial standard deviations below 45%; on the 10 s twins: 46%). A warm
  // start 0.87 rad/s off scores several times worse and the search runs, in at least 90% of
  // the trials; a start the median cannot tell from a good one is one IRLS recovers from: the
  // answers with it are consistent too (checked on all trials).
  std::mt19937 rng(12);
  const int T = 100;
  std::vector<double> q_warm, q_bad;
  int kept = 0, searched = 0;
  for (int trial = 0; trial < T; ++trial) {
    const Vec3 w = random_vec(rng, 2.0);
    const Vec3 v = trial % 2 ? random_vec(rng, 1.5) : Vec3::Zero();
    const AngularSolveOptions o;
    const Scene s0 = make_scene(rng, w, v, 50, 6, false, 0.02, 0.3);
    const auto r0 = solve_rotation_normal_flow(s0.flows, v, o);
    ASSERT_TRUE(r0.ok && std::isfinite(r0.score)) << r0.reason;
    const Vec3 w1 = w + Vec3(0.01, -0.005, 0.005);
    const Scene s1 = make_scene(rng, w1, v, 50, 6, false, 0.02, 0.3);
    const auto warm = solve_rotation_normal_flow(s1.flows.data(), s1.flows.size(), v, o, &r0.w, r0.score);
    ASSERT_TRUE(warm.ok);
    kept += !warm.searched;
    q_warm.push_back(nees(warm, w1));
    const Vec3 off = w1 + Vec3(0.5, -0.5, 0.5);
    const auto bad = solve_rotation_normal_flow(s1.flows.data(), s1.flows.size(), v, o, &off, r0.score);
    ASSERT_TRUE(bad.ok);
    searched += bad.searched;
    q_bad.push_back(nees(bad, w1));
  }
  EXPECT_GE(kept, 0.3 * T);
  EXPECT_GE(searched, 0.9 * T);
  expect_consistent(q_warm, 4.0, "warm start");
  expect_consistent(q_bad, 4.0, "bad warm start, searched");
}

TEST(AngularVelocity, PixelGradientsMoveToNormalisedCoordinates) {
  const CameraModel cam(test::pinhole(40, 30, 200, 180, 19.5, 14.5));
  const UndistortionTable table(cam);
  NormalFlow f;
  f.g = Vec2(2e-3, -1e-3);
  f.cov_g = Mat2::Identity() * 1e-8;
  Event e;
  e.x = 30;
  e.y = 4;
  e.t = 77;
  const FlowMeasurement m = to_measurement(f, e, table, 5);
  EXPECT_NEAR(m.x.x(), (30 - 19.5) / 200.0, 1e-15);
  EXPECT_NEAR(m.x.y(), (4 - 14.5) / 180.0, 1e-15);
  EXPECT_NEAR(m.g.x(), 2e-3 * 200, 1e-15);
  EXPECT_NEAR(m.g.y(), -1e-3 * 180, 1e-15);
  EXPECT_NEAR(m.cov_g(0, 0), 1e-8 * 200 * 200, 1e-15);
  EXPECT_NEAR(m.cov_g(1, 1), 1e-8 * 180 * 180, 1e-15);
  EXPECT_EQ(m.patch, 5);
  EXPECT_EQ(m.t, 77);
}

TEST(AngularVelocity, BadInputIsRefusedWithTheReason) {
  std::mt19937 rng(8);
  const Vec3 w(1, -2, 0.5);
  Scene s = make_scene(rng, w, Vec3::Zero(), 20, 2, false);
  AngularSolveOptions o;
  // Too few.
  auto r = solve_rotation_normal_flow(s.flows.data(), 29, Vec3::Zero(), o);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.reason.find("too few"), std::string::npos) << r.reason;
  // Not finite.
  auto bad = s.flows;
  bad[3].g.x() = nan();
  r = solve_rotation_normal_flow(bad, Vec3::Zero(), o);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.reason.find("not finite"), std::string::npos) << r.reason;
  r = solve_rotation_normal_flow(s.flows, Vec3(nan(), 0, 0), o);
  EXPECT_FALSE(r.ok);
  // All flows alike: w is not determined.
  auto same = s.flows;
  for (auto& f : same) f = s.flows[0];
  r = solve_rotation_normal_flow(same, Vec3::Zero(), o);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.reason.find("ill-conditioned"), std::string::npos) << r.reason;
  // Epipolar route: parallel normals in every patch give no full flow.
  auto par = make_scene(rng, w, Vec3(1, 0, 0), 40, 3, true).flows;
  for (std::size_t i = 0; i < par.size(); ++i) par[i].g = par[i - i % 3].g * (1.0 + 0.1 * (i % 3));
  r = solve_rotation_epipolar(par, Vec3(1, 0, 0), o);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.reason.find("too few patches"), std::string::npos) << r.reason;
  // Bad options.
  o.loss_scale = -1;
  EXPECT_ANY_THROW(o.validate());
}
