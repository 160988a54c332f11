// LIBS: twist_backend
// LABELS: unit
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cstring>
#include <functional>
#include <limits>
#include <random>
#include <sstream>

#include "twist/error.h"
#include "twist/est/bspline.h"
#include "twist/est/smoother.h"

using namespace twist;
using namespace twist::est;
using Spline = UniformBSpline3<4>;

namespace {

constexpr TimeNs kMs = 1'000'000;

// Ground truth v_B(t), w_B(t), and their time derivatives (for the accelerometer).
struct Truth {
  std::function<Vec3(TimeNs)> v, w, dv, dw;
};

// A random spline on the smoother's own knot grid (knot k at k dt): the smoother's model
// contains it exactly.
Truth spline_truth(TimeNs dt, TimeNs t_end, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> N(0.0, 1.0);
  auto sv = std::make_shared<Spline>(dt, -dt);
  auto sw = std::make_shared<Spline>(dt, -dt);
  Vec3 v(3.0, 0.5, -0.2), w(0.2, -0.3, 0.5);
  for (TimeNs k = 0; k * dt < t_end + 6 * dt; ++k) {
    v += 0.15 * Vec3(N(rng), N(rng), N(rng));
    w += 0.1 * Vec3(N(rng), N(rng), N(rng));
    sv->push_back(v);
    sw->push_back(w);
  }
  return {[sv](TimeNs t) { return sv->value(t); }, [sw](TimeNs t) { return sw->value(t); },
          [sv](TimeNs t) { return sv->derivative(t); }, [sw](TimeNs t) { return sw->derivative(t); }};
}

// Smooth agile motion that no spline represents exactly.
Truth sine_truth() {
  auto v = [](TimeNs tn) {
    const double t = ns_to_s(tn);
    return Vec3(4.0 + 2.0 * std::sin(2.1 * t), 1.5 * std::cos(1.3 * t + 0.4), 0.8 * std::sin(3.0 * t));
  };
  auto w = [](TimeNs tn) {
    const double t = ns_to_s(tn);
    return Vec3(1.2 * std::sin(2.7 * t + 1.0), 0.9 * std::sin(1.9 * t), 1.5 * std::cos(2.3 * t));
  };
  auto dv = [](TimeNs tn) {
    const double t = ns_to_s(tn);
    return Vec3(4.2 * std::cos(2.1 * t), -1.95 * std::sin(1.3 * t + 0.4), 2.4 * std::cos(3.0 * t));
  };
  auto dw = [](TimeNs tn) {
    const double t = ns_to_s(tn);
    return Vec3(3.24 * std::cos(2.7 * t + 1.0), 1.71 * std::cos(1.9 * t), -3.45 * std::sin(2.3 * t));
  };
  return {v, w, dv, dw};
}

struct Radar {
  Pose T_B_S;
  bool planar = false;  // 2-D radar: vz unobservable
  double scale = 0.0;   // its Doppler scale error: it reports (1 + scale) v_S - bias g
  double bias = 0.0;    // m/s, its Doppler bias
  Vec3 g = Vec3(1.05, 0.03, -0.02);  // a forward cone's bias gain (RadarVelocityMeasurement)
};

struct Scenario {
  std::vector<Radar> radars = {Radar{}};
  double radar_hz = 20.0;
  double sigma_v = 0.05;      // m/s per axis
  double camera_hz = 500.0;   // 0: no camera
  double sigma_w = 0.02;      // rad/s per axis
  Mat3 R_BC = Eigen::AngleAxisd(0.4, Vec3(0.2, 1.0, -0.3).normalized()).toRotationMatrix();
  TimeNs camera_offset = 0;   // a camera sample stamped t happened at t + camera_offset
  double angular_outliers = 0.0;  // fraction replaced by gross errors
  double radar_outliers = 0.0;    // fraction of radar velocities replaced by gross errors
  TimeNs camera_until = std::numeric_limits<TimeNs>::max();  // no camera samples after it
  double gyro_hz = 0.0;       // 0: no gyro
  double sigma_g = 0.0048;    // rad/s per axis and sample (3.4e-4 rad/s/sqrt(Hz) at 200 Hz)
  Vec3 gyro_bias = Vec3(0.05, -0.03, 0.04);  // rad/s, constant unless gyro_walk
  double gyro_walk = 0.0;     // rad/s^2/sqrt(Hz): the bias's random walk
  Mat3 R_BS = Eigen::AngleAxisd(-0.7, Vec3(0.5, -0.2, 1.0).normalized()).toRotationMatrix();
  double gyro_outliers = 0.0; // fraction replaced by gross errors
  double gyro_range = 0.0;    // rad/s: components beyond it saturate (fed as NaN); 0: none
  TimeNs imu_offset = 0;      // a gyro sample stamped t happened at t + imu_offset
  bool accel = false;         // an accelerometer sample after each gyro sample
  double sigma_a = 0.057;     // m/s^2 per axis and sample (4e-3 m/s^2/sqrt(Hz) at 200 Hz)
  Vec3 accel_bias = Vec3(0.1, -0.15, 0.08);  // m/s^2
  Vec3 t_BS = Vec3(0.05, -0.02, 0.03);       // IMU lever arm, m
  Quat q_W_B0 = Quat(Eigen::AngleAxisd(0.3, Vec3(1.0, -0.5, 0.2).normalized()));  // attitude at t0
  TimeNs radar_gap_begin = -1, radar_gap_end = -1;  // no radar scans in [begin, end)
  bool noise = true;
  std::uint32_t seed = 1;
};

struct RunResult {
  std::vector<TwistEstimate> out;
  double front_err_v = 0.0, front_err_w = 0.0;  // mean |front-end - truth|
  int n_radar = 0, n_cam = 0, n_gyro = 0;
  Vec3 bias_end = Vec3::Zero();  // the gyro's true bias at the end
};

Vec3 radar_vS(const Truth& truth, const Radar& r, TimeNs t) {
  return r.T_B_S.R().transpose() * (truth.v(t) + truth.w(t).cross(r.T_B_S.t));
}

// Feeds both streams in time order, updating when due, and returns the fixed-lag outputs.
RunResult run(FixedLagSmoother& s, const Truth& truth, const Scenario& su, TimeNs t_begin, TimeNs t_end) {
  std::mt19937 rng(su.seed);
  std::normal_distribution<double> N(0.0, 1.0);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  RunResult res;
  const TimeNs rp = s_to_ns(1.0 / su.radar_hz);
  const TimeNs cp = su.camera_hz > 0 ? s_to_ns(1.0 / su.camera_hz) : 0;
  const TimeNs gp = su.gyro_hz > 0 ? s_to_ns(1.0 / su.gyro_hz) : 0;
  const TimeNs cam_end = std::min(t_end, su.camera_until);
  TimeNs tr = t_begin, tc = t_begin + 1'234'567 + su.camera_offset, tg = t_begin + 321'000;
  Vec3 bias = su.gyro_bias;
  constexpr TimeNs kNone = std::numeric_limits<TimeNs>::max();
  // The attitude the accelerometer's gravity needs, integrated as the smoother does (trapezoid
  // on the gyro's instants), so that exact data are exact for it.
  Mat3 R_WB = su.q_W_B0.toRotationMatrix();
  Vec3 w_prev = Vec3::Zero();
  bool have_prev = false;
  TimeNs t_prev = 0;
  while (tr <= t_end || (cp > 0 && tc <= cam_end) || (gp > 0 && tg <= t_end)) {
    const TimeNs next_r = tr <= t_end ? tr : kNone;
    const TimeNs next_c = cp > 0 && tc <= cam_end ? tc : kNone;
    const TimeNs next_g = gp > 0 && tg <= t_end ? tg : kNone;
    if (next_g < next_r && next_g < next_c) {
      GyroMeasurement m;
      m.t = tg - su.imu_offset;  // stamped on the IMU clock
      m.R_BS = su.R_BS;
      m.w_S = su.R_BS.transpose() * truth.w(tg) + bias;
      if (su.noise) m.w_S += su.sigma_g * Vec3(N(rng), N(rng), N(rng));
      if (U(rng) < su.gyro_outliers) m.w_S += 3.0 * Vec3(N(rng), N(rng), N(rng));
      m.cov = Mat3::Identity() * su.sigma_g * su.sigma_g;
      for (int i = 0; i < 3; ++i)
        if (su.gyro_range > 0 && std::abs(m.w_S[i]) >= su.gyro_range) m.w_S[i] = nan();
      EXPECT_TRUE(s.add(m).accepted);
      ++res.n_gyro;
      if (su.accel) {
        const Vec3 w = truth.w(tg);
        if (have_prev) {
          const Vec3 th = 0.5 * (w_prev + w) * ns_to_s(tg - t_prev);
          if (th.norm() > 0) R_WB = R_WB * Eigen::AngleAxisd(th.norm(), th.normalized()).toRotationMatrix();
        }
        have_prev = true;
        t_prev = tg;
        w_prev = w;
        const Vec3 g_B = R_WB.transpose() * Vec3(0.0, 0.0, -9.81);
        const Vec3& p = su.t_BS;
        const Vec3 v = truth.v(tg), dv = truth.dv(tg), dw = truth.dw(tg);
        AccelMeasurement a;
        a.t = m.t;
        a.T_B_S = Pose{Quat(su.R_BS), p};
        a.a_S = su.R_BS.transpose() * (dv + w.cross(v) + dw.cross(p) + w.cross(w.cross(p)) - g_B) + su.accel_bias;
        if (su.noise) a.a_S += su.sigma_a * Vec3(N(rng), N(rng), N(rng));
        a.cov = Mat3::Identity() * su.sigma_a * su.sigma_a;
        const Admission ad = s.add(a);
        EXPECT_TRUE(ad.accepted) << ad.reason;
      }
      bias += su.gyro_walk * std::sqrt(ns_to_s(gp)) * Vec3(N(rng), N(rng), N(rng));
      tg += gp;
    } else if (next_r <= next_c) {
      for (std::size_t k = 0; k < su.radars.size() && !(tr >= su.radar_gap_begin && tr < su.radar_gap_end); ++k) {
        const Radar& r = su.radars[k];
        RadarVelocityMeasurement m;
        m.t = tr;
        m.radar = static_cast<int>(k);
        m.T_B_S = r.T_B_S;
        const Vec3 vt = radar_vS(truth, r, tr);
        m.v_S = (1.0 + r.scale) * vt - r.bias * r.g;
        m.bias_gain = r.g;
        if (su.noise) m.v_S += su.sigma_v * Vec3(N(rng), N(rng), N(rng));
        if (su.radar_outliers > 0.0 && U(rng) < su.radar_outliers) m.v_S += 2.0 * Vec3(N(rng), N(rng), N(rng));
        m.cov = Mat3::Identity() * su.sigma_v * su.sigma_v;
        if (r.planar) {
          m.v_S.z() = nan();
          m.cov.row(2).setConstant(nan());
          m.cov.col(2).setConstant(nan());
        }
        if (k == 0 && !r.planar) res.front_err_v += ((m.v_S + r.bias * r.g) / (1.0 + r.scale) - vt).norm();
        const Admission a = s.add(m);
        // Only a first scan whose clock offset puts it before the window may be refused.
        EXPECT_TRUE(a.accepted || tr == t_begin) << a.reason;
        ++res.n_radar;
      }
      tr += rp;
    } else {
      AngularVelocityMeasurement m;
      m.t = tc - su.camera_offset;  // stamped on the camera clock
      m.R_BC = su.R_BC;
      const Vec3 wt = su.R_BC.transpose() * truth.w(tc);
      m.w_C = wt;
      if (su.noise) m.w_C += su.sigma_w * Vec3(N(rng), N(rng), N(rng));
      if (U(rng) < su.angular_outliers) m.w_C += 3.0 * Vec3(N(rng), N(rng), N(rng));
      m.cov = Mat3::Identity() * su.sigma_w * su.sigma_w;
      res.front_err_w += (m.w_C - wt).norm();
      EXPECT_TRUE(s.add(m).accepted);
      ++res.n_cam;
      tc += cp;
    }
    if (s.update_due()) s.update();
    for (auto& e : s.take_output()) res.out.push_back(e);
  }
  s.flush();
  for (auto& e : s.take_output()) res.out.push_back(e);
  res.bias_end = bias;
  if (res.n_radar) res.front_err_v /= static_cast<double>(res.n_radar / su.radars.size());
  if (res.n_cam) res.front_err_w /= res.n_cam;
  return res;
}

struct Errors {
  double max_v = 0, max_w = 0, mean_v = 0, mean_w = 0;
  int n = 0;
};
Errors errors(const std::vector<TwistEstimate>& out, const Truth& truth, TimeNs from = 0) {
  Errors e;
  for (const auto& o : out) {
    if (o.t < from) continue;
    const double ev = (o.v - truth.v(o.t)).norm(), ew = (o.w - truth.w(o.t)).norm();
    e.max_v = std::max(e.max_v, ev);
    e.max_w = std::max(e.max_w, ew);
    e.mean_v += ev;
    e.mean_w += ew;
    ++e.n;
  }
  if (e.n) {
    e.mean_v /= e.n;
    e.mean_w /= e.n;
  }
  return e;
}

SmootherOptions exact_options() {
  SmootherOptions o;
  o.jerk_noise_linear = 0.0;  // the truth is a spline: no smoothness prior to bias it
  o.jerk_noise_angular = 0.0;
  o.window_knots = 10;
  o.history_knots = 20;
  return o;
}

}  // namespace

