// LIBS: twist_radar
// LABELS: unit
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <sstream>

#include "twist/error.h"
#include "twist/est/radar_ego.h"

using namespace twist;
using namespace twist::est;

namespace {

constexpr double kDeg = M_PI / 180.0;

struct ScanSpec {
  int n = 200;
  double az_half = 60 * kDeg;  // field of view, half-angles
  double el_half = 15 * kDeg;
  double r_min = 2.0, r_max = 80.0;
  bool planar = false;
};

// True (noise-free) static detections in the field of view.
std::vector<Vec3> make_points(const ScanSpec& s, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> ua(-s.az_half, s.az_half), ue(-s.el_half, s.el_half),
      ur(s.r_min, s.r_max);
  std::vector<Vec3> pts;
  for (int i = 0; i < s.n; ++i) {
    const double az = ua(rng), el = s.planar ? 0.0 : ue(rng), r = ur(rng);
    pts.emplace_back(r * std::cos(el) * std::cos(az), r * std::cos(el) * std::sin(az),
                     r * std::sin(el));
  }
  return pts;
}

// A scan of static points seen from velocity v; Doppler d = -h^T v + N(0, sd), the reported
// position perturbed in range / azimuth / elevation by `pos` (the Doppler is the true one).
RadarScan make_scan(const std::vector<Vec3>& pts, const Vec3& v, double sd, const RadarNoise& pos,
                    std::mt19937_64& rng) {
  std::normal_distribution<double> g(0.0, 1.0);
  RadarScan s;
  for (const Vec3& p : pts) {
    const double r = p.norm();
    s.doppler.push_back(-(p / r).dot(v) + sd * g(rng));
    const double az = std::atan2(p.y(), p.x()) + pos.azimuth * g(rng);
    const double el = std::asin(p.z() / r) + pos.elevation * g(rng);
    const double rr = r + pos.range * g(rng);
    s.points.emplace_back(rr * std::cos(el) * std::cos(az), rr * std::cos(el) * std::sin(az),
                          p.z() == 0.0 ? 0.0 : rr * std::sin(el));
    s.snr_db.push_back(nan());
  }
  return s;
}

RadarCalibration calib(double sd, int dims = 3, double saz = 0.0, double sel = 0.0) {
  RadarCalibration c;
  c.name = "test";
  c.dims = dims;
  c.noise.doppler = sd;
  c.noise.azimuth = saz;
  c.noise.elevation = sel;
  c.noise.range = 0.1;
  return c;
}

// sigma_d^2 (H^T H)^-1; for planar points the 2x2 block (z row / column zero).
Mat3 crb(const std::vector<Vec3>& pts, double sd) {
  Mat3 HtH = Mat3::Zero();
  for (const Vec3& p : pts) HtH += p.normalized() * p.normalized().transpose();
  if (HtH(2, 2) > 0.0) return sd * sd * HtH.inverse();
  Mat3 C = Mat3::Zero();
  C.topLeftCorner<2, 2>() = sd * sd * HtH.topLeftCorner<2, 2>().inverse();
  return C;
}

// Eigenvalues of C^-1/2 S C^-1/2: all 1 when the sample covariance S equals C.
Vec3 whitened_eigenvalues(const Mat3& S, const Mat3& C) {
  Eigen::GeneralizedSelfAdjointEigenSolver<Mat3> es(S, C);
  return es.eigenvalues();
}

// 95% interval of the mean of M chi-square(k) draws: (chi2(kM) quantiles) / M, from the normal
// approximation kM +- 1.96 sqrt(2kM), accurate for the kM >= 1000 used here.
std::pair<double, double> nees_interval(int k, int M) {
  const double mean = k * M, sd = std::sqrt(2.0 * k * M);
  return {(mean - 1.96 * sd) / M, (mean + 1.96 * sd) / M};
}

}  // namespace

TEST(RadarEgo, ExactScan3DRecoveredToPrecision) {
  std::mt19937_64 rng(1);
  const auto pts = make_points({}, rng);
  const Vec3 v(7.3, -1.2, 0.8);
  const RadarScan s = make_scan(pts, v, 0.0, {}, rng);
  const auto r = estimate_radar_velocity(s, calib(0.05), {}, 7);
  ASSERT_TRUE(r.ok) << r.reason;
  EXPECT_LT((r.v_S - v).norm(), 1e-9);
  EXPECT_TRUE(r.vz_observable);
  EXPECT_FALSE(r.zero_velocity);
  EXPECT_EQ(r.num_inliers, 200);
  // Every sample is all-inlier, so the adaptive count stops at the minimum.
  EXPECT_EQ(r.iterations, RadarEgoOptions{}.min_iterations);
  // Doppler noise only: the covariance is the Cramer-Rao bound.
  EXPECT_LT((r.cov - crb(pts, 0.05)).norm(), 1e-12 * crb(pts, 0.05).norm());
}

