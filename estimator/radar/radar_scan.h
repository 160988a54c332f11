// A radar scan laid out for fast hypothesis scoring and weighted fits: the private layer under
// estimate_radar_velocity (radar_ego.cpp). radar_scan.cpp holds the residual model, the inlier
// counts and gates, the iterated weighted least squares and the scan's preparation.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <string>

#include "twist/est/radar_ego.h"
#include "twist/random.h"

namespace twist::est::detail {

using Eigen::ArrayXd;
constexpr double kInf = std::numeric_limits<double>::infinity();

// SplitMix64 samples (twist/random.h), with an unbiased bounded draw.
class Rng {
 public:
  explicit Rng(std::uint64_t seed) : s_(seed) {}
  std::uint64_t next() {
    const std::uint64_t z = splitmix64(s_);
    s_ += kSplitMix64Gamma;
    return z;
  }
  // Uniform in [0, n): Lemire's multiply-shift on 32 bits with rejection, unbiased.
  int below(int n) {
    const std::uint64_t un = static_cast<std::uint64_t>(n);
    const std::uint64_t thresh = (0x100000000ull - un) % un;
    for (;;) {
      const std::uint64_t m = (next() >> 32) * un;
      if ((m & 0xFFFFFFFFull) >= thresh) return static_cast<int>(m >> 32);
    }
  }

 private:
  std::uint64_t s_;
};

// A scan laid out column-wise (structure of arrays) so that scoring a hypothesis or building
// the normal equations is one vectorisable pass. Per detection: direction h, Doppler d and the
// azimuth / elevation unit vectors scaled by their direction noise, a = cos(el) s_az e_az and
// e = s_el e_el. With J Sigma_p J^T = cos^2(el) s_az^2 e_az e_az^T + s_el^2 e_el e_el^T (range
// noise moves p along h and J annihilates h), the residual variance is
//   s^2 = s_d^2 + (a^T v)^2 + (e^T v)^2,
// so the point-noise term of every detection is two dot products, never a 3x3 matrix.
enum Col { kHx, kHy, kHz, kD, kAx, kAy, kEx, kEy, kEz, kMask, kCols };
constexpr int kScanCols = kEz + 1;  // also kept in float for the inlier tests
// Columns are padded to a multiple of this with h = d = a = e = 0 and mask 0: such a row adds
// exactly 0 to every sum of a fit, so the fits' packet loops need no scalar tail.
constexpr int kPad = 8;

struct Prepared {
  int n = 0;
  int stride = 0;     // column length: n rounded up to kPad
  bool planar = false;
  int m = 3;          // minimal sample size
  double sd2 = 0.0;   // Doppler variance
  // Every column in one buffer, the float copies in another; sized on the first scan and only
  // grown after (uninitialised: prepare writes every entry), so that one Prepared reused for
  // several solves allocates once.
  ArrayXd buf;
  // The scan columns in float: the inlier tests of RANSAC and the gates run on 4 lanes
  // instead of 2 (a residual of 10 m/s in float is good to 1e-6 m/s, far below any gate).
  Eigen::ArrayXf fbuf;

  using MapA = Eigen::Map<ArrayXd>;
  using CMapA = Eigen::Map<const ArrayXd>;
  MapA col(Col c) { return MapA(buf.data() + static_cast<std::ptrdiff_t>(c) * stride, n); }
  CMapA col(Col c) const { return CMapA(ptr(c), n); }
  double* ptr(Col c) { return buf.data() + static_cast<std::ptrdiff_t>(c) * stride; }
  const double* ptr(Col c) const { return buf.data() + static_cast<std::ptrdiff_t>(c) * stride; }
  double at(Col c, int i) const { return ptr(c)[i]; }
  float* fptr(Col c) { return fbuf.data() + static_cast<std::ptrdiff_t>(c) * stride; }
  const float* fptr(Col c) const { return fbuf.data() + static_cast<std::ptrdiff_t>(c) * stride; }
  // Every s_i^2 times f: the Doppler variance and the direction-noise columns.
  void scale_noise(double f) {
    sd2 *= f;
    const double g = std::sqrt(f);
    for (Col c : {kAx, kAy, kEx, kEy, kEz}) {
      col(c) *= g;
      Eigen::Map<Eigen::ArrayXf>(fptr(c), n) = col(c).cast<float>();
    }
  }
};

struct Fit {
  Vec3 v = Vec3::Zero();
  Mat3 info = Mat3::Zero();  // A = sum w h h^T / s^2
  Mat3 cov = Mat3::Zero();   // A^-1 (sum w^2 h h^T / s^2) A^-1: the sandwich of fixed weights
  double cond = kInf;
  double chi2 = 0.0;         // sum over the mask of (r / s)^2 at v
};

// Inliers of hypothesis v. Counted in blocks; once the count cannot reach `bound` any more the
// hypothesis is abandoned and a number below `bound` is returned (exact bail-out: a hypothesis
// that could tie or beat the bound is always counted in full).
int count_inliers(const Prepared& P, const Vec3& v, double k2, int bound);
// Sets kMask to the inliers of v (r^2 <= k2 s^2) and returns their count.
int gate(Prepared& P, const Vec3& v, double k2);
// MSAC cost of v: sum of min(r^2 / s^2, k2), the tie-break between equal counts.
double msac_cost(const Prepared& P, const Vec3& v, double k2);
// Weighted least squares on the masked detections, iterated because s_i (and the robust
// weight) depend on v; false (cond = inf) when the normal matrix is ill-conditioned.
bool iterate_fit(Prepared& P, Vec3& v, RadarLoss loss, double c, int iterations, double max_cond,
                 double& cond, bool& converged);
// Information, covariance and chi2 at the final v.
bool final_fit(Prepared& P, const Vec3& v, RadarLoss loss, double c, double max_cond, Fit& fit);
// The p-quantile of the chi-square distribution with dof degrees of freedom.
double chi2_quantile(int dof, double p);
// Degrees of freedom of a fit: inliers minus the unknowns.
int fit_dof(const Prepared& P, const Fit&);
RadarEgoResult refuse(std::string reason, int iterations = 0);
// res from the fit: velocity, covariance, inliers, chi2 (ok = true).
void finish(const Prepared& P, const Fit& fit, const RadarEgoOptions& opt, RadarEgoResult& res);
// Why too few inliers refuse the scan (empty when enough).
std::string count_refusal(int inliers, int n, const RadarEgoOptions& opt);
std::string cond_refusal(double cond, const RadarEgoOptions& opt);
// Checks the scan and fills P; the refusal (empty when usable). Without noise_columns only h,
// d are laid out (the a / e columns and the float copies are left unset): enough for plain_fit.
std::string prepare(const RadarScan& scan, const RadarCalibration& radar,
                    const RadarEgoOptions& opt, Prepared& P, bool noise_columns = true);
// Unweighted least squares on every detection (v = -(H^T H)^-1 H^T d, cov = (H^T H)^-1,
// chi2 = |H v + d|^2); false (fit.cond) when H^T H is ill-conditioned.
bool plain_fit(const Prepared& P, double max_cond, Fit& fit);

}  // namespace twist::est::detail