// ------------------------------------------------------------------ exact data

TEST(Smoother, ExactSplineRecoveredThroughSlidesAndMarginalisation) {
  const SmootherOptions o = exact_options();
  const Truth truth = spline_truth(o.knot_spacing_ns, 3 * kNsPerS, 5);
  Scenario su;
  su.noise = false;
  su.radar_hz = 200.0;  // denser than the knots: the spline is determined without a prior
  su.radars = {Radar{Pose{Quat(Eigen::AngleAxisd(0.3, Vec3::UnitZ())), Vec3(0.5, 0.1, -0.2)}}};
  FixedLagSmoother s(o);
  const RunResult r = run(s, truth, su, 0, 3 * kNsPerS);
  ASSERT_GT(r.out.size(), 550u);
  EXPECT_GT(s.stats().marginalised_knots, 130);
  const Errors e = errors(r.out, truth);
  EXPECT_LT(e.max_v, 1e-6);
  EXPECT_LT(e.max_w, 1e-6);
  // Queries over the kept span (history and window) agree too.
  for (TimeNs t = s.query_begin_ns(); t <= s.query_end_ns(); t += 3 * kMs + 17) {
    const TwistSample q = s.twist_at(t);
    EXPECT_LT((q.v - truth.v(t)).norm(), 1e-6) << t;
    EXPECT_LT((q.w - truth.w(t)).norm(), 1e-6) << t;
  }
}

TEST(Smoother, ExactSplineRecoveredWithFixedWeights) {
  SmootherOptions o = exact_options();
  o.weights = SmootherWeights::kFixed;
  const Truth truth = spline_truth(o.knot_spacing_ns, 2 * kNsPerS, 6);
  Scenario su;
  su.noise = false;
  su.radar_hz = 200.0;
  FixedLagSmoother s(o);
  const Errors e = errors(run(s, truth, su, 0, 2 * kNsPerS).out, truth);
  EXPECT_LT(e.max_v, 1e-6);
  EXPECT_LT(e.max_w, 1e-6);
}

TEST(Smoother, MarginalisedSolutionEqualsBatchSolve) {
  // Realistic rates and a smoothness prior, a lever arm that couples v and w, noise: the
  // marginalised fixed-lag solution of the window must equal the batch solution of everything.
  SmootherOptions o;
  o.window_knots = 15;
  SmootherOptions ob = o;
  ob.window_knots = 1000;  // never marginalises over this sequence
  const Truth truth = sine_truth();
  Scenario su;
  su.radars = {Radar{Pose{Quat::Identity(), Vec3(0.8, 0.3, 0.1)}}};
  FixedLagSmoother s(o), batch(ob);
  run(s, truth, su, 0, 2 * kNsPerS);
  ob.update_rate_hz = 1e-3;  // one solve at the end
  run(batch, truth, su, 0, 2 * kNsPerS);
  EXPECT_GT(s.stats().marginalised_knots, 80);
  EXPECT_EQ(batch.stats().marginalised_knots, 0);
  const TimeNs from = s.query_end_ns() - (o.window_knots - 4) * o.knot_spacing_ns;
  int n = 0;
  for (TimeNs t = from; t <= s.query_end_ns(); t += 2 * kMs) {
    const TwistEstimate a = s.estimate_at(t), b = batch.estimate_at(t);
    EXPECT_LT((a.v - b.v).norm(), 1e-6) << t;
    EXPECT_LT((a.w - b.w).norm(), 1e-6) << t;
    EXPECT_LT((a.cov - b.cov).norm(), 1e-6 * b.cov.norm()) << t;
    ++n;
  }
  EXPECT_GT(n, 50);
}

TEST(Smoother, CeresPathEqualsDirectLinearSolve) {
  // The nonlinear machinery (Ceres, linearised marginalisation prior) on a problem that is in
  // fact linear must reproduce the direct solve.
  SmootherOptions o;
  o.window_knots = 10;
  SmootherOptions on = o;
  on.tightly_coupled = true;  // takes the Ceres path; only loose measurements are fed
  ASSERT_TRUE(o.linear());
  ASSERT_FALSE(on.linear());
  const Truth truth = sine_truth();
  Scenario su;
  su.radars = {Radar{Pose{Quat::Identity(), Vec3(0.8, 0.3, 0.1)}}};
  FixedLagSmoother a(o), b(on);
  const RunResult ra = run(a, truth, su, 0, 1500 * kMs);
  const RunResult rb = run(b, truth, su, 0, 1500 * kMs);
  ASSERT_EQ(ra.out.size(), rb.out.size());
  for (std::size_t i = 0; i < ra.out.size(); ++i) {
    EXPECT_LT((ra.out[i].v - rb.out[i].v).norm(), 1e-6);
    EXPECT_LT((ra.out[i].w - rb.out[i].w).norm(), 1e-6);
    EXPECT_LT((ra.out[i].cov - rb.out[i].cov).norm(), 1e-5 * ra.out[i].cov.norm());
  }
}

// ------------------------------------------------------------------ noisy data

TEST(Smoother, NoisyErrorBelowFrontEndAndConsistentWithItsCovariance) {
  // The truth is in the model and the prior is off, so the smoother is the exact linear
  // Gaussian estimator: its errors must follow its own covariance (NEES ~ chi2(3) mean 3) and
  // be well below the front-ends' measurement errors.
  const SmootherOptions o = exact_options();
  const Truth truth = spline_truth(o.knot_spacing_ns, 4 * kNsPerS, 9);
  Scenario su;
  su.radar_hz = 100.0;
  FixedLagSmoother s(o);
  const RunResult r = run(s, truth, su, 0, 4 * kNsPerS);
  const Errors e = errors(r.out, truth);
  EXPECT_LT(e.mean_v, r.front_err_v);
  EXPECT_LT(e.mean_w, r.front_err_w);
  std::cout << "front-end mean error v " << r.front_err_v << " m/s, w " << r.front_err_w
            << " rad/s; smoother v " << e.mean_v << " m/s, w " << e.mean_w << " rad/s\n";
  double nees_v = 0, nees_w = 0;
  for (const auto& x : r.out) {
    const Vec3 dv = x.v - truth.v(x.t), dw = x.w - truth.w(x.t);
    nees_v += dv.dot(x.cov.topLeftCorner<3, 3>().ldlt().solve(dv));
    nees_w += dw.dot(x.cov.bottomRightCorner<3, 3>().ldlt().solve(dw));
  }
  nees_v /= r.out.size();
  nees_w /= r.out.size();
  std::cout << "mean NEES v " << nees_v << ", w " << nees_w << " (3 expected)\n";
  // Samples 5 ms apart are correlated over a knot or two: about 200 independent ones, so the
  // mean of chi2(3) has a standard error near sqrt(6 / 200) = 0.17; allow 4 of them.
  EXPECT_NEAR(nees_v, 3.0, 0.7);
  EXPECT_NEAR(nees_w, 3.0, 0.7);
}

TEST(Smoother, NoisyRealisticRatesBeatTheFrontEnds) {
  // 20 Hz radar, 500 Hz angular, 20 ms knots, the default smoothness prior, motion outside the
  // model (sines).
  SmootherOptions o;
  const Truth truth = sine_truth();
  Scenario su;
  FixedLagSmoother s(o);
  const RunResult r = run(s, truth, su, 0, 4 * kNsPerS);
  const Errors e = errors(r.out, truth);
  EXPECT_LT(e.mean_v, r.front_err_v);
  EXPECT_LT(e.mean_w, 0.6 * r.front_err_w);
  std::cout << "front-end mean error v " << r.front_err_v << " m/s, w " << r.front_err_w
            << " rad/s; smoother v " << e.mean_v << " m/s, w " << e.mean_w << " rad/s\n";
}

// ------------------------------------------------------------------ outliers

TEST(Smoother, RobustLossRejectsAngularOutliers) {
  SmootherOptions o;
  o.loss = SmootherLoss::kCauchy;
  SmootherOptions ol;  // plain least squares for comparison
  const Truth truth = sine_truth();
  Scenario su;
  su.angular_outliers = 0.1;
  FixedLagSmoother robust(o), plain(ol);
  const RunResult rr = run(robust, truth, su, 0, 2 * kNsPerS);
  const RunResult rp = run(plain, truth, su, 0, 2 * kNsPerS);
  const Errors er = errors(rr.out, truth), ep = errors(rp.out, truth);
  // Inlier noise alone gives a front-end error of about 1.6 sigma_w; 10% gross outliers
  // (3 rad/s per axis) hurt plain least squares, the Cauchy loss keeps the smoother below the
  // inlier noise level.
  EXPECT_LT(er.mean_w, 1.6 * su.sigma_w);
  EXPECT_GT(ep.mean_w, 1.5 * er.mean_w);
}