TEST(RadarEgo, ExactScan2DMarksVzUnobservable) {
  std::mt19937_64 rng(2);
  ScanSpec spec;
  spec.planar = true;
  const auto pts = make_points(spec, rng);
  const Vec3 v(-4.0, 2.5, 0.0);
  const RadarScan s = make_scan(pts, v, 0.0, {}, rng);
  for (int dims : {2, 3}) {  // dims 3 with every z == 0 is solved as 2-D (planar_when_flat)
    const auto r = estimate_radar_velocity(s, calib(0.05, dims), {}, 3);
    ASSERT_TRUE(r.ok) << r.reason;
    EXPECT_LT((r.v_S.head<2>() - v.head<2>()).norm(), 1e-9);
    EXPECT_FALSE(r.vz_observable);
    EXPECT_TRUE(std::isnan(r.v_S.z()));
    EXPECT_TRUE(std::isnan(r.cov(2, 2)) && std::isnan(r.cov(0, 2)) && std::isnan(r.cov(2, 1)));
    EXPECT_TRUE((r.cov.topLeftCorner<2, 2>().allFinite()));
  }
}

TEST(RadarEgo, BiasGainPredictsWhatADopplerBiasDoesToTheFit) {
  // Every Doppler 0.07 m/s too receding: the fit is v - b g exactly, g the measurement's bias
  // gain (3-D and planar); an unsolved scan has none.
  for (bool planar : {false, true}) {
    std::mt19937_64 rng(planar ? 12 : 11);
    ScanSpec spec;
    spec.planar = planar;
    const auto pts = make_points(spec, rng);
    const Vec3 v = planar ? Vec3(6.0, -1.5, 0.0) : Vec3(6.0, -1.5, 0.7);
    RadarScan s = make_scan(pts, v, 0.0, {}, rng);
    const double b = 0.07;
    for (double& d : s.doppler) d += b;
    const RadarCalibration c = calib(0.05, planar ? 2 : 3);
    const auto r = estimate_radar_velocity(s, c, {}, 5);
    ASSERT_TRUE(r.ok) << r.reason;
    ASSERT_EQ(r.num_inliers, 200);
    const RadarVelocityMeasurement m = velocity_measurement(s, r, c);
    const int n = planar ? 2 : 3;
    EXPECT_LT((r.v_S.head(n) + b * m.bias_gain.head(n) - v.head(n)).norm(), 1e-9) << planar;
    EXPECT_GT(m.bias_gain.x(), 1.0);  // a forward cone: mostly along the boresight, 1 / cos
    if (planar) {
      EXPECT_EQ(m.bias_gain.z(), 0.0);
    }
    RadarEgoResult bad = r;
    bad.ok = false;
    EXPECT_EQ(velocity_measurement(s, bad, c).bias_gain, Vec3::Zero());
  }
}

TEST(RadarEgo, PlainLeastSquaresExactOnCleanScan) {
  std::mt19937_64 rng(3);
  const auto pts = make_points({}, rng);
  const Vec3 v(3.0, 0.5, -0.2);
  const auto r = estimate_radar_velocity_lsq(make_scan(pts, v, 0.0, {}, rng), calib(0.1));
  ASSERT_TRUE(r.ok) << r.reason;
  EXPECT_LT((r.v_S - v).norm(), 1e-9);
  EXPECT_LT((r.cov - crb(pts, 0.1)).norm(), 1e-12 * crb(pts, 0.1).norm());
  EXPECT_EQ(r.doppler_sigma, 0.1);  // the noise its covariance is in units of
}

// doppler_sigma * residual_scale is the RMS residual, as for the robust fit (the pipeline's
// noise tracker reads it from either).
TEST(RadarEgo, PlainLeastSquaresNoiseScaleIsTheRmsResidual) {
  std::mt19937_64 rng(4);
  const auto pts = make_points({}, rng);
  const Vec3 v(3.0, 0.5, -0.2);
  const RadarScan s = make_scan(pts, v, 0.2, {}, rng);
  const auto r = estimate_radar_velocity_lsq(s, calib(0.1));
  ASSERT_TRUE(r.ok) << r.reason;
  double sse = 0.0;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const double e = s.doppler[i] + s.points[i].normalized().dot(r.v_S);
    sse += e * e;
  }
  const double rms = std::sqrt(sse / static_cast<double>(pts.size() - 3));
  EXPECT_NEAR(r.doppler_sigma * r.residual_scale, rms, 1e-12 * rms);
  EXPECT_NEAR(rms, 0.2, 0.05);  // the scan's noise, not the calibrated 0.1
}

