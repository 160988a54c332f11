// The residual model, inlier counts, gates and weighted fits of a radar scan (radar_scan.h),
// and the per-detection noise of twist/est/radar_ego.h.
#include "radar_scan.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <sstream>
#include <utility>

#include "twist/error.h"

namespace twist::est {
namespace detail {
namespace {

// The residual r_i = d_i + h_i^T v (zero for a static point without noise) and its variance
// s_i^2 at hypothesis v, read straight from the columns (the hot loops inline this).
template <typename T>
struct Residual {
  const T *__restrict hx, *__restrict hy, *__restrict hz, *__restrict d, *__restrict ax,
      *__restrict ay, *__restrict ex, *__restrict ey, *__restrict ez;
  T vx, vy, vz, sd2;
  Residual(const T* base, std::ptrdiff_t n, const Vec3& v, double sd2_)
      : hx(base + kHx * n), hy(base + kHy * n), hz(base + kHz * n), d(base + kD * n),
        ax(base + kAx * n), ay(base + kAy * n), ex(base + kEx * n), ey(base + kEy * n),
        ez(base + kEz * n), vx(static_cast<T>(v.x())), vy(static_cast<T>(v.y())),
        vz(static_cast<T>(v.z())), sd2(static_cast<T>(sd2_)) {}
  T r(std::ptrdiff_t i) const { return d[i] + hx[i] * vx + hy[i] * vy + hz[i] * vz; }
  T s2(std::ptrdiff_t i) const {
    const T a = ax[i] * vx + ay[i] * vy;
    const T b = ex[i] * vx + ey[i] * vy + ez[i] * vz;
    return sd2 + a * a + b * b;
  }
  // 1 for an inlier (r^2 <= k^2 s^2), else 0, as T so that GCC vectorises the loops (a sum of
  // 0 / 1 is exact in any order; separate lane accumulators below let the compiler reorder it
  // without -ffast-math).
  T inlier(std::ptrdiff_t i, T k2) const {
    const T ri = r(i);
    return ri * ri <= k2 * s2(i) ? T(1) : T(0);
  }
};

Residual<float> fast_residual(const Prepared& P, const Vec3& v) {
  return {P.fbuf.data(), P.n, v, P.sd2};
}
Residual<double> exact_residual(const Prepared& P, const Vec3& v) {
  return {P.buf.data(), P.n, v, P.sd2};
}

constexpr int kLanes = 8;
constexpr std::ptrdiff_t kBlock = 64;

}  // namespace

// Inliers of hypothesis v. Counted in blocks; once the count cannot reach `bound` any more the
// hypothesis is abandoned and a number below `bound` is returned (exact bail-out: a hypothesis
// that could tie or beat the bound is always counted in full).
int count_inliers(const Prepared& P, const Vec3& v, double k2, int bound) {
  const auto R = fast_residual(P, v);
  const float fk2 = static_cast<float>(k2);
  const std::ptrdiff_t n = P.n;
  std::ptrdiff_t total = 0;
  for (std::ptrdiff_t start = 0; start < n; start += kBlock) {
    const std::ptrdiff_t end = std::min(n, start + kBlock);
    float acc[kLanes] = {};  // at most kBlock per lane: exact in float
    std::ptrdiff_t i = start;
    for (; i + kLanes <= end; i += kLanes)
      for (int j = 0; j < kLanes; ++j) acc[j] += R.inlier(i + j, fk2);
    for (; i < end; ++i) acc[0] += R.inlier(i, fk2);
    for (int j = 0; j < kLanes; ++j) total += static_cast<std::ptrdiff_t>(acc[j]);
    if (total + (n - end) < bound) break;
  }
  return static_cast<int>(total);
}

// kMask = 1 where r_i^2 <= k^2 s_i^2 at v; returns how many entries changed.
int gate(Prepared& P, const Vec3& v, double k2) {
  const auto R = fast_residual(P, v);
  const float fk2 = static_cast<float>(k2);
  double* fresh = P.col(kW).data();
  const std::ptrdiff_t n = P.n;
  // Through a block on the stack: stores that cannot alias the columns let GCC vectorise.
  float tmp[kBlock];
  for (std::ptrdiff_t start = 0; start < n; start += kBlock) {
    const std::ptrdiff_t len = std::min(kBlock, n - start);
    for (std::ptrdiff_t j = 0; j < len; ++j) tmp[j] = R.inlier(start + j, fk2);
    std::copy(tmp, tmp + len, fresh + start);
  }
  const Prepared& C = P;
  const int changed = static_cast<int>((C.col(kW) - C.col(kMask)).abs().sum());
  P.col(kMask) = C.col(kW);
  return changed;
}

// MSAC cost sum_i min(r_i^2 / s_i^2, k^2): breaks ties between hypotheses of equal count.
double msac_cost(const Prepared& P, const Vec3& v, double k2) {
  const auto R = exact_residual(P, v);
  double cost = 0.0;
  for (std::ptrdiff_t i = 0; i < P.n; ++i) {
    const double r = R.r(i);
    cost += std::min(r * r / R.s2(i), k2);
  }
  return cost;
}

namespace {

// Condition number of the observable block of a symmetric information matrix.
double condition(const Mat3& A, bool planar) {
  double lo, hi;
  if (planar) {
    const double t = 0.5 * (A(0, 0) + A(1, 1));
    const double q = std::hypot(0.5 * (A(0, 0) - A(1, 1)), A(0, 1));
    lo = t - q;
    hi = t + q;
  } else {
    Eigen::SelfAdjointEigenSolver<Mat3> es;
    es.computeDirect(A, Eigen::EigenvaluesOnly);
    lo = es.eigenvalues()(0);
    hi = es.eigenvalues()(2);
  }
  if (!(hi > 0.0) || !(lo > 0.0)) return kInf;
  return hi / lo;
}

// Inverse of the observable block; the unobservable z row / column of a 2-D fit stays zero.
Mat3 inverse_block(const Mat3& A, bool planar) {
  Mat3 out = Mat3::Zero();
  if (planar)
    out.topLeftCorner<2, 2>() = A.topLeftCorner<2, 2>().inverse();
  else
    out = A.inverse();
  return out;
}

struct Sums {
  Mat3 A = Mat3::Zero();  // sum q h h^T,   q = w / s^2
  Mat3 B = Mat3::Zero();  // sum w q h h^T
  Vec3 b = Vec3::Zero();  // -sum q d h
  double chi2 = 0.0;      // sum mask (r / s)^2
};

Mat3 sym3(const double* t) {
  Mat3 A;
  A << t[0], t[1], t[2], t[1], t[3], t[4], t[2], t[4], t[5];
  return A;
}

// The normal equations at v. Robust weights w(u) from u^2 = (r / s)^2 times the mask (IRLS:
// minimising sum rho(u) is a sequence of weighted least-squares problems with
// w = rho'(u) / u), q = w / s^2, then A = sum q h h^T and b = -sum q d h as G^T q; when
// `final`, also B = sum w q h h^T and chi2. Eigen expressions: vectorised passes.
Sums accumulate(Prepared& P, const Vec3& v, RadarLoss loss, double c, bool final) {
  const Prepared& C = P;
  const double vx = v.x(), vy = v.y(), vz = v.z();
  P.col(kInv) = (P.sd2 + (C.col(kAx) * vx + C.col(kAy) * vy).square() +
                 (C.col(kEx) * vx + C.col(kEy) * vy + C.col(kEz) * vz).square())
                    .inverse();
  const auto u2 =
      (C.col(kD) + C.col(kHx) * vx + C.col(kHy) * vy + C.col(kHz) * vz).square() * C.col(kInv);
  // q = w / s^2 in one pass (w itself only for the final pass).
  switch (loss) {
    case RadarLoss::kHuber:  // w = min(1, c / |u|); u = 0 gives min(1, inf) = 1
      P.col(kQ) = C.col(kMask) * (c / u2.sqrt()).min(1.0) * C.col(kInv);
      break;
    case RadarLoss::kCauchy:  // w = 1 / (1 + u^2 / c^2)
      P.col(kQ) = C.col(kMask) / (1.0 + u2 / (c * c)) * C.col(kInv);
      break;
    case RadarLoss::kNone:
      P.col(kQ) = C.col(kMask) * C.col(kInv);
      break;
  }
  Eigen::Matrix<double, kG, 1> t = C.G().transpose() * C.col(kQ).matrix();
  Sums S;
  S.A = sym3(t.data());
  S.b << -t[6], -t[7], -t[8];
  if (final) {
    P.col(kQ) = C.col(kQ).square() / C.col(kInv);  // w q = q^2 s^2
    t = C.G().transpose() * C.col(kQ).matrix();
    S.B = sym3(t.data());
    S.chi2 = (C.col(kMask) * u2).sum();
  }
  return S;
}


}  // namespace

// Weighted least squares on the masked detections (column kMask), iterated because s_i (and
// the robust weight) depend on v:
//   v = argmin sum_i w_i (d_i + h_i^T v)^2 / s_i^2  =>  (sum q_i h_i h_i^T) v = -sum q_i h_i d_i,
// q_i = w_i / s_i^2. Stops when a step moves v by less than 1% of its standard deviation
// (step^T A step < 1e-4: the error left is 1e-4 of the variance). Returns false (cond = inf)
// when the normal matrix is ill-conditioned.
bool iterate_fit(Prepared& P, Vec3& v, RadarLoss loss, double c, int iterations, double max_cond,
                 double& cond, bool& converged) {
  converged = false;
  for (int it = 0; it < std::max(1, iterations) && !converged; ++it) {
    const Sums S = accumulate(P, v, loss, c, false);
    cond = condition(S.A, P.planar);
    if (!(cond <= max_cond)) return false;
    const Vec3 v_new = inverse_block(S.A, P.planar) * S.b;
    const Vec3 step = v_new - v;
    v = v_new;
    converged = step.dot(S.A * step) < 1e-4;
  }
  return true;
}

// Information, covariance and chi2 at the final v.
bool final_fit(Prepared& P, const Vec3& v, RadarLoss loss, double c, double max_cond, Fit& fit) {
  const Sums S = accumulate(P, v, loss, c, true);
  fit.cond = condition(S.A, P.planar);
  if (!(fit.cond <= max_cond)) return false;
  const Mat3 Ainv = inverse_block(S.A, P.planar);
  fit.v = v;
  fit.info = S.A;
  fit.cov = loss == RadarLoss::kNone ? Ainv : Mat3(Ainv * S.B * Ainv);
  fit.chi2 = S.chi2;
  return true;
}

// Chi-square quantile for 2 or 3 degrees of freedom, by bisection on the closed-form CDF.
double chi2_quantile(int dof, double p) {
  auto cdf = [dof](double x) {
    if (dof == 2) return 1.0 - std::exp(-0.5 * x);
    return std::erf(std::sqrt(0.5 * x)) -
           std::sqrt(2.0 * x / 3.14159265358979323846) * std::exp(-0.5 * x);
  };
  double lo = 0.0, hi = 200.0;
  for (int i = 0; i < 100; ++i) {
    const double mid = 0.5 * (lo + hi);
    (cdf(mid) < p ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

int fit_dof(const Prepared& P, const Fit&) {
  return static_cast<int>(P.col(kMask).sum()) - P.m;
}

RadarEgoResult refuse(std::string reason, int iterations) {
  RadarEgoResult r;
  r.ok = false;
  r.reason = std::move(reason);
  r.iterations = iterations;
  return r;
}

void finish(const Prepared& P, const Fit& fit, const RadarEgoOptions& opt, RadarEgoResult& res) {
  const auto mask = P.col(kMask);
  res.ok = true;
  res.v_S = fit.v;
  res.cov = fit.cov;
  res.condition = fit.cond;
  res.chi2 = fit.chi2;
  res.num_inliers = static_cast<int>(mask.sum());
  res.inlier.resize(static_cast<std::size_t>(P.n));
  for (int i = 0; i < P.n; ++i) res.inlier[static_cast<std::size_t>(i)] = mask[i] > 0.5 ? 1 : 0;
  res.vz_observable = !P.planar;
  res.doppler_sigma = std::sqrt(P.sd2);
  // sqrt(chi2 / dof): the RMS of the normalised inlier residuals. Not a median: the ARS408
  // quantises its velocities, so that at low speed most residuals of a scan can be exactly 0
  // and a median scale (and the gate that follows it) collapses to 0. The refit's gate at
  // 4 s_i truncates a Gaussian's variance by 0.1%, negligible here.
  const int dof = fit_dof(P, fit);
  res.residual_scale = dof > 0 ? std::sqrt(fit.chi2 / dof) : nan();
  if (P.planar) {
    res.v_S.z() = nan();
    res.cov.row(2).setConstant(nan());
    res.cov.col(2).setConstant(nan());
  }
}

std::string count_refusal(int inliers, int n, const RadarEgoOptions& opt) {
  if (inliers >= opt.min_inliers && inliers >= opt.min_inlier_fraction * n) return {};
  std::ostringstream os;
  os << "only " << inliers << " of " << n << " detections agree on one velocity (need "
     << opt.min_inliers << " and a share of " << opt.min_inlier_fraction << ")";
  return os.str();
}

std::string cond_refusal(double cond, const RadarEgoOptions& opt) {
  std::ostringstream os;
  os << "ill-conditioned geometry: condition number " << cond << " of the inliers' information "
     << "matrix exceeds " << opt.max_condition << " (detections along too few bearings)";
  return os.str();
}

std::string prepare(const RadarScan& scan, const RadarCalibration& radar,
                    const RadarEgoOptions& opt, Prepared& P) {
  if (std::string bad = opt.validate(); !bad.empty()) return "invalid options: " + bad;
  if (radar.dims != 2 && radar.dims != 3)
    return "radar '" + radar.name + "' has dims " + std::to_string(radar.dims) + " (2 or 3)";
  const RadarNoise& nz = radar.noise;
  if (!(std::isnan(nz.doppler) || (std::isfinite(nz.doppler) && nz.doppler > 0.0)))
    return "radar '" + radar.name + "' noise.doppler must be > 0 (the inlier gate and the "
           "covariance are in units of it) or NaN (unknown: estimated), got " + std::to_string(nz.doppler);
  if (!(std::isfinite(nz.azimuth) && nz.azimuth >= 0.0 && std::isfinite(nz.elevation) &&
        nz.elevation >= 0.0 && std::isfinite(nz.range) && nz.range >= 0.0))
    return "radar '" + radar.name + "' noise.range / azimuth / elevation must be finite and >= 0";
  const std::size_t n = scan.points.size();
  if (n == 0) return "empty scan";
  if (scan.doppler.size() != n)
    return "scan has " + std::to_string(n) + " points but " + std::to_string(scan.doppler.size()) +
           " Doppler values";
  if (n > static_cast<std::size_t>(std::numeric_limits<int>::max() / 16))
    return "scan has too many detections (" + std::to_string(n) + ")";

  bool flat = true;
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3& p = scan.points[i];
    if (!p.allFinite() || !std::isfinite(scan.doppler[i]))
      return "detection " + std::to_string(i) + " has a non-finite position or Doppler";
    if (p.z() != 0.0) flat = false;
  }
  P.planar = radar.dims == 2 || (opt.planar_when_flat && flat);
  P.m = P.planar ? 2 : 3;
  P.n = static_cast<int>(n);
  // Unknown noise (NaN) starts from the options' guess; estimate_radar_velocity then finds it.
  const double sd = std::isnan(nz.doppler) ? opt.doppler_sigma_start : nz.doppler;
  P.sd2 = sd * sd;
  P.buf.resize(static_cast<Eigen::Index>(kCols) * P.n);
  auto hx = P.col(kHx), hy = P.col(kHy), hz = P.col(kHz), dd = P.col(kD), ax = P.col(kAx),
       ay = P.col(kAy), ex = P.col(kEx), ey = P.col(kEy), ez = P.col(kEz);
  // A 2-D radar's hypotheses have vz = 0, so e_el^T v = 0 and its elevation noise drops out.
  const double saz = nz.azimuth, sel = P.planar ? 0.0 : nz.elevation;
  // Gather x, y, z (a 2-D radar measures no elevation: its points are taken in the x-y plane)
  // into workspace columns, then everything else as vectorised column expressions.
  auto x = P.col(kInv), y = P.col(kW), z = P.col(kQ), rxy = P.col(kMask), ir = P.col(kGxx);
  for (int i = 0; i < P.n; ++i) {
    const Vec3& p = scan.points[static_cast<std::size_t>(i)];
    x[i] = p.x();
    y[i] = p.y();
    z[i] = P.planar ? 0.0 : p.z();
    dd[i] = scan.doppler[static_cast<std::size_t>(i)];
  }
  rxy = (x.square() + y.square()).sqrt();
  ir = (rxy.square() + z.square()).sqrt();  // r, for now
  if (Eigen::Index bad; !(ir.minCoeff(&bad) >= opt.min_range))
    return "detection " + std::to_string(bad) + " at range " + std::to_string(ir[bad]) +
           " m (below min_range " + std::to_string(opt.min_range) + " m): no direction";
  ir = ir.inverse();
  hx = x * ir;
  hy = y * ir;
  hz = z * ir;
  ez = rxy * ir;  // cos(el) for now; sin(el) = hz
  // (cos az, sin az) = (x, y) / rxy; a point straight above has cos(el) = 0, so its e_az
  // does not matter.
  rxy = rxy.max(std::numeric_limits<double>::min()).inverse();
  ax = -y * rxy * ez * saz;
  ay = x * rxy * ez * saz;
  ex = -hz * x * rxy * sel;
  ey = -hz * y * rxy * sel;
  ez *= sel;
  P.col(kMask).setZero();
  P.col(kGxx) = hx * hx;
  P.col(kGxy) = hx * hy;
  P.col(kGxz) = hx * hz;
  P.col(kGyy) = hy * hy;
  P.col(kGyz) = hy * hz;
  P.col(kGzz) = hz * hz;
  P.col(kGdx) = dd * hx;
  P.col(kGdy) = dd * hy;
  P.col(kGdz) = dd * hz;
  P.make_float();
  if (P.n < P.m)
    return std::to_string(P.n) + " detections, a " + std::to_string(P.planar ? 2 : 3) +
           "-D fit needs at least " + std::to_string(std::max(P.m, opt.min_inliers));
  return {};
}

}  // namespace detail

double radar_residual_sigma(const Vec3& p, const Vec3& v, const RadarNoise& noise) {
  const Mat3 Sp = radar_point_covariance(p, noise);
  const double r = p.norm();
  const Vec3 h = p / r;
  const Mat3 J = (Mat3::Identity() - h * h.transpose()) / r;
  return std::sqrt(noise.doppler * noise.doppler + v.dot(J * Sp * J.transpose() * v));
}

Mat3 radar_point_covariance(const Vec3& p, const RadarNoise& noise) {
  // p = r (cos el cos az, cos el sin az, sin el)
  const double r = p.norm();
  const double az = std::atan2(p.y(), p.x());
  const double el = std::asin(p.z() / r);
  const double ca = std::cos(az), sa = std::sin(az), ce = std::cos(el), se = std::sin(el);
  Mat3 G;
  G.col(0) << ce * ca, ce * sa, se;
  G.col(1) << -r * ce * sa, r * ce * ca, 0.0;
  G.col(2) << -r * se * ca, -r * se * sa, r * ce;
  const Vec3 var(noise.range * noise.range, noise.azimuth * noise.azimuth,
                 noise.elevation * noise.elevation);
  return G * var.asDiagonal() * G.transpose();
}

}  // namespace twist::est