TEST(Smoother, RobustIrlsFindsTheMinimumCeresFinds) {
  // Loosely coupled with a Cauchy loss, the window is affine in the knots and IRLS solves it
  // without Ceres. With 10% gross angular outliers both reach the same minimum of the same cost:
  // outputs within a thousandth of their standard deviation (IRLS stops at a step of 1e-3
  // sigma; Levenberg-Marquardt at a relative cost change of 1e-12), and the same covariances.
  SmootherOptions o;
  o.loss = SmootherLoss::kCauchy;
  SmootherOptions oc = o;
  oc.robust_irls = false;
  const Truth truth = sine_truth();
  Scenario su;
  su.angular_outliers = 0.1;
  su.radars = {Radar{Pose{Quat::Identity(), Vec3(0.8, 0.3, 0.1)}}};
  FixedLagSmoother irls(o), ceres(oc);
  const RunResult ri = run(irls, truth, su, 0, 1500 * kMs);
  const RunResult rc = run(ceres, truth, su, 0, 1500 * kMs);
  ASSERT_EQ(ri.out.size(), rc.out.size());
  ASSERT_GT(ri.out.size(), 100u);
  double worst = 0.0;
  for (std::size_t i = 0; i < ri.out.size(); ++i) {
    Eigen::Matrix<double, 6, 1> d;
    d << ri.out[i].v - rc.out[i].v, ri.out[i].w - rc.out[i].w;
    worst = std::max(worst, std::sqrt(d.dot(rc.out[i].cov.ldlt().solve(d))));
    EXPECT_LT((ri.out[i].cov - rc.out[i].cov).norm(), 1e-3 * rc.out[i].cov.norm()) << i;
  }
  std::cout << "largest IRLS - Ceres difference: " << worst << " standard deviations\n";
  EXPECT_LT(worst, 1e-2);
}

TEST(Smoother, RobustIrlsWithAWideKneeEqualsDirectLinearSolve) {
  // A Cauchy knee a million sigmas wide weighs every residual by 1 - O(1e-12): the robust window
  // (IRLS over terms linearised once per update, the information at the solution from that
  // linearisation, the Ceres solver's marginalisation into a prior) must then give the minimum
  // and the information of the direct linear solve. A 2-D radar with a lever arm couples v_x,
  // v_y with w_B; v_z, which only the smoothness prior touches, is a rank-deficient group of its
  // own (NaN throughout).
  SmootherOptions o;
  SmootherOptions orob = o;
  orob.loss = SmootherLoss::kCauchy;
  orob.loss_scale = 1e6;
  ASSERT_TRUE(o.linear());
  ASSERT_FALSE(orob.linear());
  const Truth truth = sine_truth();
  Scenario su;
  su.radars = {Radar{Pose{Quat::Identity(), Vec3(0.8, 0.3, 0.1)}, true}};
  FixedLagSmoother a(o), b(orob);
  const RunResult ra = run(a, truth, su, 0, 2 * kNsPerS);
  const RunResult rb = run(b, truth, su, 0, 2 * kNsPerS);
  ASSERT_EQ(ra.out.size(), rb.out.size());
  ASSERT_GT(ra.out.size(), 300u);
  EXPECT_GT(b.stats().marginalised_knots, 50);
  int nan_values = 0;
  double worst = 0.0;
  for (std::size_t i = 0; i < ra.out.size(); ++i) {
    const TwistEstimate &x = ra.out[i], &y = rb.out[i];
    for (int c = 0; c < 3; ++c) {
      ASSERT_EQ(std::isnan(x.v[c]), std::isnan(y.v[c])) << i;
      ASSERT_EQ(std::isnan(x.w[c]), std::isnan(y.w[c])) << i;
      if (!std::isnan(x.v[c])) {
        worst = std::max(worst, std::abs(x.v[c] - y.v[c]));
        EXPECT_NEAR(x.v[c], y.v[c], 1e-9 * (1.0 + std::abs(x.v[c]))) << i;
      }
      if (!std::isnan(x.w[c])) {
        worst = std::max(worst, std::abs(x.w[c] - y.w[c]));
        EXPECT_NEAR(x.w[c], y.w[c], 1e-9 * (1.0 + std::abs(x.w[c]))) << i;
      }
      nan_values += std::isnan(x.v[c]) + std::isnan(x.w[c]);
    }
    for (int r = 0; r < 6; ++r)
      for (int c = 0; c < 6; ++c) {
        ASSERT_EQ(std::isnan(x.cov(r, c)), std::isnan(y.cov(r, c))) << i;
        if (!std::isnan(x.cov(r, c))) {
          EXPECT_NEAR(x.cov(r, c), y.cov(r, c), 1e-8 * std::sqrt(x.cov(r, r) * x.cov(c, c))) << i << " " << r << c;
        }
      }
  }
  std::cout << "largest IRLS - linear difference " << worst << "; " << nan_values << " NaN of "
            << 6 * ra.out.size() << " values\n";
  EXPECT_EQ(nan_values, static_cast<int>(ra.out.size()));  // v_z: found unobserved, not filled
}

// ------------------------------------------------------------------ observability

TEST(Smoother, SingleRadarWithoutCameraLeavesAngularVelocityNaN) {
  SmootherOptions o;
  Scenario su;
  su.camera_hz = 0.0;
  FixedLagSmoother s(o);
  const Truth truth = sine_truth();
  const RunResult r = run(s, truth, su, 0, 1 * kNsPerS);
  ASSERT_FALSE(r.out.empty());
  for (const auto& x : r.out) {
    EXPECT_TRUE(x.v.allFinite());
    EXPECT_TRUE(x.w.array().isNaN().all()) << x.w.transpose();
    EXPECT_TRUE((x.cov.topLeftCorner<3, 3>().allFinite()));
    EXPECT_TRUE((x.cov.bottomRightCorner<3, 3>().array().isNaN().all()));
  }
  EXPECT_LT(errors(r.out, truth).mean_v, r.front_err_v);
}

TEST(Smoother, LeverArmRadarAloneObservesOnlyVelocityAlongTheArm) {
  // v_S = v_B + w_B x t_BS: only t^T v_B is free of w_B. With t along x, vx is observable and
  // vy, vz, w are not.
  SmootherOptions o;
  Scenario su;
  su.camera_hz = 0.0;
  su.radars = {Radar{Pose{Quat::Identity(), Vec3(1.0, 0.0, 0.0)}}};
  FixedLagSmoother s(o);
  const RunResult r = run(s, sine_truth(), su, 0, 1 * kNsPerS);
  ASSERT_FALSE(r.out.empty());
  for (const auto& x : r.out) {
    EXPECT_TRUE(std::isfinite(x.v.x()));
    EXPECT_TRUE(std::isnan(x.v.y()) && std::isnan(x.v.z()));
    EXPECT_TRUE(x.w.array().isNaN().all());
  }
}

TEST(Smoother, CameraOnlyLeavesLinearVelocityNaN) {
  SmootherOptions o;
  FixedLagSmoother s(o);
  const Truth truth = sine_truth();
  for (TimeNs t = 0; t <= kNsPerS; t += 2 * kMs) {
    AngularVelocityMeasurement m;
    m.t = t;
    m.w_C = truth.w(t);
    m.cov = Mat3::Identity() * 1e-4;
    ASSERT_TRUE(s.add(m).accepted);
  }
  s.flush();
  const auto out = s.take_output();
  ASSERT_FALSE(out.empty());
  for (const auto& x : out) {
    EXPECT_TRUE(x.v.array().isNaN().all());
    EXPECT_TRUE(x.w.allFinite());
  }
}

// Radar over 2 s, the camera over the first second only: past the camera's last measurement w
// rests on the jerk prior alone and its sigma grows fast (q = 1000 rad/s^3/sqrt(Hz): past
// 1 rad/s some 20 ms later); from there on it is NaN, not an extrapolation. Each output is the
// unlimited run's where that run's sigma is within max_sigma_angular, NaN where not.
TEST(Smoother, AngularGapLongerThanTheSplineBridgesIsNaN) {
  const Truth truth = sine_truth();
  auto run_gap = [&](double max_sigma) {
    SmootherOptions o;
    o.max_sigma_angular = max_sigma;
    FixedLagSmoother s(o);
    std::vector<TwistEstimate> out;
    for (TimeNs t = 0; t <= 2 * kNsPerS; t += 2 * kMs) {
      if (t % (50 * kMs) == 0) {
        RadarVelocityMeasurement m;
        m.t = t;
        m.v_S = truth.v(t);
        m.cov = Mat3::Identity() * 1e-4;
        EXPECT_TRUE(s.add(m).accepted);
      }
      if (t <= kNsPerS) {
        AngularVelocityMeasurement m;
        m.t = t;
        m.w_C = truth.w(t);
        m.cov = Mat3::Identity() * 1e-4;
        EXPECT_TRUE(s.add(m).accepted);
      }
      if (s.update_due()) s.update();
      for (auto& e : s.take_output()) out.push_back(e);
    }
    s.flush();
    for (auto& e : s.take_output()) out.push_back(e);
    return out;
  };
  const auto limited = run_gap(1.0), free = run_gap(0.0);
  ASSERT_EQ(limited.size(), free.size());
  int nan_after = 0, finite_gap = 0;
  for (std::size_t i = 0; i < limited.size(); ++i) {
    const TwistEstimate &a = limited[i], &b = free[i];
    ASSERT_EQ(a.t, b.t);
    EXPECT_TRUE(a.v.allFinite()) << a.t;
    EXPECT_EQ(a.v, b.v);
    EXPECT_TRUE(b.w.allFinite()) << b.t;  // no limit: the extrapolation is written
    for (int c = 0; c < 3; ++c) {
      if (b.cov(3 + c, 3 + c) <= 1.0) {
        EXPECT_EQ(a.w[c], b.w[c]) << a.t;
        EXPECT_EQ(a.cov(3 + c, 3 + c), b.cov(3 + c, 3 + c));
      } else {
        EXPECT_TRUE(std::isnan(a.w[c])) << a.t;
        EXPECT_TRUE(std::isnan(a.cov(3 + c, 3 + c)));
        EXPECT_TRUE(std::isnan(a.cov(0, 3 + c)));  // its row and column go with it
      }
    }
    if (a.t < kNsPerS) {
      EXPECT_TRUE(a.w.allFinite()) << a.t;
    }
    if (a.t > kNsPerS && a.t < kNsPerS + 50 * kMs && a.w.allFinite()) ++finite_gap;
    if (a.t > kNsPerS + 200 * kMs) nan_after += a.w.array().isNaN().all();
  }
  EXPECT_GE(finite_gap, 2);  // the spline bridges the first milliseconds
  EXPECT_GT(nan_after, 100);  // 160 samples from 1.2 to 2 s
}

// ------------------------------------------------------------------ gyroscope

namespace {

// The three window solvers: exact linear, IRLS on a robust loss, Ceres (tightly_coupled routes
// loose measurements through it).
std::vector<std::pair<const char*, SmootherOptions>> solver_variants(SmootherOptions o) {
  SmootherOptions irls = o, ceres = o;
  o.loss = SmootherLoss::kNone;
  irls.loss = SmootherLoss::kCauchy;
  ceres.loss = SmootherLoss::kNone;
  ceres.tightly_coupled = true;
  return {{"linear", o}, {"irls", irls}, {"ceres", ceres}};
}

}  // namespace