// The closed form used in the hot loop equals the Jacobian form of DESIGN 2.1, and that equals a
// numerical derivative of d(p) = -p^T v / |p| through the spherical noise.
TEST(RadarEgo, ResidualSigmaMatchesNumericalPropagation) {
  RadarNoise nz;
  nz.doppler = 0.07;
  nz.range = 0.3;
  nz.azimuth = 1.1 * kDeg;
  nz.elevation = 0.7 * kDeg;
  const Vec3 v(6.0, -2.0, 1.0);
  for (const Vec3& p : {Vec3(20, 5, 2), Vec3(3, -4, -1), Vec3(40, 30, 8)}) {
    // d as a function of (r, az, el)
    auto dop = [&](double r, double az, double el) {
      const Vec3 q(r * std::cos(el) * std::cos(az), r * std::cos(el) * std::sin(az),
                   r * std::sin(el));
      return -q.normalized().dot(v);
    };
    const double r = p.norm(), az = std::atan2(p.y(), p.x()), el = std::asin(p.z() / r);
    const double e = 1e-6;
    const Vec3 g((dop(r + e, az, el) - dop(r - e, az, el)) / (2 * e),
                 (dop(r, az + e, el) - dop(r, az - e, el)) / (2 * e),
                 (dop(r, az, el + e) - dop(r, az, el - e)) / (2 * e));
    const double s2 = nz.doppler * nz.doppler + std::pow(g[0] * nz.range, 2) +
                      std::pow(g[1] * nz.azimuth, 2) + std::pow(g[2] * nz.elevation, 2);
    EXPECT_NEAR(radar_residual_sigma(p, v, nz), std::sqrt(s2), 1e-8);
    // Sigma_p against its definition G diag G^T with a numerical G.
    auto cart = [](double r, double az, double el) {
      return Vec3(r * std::cos(el) * std::cos(az), r * std::cos(el) * std::sin(az),
                  r * std::sin(el));
    };
    Mat3 G;
    G.col(0) = (cart(r + e, az, el) - cart(r - e, az, el)) / (2 * e);
    G.col(1) = (cart(r, az + e, el) - cart(r, az - e, el)) / (2 * e);
    G.col(2) = (cart(r, az, el + e) - cart(r, az, el - e)) / (2 * e);
    const Mat3 S = G * Vec3(nz.range * nz.range, nz.azimuth * nz.azimuth,
                            nz.elevation * nz.elevation).asDiagonal() * G.transpose();
    EXPECT_LT((radar_point_covariance(p, nz) - S).norm(), 1e-8 * S.norm());
  }
  // The estimator's covariance is (sum h h^T / s_i^2)^-1 with these s_i at its estimate.
  std::mt19937_64 rng(4);
  const auto pts = make_points({}, rng);
  const RadarScan s = make_scan(pts, v, 0.0, {}, rng);
  RadarCalibration c = calib(nz.doppler, 3, nz.azimuth, nz.elevation);
  RadarEgoOptions o;
  o.loss = RadarLoss::kNone;
  const auto res = estimate_radar_velocity(s, c, o, 1);
  ASSERT_TRUE(res.ok) << res.reason;
  Mat3 A = Mat3::Zero();
  for (const Vec3& p : s.points) {
    const double si = radar_residual_sigma(p, res.v_S, c.noise);
    A += p.normalized() * p.normalized().transpose() / (si * si);
  }
  EXPECT_LT((res.cov - A.inverse()).norm(), 1e-9 * res.cov.norm());
}

// Gaussian Doppler noise only: the error covariance sits on the Cramer-Rao bound
// sigma_d^2 (H^T H)^-1 and the NEES is chi-square(k). With M runs the sampling error of a
// whitened variance is about sqrt(2 / M) = 2.2% for M = 4000, so 10% is > 4 sigma of it.
TEST(RadarEgo, MonteCarloDopplerNoiseMeetsCramerRao) {
  for (bool planar : {false, true}) {
    std::mt19937_64 rng(planar ? 11 : 10);
    ScanSpec spec;
    spec.planar = planar;
    const auto pts = make_points(spec, rng);
    const Vec3 v = planar ? Vec3(8.0, -1.5, 0.0) : Vec3(8.0, -1.5, 0.6);
    const double sd = 0.1;
    const int M = 4000, k = planar ? 2 : 3;
    const Mat3 C = crb(pts, sd);
    Mat3 S = Mat3::Zero();
    double nees = 0.0;
    for (int m = 0; m < M; ++m) {
      const auto r = estimate_radar_velocity(make_scan(pts, v, sd, {}, rng), calib(sd, 3), {},
                                             static_cast<std::uint64_t>(m));
      ASSERT_TRUE(r.ok) << r.reason;
      Vec3 e = r.v_S - v;
      if (planar) e.z() = 0.0;
      S += e * e.transpose();
      if (planar)
        nees += e.head<2>().dot(r.cov.topLeftCorner<2, 2>().inverse() * e.head<2>());
      else
        nees += e.dot(r.cov.inverse() * e);
    }
    S /= M;
    nees /= M;
    if (planar) {
      Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::Matrix2d> es(
          S.topLeftCorner<2, 2>().eval(), C.topLeftCorner<2, 2>().eval());
      std::printf("[ metric ] 2-D error cov / CRB eigenvalues %.4f %.4f\n", es.eigenvalues()[0],
                  es.eigenvalues()[1]);
      for (int i = 0; i < 2; ++i) EXPECT_NEAR(es.eigenvalues()[i], 1.0, 0.10) << "2-D";
    } else {
      const Vec3 ev = whitened_eigenvalues(S, C);
      std::printf("[ metric ] 3-D error cov / CRB eigenvalues %.4f %.4f %.4f\n", ev[0], ev[1], ev[2]);
      for (int i = 0; i < 3; ++i) EXPECT_NEAR(ev[i], 1.0, 0.10) << "3-D";
    }
    const auto [lo, hi] = nees_interval(k, M);
    std::printf("[ metric ] %s Doppler-only MC (M=%d): NEES %.4f in [%.4f, %.4f]\n",
                planar ? "2-D" : "3-D", M, nees, lo, hi);
    EXPECT_GT(nees, lo) << (planar ? "2-D" : "3-D");
    EXPECT_LT(nees, hi) << (planar ? "2-D" : "3-D");
  }
}

