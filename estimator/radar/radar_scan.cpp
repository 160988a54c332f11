// The residual model, inlier counts, gates and weighted fits of a radar scan (radar_scan.h),
// and the per-detection noise of twist/est/radar_ego.h.
#include "radar_scan.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <sstream>
#include <utility>

#include "twist/error.h"

namespace twist::est {
namespace detail {
namespace {

// The residual r_i = d_i + h_i^T v (zero for a static point without noise) and its variance
// s_i^2 at hypothesis v, read straight from the columns (the hot loops inline this). A 2-D
// scan (kPlanar) has h_z = 0 and e = 0 and its hypotheses v_z = 0: those terms are exact zeros
// and are skipped.
template <typename T, bool kPlanar>
struct Residual {
  const T *__restrict hx, *__restrict hy, *__restrict hz, *__restrict d, *__restrict ax,
      *__restrict ay, *__restrict ex, *__restrict ey, *__restrict ez;
  T vx, vy, vz, sd2;
  Residual(const T* base, std::ptrdiff_t stride, const Vec3& v, double sd2_)
      : hx(base + kHx * stride), hy(base + kHy * stride), hz(base + kHz * stride),
        d(base + kD * stride), ax(base + kAx * stride), ay(base + kAy * stride),
        ex(base + kEx * stride), ey(base + kEy * stride), ez(base + kEz * stride),
        vx(static_cast<T>(v.x())), vy(static_cast<T>(v.y())), vz(static_cast<T>(v.z())),
        sd2(static_cast<T>(sd2_)) {}
  T r(std::ptrdiff_t i) const {
    const T rxy = d[i] + hx[i] * vx + hy[i] * vy;
    if constexpr (kPlanar) return rxy;
    else return rxy + hz[i] * vz;
  }
  T s2(std::ptrdiff_t i) const {
    const T a = ax[i] * vx + ay[i] * vy;
    if constexpr (kPlanar) return sd2 + a * a;
    else {
      const T b = ex[i] * vx + ey[i] * vy + ez[i] * vz;
      return sd2 + a * a + b * b;
    }
  }
  // 1 for an inlier (r^2 <= k^2 s^2), else 0, as T so that GCC vectorises the loops (a sum of
  // 0 / 1 is exact in any order; separate lane accumulators below let the compiler reorder it
  // without -ffast-math).
  T inlier(std::ptrdiff_t i, T k2) const {
    const T ri = r(i);
    return ri * ri <= k2 * s2(i) ? T(1) : T(0);
  }
};

template <bool kPlanar>
Residual<float, kPlanar> fast_residual(const Prepared& P, const Vec3& v) {
  return {P.fbuf.data(), P.stride, v, P.sd2};
}

constexpr int kLanes = 8;
constexpr std::ptrdiff_t kBlock = 64;

// The hot loops (inlier counts, gates, the fits' sums) also built for AVX2, picked at load time
// on CPUs that have it: twice the lanes a register. AVX2 alone, not FMA: the same operations in
// the same lanes, so the same roundings and inlier sets as the default clone. A build without
// clones sums in 2 lanes instead of 4: equal up to the order of the additions.
// GCC only (Clang does not clone templates), and not under AddressSanitizer (its runtime is not
// up yet when the loader resolves the clones); -DTWIST_NO_WIDE_CLONES builds the baseline alone.
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && defined(__ELF__) && \
    !defined(__SANITIZE_ADDRESS__) && !defined(TWIST_NO_WIDE_CLONES)
#define TWIST_WIDE_CLONES __attribute__((target_clones("avx2", "default")))
constexpr int kW = 4;  // doubles a vector: one AVX register (two SSE2 ones in the default clone)
#else
#define TWIST_WIDE_CLONES
constexpr int kW = 2;  // doubles a vector: one SSE2 / NEON register
#endif

template <bool kPlanar>
TWIST_WIDE_CLONES int count_inliers_impl(const Prepared& P, const Vec3& v, double k2, int bound) {
  const auto R = fast_residual<kPlanar>(P, v);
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

template <bool kPlanar>
TWIST_WIDE_CLONES int gate_impl(Prepared& P, const Vec3& v, double k2) {
  const auto R = fast_residual<kPlanar>(P, v);
  const float fk2 = static_cast<float>(k2);
  double* mask = P.ptr(kMask);  // doubles: cannot alias the float columns
  const std::ptrdiff_t n = P.n;
  std::ptrdiff_t changed = 0;
  for (std::ptrdiff_t start = 0; start < n; start += kBlock) {
    const std::ptrdiff_t end = std::min(n, start + kBlock);
    float acc[kLanes] = {};  // |fresh - old| is 0 or 1: exact in float, as in count_inliers
    std::ptrdiff_t i = start;
    for (; i + kLanes <= end; i += kLanes)
      for (int j = 0; j < kLanes; ++j) {
        const float fresh = R.inlier(i + j, fk2);
        acc[j] += std::abs(fresh - static_cast<float>(mask[i + j]));
        mask[i + j] = fresh;
      }
    for (; i < end; ++i) {
      const float fresh = R.inlier(i, fk2);
      acc[0] += std::abs(fresh - static_cast<float>(mask[i]));
      mask[i] = fresh;
    }
    for (int j = 0; j < kLanes; ++j) changed += static_cast<std::ptrdiff_t>(acc[j]);
  }
  return static_cast<int>(changed);
}

}  // namespace

// Inliers of hypothesis v. Counted in blocks; once the count cannot reach `bound` any more the
// hypothesis is abandoned and a number below `bound` is returned (exact bail-out: a hypothesis
// that could tie or beat the bound is always counted in full).
int count_inliers(const Prepared& P, const Vec3& v, double k2, int bound) {
  return P.planar ? count_inliers_impl<true>(P, v, k2, bound)
                  : count_inliers_impl<false>(P, v, k2, bound);
}

// kMask = 1 where r_i^2 <= k^2 s_i^2 at v; returns how many entries changed.
int gate(Prepared& P, const Vec3& v, double k2) {
  return P.planar ? gate_impl<true>(P, v, k2) : gate_impl<false>(P, v, k2);
}

// MSAC cost sum_i min(r_i^2 / s_i^2, k^2): breaks ties between hypotheses of equal count.
double msac_cost(const Prepared& P, const Vec3& v, double k2) {
  const Residual<double, false> R(P.buf.data(), P.stride, v, P.sd2);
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

// kW rows at a time as a GCC / Clang vector (the width of the target, above). The helpers are
// inlined, so the vector ABI that GCC warns about (-Wpsabi) never crosses a call.
#if defined(__GNUC__)  // Clang too
#pragma GCC diagnostic ignored "-Wpsabi"
#endif
typedef double Dv __attribute__((vector_size(kW * sizeof(double))));
inline Dv loadv(const double* p) {
  Dv v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
inline void storev(double* p, const Dv& v) { std::memcpy(p, &v, sizeof v); }
// Pairwise: (v0 + v1) + (v2 + v3) + ...
inline double sumv(const Dv& v) {
  double s = v[0] + v[1];
  for (int j = 2; j < kW; j += 2) s += v[j] + v[j + 1];
  return s;
}
// Lane by lane; vectorised as one instruction (radar_scan.cpp is built without errno from sqrt).
inline Dv sqrtv(const Dv& x) {
  Dv r;
  for (int j = 0; j < kW; ++j) r[j] = std::sqrt(x[j]);
  return r;
}

// The normal equations at v in one pass over the rows, with the point noise of each row folded
// in as it goes (nothing per row is stored):
//   s^2 = s_d^2 + (a^T v)^2 + (e^T v)^2,  r = d + h^T v,  u^2 = r^2 / s^2,
//   w = mask * rho'(u) / u  (IRLS: minimising sum rho(u) is a sequence of weighted least-squares
//   problems),  q = w / s^2,
//   A = sum q h h^T,  b = -sum q d h;  when kFinal also B = sum w q h h^T and chi2 = sum mask u^2.
// Each sum is kept per lane and added at the end (exact up to the order of the additions).
template <bool kPlanar, RadarLoss kLoss, bool kFinal>
TWIST_WIDE_CLONES Sums accumulate_rows(const Prepared& P, const Vec3& v, double c) {
  const double *hx = P.ptr(kHx), *hy = P.ptr(kHy), *hz = P.ptr(kHz), *dd = P.ptr(kD),
               *ax = P.ptr(kAx), *ay = P.ptr(kAy), *ex = P.ptr(kEx), *ey = P.ptr(kEy),
               *ez = P.ptr(kEz), *mk = P.ptr(kMask);
  const double vx = v.x(), vy = v.y(), vz = v.z(), sd2 = P.sd2, c2 = c * c;
  const double c2_knee = c2 * (1.0 - 1e-12);
  // A: xx xy xz yy yz zz, then b: x y z; B: xx xy xz yy yz zz.
  Dv a_xx{}, a_xy{}, a_xz{}, a_yy{}, a_yz{}, a_zz{}, b_x{}, b_y{}, b_z{};
  Dv B_xx{}, B_xy{}, B_xz{}, B_yy{}, B_yz{}, B_zz{}, chi2{};
  for (std::ptrdiff_t i = 0; i < P.stride; i += kW) {
    const Dv x = loadv(hx + i), y = loadv(hy + i), d = loadv(dd + i);
    const Dv an = loadv(ax + i) * vx + loadv(ay + i) * vy;
    Dv s2 = sd2 + an * an;
    Dv r = d + x * vx + y * vy;
    Dv z{};
    if constexpr (!kPlanar) {
      z = loadv(hz + i);
      const Dv en = loadv(ex + i) * vx + loadv(ey + i) * vy + loadv(ez + i) * vz;
      s2 += en * en;
      r += z * vz;
    }
    const Dv inv = 1.0 / s2;
    const Dv u2 = r * r * inv;
    Dv w = loadv(mk + i);
    // Huber: w = min(1, c / |u|) (u = 0: min(inf, 1)), which is exactly 1 wherever u^2 is below
    // c^2 (1 - 1e-12); most rows are, and skip the square root and the division.
    if constexpr (kLoss == RadarLoss::kHuber) {
      const Dv t = w * u2;
      bool past = false;
      for (int j = 0; j < kW; ++j) past = past || t[j] >= c2_knee;
      if (past)
        for (int j = 0; j < kW; ++j) w[j] *= std::min(c / std::sqrt(u2[j]), 1.0);
    }
    if constexpr (kLoss == RadarLoss::kCauchy) w /= 1.0 + u2 / c2;
    const Dv q = w * inv;
    const Dv qx = q * x, qy = q * y;
    a_xx += qx * x;
    a_xy += qx * y;
    a_yy += qy * y;
    b_x += qx * d;
    b_y += qy * d;
    if constexpr (!kPlanar) {
      const Dv qz = q * z;
      a_xz += qx * z;
      a_yz += qy * z;
      a_zz += qz * z;
      b_z += qz * d;
    }
    if constexpr (kFinal) {
      const Dv wq = w * q, wqx = wq * x, wqy = wq * y;
      B_xx += wqx * x;
      B_xy += wqx * y;
      B_yy += wqy * y;
      if constexpr (!kPlanar) {
        B_xz += wqx * z;
        B_yz += wqy * z;
        B_zz += wq * z * z;
      }
      chi2 += loadv(mk + i) * u2;
    }
  }
  Sums S;
  S.A << sumv(a_xx), sumv(a_xy), sumv(a_xz), sumv(a_xy), sumv(a_yy), sumv(a_yz), sumv(a_xz),
      sumv(a_yz), sumv(a_zz);
  S.b << -sumv(b_x), -sumv(b_y), -sumv(b_z);
  if constexpr (kFinal) {
    S.B << sumv(B_xx), sumv(B_xy), sumv(B_xz), sumv(B_xy), sumv(B_yy), sumv(B_yz), sumv(B_xz),
        sumv(B_yz), sumv(B_zz);
    S.chi2 = sumv(chi2);
  }
  return S;
}

template <bool kPlanar, bool kFinal>
Sums accumulate_loss(const Prepared& P, const Vec3& v, RadarLoss loss, double c) {
  switch (loss) {
    case RadarLoss::kHuber: return accumulate_rows<kPlanar, RadarLoss::kHuber, kFinal>(P, v, c);
    case RadarLoss::kCauchy: return accumulate_rows<kPlanar, RadarLoss::kCauchy, kFinal>(P, v, c);
    case RadarLoss::kNone: break;
  }
  return accumulate_rows<kPlanar, RadarLoss::kNone, kFinal>(P, v, c);
}

Sums accumulate(const Prepared& P, const Vec3& v, RadarLoss loss, double c, bool final) {
  if (P.planar)
    return final ? accumulate_loss<true, true>(P, v, loss, c) : accumulate_loss<true, false>(P, v, loss, c);
  return final ? accumulate_loss<false, true>(P, v, loss, c) : accumulate_loss<false, false>(P, v, loss, c);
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

// Unweighted least squares on every row: A = sum h h^T, b = -sum d h, v = A^-1 b, cov = A^-1,
// chi2 = sum (d + h^T v)^2.
namespace {

struct PlainSums {
  Mat3 A;
  Vec3 b;
};

TWIST_WIDE_CLONES PlainSums plain_sums(const Prepared& P) {
  const double *hx = P.ptr(kHx), *hy = P.ptr(kHy), *hz = P.ptr(kHz), *dd = P.ptr(kD);
  Dv a_xx{}, a_xy{}, a_xz{}, a_yy{}, a_yz{}, a_zz{}, b_x{}, b_y{}, b_z{};
  for (std::ptrdiff_t i = 0; i < P.stride; i += kW) {
    const Dv x = loadv(hx + i), y = loadv(hy + i), z = loadv(hz + i), d = loadv(dd + i);
    a_xx += x * x;
    a_xy += x * y;
    a_xz += x * z;
    a_yy += y * y;
    a_yz += y * z;
    a_zz += z * z;
    b_x += x * d;
    b_y += y * d;
    b_z += z * d;
  }
  PlainSums S;
  S.A << sumv(a_xx), sumv(a_xy), sumv(a_xz), sumv(a_xy), sumv(a_yy), sumv(a_yz), sumv(a_xz),
      sumv(a_yz), sumv(a_zz);
  S.b << -sumv(b_x), -sumv(b_y), -sumv(b_z);
  return S;
}

TWIST_WIDE_CLONES double plain_chi2(const Prepared& P, const Vec3& v) {
  const double *hx = P.ptr(kHx), *hy = P.ptr(kHy), *hz = P.ptr(kHz), *dd = P.ptr(kD);
  const double vx = v.x(), vy = v.y(), vz = v.z();
  Dv chi2{};
  for (std::ptrdiff_t i = 0; i < P.stride; i += kW) {
    const Dv r = loadv(dd + i) + loadv(hx + i) * vx + loadv(hy + i) * vy + loadv(hz + i) * vz;
    chi2 += r * r;
  }
  return sumv(chi2);
}

}  // namespace

bool plain_fit(const Prepared& P, double max_cond, Fit& fit) {
  const PlainSums S = plain_sums(P);
  fit.cond = condition(S.A, P.planar);
  if (!(fit.cond <= max_cond)) return false;
  fit.info = S.A;
  fit.cov = inverse_block(S.A, P.planar);
  fit.v = fit.cov * S.b;
  fit.chi2 = plain_chi2(P, fit.v);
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

namespace {
TWIST_WIDE_CLONES void mask_bytes(const double* mask, int n, std::uint8_t* out) {
  for (int i = 0; i < n; ++i) out[i] = static_cast<std::uint8_t>(mask[i]);  // 0 or 1
}
}  // namespace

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
  mask_bytes(P.ptr(kMask), P.n, res.inlier.data());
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

namespace {

// The refusals of a scan that do not depend on its detections, in the order they are reported.
std::string header_refusal(const RadarScan& scan, const RadarCalibration& radar,
                           const RadarEgoOptions& opt) {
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
  return {};
}

bool solved_planar(const RadarCalibration& radar, const RadarEgoOptions& opt, bool flat) {
  return radar.dims == 2 || (opt.planar_when_flat && flat);
}

// The refusal for the detections themselves (a non-finite value, a point too close, too few
// points), found again one detection at a time: the fast passes only flag that one exists.
std::string detection_refusal(const RadarScan& scan, const RadarCalibration& radar,
                              const RadarEgoOptions& opt) {
  const std::size_t n = scan.points.size();
  bool flat = true;
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3& p = scan.points[i];
    if (!p.allFinite() || !std::isfinite(scan.doppler[i]))
      return "detection " + std::to_string(i) + " has a non-finite position or Doppler";
    if (p.z() != 0.0) flat = false;
  }
  const bool planar = solved_planar(radar, opt, flat);
  std::size_t nearest = 0;
  double r_min = kInf;
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3& p = scan.points[i];
    const double z = planar ? 0.0 : p.z();
    const double rxy = std::sqrt(p.x() * p.x() + p.y() * p.y());
    const double r = std::sqrt(rxy * rxy + z * z);
    if (r < r_min) {
      r_min = r;
      nearest = i;
    }
  }
  if (!(r_min >= opt.min_range))
    return "detection " + std::to_string(nearest) + " at range " + std::to_string(r_min) +
           " m (below min_range " + std::to_string(opt.min_range) + " m): no direction";
  const int m = planar ? 2 : 3;
  if (static_cast<int>(n) < m)
    return std::to_string(n) + " detections, a " + std::to_string(m) + "-D fit needs at least " +
           std::to_string(std::max(m, opt.min_inliers));
  return {};
}

struct RowFlags {
  bool finite;   // every coordinate and Doppler finite
  bool flat;     // every z == 0
  double r_min;  // the smallest range
};

// The columns of every row (n rounded up to kPad), kW rows at a time:
//   r_xy = |p_xy|, r = |p|, h = p / r, (cos el, sin el) = (r_xy, z) / r, (cos az, sin az) =
//   (x, y) / r_xy,  a = s_az cos(el) (-sin az, cos az, 0),
//   e = s_el (-sin el cos az, -sin el sin az, cos el).
// A point straight above has cos(el) = 0, so its e_az does not matter (r_xy floored). Bad
// input is only flagged here (x - x is 0 exactly when x is finite, NaN otherwise);
// detection_refusal finds which detection it is.
// kNoise: also a, e and the mask (cleared).
template <bool kNoise>
TWIST_WIDE_CLONES RowFlags lay_out_rows(Prepared& P, bool dims2, double saz, double sel) {
  double *hx = P.ptr(kHx), *hy = P.ptr(kHy), *hz = P.ptr(kHz), *dd = P.ptr(kD), *ax = P.ptr(kAx),
         *ay = P.ptr(kAy), *ex = P.ptr(kEx), *ey = P.ptr(kEy), *ez = P.ptr(kEz),
         *mk = P.ptr(kMask);
  const double tiny = std::numeric_limits<double>::min();
  Dv nonfinite{}, z_max{}, r_min = Dv{} + kInf;
  for (std::ptrdiff_t i = 0; i < P.stride; i += kW) {
    const Dv x = loadv(hx + i), y = loadv(hy + i), z_measured = loadv(ez + i), d = loadv(dd + i);
    const Dv z = dims2 ? Dv{} : z_measured;
    nonfinite += (x - x) + (y - y) + (z_measured - z_measured) + (d - d);
    const Dv rxy = sqrtv(x * x + y * y);
    const Dv r = sqrtv(rxy * rxy + z * z);
    for (int j = 0; j < kW; ++j) {
      z_max[j] = std::max(z_max[j], std::abs(z_measured[j]));
      r_min[j] = std::min(r_min[j], r[j]);
    }
    const Dv ir = 1.0 / r;
    const Dv sin_el = z * ir, cos_el = rxy * ir;
    storev(hx + i, x * ir);
    storev(hy + i, y * ir);
    storev(hz + i, sin_el);
    if constexpr (!kNoise) continue;
    Dv rxy_floored;
    for (int j = 0; j < kW; ++j) rxy_floored[j] = std::max(rxy[j], tiny);
    const Dv irxy = 1.0 / rxy_floored;
    storev(mk + i, Dv{});
    storev(ax + i, -y * irxy * cos_el * saz);
    storev(ay + i, x * irxy * cos_el * saz);
    storev(ex + i, -sin_el * x * irxy * sel);
    storev(ey + i, -sin_el * y * irxy * sel);
    storev(ez + i, cos_el * sel);
  }
  RowFlags flags{true, true, kInf};
  for (int j = 0; j < kW; ++j) {
    flags.finite = flags.finite && nonfinite[j] == 0.0;
    flags.flat = flags.flat && z_max[j] == 0.0;
    flags.r_min = std::min(flags.r_min, r_min[j]);
  }
  return flags;
}

TWIST_WIDE_CLONES void copy_to_float(Prepared& P) {
  const double* from = P.ptr(kHx);
  float* to = P.fptr(kHx);
  for (std::ptrdiff_t i = 0; i < kScanCols * static_cast<std::ptrdiff_t>(P.stride); ++i)
    to[i] = static_cast<float>(from[i]);
}

}  // namespace

std::string prepare(const RadarScan& scan, const RadarCalibration& radar,
                    const RadarEgoOptions& opt, Prepared& P, bool noise_columns) {
  if (std::string bad = header_refusal(scan, radar, opt); !bad.empty()) return bad;
  const RadarNoise& nz = radar.noise;
  const int n = static_cast<int>(scan.points.size());
  P.n = n;
  P.stride = (n + kPad - 1) / kPad * kPad;
  const Eigen::Index stride = P.stride;
  if (P.buf.size() < kCols * stride) P.buf.resize(kCols * stride);
  if (noise_columns && P.fbuf.size() < kScanCols * stride) P.fbuf.resize(kScanCols * stride);
  // Unknown noise (NaN) starts from the options' guess; estimate_radar_velocity then finds it.
  const double sd = std::isnan(nz.doppler) ? opt.doppler_sigma_start : nz.doppler;
  P.sd2 = sd * sd;
  // Gather x, y, z and d into the columns h and d (z, as measured, into e_z for now). The rows
  // past n repeat detection 0, which flags nothing new, so that the pass below runs on whole
  // packets; they are zeroed after it.
  double *hx = P.ptr(kHx), *hy = P.ptr(kHy), *dd = P.ptr(kD), *ez = P.ptr(kEz);
  const Vec3* points = scan.points.data();
  const double* doppler = scan.doppler.data();
  for (int i = 0; i < n; ++i) {
    hx[i] = points[i].x();
    hy[i] = points[i].y();
    ez[i] = points[i].z();
    dd[i] = doppler[i];
  }
  for (int i = n; i < P.stride; ++i) {
    hx[i] = hx[0];
    hy[i] = hy[0];
    ez[i] = ez[0];
    dd[i] = dd[0];
  }
  // A 2-D radar measures no elevation: its points are taken in the x-y plane. A 3-D radar is
  // laid out as 3-D; should all its z be 0 and planar_when_flat, the elevation terms are zeroed
  // after (its h_z already is).
  const bool dims2 = radar.dims == 2;
  const double saz = nz.azimuth, sel = dims2 ? 0.0 : nz.elevation;
  const RowFlags flags = noise_columns ? lay_out_rows<true>(P, dims2, saz, sel)
                                       : lay_out_rows<false>(P, dims2, saz, sel);
  const bool finite = flags.finite, flat = flags.flat, near = !(flags.r_min >= opt.min_range);
  if (!finite || near) return detection_refusal(scan, radar, opt);
  P.planar = solved_planar(radar, opt, flat);
  P.m = P.planar ? 2 : 3;
  if (n < P.m) return detection_refusal(scan, radar, opt);
  if (P.planar && !dims2)  // hypotheses have v_z = 0: the elevation noise drops out
    for (Col c : {kHz, kEx, kEy, kEz}) std::fill(P.ptr(c), P.ptr(c) + n, 0.0);
  if (!noise_columns) {
    for (Col c : {kHx, kHy, kHz, kD}) std::fill(P.ptr(c) + n, P.ptr(c) + P.stride, 0.0);
    return {};
  }
  for (Col c : {kHx, kHy, kHz, kD, kAx, kAy, kEx, kEy, kEz})
    std::fill(P.ptr(c) + n, P.ptr(c) + P.stride, 0.0);
  copy_to_float(P);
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