TEST(Smoother, GyroAndCameraRecoverTheSplineAndTheGyroBiasExactly) {
  // Exact data, no bias prior, no walk: the camera and the gyro disagree by exactly the bias, so
  // every solver must return the spline and the bias to numerical precision, with the IMU's
  // clock offset applied.
  SmootherOptions o = exact_options();
  o.gyro_bias_prior_sigma = 0.0;
  o.gyro_bias_random_walk = 0.0;
  const Truth truth = spline_truth(o.knot_spacing_ns, 2 * kNsPerS, 21);
  Scenario su;
  su.noise = false;
  su.radar_hz = 200.0;
  su.gyro_hz = 200.0;
  su.imu_offset = 3 * kMs + 123;
  for (const auto& [name, opt] : solver_variants(o)) {
    FixedLagSmoother s(opt);
    s.set_imu_time_offset(su.imu_offset);
    const RunResult r = run(s, truth, su, 0, 2 * kNsPerS);
    ASSERT_GT(r.out.size(), 350u) << name;
    EXPECT_EQ(s.stats().gyro_samples, r.n_gyro) << name;
    const Errors e = errors(r.out, truth);
    EXPECT_LT(e.max_v, 1e-6) << name;
    EXPECT_LT(e.max_w, 1e-6) << name;
    EXPECT_LT((s.gyro_bias() - su.gyro_bias).norm(), 1e-8) << name << ": " << s.gyro_bias().transpose();
    EXPECT_TRUE(s.gyro_bias_sigma().allFinite()) << name;
  }
}

TEST(Smoother, GyroBiasOfFiveHundredthsRecoveredWithinFiveThousandthsInTwoSeconds) {
  // Issue 20's target on the smoother alone: a 0.05 rad/s bias, a realistic gyro (ADIS16448
  // white noise 3.4e-4 rad/s/sqrt(Hz) at 200 Hz, walk 3.9e-5 rad/s^2/sqrt(Hz)) and a camera
  // front-end of 0.02 rad/s per axis at 500 Hz, motion outside the model. After 2 s the bias is
  // within 0.005 rad/s on every axis, and within 4 of its own sigmas.
  SmootherOptions o;
  o.gyro_bias_random_walk = 3.8785e-5;
  Scenario su;
  su.gyro_hz = 200.0;
  su.gyro_walk = 3.8785e-5;
  su.gyro_bias = Vec3(0.05, -0.05, 0.05);
  const Truth truth = sine_truth();
  for (const auto& [name, opt] : solver_variants(o)) {
    for (std::uint32_t seed = 1; seed <= 3; ++seed) {
      su.seed = seed;
      FixedLagSmoother s(opt);
      const RunResult r = run(s, truth, su, 0, 2 * kNsPerS);
      const Vec3 err = s.gyro_bias() - r.bias_end, sd = s.gyro_bias_sigma();
      std::cout << name << " seed " << seed << ": bias error " << err.transpose() << " rad/s, sigma "
                << sd.transpose() << "\n";
      for (int c = 0; c < 3; ++c) {
        EXPECT_LT(std::abs(err[c]), 0.005) << name << " seed " << seed << " axis " << c;
        EXPECT_LT(std::abs(err[c]), 4.0 * sd[c]) << name << " seed " << seed << " axis " << c;
      }
    }
  }
}

TEST(Smoother, AccelerometerRecoversTheSplineItsBiasAndGravityExactly) {
  // Exact data: radar, camera, gyro and accelerometer (with a bias, a lever arm, the body tilted
  // and tumbling). Every solver returns the spline, the accelerometer bias and gravity in B (the
  // attitude integrated as the smoother does, a trapezoid on the gyro's instants).
  SmootherOptions o = exact_options();
  o.gyro_bias_prior_sigma = 0.0;
  o.gyro_bias_random_walk = 0.0;
  o.accel_bias_prior_sigma = 0.0;
  o.accel_bias_random_walk = 0.0;
  o.gravity_prior_sigma = 1e3;
  o.gravity_random_walk = 0.0;
  const Truth truth = spline_truth(o.knot_spacing_ns, 2 * kNsPerS, 31);
  Scenario su;
  su.noise = false;
  su.radar_hz = 100.0;
  su.gyro_hz = 200.0;
  su.gyro_bias = Vec3::Zero();  // the integrated attitude then is the truth's
  su.accel = true;
  for (const auto& [name, opt] : solver_variants(o)) {
    FixedLagSmoother s(opt);
    const RunResult r = run(s, truth, su, 0, 2 * kNsPerS);
    EXPECT_EQ(s.stats().accel_samples, r.n_gyro) << name;
    // From 0.5 s: before the body has turned, gravity and the bias are nearly one direction of
    // the data, and the weak gravity prior (sigma 1e3) still moves the first outputs (2e-5 m/s).
    const Errors e = errors(r.out, truth, kNsPerS / 2);
    EXPECT_LT(e.max_v, 1e-6) << name;
    EXPECT_LT(e.max_w, 1e-6) << name;
    EXPECT_LT((s.accel_bias() - su.accel_bias).norm(), 1e-6) << name << ": " << s.accel_bias().transpose() << " sigma " << s.accel_bias_sigma().transpose();
    // Gravity in B at the last gyro sample, from the same trapezoid integration.
    Mat3 R = su.q_W_B0.toRotationMatrix();
    const TimeNs gp = s_to_ns(1.0 / su.gyro_hz);
    TimeNs t = 321'000;
    for (; t + gp <= 2 * kNsPerS; t += gp) {
      const Vec3 th = 0.5 * (truth.w(t) + truth.w(t + gp)) * ns_to_s(gp);
      R = R * Eigen::AngleAxisd(th.norm(), th.normalized()).toRotationMatrix();
    }
    const Vec3 g_true = R.transpose() * Vec3(0, 0, -9.81);
    EXPECT_LT((s.gravity_body() - g_true).norm(), 1e-6) << name << ": " << s.gravity_body().transpose() << " vs "
                                                       << g_true.transpose();
  }
}

TEST(Smoother, AccelerometerCarriesTheLinearVelocityThroughARadarGap) {
  // The radar stops for 1 s (3 s to 4 s); camera, gyro and a realistic accelerometer go on
  // (ADIS16448: 4e-3 m/s^2/sqrt(Hz), a 0.1-0.15 m/s^2 bias). The white noise alone integrates to
  // 4e-3 m/s over the 1 s. The bias and gravity come from the radar's v_B (0.05 m/s at 20 Hz)
  // against the accelerometer as the body turns: after 1 s they were 0.07-0.1 m/s^2 off (a
  // 1 s gap then cost 0.17 m/s, at 1.8 sigmas); 3 s give about (3)^1.5 = 5 times better, some
  // 0.02 m/s^2. Gravity in B rests on the attitude the gyro carries: its bias error, ~1e-3 rad/s
  // integrated over 4 s, turns gravity by 4e-3 rad, 0.04 m/s^2. Budget over the 1 s gap: 0.004
  // + 0.02 + 0.04 ~ 0.06 m/s; bound 0.1 m/s, and 4 of its own sigmas. Without the
  // accelerometer the spline bridges the gap on the jerk prior alone (0.75 m/s off).
  SmootherOptions o;
  Scenario su;
  su.gyro_hz = 200.0;
  su.accel = true;
  su.radar_gap_begin = 3 * kNsPerS;
  su.radar_gap_end = 4 * kNsPerS;
  const Truth truth = sine_truth();
  FixedLagSmoother s(o);
  const RunResult r = run(s, truth, su, 0, 5 * kNsPerS);
  double worst = 0, worst_sigmas = 0;
  int n = 0;
  for (const auto& e : r.out) {
    if (e.t < su.radar_gap_begin || e.t >= su.radar_gap_end) continue;
    const Vec3 err = e.v - truth.v(e.t);
    ASSERT_TRUE(err.allFinite()) << e.t;
    worst = std::max(worst, err.norm());
    for (int c = 0; c < 3; ++c) worst_sigmas = std::max(worst_sigmas, std::abs(err[c]) / std::sqrt(e.cov(c, c)));
    ++n;
  }
  std::cout << "radar gap with the accelerometer: worst |v error| " << worst << " m/s (" << worst_sigmas
            << " sigmas), accelerometer bias " << s.accel_bias().transpose() << " (true "
            << su.accel_bias.transpose() << ")\n";
  EXPECT_GT(n, 150);
  EXPECT_LT(worst, 0.1);
  EXPECT_LT(worst_sigmas, 4.0);
  Scenario without = su;
  without.accel = false;
  FixedLagSmoother s2(o);
  const RunResult r2 = run(s2, truth, without, 0, 5 * kNsPerS);
  double worst2 = 0;
  for (const auto& e : r2.out)
    if (e.t >= su.radar_gap_begin && e.t < su.radar_gap_end && e.v.allFinite())
      worst2 = std::max(worst2, (e.v - truth.v(e.t)).norm());
  std::cout << "radar gap without it: worst |v error| " << worst2 << " m/s\n";
  EXPECT_GT(worst2, 5.0 * worst);
}

TEST(Smoother, RefusesAccelerometerSamplesWithoutTheirGyroSample) {
  SmootherOptions o;
  FixedLagSmoother s(o);
  AccelMeasurement a;
  a.t = 1000;
  a.a_S = Vec3(0, 0, 9.81);
  a.cov = Mat3::Identity() * 1e-3;
  Admission ad = s.add(a);
  EXPECT_FALSE(ad.accepted);
  EXPECT_NE(ad.reason.find("no gyro sample of its instant"), std::string::npos) << ad.reason;
  GyroMeasurement g;
  g.t = 1000;
  g.w_S = Vec3(0.1, nan(), 0.0);  // saturated y
  g.cov = Mat3::Identity() * 1e-5;
  ASSERT_TRUE(s.add(g).accepted);
  ad = s.add(a);
  EXPECT_FALSE(ad.accepted);
  EXPECT_NE(ad.reason.find("saturated"), std::string::npos) << ad.reason;
  g.t = 6000;
  g.w_S = Vec3(0.1, 0.2, 0.0);
  ASSERT_TRUE(s.add(g).accepted);
  a.t = 6000;
  a.cov(1, 1) = -1.0;
  ad = s.add(a);
  EXPECT_FALSE(ad.accepted);
  EXPECT_NE(ad.reason.find("accelerometer at t=6000"), std::string::npos) << ad.reason;
  a.cov = Mat3::Identity() * 1e-3;
  a.a_S.x() = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(s.add(a).accepted);
  a.a_S.x() = 0.0;
  EXPECT_TRUE(s.add(a).accepted);
  EXPECT_EQ(s.stats().accel_samples, 1);
}

TEST(Smoother, GyroCarriesTheAngularVelocityThroughACameraGap) {
  // The camera stops at 1 s (sky, a still phase); the gyro goes on. Camera alone, the spline
  // cannot bridge 1.5 s (AngularGapLongerThanTheSplineBridgesIsNaN); with the gyro, w_B stays
  // finite and right: its error is the bias's uncertainty after 1 s of camera (a few 1e-3) plus
  // the gyro's white noise over a knot (4.8e-3 / sqrt(4)), each output within its covariance.
  SmootherOptions o;
  Scenario su;
  su.gyro_hz = 200.0;
  su.camera_until = 1 * kNsPerS;
  const Truth truth = sine_truth();
  for (const auto& [name, opt] : solver_variants(o)) {
    FixedLagSmoother s(opt);
    const RunResult r = run(s, truth, su, 0, 2500 * kMs);
    int n = 0;
    double sum = 0.0, nees = 0.0;
    for (const auto& x : r.out) {
      if (x.t < 1200 * kMs || x.t > 2400 * kMs) continue;
      ASSERT_TRUE(x.w.allFinite()) << name << " t " << x.t;
      const Vec3 dw = x.w - truth.w(x.t);
      sum += dw.norm();
      nees += dw.dot(x.cov.bottomRightCorner<3, 3>().ldlt().solve(dw));
      ++n;
    }
    ASSERT_GT(n, 200) << name;
    std::cout << name << ": gap mean |w error| " << sum / n << " rad/s, NEES " << nees / n << "\n";
    EXPECT_LT(sum / n, 0.01) << name;
    // Correlated over the whole gap (one bias error), so a wide band around 3.
    EXPECT_LT(nees / n, 12.0) << name;
  }
}