// Direction noise (azimuth / elevation) matters at speed: at 10 m/s, 0.5 deg of azimuth noise
// is 0.09 m/s of Doppler residual, more than sigma_d. The covariance of DESIGN 2.1 stays
// consistent (NEES in its 95% interval); the textbook sigma_d^2 (H^T H)^-1 is optimistic.
// 100 detections keep the errors-in-variables bias (O(sigma_az^2)) below 0.1 sigma.
TEST(RadarEgo, MonteCarloPositionNoiseCovarianceIsConsistent) {
  std::mt19937_64 rng(20);
  ScanSpec spec;
  spec.n = 100;
  const auto pts = make_points(spec, rng);
  const Vec3 v(9.0, -2.0, 0.5);
  RadarNoise pos;
  pos.range = 0.1;
  pos.azimuth = 0.5 * kDeg;
  pos.elevation = 0.5 * kDeg;
  const double sd = 0.05;
  const RadarCalibration c = calib(sd, 3, pos.azimuth, pos.elevation);
  const int M = 2000;
  double nees = 0.0, nees_naive = 0.0;
  for (int m = 0; m < M; ++m) {
    const RadarScan s = make_scan(pts, v, sd, pos, rng);
    const auto r = estimate_radar_velocity(s, c, {}, static_cast<std::uint64_t>(m));
    ASSERT_TRUE(r.ok) << r.reason;
    const Vec3 e = r.v_S - v;
    nees += e.dot(r.cov.inverse() * e);
    Mat3 HtH = Mat3::Zero();
    for (const Vec3& p : s.points) HtH += p.normalized() * p.normalized().transpose();
    nees_naive += e.dot(HtH * e) / (sd * sd);
  }
  nees /= M;
  nees_naive /= M;
  const auto [lo, hi] = nees_interval(3, M);
  std::printf("[ metric ] position-noise MC (M=%d): NEES %.4f in [%.4f, %.4f], naive %.3f\n", M,
              nees, lo, hi, nees_naive);
  EXPECT_GT(nees, lo);
  EXPECT_LT(nees, hi);
  EXPECT_GT(nees_naive, 1.5 * hi) << "the Doppler-only covariance should be optimistic here";
}

namespace {

// Replaces the first `share` of the detections by outliers: 60% of them on `objects` moving
// targets (clusters of 4 m, each with its own velocity u of 3 to 12 m/s: d = h^T (u - v)), the
// rest random clutter (any Doppler in +-20 m/s).
void add_outliers(RadarScan& s, const Vec3& v, double sd, double share, int objects,
                  std::mt19937_64& rng) {
  const int n_out = static_cast<int>(std::lround(share * static_cast<double>(s.size())));
  const int n_obj = n_out * 6 / 10;
  std::uniform_real_distribution<double> u(-1.0, 1.0), ur(3.0, 12.0), uc(5.0, 80.0);
  std::normal_distribution<double> g(0.0, 1.0);
  std::vector<Vec3> vel, ctr;
  for (int o = 0; o < objects; ++o) {
    vel.push_back(Vec3(u(rng), u(rng), 0.1 * u(rng)).normalized() * ur(rng));
    const double az = 55 * kDeg * u(rng), r = uc(rng);
    ctr.emplace_back(r * std::cos(az), r * std::sin(az), 0.5 * u(rng));
  }
  for (int i = 0; i < n_out; ++i) {
    const std::size_t j = static_cast<std::size_t>(i);
    if (i < n_obj) {
      const std::size_t o = static_cast<std::size_t>(i % objects);
      s.points[j] = ctr[o] + Vec3(2 * u(rng), 2 * u(rng), 0.5 * u(rng));
      s.doppler[j] = s.points[j].normalized().dot(vel[o] - v) + sd * g(rng);
    } else {
      const double az = 60 * kDeg * u(rng), el = 15 * kDeg * u(rng), r = uc(rng);
      s.points[j] = Vec3(r * std::cos(el) * std::cos(az), r * std::cos(el) * std::sin(az),
                         r * std::sin(el));
      s.doppler[j] = 20.0 * u(rng);
    }
  }
}

}  // namespace

// 40% outliers: the error stays within 1.5x the error on the same scans without them (the
// inliers alone carry 60% of the information, so the ideal ratio is sqrt(1 / 0.6) = 1.29).
// Plain least squares on the same scans is far off.
TEST(RadarEgo, FortyPercentOutliers) {
  for (RadarLoss loss : {RadarLoss::kHuber, RadarLoss::kCauchy, RadarLoss::kNone}) {
    std::mt19937_64 rng(30);
    ScanSpec spec;
    spec.n = 300;
    const double sd = 0.1;
    const int M = 300;
    RadarEgoOptions o;
    o.loss = loss;
    double se_clean = 0, se_out = 0, se_lsq = 0;
    int misflagged = 0;
    for (int m = 0; m < M; ++m) {
      const auto pts = make_points(spec, rng);
      const Vec3 v(std::uniform_real_distribution<double>(-10, 10)(rng), 2.0, 0.3);
      const RadarScan clean = make_scan(pts, v, sd, {}, rng);
      RadarScan dirty = clean;
      add_outliers(dirty, v, sd, 0.4, 3, rng);
      const auto rc = estimate_radar_velocity(clean, calib(sd), o, static_cast<std::uint64_t>(m));
      const auto ro = estimate_radar_velocity(dirty, calib(sd), o, static_cast<std::uint64_t>(m));
      const auto rl = estimate_radar_velocity_lsq(dirty, calib(sd), o);
      ASSERT_TRUE(rc.ok && ro.ok && rl.ok) << rc.reason << ro.reason << rl.reason;
      se_clean += (rc.v_S - v).squaredNorm();
      se_out += (ro.v_S - v).squaredNorm();
      se_lsq += (rl.v_S - v).squaredNorm();
      // Clutter with |d + h^T v| beyond 5 sigma must not be used.
      for (std::size_t i = 0; i < dirty.size(); ++i) {
        const double res = dirty.doppler[i] + dirty.points[i].normalized().dot(v);
        if (std::abs(res) > 5 * sd && ro.inlier[i]) ++misflagged;
      }
    }
    const double rms_clean = std::sqrt(se_clean / M), rms_out = std::sqrt(se_out / M),
                 rms_lsq = std::sqrt(se_lsq / M);
    std::printf("[ metric ] 40%% outliers, loss %d: rms %.4f (clean %.4f, ratio %.3f), lsq %.3f\n",
                static_cast<int>(loss), rms_out, rms_clean, rms_out / rms_clean, rms_lsq);
    EXPECT_LT(rms_out, 1.5 * rms_clean) << "loss " << static_cast<int>(loss);
    EXPECT_GT(rms_lsq, 20 * rms_out);
    EXPECT_EQ(misflagged, 0);
  }
}

TEST(RadarEgo, StandingRadarIsDetectedAsZeroVelocity) {
  std::mt19937_64 rng(40);
  const auto pts = make_points({}, rng);
  const double sd = 0.1;
  RadarScan s = make_scan(pts, Vec3::Zero(), sd, {}, rng);
  add_outliers(s, Vec3::Zero(), sd, 0.3, 2, rng);
  const auto r = estimate_radar_velocity(s, calib(sd), {}, 1);
  ASSERT_TRUE(r.ok) << r.reason;
  EXPECT_TRUE(r.zero_velocity);
  EXPECT_EQ(r.v_S, Vec3::Zero());
  EXPECT_TRUE(r.cov.allFinite());
  // Slow but moving (5 sigma_d along the boresight): not zero.
  const auto r2 = estimate_radar_velocity(make_scan(pts, Vec3(0.5, 0, 0), sd, {}, rng),
                                          calib(sd), {}, 1);
  ASSERT_TRUE(r2.ok) << r2.reason;
  EXPECT_FALSE(r2.zero_velocity);
  EXPECT_NEAR(r2.v_S.x(), 0.5, 5 * std::sqrt(r2.cov(0, 0)));
  // With the test switched off the same standing scan is solved and lands near 0.
  RadarEgoOptions o;
  o.zero_velocity_test = false;
  const auto r3 = estimate_radar_velocity(s, calib(sd), o, 1);
  ASSERT_TRUE(r3.ok) << r3.reason;
  EXPECT_FALSE(r3.zero_velocity);
  EXPECT_LT(r3.v_S.norm(), 5 * std::sqrt(r3.cov.trace()));
}