TEST(Smoother, GyroOutliersAreRejectedByTheRobustLoss) {
  // 5% of the gyro samples carry errors of about 5 rad/s: with the Cauchy loss the bias and w_B
  // keep the accuracy of a clean run's bounds (as in the bias test).
  SmootherOptions o;
  o.loss = SmootherLoss::kCauchy;
  Scenario su;
  su.gyro_hz = 200.0;
  su.gyro_outliers = 0.05;
  const Truth truth = sine_truth();
  FixedLagSmoother s(o);
  const RunResult r = run(s, truth, su, 0, 2 * kNsPerS);
  const Errors e = errors(r.out, truth, 200 * kMs);
  std::cout << "gyro outliers: mean |w error| " << e.mean_w << " rad/s, bias error "
            << (s.gyro_bias() - r.bias_end).transpose() << "\n";
  EXPECT_LT(e.mean_w, 0.01);
  for (int c = 0; c < 3; ++c) EXPECT_LT(std::abs(s.gyro_bias()[c] - r.bias_end[c]), 0.005) << c;
}

TEST(Smoother, SaturatedGyroAxesAreLeftOutAndTheCameraCarriesThem) {
  // |w_S| beyond 1 rad/s on an axis saturates it (fed as NaN, as the pipeline does with a
  // clipped sample): those axes come from the camera alone, the others from both.
  SmootherOptions o;
  Scenario su;
  su.gyro_hz = 200.0;
  su.gyro_range = 1.0;
  const Truth truth = sine_truth();
  FixedLagSmoother s(o);
  const RunResult r = run(s, truth, su, 0, 2 * kNsPerS);
  EXPECT_EQ(s.stats().gyro_samples, r.n_gyro);
  EXPECT_EQ(s.stats().rejected_invalid, 0);
  const Errors e = errors(r.out, truth, 200 * kMs);
  std::cout << "saturated gyro: mean |w error| " << e.mean_w << " rad/s\n";
  EXPECT_LT(e.mean_w, 0.01);
  for (const auto& x : r.out) EXPECT_TRUE(x.w.allFinite()) << x.t;
}

TEST(Smoother, GyroAloneLeavesTheBiasAtItsPriorAndSaysSo) {
  // Nothing but the gyro measures w_B: the bias is not observable. With the prior, w_B carries
  // the prior's sigma (0.1 rad/s) and the bias is reported NaN (not an estimate); without it,
  // w_B itself is NaN.
  SmootherOptions o;
  Scenario su;
  su.gyro_hz = 200.0;
  su.camera_hz = 0.0;
  su.radars = {Radar{}};  // at B's origin: no lever arm, no w
  const Truth truth = sine_truth();
  {
    FixedLagSmoother s(o);
    const RunResult r = run(s, truth, su, 0, 1 * kNsPerS);
    EXPECT_TRUE(std::isnan(s.gyro_bias().x()));
    const TwistEstimate& x = r.out.at(r.out.size() / 2);
    EXPECT_TRUE(x.w.allFinite());
    EXPECT_NEAR(std::sqrt(x.cov(3, 3)), o.gyro_bias_prior_sigma, 0.01);
  }
  o.gyro_bias_prior_sigma = 0.0;
  FixedLagSmoother s(o);
  const RunResult r = run(s, truth, su, 0, 1 * kNsPerS);
  EXPECT_TRUE(std::isnan(s.gyro_bias().x()));
  EXPECT_TRUE(std::isnan(r.out.at(r.out.size() / 2).w.x()));
  EXPECT_TRUE(r.out.at(r.out.size() / 2).v.allFinite());
}

TEST(Smoother, RefusesBadGyroSamplesWithReasons) {
  FixedLagSmoother s((SmootherOptions()));
  GyroMeasurement g;
  g.t = 10 * kMs;
  g.cov = Mat3::Identity() * 1e-4;
  g.w_S = Vec3::Constant(nan());
  EXPECT_NE(s.add(g).reason.find("no finite component"), std::string::npos);
  g.w_S = Vec3(0.1, std::numeric_limits<double>::infinity(), 0.0);
  EXPECT_NE(s.add(g).reason.find("infinite"), std::string::npos);
  g.w_S = Vec3(0.1, 0.2, 0.3);
  g.R_BS = Mat3::Identity() * 2.0;
  EXPECT_NE(s.add(g).reason.find("R_BS is not a rotation"), std::string::npos);
  g.R_BS = Mat3::Identity();
  g.cov = -Mat3::Identity();
  EXPECT_NE(s.add(g).reason.find("not positive definite"), std::string::npos);
  EXPECT_EQ(s.stats().rejected_invalid, 4);
  EXPECT_EQ(s.stats().gyro_samples, 0);
  // Nothing was lost: a good sample after them is taken, and the clock is fixed from then on.
  g.cov = Mat3::Identity() * 1e-4;
  EXPECT_TRUE(s.add(g).accepted);
  EXPECT_EQ(s.stats().gyro_samples, 1);
  EXPECT_THROW(s.set_imu_time_offset(1), std::logic_error);
}

// ------------------------------------------------------------------ Doppler scales

namespace {

// Two radars at different mounts: radar 1 reads its Doppler 1% high.
Scenario two_radars(double scale1) {
  Scenario su;
  su.radars = {Radar{Pose{Quat::Identity(), Vec3(0.3, 0.1, 0.0)}},
               Radar{Pose{Quat(Eigen::AngleAxisd(1.0, Vec3::UnitZ())), Vec3(-0.2, 0.4, 0.1)}}};
  su.radars[1].scale = scale1;
  return su;
}

}  // namespace

TEST(Smoother, DopplerScaleOfTheSecondRadarRecoveredExactly) {
  // Exact data, no prior: radar 1 sees the same v_B as the reference radar 0, 1% too fast. Every
  // solver must return that 1% and the spline to numerical precision.
  SmootherOptions o = exact_options();
  o.estimate_doppler_scales = true;
  o.doppler_scale_prior_sigma = 0.0;
  const Truth truth = spline_truth(o.knot_spacing_ns, 2 * kNsPerS, 23);
  Scenario su = two_radars(0.01);
  su.noise = false;
  su.radar_hz = 100.0;
  for (const auto& [name, opt] : solver_variants(o)) {
    FixedLagSmoother s(opt);
    const RunResult r = run(s, truth, su, 0, 2 * kNsPerS);
    ASSERT_GT(r.out.size(), 350u) << name;
    const Errors e = errors(r.out, truth);
    EXPECT_LT(e.max_v, 1e-6) << name;
    EXPECT_LT(e.max_w, 1e-6) << name;
    EXPECT_NEAR(s.doppler_scale(1), 0.01, 1e-9) << name;
    EXPECT_TRUE(std::isfinite(s.doppler_scale_sigma(1))) << name;
    EXPECT_EQ(s.doppler_scale(0), 0.0) << name;  // the reference
    EXPECT_EQ(s.doppler_scale_sigma(0), 0.0) << name;
  }
  // No reference: the lever arms in rotation give both scales absolutely, also exactly.
  o.doppler_scale_reference = -1;
  su.radars[0].scale = -0.005;
  for (const auto& [name, opt] : solver_variants(o)) {
    FixedLagSmoother s(opt);
    const RunResult r = run(s, truth, su, 0, 2 * kNsPerS);
    const Errors e = errors(r.out, truth);
    EXPECT_LT(e.max_v, 1e-6) << name << " (no reference)";
    EXPECT_NEAR(s.doppler_scale(0), -0.005, 1e-9) << name << " (no reference)";
    EXPECT_NEAR(s.doppler_scale(1), 0.01, 1e-9) << name << " (no reference)";
  }
}

TEST(Smoother, DopplerScaleOfOnePercentRecoveredWithinATenthOfAPercent) {
  // Issue 20's target on the smoother: a 1% scale error on one of two radars, each giving
  // v_S with 0.01 m/s per axis at 20 Hz (a 4-D radar scan's least-squares ego-velocity), 6 s of
  // motion outside the model at |v| ~ 4.5 m/s. The ratio of both radars' speeds gives
  // var(kappa) ~ (sigma / |v|)^2 (1 / N_0 + 1 / N_1) over N = 120 scans each: sigma ~ 3e-4, so
  // 0.1% is 3.5 sigma; checked within 0.1% and 4 sigmas.
  SmootherOptions o;
  o.estimate_doppler_scales = true;
  Scenario su = two_radars(0.01);
  su.sigma_v = 0.01;
  const Truth truth = sine_truth();
  for (const auto& [name, opt] : solver_variants(o)) {
    for (std::uint32_t seed = 1; seed <= 3; ++seed) {
      su.seed = seed;
      FixedLagSmoother s(opt);
      const RunResult r = run(s, truth, su, 0, 6 * kNsPerS);
      const double err = s.doppler_scale(1) - 0.01, sd = s.doppler_scale_sigma(1);
      std::cout << name << " seed " << seed << ": scale error " << err << ", sigma " << sd << "\n";
      EXPECT_LT(std::abs(err), 0.001) << name << " seed " << seed;
      EXPECT_LT(std::abs(err), 4.0 * sd) << name << " seed " << seed;
      EXPECT_LT(errors(r.out, truth, kNsPerS).mean_v, r.front_err_v) << name << " seed " << seed;
    }
  }
}

TEST(Smoother, DopplerBiasesAndScaleRecoveredExactly) {
  // Exact data, no priors: both radars read a Doppler bias (0.04, -0.03 m/s), radar 1 also 1%
  // fast. Two boresights tell the biases from v_B; every solver returns all three. A gyro (its
  // bias too) makes 7 slow rows, more than a knot's 6: the linear solver's shift of them past a
  // new knot once overlapped itself and corrupted them.
  SmootherOptions o = exact_options();
  o.estimate_doppler_scales = true;
  o.estimate_doppler_biases = true;
  o.doppler_scale_prior_sigma = 0.0;
  o.doppler_bias_prior_sigma = 0.0;
  o.gyro_bias_prior_sigma = 0.0;
  o.gyro_bias_random_walk = 0.0;
  const Truth truth = spline_truth(o.knot_spacing_ns, 2 * kNsPerS, 29);
  Scenario su = two_radars(0.01);
  su.radars[0].bias = 0.04;
  su.radars[1].bias = -0.03;
  su.noise = false;
  su.radar_hz = 100.0;
  su.gyro_hz = 200.0;
  for (const auto& [name, opt] : solver_variants(o)) {
    FixedLagSmoother s(opt);
    const RunResult r = run(s, truth, su, 0, 2 * kNsPerS);
    const Errors e = errors(r.out, truth);
    EXPECT_LT(e.max_v, 1e-6) << name;
    EXPECT_NEAR(s.doppler_scale(1), 0.01, 1e-9) << name;
    EXPECT_NEAR(s.doppler_bias(0), 0.04, 1e-8) << name;
    EXPECT_NEAR(s.doppler_bias(1), -0.03, 1e-8) << name;
    EXPECT_TRUE(std::isfinite(s.doppler_bias_sigma(0))) << name;
    EXPECT_LT((s.gyro_bias() - su.gyro_bias).norm(), 1e-8) << name;
  }
}