TEST(RadarEgo, BadScansAreRefusedWithAReason) {
  std::mt19937_64 rng(50);
  const auto pts = make_points({}, rng);
  const RadarScan good = make_scan(pts, Vec3(5, 0, 0), 0.1, {}, rng);
  auto expect_refusal = [](const RadarEgoResult& r, const std::string& what) {
    EXPECT_FALSE(r.ok);
    EXPECT_NE(r.reason.find(what), std::string::npos) << "reason: " << r.reason;
    EXPECT_TRUE(std::isnan(r.v_S.x()));
  };
  const RadarCalibration c = calib(0.1);
  expect_refusal(estimate_radar_velocity(RadarScan{}, c, {}, 1), "empty scan");
  expect_refusal(estimate_radar_velocity_lsq(RadarScan{}, c), "empty scan");

  RadarScan s = good;
  s.points[17].y() = nan();
  expect_refusal(estimate_radar_velocity(s, c, {}, 1), "detection 17 has a non-finite");
  s = good;
  s.doppler[3] = std::numeric_limits<double>::infinity();
  expect_refusal(estimate_radar_velocity(s, c, {}, 1), "detection 3 has a non-finite");
  s = good;
  s.points[5] = Vec3::Zero();
  expect_refusal(estimate_radar_velocity(s, c, {}, 1), "detection 5 at range 0");
  s = good;
  s.doppler.pop_back();
  expect_refusal(estimate_radar_velocity(s, c, {}, 1), "Doppler values");

  // All detections along one bearing: only the velocity along it is known.
  s = good;
  for (std::size_t i = 0; i < s.size(); ++i) s.points[i] = Vec3(1, 0.2, 0.1) * (2.0 + i);
  expect_refusal(estimate_radar_velocity(s, c, {}, 1), "too few bearings");
  expect_refusal(estimate_radar_velocity_lsq(s, c), "ill-conditioned");
  // The same standing still (every d = 0): the zero-velocity test needs the geometry too.
  RadarScan still = s;
  for (double& d : still.doppler) d = 0.0;
  expect_refusal(estimate_radar_velocity(still, c, {}, 1), "too few bearings");
  // Two bearings in 3-D: rank 2.
  for (std::size_t i = 0; i < s.size(); ++i)
    s.points[i] = (i % 2 ? Vec3(1, 0.2, 0.1) : Vec3(1, -0.3, 0)) * (2.0 + i);
  expect_refusal(estimate_radar_velocity(s, c, {}, 1), "too few bearings");
  expect_refusal(estimate_radar_velocity_lsq(s, c), "ill-conditioned");

  // Too few detections, and too few agreeing ones.
  s = good;
  s.points.resize(4);
  s.doppler.resize(4);
  expect_refusal(estimate_radar_velocity(s, c, {}, 1), "agree");
  s.points.resize(2);
  s.doppler.resize(2);
  expect_refusal(estimate_radar_velocity(s, c, {}, 1), "needs at least");
  s = good;
  std::uniform_real_distribution<double> u(-30, 30);
  for (double& d : s.doppler) d = u(rng);  // pure clutter
  expect_refusal(estimate_radar_velocity(s, c, {}, 1), "agree on one velocity");

  // Calibration and options.
  RadarCalibration c0 = c;
  c0.noise.doppler = 0.0;
  expect_refusal(estimate_radar_velocity(good, c0, {}, 1), "noise.doppler must be > 0");
  c0 = c;
  c0.dims = 4;
  expect_refusal(estimate_radar_velocity(good, c0, {}, 1), "dims 4");
  RadarEgoOptions bad;
  bad.success_probability = 1.0;
  expect_refusal(estimate_radar_velocity(good, c, bad, 1), "success_probability");
}

TEST(RadarEgo, DeterministicForASeed) {
  std::mt19937_64 rng(60);
  const auto pts = make_points({}, rng);
  const Vec3 v(4, 1, 0);
  RadarScan s = make_scan(pts, v, 0.1, {}, rng);
  add_outliers(s, v, 0.1, 0.4, 3, rng);
  const auto a = estimate_radar_velocity(s, calib(0.1), {}, 123);
  const auto b = estimate_radar_velocity(s, calib(0.1), {}, 123);
  ASSERT_TRUE(a.ok && b.ok);
  EXPECT_EQ(a.v_S, b.v_S);
  EXPECT_EQ(a.cov, b.cov);
  EXPECT_EQ(a.inlier, b.inlier);
  EXPECT_EQ(a.iterations, b.iterations);
  // Another seed draws other samples but lands on the same consensus; the refits stop within
  // 1% of a standard deviation of their fixed point, so the two differ by at most 2% of one.
  const auto c = estimate_radar_velocity(s, calib(0.1), {}, 124);
  ASSERT_TRUE(c.ok);
  EXPECT_EQ(c.inlier, a.inlier);
  const Vec3 dv = c.v_S - a.v_S;
  EXPECT_LT(dv.dot(a.cov.inverse() * dv), 0.02 * 0.02);
}

TEST(RadarEgo, OptionsYamlRoundTripAndErrors) {
  RadarEgoOptions o;
  o.inlier_sigma = 2.5;
  o.loss = RadarLoss::kCauchy;
  o.max_iterations = 77;
  o.zero_velocity_test = false;
  std::ostringstream a;
  o.print(a);
  const RadarEgoOptions back = RadarEgoOptions::from_yaml(YAML::Load(a.str()));
  std::ostringstream b;
  back.print(b);
  EXPECT_EQ(a.str(), b.str());
  EXPECT_EQ(back.loss, RadarLoss::kCauchy);
  EXPECT_EQ(back.max_iterations, 77);
  // Keys absent keep their defaults.
  const auto partial = RadarEgoOptions::from_yaml(YAML::Load("min_inliers: 9"));
  EXPECT_EQ(partial.min_inliers, 9);
  EXPECT_EQ(partial.inlier_sigma, RadarEgoOptions{}.inlier_sigma);
  EXPECT_THROW(RadarEgoOptions::from_yaml(YAML::Load("inlier_sigmaa: 3")), InputError);
  EXPECT_THROW(RadarEgoOptions::from_yaml(YAML::Load("loss: l1")), InputError);
  EXPECT_THROW(RadarEgoOptions::from_yaml(YAML::Load("max_iterations: many")), InputError);
  EXPECT_THROW(RadarEgoOptions::from_yaml(YAML::Load("success_probability: 1.5")), InputError);
  EXPECT_THROW(RadarEgoOptions::from_yaml(YAML::Load("[1, 2]")), InputError);
  try {
    RadarEgoOptions::from_yaml(YAML::Load("inlier_sigmaa: 3"));
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("inlier_sigmaa"), std::string::npos);
  }
}

// A calibration that claims half the true Doppler noise: the covariance is 4x too small and
// the gate cuts true inliers (NEES above 12 for 3 dof). inflate_covariance rescales the noise
// by chi2 / dof until consistent, finds the factor 2 and brings the NEES back to ~3.
TEST(RadarEgo, InflateCovarianceRepairsAnUnderstatedNoise) {
  std::mt19937_64 rng(70);
  const auto pts = make_points({}, rng);
  const Vec3 v(6.0, 1.0, -0.3);
  RadarEgoOptions inflate;
  inflate.inflate_covariance = true;
  const int M = 1000;
  double nees_plain = 0.0, nees_inflated = 0.0, scale = 0.0;
  for (int m = 0; m < M; ++m) {
    const RadarScan s = make_scan(pts, v, 0.1, {}, rng);
    const auto a = estimate_radar_velocity(s, calib(0.05), {}, static_cast<std::uint64_t>(m));
    const auto b = estimate_radar_velocity(s, calib(0.05), inflate, static_cast<std::uint64_t>(m));
    ASSERT_TRUE(a.ok && b.ok) << a.reason << b.reason;
    nees_plain += (a.v_S - v).dot(a.cov.inverse() * (a.v_S - v));
    nees_inflated += (b.v_S - v).dot(b.cov.inverse() * (b.v_S - v));
    scale += b.noise_scale;
    EXPECT_EQ(a.noise_scale, 1.0);
  }
  scale /= M;
  nees_plain /= M;
  nees_inflated /= M;
  std::printf("[ metric ] sigma_d understated 2x: NEES %.3f, inflated %.3f (scale %.4f)\n",
              nees_plain, nees_inflated, scale);
  // The inflated NEES is chi2(3) up to the scatter of the per-scan scale (chi2 / dof over 200
  // inliers: sqrt(2 / 200) = 10% in variance, +1% to the mean NEES) and the sampling error of
  // the mean of 1000 (sqrt(6 / 1000) = 0.08): 3 +- 0.3 is about 3.5 sigma.
  EXPECT_GT(nees_plain, 12.0);
  EXPECT_NEAR(nees_inflated, 3.0, 0.3);
  // The factor itself: its per-scan error is about 5% / sqrt(1000) on the mean.
  EXPECT_NEAR(scale, 2.0, 0.02);
}