TEST(Smoother, DopplerBiasOfFiveCentimetresPerSecondFoundWithinItsNoise) {
  // Radar 1 reads 0.05 m/s too receding (and 1% fast); 0.01 m/s per axis at 20 Hz over 6 s.
  // The bias shows along g against the other radar: sigma ~ 0.01 sqrt(2 / 120) ~ 1.3e-3 m/s,
  // somewhat more for its correlation with v_B and the scale. Within 4 sigmas, and sigma below
  // 3e-3 m/s; the scale still within 0.1%.
  SmootherOptions o;
  o.estimate_doppler_scales = true;
  o.estimate_doppler_biases = true;
  Scenario su = two_radars(0.01);
  su.radars[1].bias = 0.05;
  su.sigma_v = 0.01;
  const Truth truth = sine_truth();
  for (const auto& [name, opt] : solver_variants(o)) {
    FixedLagSmoother s(opt);
    const RunResult r = run(s, truth, su, 0, 6 * kNsPerS);
    for (int k = 0; k < 2; ++k) {
      const double err = s.doppler_bias(k) - su.radars[k].bias, sd = s.doppler_bias_sigma(k);
      std::cout << name << " radar " << k << ": bias error " << err << " m/s, sigma " << sd << "\n";
      EXPECT_LT(std::abs(err), 4.0 * sd) << name << " " << k;
      EXPECT_LT(sd, 3e-3) << name << " " << k;
    }
    EXPECT_LT(std::abs(s.doppler_scale(1) - 0.01), 0.001) << name;
    EXPECT_LT(errors(r.out, truth, kNsPerS).mean_v, r.front_err_v) << name;
  }
}

TEST(Smoother, DopplerScalesWithoutAReferenceFromLeverArmsInRotation) {
  // No reference radar: both scales are free. Their ratio is seen as before; the common scale
  // only through w_B x t_BS (w_B from the camera, scale-free), ~0.4 m/s here: it is known far
  // less well, and the covariance must say so (errors within 4 sigmas; the absolute scale's
  // sigma several times the relative one's).
  SmootherOptions o;
  o.estimate_doppler_scales = true;
  o.doppler_scale_reference = -1;
  Scenario su = two_radars(0.01);
  su.sigma_v = 0.02;
  su.radars[0].scale = -0.005;
  FixedLagSmoother s(o);
  run(s, sine_truth(), su, 0, 6 * kNsPerS);
  for (int k = 0; k < 2; ++k) {
    const double err = s.doppler_scale(k) - su.radars[k].scale, sd = s.doppler_scale_sigma(k);
    std::cout << "radar " << k << ": scale error " << err << ", sigma " << sd << "\n";
    ASSERT_TRUE(std::isfinite(sd));
    EXPECT_LT(std::abs(err), 4.0 * sd) << k;
    EXPECT_GT(sd, 1e-3) << k;  // far above the 4e-4 of the relative scale
  }
}

TEST(Smoother, DopplerScaleOutliersAreRejectedByTheRobustLoss) {
  // 5% of the radar velocities carry 2 m/s gross errors (200 sigmas): with the Cauchy loss the
  // scale is still within the target (0.1%) and its own 4 sigmas, as without outliers.
  SmootherOptions o;
  o.estimate_doppler_scales = true;
  o.loss = SmootherLoss::kCauchy;
  Scenario su = two_radars(0.01);
  su.sigma_v = 0.01;
  su.radar_outliers = 0.05;
  FixedLagSmoother s(o);
  const Truth truth = sine_truth();
  run(s, truth, su, 0, 6 * kNsPerS);
  const double err = s.doppler_scale(1) - 0.01;
  std::cout << "robust: scale error " << err << ", sigma " << s.doppler_scale_sigma(1) << "\n";
  EXPECT_LT(std::abs(err), 0.001);
  EXPECT_LT(std::abs(err), 4.0 * s.doppler_scale_sigma(1));
}

TEST(Smoother, OneRadarAloneLeavesItsDopplerScaleNaN) {
  // One radar and no reference: kappa and v_B trade exactly (no lever arm in rotation at the
  // body origin), so only the prior holds kappa and the scale is NaN, its sigma the prior's;
  // v_B is still given, with the prior's scale uncertainty in its covariance.
  SmootherOptions o;
  o.estimate_doppler_scales = true;
  o.doppler_scale_reference = -1;
  Scenario su;
  FixedLagSmoother s(o);
  const RunResult r = run(s, sine_truth(), su, 0, 2 * kNsPerS);
  EXPECT_TRUE(std::isnan(s.doppler_scale(0)));
  EXPECT_NEAR(s.doppler_scale_sigma(0), o.doppler_scale_prior_sigma, 0.1 * o.doppler_scale_prior_sigma);
  EXPECT_TRUE(std::isnan(s.doppler_scale(3)));  // a radar that never spoke
  ASSERT_FALSE(r.out.empty());
  const TwistEstimate& e = r.out[r.out.size() / 2];
  EXPECT_TRUE(e.v.allFinite());
  // sigma of v_B along v grows by about |v| sigma_s (4.5 m/s x 0.02 = 0.09 m/s).
  const Vec3 u = e.v.normalized();
  EXPECT_GT(std::sqrt(u.dot(e.cov.topLeftCorner<3, 3>() * u)), 0.05);
}

TEST(Smoother, DopplerScaleOptionsRefuseWhatTheyCannotDo) {
  SmootherOptions o;
  o.estimate_doppler_scales = true;
  o.weights = SmootherWeights::kFixed;
  EXPECT_NE(o.validate().find("weights: covariance"), std::string::npos) << o.validate();
  o.weights = SmootherWeights::kCovariance;
  SmootherOptions b;
  b.estimate_doppler_biases = true;
  b.weights = SmootherWeights::kFixed;
  EXPECT_NE(b.validate().find("estimate_doppler_biases"), std::string::npos) << b.validate();
  b.weights = SmootherWeights::kCovariance;
  b.doppler_bias_prior_sigma = -0.1;
  EXPECT_NE(b.validate().find("doppler_bias_prior_sigma"), std::string::npos) << b.validate();
  o.doppler_scale_reference = -2;
  EXPECT_NE(o.validate().find("doppler_scale_reference"), std::string::npos) << o.validate();
  o.doppler_scale_reference = 0;
  EXPECT_EQ(o.validate(), "");
  SmootherOptions off;  // not estimated: NaN, not 0
  FixedLagSmoother s(off);
  EXPECT_TRUE(std::isnan(s.doppler_scale(0)));
  EXPECT_TRUE(std::isnan(s.doppler_scale_sigma(0)));
  EXPECT_TRUE(std::isnan(s.doppler_bias(0)));
  EXPECT_TRUE(std::isnan(s.doppler_bias_sigma(0)));
}

TEST(Smoother, PlanarRadarLeavesVzNaN) {
  SmootherOptions o;
  Scenario su;
  su.radars = {Radar{Pose{}, true}};
  FixedLagSmoother s(o);
  const RunResult r = run(s, sine_truth(), su, 0, 1 * kNsPerS);
  ASSERT_FALSE(r.out.empty());
  for (const auto& x : r.out) {
    EXPECT_TRUE(std::isfinite(x.v.x()) && std::isfinite(x.v.y()));
    EXPECT_TRUE(std::isnan(x.v.z()));
    EXPECT_TRUE(x.w.allFinite());
  }
}

// ------------------------------------------------------------------ clock offsets

TEST(Smoother, CameraClockOffsetOfFiveMillisecondsRecovered) {
  // Two radars at different mounts observe w_B (across their baseline) on the radar clock, the
  // camera observes it 5 ms late on its own clock: the offset is observable through the
  // angular acceleration. Three noise draws; each must land within 0.5 ms and within 3 of its
  // own reported sigmas.
  SmootherOptions o;
  o.estimate_time_offsets = true;
  for (std::uint32_t seed = 1; seed <= 3; ++seed) {
    Scenario su;
    su.seed = seed;
    su.radar_hz = 20.0;
    su.sigma_v = 0.01;
    su.sigma_w = 0.01;
    su.camera_offset = 5 * kMs;
    su.radars = {Radar{Pose{Quat::Identity(), Vec3(0.4, 0.5, 0.0)}},
                 Radar{Pose{Quat(Eigen::AngleAxisd(0.5, Vec3::UnitZ())), Vec3(-0.4, -0.5, 0.3)}}};
    FixedLagSmoother s(o);
    const Truth truth = sine_truth();
    const RunResult r = run(s, truth, su, 0, 6 * kNsPerS);
    const double est = s.camera_time_offset_ns();
    const double sig = s.camera_time_offset_sigma_ns();
    std::cout << "seed " << seed << ": camera offset " << est * 1e-6 << " ms (sigma " << sig * 1e-6
              << " ms)\n";
    EXPECT_NEAR(est, 5e6, 0.5e6);
    ASSERT_TRUE(std::isfinite(sig));
    EXPECT_LT(std::abs(est - 5e6), 3.0 * sig);
    EXPECT_EQ(s.radar_time_offset_ns(0), 0.0);  // the reference clock stays put
    EXPECT_EQ(s.radar_time_offset_ns(1), 0.0);  // radar offsets are not estimated by default
    EXPECT_TRUE(std::isnan(s.radar_time_offset_sigma_ns(1)));
    // With the offset found, w_B is better than the front-end's.
    EXPECT_LT(errors(r.out, truth, 2 * kNsPerS).mean_w, r.front_err_w);
  }
}

TEST(Smoother, CameraClockOffsetRecoveredAgainstTheGyro) {
  // One radar at B's origin (it sees no rotation), a gyro on the IMU clock (held at its stated
  // offset) and the camera 5 ms late on its own: the gyro makes the camera's offset observable
  // (w_B on both clocks) where the radar alone could not. The same bounds as with two radars.
  SmootherOptions o;
  o.estimate_time_offsets = true;
  for (std::uint32_t seed = 1; seed <= 3; ++seed) {
    Scenario su;
    su.seed = seed;
    su.sigma_w = 0.01;
    su.camera_offset = 5 * kMs;
    su.gyro_hz = 200.0;
    su.radars = {Radar{}};
    FixedLagSmoother s(o);
    const Truth truth = sine_truth();
    run(s, truth, su, 0, 3 * kNsPerS);
    const double est = s.camera_time_offset_ns();
    const double sig = s.camera_time_offset_sigma_ns();
    std::cout << "seed " << seed << ": camera offset against the gyro " << est * 1e-6 << " ms (sigma "
              << sig * 1e-6 << " ms)\n";
    EXPECT_NEAR(est, 5e6, 0.5e6);
    ASSERT_TRUE(std::isfinite(sig));
    EXPECT_LT(std::abs(est - 5e6), 3.0 * sig);
  }
}