TEST(RadarEgo, SideRadarMovingAlongItsYIsNotStanding) {
  // A car's side radar: the car moves along the radar's y axis, so static points near the
  // boresight have d ~ 0, and with the ARS408's 0.25 m/s steps exactly 0. They are most of the
  // scan; the rest, spread over the field of view, show the motion. v = 0 explains the first
  // group only: the scan must be solved, not called standing.
  std::mt19937_64 rng(41);
  std::uniform_real_distribution<double> narrow(-1.5 * kDeg, 1.5 * kDeg), wide(-60 * kDeg, 60 * kDeg), ur(3, 40);
  const Vec3 v(0.0, 3.0, 0.0);
  RadarScan s;
  for (int i = 0; i < 100; ++i) {
    const double az = i < 60 ? narrow(rng) : wide(rng), r = ur(rng);
    const Vec3 p(r * std::cos(az), r * std::sin(az), 0.0);
    s.points.push_back(p);
    s.doppler.push_back(0.25 * std::round(-p.normalized().dot(v) / 0.25));
  }
  const auto r = estimate_radar_velocity(s, calib(0.1, 2), {}, 1);
  ASSERT_TRUE(r.ok) << r.reason;
  EXPECT_FALSE(r.zero_velocity);
  EXPECT_NEAR(r.v_S.y(), 3.0, 0.1);
  EXPECT_NEAR(r.v_S.x(), 0.0, 0.1);
}

// A radar that states no Doppler noise (NaN): each scan finds it from its inliers.
TEST(RadarEgo, UnknownNoiseIsFoundFromTheScan) {
  ScanSpec spec;
  spec.n = 200;
  RadarCalibration unknown = calib(nan());
  unknown.noise.range = 0.0;
  {  // exact input: exact velocity (the scale settles at its floor, start / 4)
    std::mt19937_64 rng(60);
    const auto pts = make_points(spec, rng);
    const Vec3 v(4.0, -1.0, 0.5);
    const auto r = estimate_radar_velocity(make_scan(pts, v, 0.0, {}, rng), unknown, {}, 1);
    ASSERT_TRUE(r.ok) << r.reason;
    EXPECT_LT((r.v_S - v).norm(), 1e-9);
    EXPECT_DOUBLE_EQ(r.doppler_sigma, 0.25 * RadarEgoOptions{}.doppler_sigma_start);
  }
  // Noisy input, the truth half and three times the first guess (0.1 m/s). One scan's estimate
  // of sigma from n = 200 residuals has a relative sd of 1 / sqrt(2 n) = 5%; the mean of M = 200
  // scans is good to 0.4%, so 2% bounds it (5 sigma) with room for the truncation at the gate.
  for (const double sd : {0.05, 0.3}) {
    for (const double outliers : {0.0, 0.4}) {
      std::mt19937_64 rng(61);
      const int M = 200;
      double found = 0, nees = 0, nees_known = 0;
      for (int m = 0; m < M; ++m) {
        const auto pts = make_points(spec, rng);
        const Vec3 v(std::uniform_real_distribution<double>(-10, 10)(rng), 2.0, 0.3);
        RadarScan s = make_scan(pts, v, sd, {}, rng);
        if (outliers > 0) add_outliers(s, v, sd, outliers, 3, rng);
        const auto r = estimate_radar_velocity(s, unknown, {}, static_cast<std::uint64_t>(m));
        ASSERT_TRUE(r.ok) << r.reason;
        found += r.doppler_sigma / M;
        nees += (r.v_S - v).dot(r.cov.inverse() * (r.v_S - v)) / M;
        const auto k = estimate_radar_velocity(s, calib(sd), {}, static_cast<std::uint64_t>(m));
        nees_known += (k.v_S - v).dot(k.cov.inverse() * (k.v_S - v)) / M;
      }
      std::printf("[ metric ] unknown noise, true %.2f m/s, %.0f%% outliers: found %.4f m/s, NEES %.2f (3 dof; %.2f with the noise known)\n",
                  sd, 100 * outliers, found, nees, nees_known);
      if (outliers == 0) {
        EXPECT_NEAR(found / sd, 1.0, 0.02) << "sd " << sd;
        const auto [lo, hi] = nees_interval(3, M);
        EXPECT_GT(nees, lo) << "sd " << sd;
        EXPECT_LT(nees, hi) << "sd " << sd;
      } else {
        // Movers and clutter that fall inside the gate widen the scale found (by 7-11% here),
        // and the wider gate lets a few more in: the estimate may lose a little against the
        // same estimator told the truth, not more than a quarter in NEES.
        EXPECT_GE(found / sd, 1.0) << "sd " << sd;
        EXPECT_LE(found / sd, 1.15) << "sd " << sd;
        EXPECT_LE(nees, 1.25 * nees_known) << "sd " << sd;
      }
    }
  }
  // Bad input: a negative or infinite noise is refused (NaN is the word for unknown).
  std::mt19937_64 rng(62);
  const RadarScan s = make_scan(make_points(spec, rng), Vec3(1, 0, 0), 0.1, {}, rng);
  for (const double bad : {-0.1, 0.0, std::numeric_limits<double>::infinity()}) {
    const auto r = estimate_radar_velocity(s, calib(bad), {}, 1);
    EXPECT_FALSE(r.ok);
    EXPECT_NE(r.reason.find("or NaN (unknown"), std::string::npos) << r.reason;
  }
}