TEST(Smoother, ImuClockOffsetRecoveredAgainstTheCamera) {
  // The IMU stamps its samples 4 ms late (a sample stamped t happened at t - 4 ms), stated as 0;
  // the camera's clock is held (known). w_B seen by both gives the offset through the angular
  // acceleration: within 0.5 ms and 3 of its sigmas, in 4 s.
  SmootherOptions o;
  o.estimate_imu_time_offset = true;
  Scenario su;
  su.gyro_hz = 200.0;
  su.gyro_bias = Vec3::Zero();
  su.imu_offset = -4 * kMs;
  FixedLagSmoother s(o);
  const Truth truth = sine_truth();
  const RunResult r = run(s, truth, su, 0, 4 * kNsPerS);
  const double est = s.imu_time_offset_ns(), sig = s.imu_time_offset_sigma_ns();
  std::cout << "imu offset " << est * 1e-6 << " ms (sigma " << sig * 1e-6 << " ms), true -4 ms\n";
  ASSERT_TRUE(std::isfinite(sig));
  EXPECT_NEAR(est, -4e6, 0.5e6);
  EXPECT_LT(std::abs(est + 4e6), 3.0 * sig + 1e4);
  EXPECT_EQ(s.camera_time_offset_ns(), 0.0);  // not estimated
  EXPECT_LT(errors(r.out, truth, kNsPerS).mean_w, r.front_err_w);
}

TEST(Smoother, ImuAndCameraClocksBothFreeWithNothingElseStayHeld) {
  // One radar at the origin sees no w_B: camera and IMU agree with each other whatever their
  // common offset, so neither is estimated (held at the initial values, sigma NaN).
  SmootherOptions o;
  o.estimate_imu_time_offset = true;
  o.estimate_time_offsets = true;
  Scenario su;
  su.gyro_hz = 200.0;
  FixedLagSmoother s(o);
  s.set_imu_time_offset(1 * kMs);
  run(s, sine_truth(), su, 0, 1 * kNsPerS);
  EXPECT_EQ(s.imu_time_offset_ns(), 1e6);
  EXPECT_TRUE(std::isnan(s.imu_time_offset_sigma_ns()));
  EXPECT_TRUE(std::isnan(s.camera_time_offset_sigma_ns()));
}

TEST(Smoother, SecondRadarClockOffsetRecovered) {
  // Radar 1 stamps its scans 3 ms early; radar 0 is the time base and both see v_B (through
  // their lever arms): the offset shows through the linear acceleration.
  SmootherOptions o;
  o.estimate_radar_time_offsets = true;
  Scenario su;
  su.sigma_v = 0.01;
  su.sigma_w = 0.01;
  su.radars = {Radar{Pose{Quat::Identity(), Vec3(0.4, 0.5, 0.0)}},
               Radar{Pose{Quat(Eigen::AngleAxisd(0.5, Vec3::UnitZ())), Vec3(-0.4, -0.5, 0.3)}}};
  FixedLagSmoother s(o);
  s.set_radar_time_offset(1, -3 * kMs);  // initial guess 0 ms off by 3 ms ...
  const Truth truth = sine_truth();
  // ... the truth: radar 1 measures at its stamp + 0 (feed it as is), so the estimate must go
  // from -3 ms back to 0.
  const RunResult r = run(s, truth, su, 0, 6 * kNsPerS);
  const double est = s.radar_time_offset_ns(1), sig = s.radar_time_offset_sigma_ns(1);
  std::cout << "radar 1 offset " << est * 1e-6 << " ms (sigma " << sig * 1e-6 << " ms)\n";
  EXPECT_NEAR(est, 0.0, 0.5e6);
  ASSERT_TRUE(std::isfinite(sig));
  EXPECT_LT(std::abs(est), 3.0 * sig + 1e4);
  EXPECT_EQ(s.camera_time_offset_ns(), 0.0);  // not estimated
  EXPECT_LT(errors(r.out, truth, 2 * kNsPerS).mean_v, r.front_err_v);
}

TEST(Smoother, UnobservableClockOffsetStaysAtItsPrior) {
  // One radar at the body origin gives no w_B, so nothing ties the camera clock to the radar
  // clock: the offset is not estimated (it keeps its initial value, no sigma).
  SmootherOptions o;
  o.estimate_time_offsets = true;
  Scenario su;
  su.camera_offset = 5 * kMs;
  FixedLagSmoother s(o);
  s.set_camera_time_offset(2 * kMs);
  run(s, sine_truth(), su, 0, 1 * kNsPerS);
  EXPECT_EQ(s.camera_time_offset_ns(), 2e6);
  EXPECT_TRUE(std::isnan(s.camera_time_offset_sigma_ns()));
}

// ------------------------------------------------------------------ tight coupling

namespace {

// Static scene points (body frame at t: a cloud around the sensor) and their Doppler / flows.
DopplerScanMeasurement doppler_scan(const Truth& truth, TimeNs t, const Pose& T_B_S, int n,
                                    double sigma, double noise, std::mt19937& rng, double outliers) {
  std::normal_distribution<double> N(0.0, 1.0);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  DopplerScanMeasurement m;
  m.t = t;
  m.T_B_S = T_B_S;
  m.sigma = {sigma};
  const Vec3 vS = T_B_S.R().transpose() * (truth.v(t) + truth.w(t).cross(T_B_S.t));
  for (int i = 0; i < n; ++i) {
    const Vec3 p(5.0 + 20.0 * U(rng), 15.0 * N(rng), 3.0 * N(rng));
    double d = -p.normalized().dot(vS) + noise * N(rng);
    if (U(rng) < outliers) d += 2.0 + 4.0 * U(rng);  // a moving object
    m.points.push_back(p);
    m.doppler.push_back(d);
  }
  return m;
}

NormalFlowPatchMeasurement flow_patch(const Truth& truth, TimeNs t, const Pose& T_B_C, int n,
                                      double sigma, double noise, std::mt19937& rng) {
  std::normal_distribution<double> N(0.0, 1.0);
  std::uniform_real_distribution<double> U(-0.5, 0.5);
  NormalFlowPatchMeasurement m;
  m.t = t;
  m.T_B_C = T_B_C;
  const Mat3 R_CB = T_B_C.R().transpose();
  const Vec3 wc = R_CB * truth.w(t), vc = R_CB * (truth.v(t) + truth.w(t).cross(T_B_C.t));
  const double rho = 0.05 + 0.5 * (U(rng) + 0.5);
  const Vec2 c(U(rng), U(rng));
  for (int i = 0; i < n; ++i) {
    NormalFlowObservation f;
    f.x = c + 0.02 * Vec2(U(rng), U(rng));
    const double x = f.x.x(), y = f.x.y();
    Eigen::Matrix<double, 2, 3> A, B;
    A << -1, 0, x, 0, -1, y;
    B << x * y, -(1 + x * x), y, 1 + y * y, -x * y, -x;
    const double a = N(rng) * 3.0;
    f.n = Vec2(std::cos(a), std::sin(a));
    f.sigma = sigma;
    f.s = f.n.dot(rho * A * vc + B * wc) + noise * N(rng);
    m.flows.push_back(f);
  }
  return m;
}

}  // namespace

TEST(Smoother, TightlyCoupledExactDopplerAndNormalFlowRecoverTheSpline) {
  SmootherOptions o = exact_options();
  o.tightly_coupled = true;
  o.window_knots = 8;
  const Truth truth = spline_truth(o.knot_spacing_ns, kNsPerS, 21);
  const Pose T_B_S{Quat(Eigen::AngleAxisd(0.2, Vec3::UnitZ())), Vec3(0.3, 0.0, 0.1)};
  const Pose T_B_C{Quat(Eigen::AngleAxisd(-0.5, Vec3(1, 1, 0).normalized())), Vec3(0.1, 0.05, 0.0)};
  std::mt19937 rng(3);
  FixedLagSmoother s(o);
  std::vector<TwistEstimate> out;
  for (TimeNs t = 0; t <= kNsPerS; t += 5 * kMs) {
    if (t % (10 * kMs) == 0) {
      ASSERT_TRUE(s.add(doppler_scan(truth, t, T_B_S, 30, 0.05, 0.0, rng, 0.0)).accepted);
    }
    ASSERT_TRUE(s.add(flow_patch(truth, t + kMs, T_B_C, 8, 0.01, 0.0, rng)).accepted);
    ASSERT_TRUE(s.add(flow_patch(truth, t + 3 * kMs, T_B_C, 8, 0.01, 0.0, rng)).accepted);
    if (s.update_due()) s.update();
    for (auto& e : s.take_output()) out.push_back(e);
  }
  s.flush();
  for (auto& e : s.take_output()) out.push_back(e);
  ASSERT_GT(out.size(), 190u);
  const Errors e = errors(out, truth);
  EXPECT_LT(e.max_v, 1e-6);
  EXPECT_LT(e.max_w, 1e-6);
  EXPECT_GT(s.stats().marginalised_knots, 35);
}

TEST(Smoother, TightlyCoupledDopplerWithMovingObjects) {
  // 20% of the detections are moving objects; the Cauchy loss on each detection removes them.
  SmootherOptions o;
  o.tightly_coupled = true;
  o.loss = SmootherLoss::kCauchy;
  o.window_knots = 10;
  const Truth truth = sine_truth();
  std::mt19937 rng(8);
  const double sigma = 0.05;
  FixedLagSmoother s(o);
  Scenario su;  // camera for w_B, loosely coupled
  std::normal_distribution<double> N(0.0, 1.0);
  std::vector<TwistEstimate> out;
  TimeNs tc = 0;
  double lsq_err = 0;
  int scans = 0;
  for (TimeNs t = 0; t <= 2 * kNsPerS; t += 50 * kMs) {
    const auto scan = doppler_scan(truth, t, Pose{}, 60, sigma, sigma, rng, 0.2);
    // What plain least squares on this scan would give (the non-robust front-end).
    Eigen::Matrix3d HtH = Eigen::Matrix3d::Zero();
    Vec3 Htd = Vec3::Zero();
    for (std::size_t i = 0; i < scan.points.size(); ++i) {
      const Vec3 h = -scan.points[i].normalized();
      HtH += h * h.transpose();
      Htd += h * scan.doppler[i];
    }
    lsq_err += (HtH.ldlt().solve(Htd) - truth.v(t)).norm();
    ++scans;
    ASSERT_TRUE(s.add(scan).accepted);
    for (; tc < t + 50 * kMs; tc += 2 * kMs) {
      AngularVelocityMeasurement m;
      m.t = tc;
      m.w_C = truth.w(tc) + 0.02 * Vec3(N(rng), N(rng), N(rng));
      m.cov = Mat3::Identity() * 4e-4;
      ASSERT_TRUE(s.add(m).accepted);
    }
    if (s.update_due()) s.update();
    for (auto& e : s.take_output()) out.push_back(e);
  }
  s.flush();
  for (auto& e : s.take_output()) out.push_back(e);
  const Errors e = errors(out, truth, 200 * kMs);
  lsq_err /= scans;
  // Inliers only: sigma sqrt(tr (H^T H)^-1) is about 0.05 * sqrt(3 / (60 * 0.8 / 3)) = 0.02
  // per scan; the smoother must stay at that level while plain LS is pulled far off.
  std::cout << "Doppler with moving objects: plain LS per scan " << lsq_err << " m/s, smoother "
            << e.mean_v << " m/s\n";
  EXPECT_LT(e.mean_v, 0.05);
  EXPECT_GT(lsq_err, 4.0 * e.mean_v);
}

// The same input gives the same bytes whatever the heap looks like: a run between allocations
// of other sizes (which moves every block the smoother allocates) must equal a plain run to the
// last bit. Summing in address order once made tightly coupled estimates depend on ASLR.
std::vector<TwistEstimate> tight_noisy_run(bool perturb_heap) {
  SmootherOptions o;
  o.tightly_coupled = true;
  o.loss = SmootherLoss::kCauchy;
  o.window_knots = 8;
  const Truth truth = sine_truth();
  const Pose T_B_C{Quat(Eigen::AngleAxisd(-0.5, Vec3(1, 1, 0).normalized())), Vec3(0.1, 0.05, 0.0)};
  std::mt19937 rng(5);
  std::vector<std::vector<char>> ballast;
  FixedLagSmoother s(o);
  std::vector<TwistEstimate> out;
  for (TimeNs t = 0; t <= 600 * kMs; t += 5 * kMs) {
    if (perturb_heap) ballast.emplace_back(static_cast<std::size_t>(24 + 40 * (t / kMs % 7)));
    if (t % (50 * kMs) == 0) {
      EXPECT_TRUE(s.add(doppler_scan(truth, t, Pose{}, 40, 0.05, 0.05, rng, 0.1)).accepted);
    }
    EXPECT_TRUE(s.add(flow_patch(truth, t + kMs, T_B_C, 6, 0.01, 0.01, rng)).accepted);
    EXPECT_TRUE(s.add(flow_patch(truth, t + 3 * kMs, T_B_C, 6, 0.01, 0.01, rng)).accepted);
    if (s.update_due()) s.update();
    for (auto& e : s.take_output()) out.push_back(e);
  }
  s.flush();
  for (auto& e : s.take_output()) out.push_back(e);
  return out;
}

TEST(Smoother, TightlyCoupledBytesDoNotDependOnTheHeap) {
  const auto a = tight_noisy_run(false);
  const auto b = tight_noisy_run(true);
  ASSERT_EQ(a.size(), b.size());
  ASSERT_GT(a.size(), 100u);
  int differ = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    differ += std::memcmp(a[i].v.data(), b[i].v.data(), sizeof(double) * 3) != 0 ||
              std::memcmp(a[i].w.data(), b[i].w.data(), sizeof(double) * 3) != 0;
  }
  EXPECT_EQ(differ, 0) << "of " << a.size() << " samples";
}

// ------------------------------------------------------------------ streaming, bad input

TEST(Smoother, RestartsAfterALongGap) {
  SmootherOptions o;
  const Truth truth = sine_truth();
  Scenario su;
  FixedLagSmoother s(o);
  RunResult a = run(s, truth, su, 0, kNsPerS);
  RunResult b = run(s, truth, su, 3 * kNsPerS, 4 * kNsPerS);
  EXPECT_EQ(s.stats().restarts, 1);
  for (const auto& x : b.out) {
    EXPECT_TRUE(x.t >= 3 * kNsPerS && x.t <= 4 * kNsPerS + 2 * kMs) << x.t;
  }
  EXPECT_GT(a.out.size(), 190u);
  EXPECT_GT(b.out.size(), 190u);
  EXPECT_LT(errors(b.out, truth).mean_v, su.sigma_v * 1.6);
  EXPECT_GE(s.query_begin_ns(), 3 * kNsPerS - o.knot_spacing_ns);
}

TEST(Smoother, LongRunsStayBoundedAndAccurate) {
  SmootherOptions o;
  o.window_knots = 10;
  o.history_knots = 10;
  FixedLagSmoother s(o);
  Scenario su;
  const Truth truth = sine_truth();
  const RunResult r = run(s, truth, su, 0, 20 * kNsPerS);
  // A thousand marginalisations later the error is what it was at the start.
  std::vector<TwistEstimate> first, last;
  for (const auto& x : r.out) (x.t < 5 * kNsPerS ? first : last).push_back(x);
  const Errors e0 = errors(first, truth, 0), e1 = errors(last, truth, 15 * kNsPerS);
  EXPECT_GT(s.stats().marginalised_knots, 980);
  EXPECT_LT(e1.mean_v, 1.3 * e0.mean_v);
  EXPECT_LT(e1.mean_w, 1.3 * e0.mean_w);
  // Only window + history knots are kept: the queryable span is bounded.
  EXPECT_LE(s.query_end_ns() - s.query_begin_ns(), (o.window_knots + o.history_knots) * o.knot_spacing_ns);
  EXPECT_THROW(s.twist_at(0), std::out_of_range);
}

TEST(Smoother, RefusesBadMeasurementsWithReasons) {
  SmootherOptions o;
  FixedLagSmoother s(o);
  RadarVelocityMeasurement r;
  r.t = 100 * kMs;
  r.v_S = Vec3(nan(), nan(), nan());
  Admission a = s.add(r);
  EXPECT_FALSE(a.accepted);
  EXPECT_NE(a.reason.find("no finite component"), std::string::npos) << a.reason;
  r.v_S = Vec3(1, 2, 3);
  r.cov = -Mat3::Identity();
  a = s.add(r);
  EXPECT_FALSE(a.accepted);
  EXPECT_NE(a.reason.find("positive definite"), std::string::npos) << a.reason;
  r.cov = Mat3::Identity() * 0.01;
  r.T_B_S.q.coeffs() << 0, 0, 0, 2;
  EXPECT_FALSE(s.add(r).accepted);
  r.T_B_S = Pose{};
  EXPECT_TRUE(s.add(r).accepted);

  AngularVelocityMeasurement w;
  w.t = 101 * kMs;
  w.R_BC = 2.0 * Mat3::Identity();
  a = s.add(w);
  EXPECT_FALSE(a.accepted);
  EXPECT_NE(a.reason.find("rotation"), std::string::npos) << a.reason;

  DopplerScanMeasurement d;
  d.t = 102 * kMs;
  d.points = {Vec3(1, 0, 0)};
  d.doppler = {0.1};
  d.sigma = {0.1};
  a = s.add(d);
  EXPECT_FALSE(a.accepted);
  EXPECT_NE(a.reason.find("tightly_coupled"), std::string::npos) << a.reason;

  // Far behind the window once it has moved on.
  for (TimeNs t = 110 * kMs; t < 2 * kNsPerS; t += 20 * kMs) {
    r.t = t;
    ASSERT_TRUE(s.add(r).accepted);
    if (s.update_due()) s.update();
  }
  r.t = 120 * kMs;
  a = s.add(r);
  EXPECT_FALSE(a.accepted);
  EXPECT_NE(a.reason.find("older than the smoother window"), std::string::npos) << a.reason;
  EXPECT_EQ(s.stats().rejected_old, 1);
  EXPECT_EQ(s.stats().rejected_invalid, 5);
}

TEST(Smoother, RefusesBadTightMeasurements) {
  SmootherOptions o;
  o.tightly_coupled = true;
  FixedLagSmoother s(o);
  DopplerScanMeasurement d;
  d.t = 0;
  EXPECT_NE(s.add(d).reason.find("no detections"), std::string::npos);
  d.points = {Vec3(1, 0, 0), Vec3(0, 1, 0)};
  d.doppler = {0.1};
  d.sigma = {0.1};
  EXPECT_NE(s.add(d).reason.find("Doppler values"), std::string::npos);
  d.doppler = {0.1, 0.2};
  d.points[1] = Vec3::Zero();
  EXPECT_NE(s.add(d).reason.find("range 0"), std::string::npos);
  d.points[1] = Vec3(0, 1, 0);
  d.sigma = {0.1, -1.0};
  EXPECT_NE(s.add(d).reason.find("sigma"), std::string::npos);
  NormalFlowPatchMeasurement p;
  EXPECT_NE(s.add(p).reason.find("empty"), std::string::npos);
  NormalFlowObservation f;
  f.n = Vec2(1.0, 1.0);
  p.flows = {f};
  EXPECT_NE(s.add(p).reason.find("unit"), std::string::npos);
  f.n = Vec2(1.0, 0.0);
  f.s = nan();
  p.flows = {f};
  EXPECT_NE(s.add(p).reason.find("NaN"), std::string::npos);
  EXPECT_EQ(s.stats().rejected_invalid, 7);
}

TEST(Smoother, QueriesOutsideTheEstimateThrow) {
  FixedLagSmoother s{SmootherOptions{}};
  EXPECT_FALSE(s.has_estimate());
  EXPECT_THROW(s.twist_at(0), std::out_of_range);
  RadarVelocityMeasurement r;
  r.cov = Mat3::Identity() * 0.01;
  for (TimeNs t = 0; t <= 200 * kMs; t += 50 * kMs) {
    r.t = t;
    s.add(r);
  }
  EXPECT_THROW(s.twist_at(100 * kMs), std::out_of_range);  // no update() yet
  s.update();
  EXPECT_NO_THROW(s.twist_at(100 * kMs));
  EXPECT_THROW(s.twist_at(201 * kMs), std::out_of_range);  // beyond the newest data
  try {
    s.twist_at(-kNsPerS);
    FAIL();
  } catch (const std::out_of_range& e) {
    EXPECT_NE(std::string(e.what()).find("outside the span"), std::string::npos);
  }
}

TEST(Smoother, OptionsValidateLoadAndPrint) {
  SmootherOptions o;
  EXPECT_EQ(o.validate(), "");
  o.knot_spacing_ns = 0;
  o.window_knots = 2;
  // The first problem, with its key path.
  EXPECT_EQ(o.validate().rfind("smoother.knot_spacing_ns: must be in", 0), 0u) << o.validate();
  EXPECT_THROW(FixedLagSmoother{o}, std::invalid_argument);
  o.knot_spacing_ns = SmootherOptions().knot_spacing_ns;
  EXPECT_EQ(o.validate().rfind("smoother.window_knots: must be in", 0), 0u) << o.validate();

  SmootherOptions p;
  p.knot_spacing_ns = 25'000'000;
  p.window_knots = 30;
  p.weights = SmootherWeights::kFixed;
  p.loss = SmootherLoss::kHuber;
  p.estimate_time_offsets = true;
  p.jerk_noise_angular = 123.5;
  std::ostringstream os;
  p.print(os);
  const SmootherOptions q = SmootherOptions::from_yaml(YAML::Load(os.str()));
  std::ostringstream os2;
  q.print(os2);
  EXPECT_EQ(os.str(), os2.str());
  EXPECT_EQ(q.knot_spacing_ns, 25'000'000);
  EXPECT_EQ(q.weights, SmootherWeights::kFixed);
  EXPECT_EQ(q.loss, SmootherLoss::kHuber);

  EXPECT_EQ(SmootherOptions::from_yaml(YAML::Load("knot_spacing_ns: 1.5e7")).knot_spacing_ns, 15'000'000);
  try {
    SmootherOptions::from_yaml(YAML::Load("knot_spacing: 20000000"));
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("knot_spacing"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("smoother.knot_spacing: unknown key"), std::string::npos) << e.what();
  }
  EXPECT_THROW(SmootherOptions::from_yaml(YAML::Load("loss: tukey")), InputError);
  EXPECT_THROW(SmootherOptions::from_yaml(YAML::Load("window_knots: many")), InputError);
  EXPECT_THROW(SmootherOptions::from_yaml(YAML::Load("window_knots: 3")), InputError);
}
