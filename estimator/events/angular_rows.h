// The linear problem both angular routes reduce to, and its robust solver (private to the
// event front-end). Row i of patch k:
//   r_i = b_i^T w + rho_k a_i - y_i,   var_i = d_i^T S_i d_i + c_i,  d_i = Bm_i w + rho_k Av_i,
// where (general route) d_i is the motion field and S_i = cov_g, or (epipolar route) a = 0,
// Bm = 0 and c_i the row's fixed variance. var0_i: the variance before any estimate.
// The solver (angular_irls.cpp): an LMedS start, IRLS, an inlier refit and the covariance, as
// twist/est/angular_velocity.h derives.
#pragma once

#include <limits>
#include <string>
#include <vector>

#include "twist/est/angular_velocity.h"

namespace twist::est::detail {

using Loss = AngularSolveOptions::Loss;
using M23 = Eigen::Matrix<double, 2, 3>;

// Variances below this are treated as this (an exact input with cov_g = 0 gets equal weights).
constexpr double kVarFloor = 1e-30;

// Dense patch indices 0..K-1, rows ordered by patch.
struct PatchGroups {
  std::vector<int> order;   // row indices sorted by patch
  std::vector<int> start;   // K + 1 offsets into order
};

struct Rows {
  std::vector<Vec3> b;
  std::vector<double> a, y, q, c, var0;
  std::vector<M23> Bm;
  std::vector<Vec2> Av;
  std::vector<Mat2> S;
  std::vector<Vec2> x;  // image position (for the spatial blocks of the jackknife)
  PatchGroups groups;
  double prior_h = 0;  // 1 / sigma_rho^2 of the inverse-depth prior N(0, sigma_rho^2) (0: none)
  double prior_m = 0;  // its mean
  // n rows of zeros with y = q = 1; each form then writes the entries it uses.
  void reset(std::size_t n) {
    b.assign(n, Vec3::Zero());
    a.assign(n, 0.0);
    y.assign(n, 1.0);
    q.assign(n, 1.0);
    c.assign(n, 0.0);
    var0.assign(n, 0.0);
    Bm.assign(n, M23::Zero());
    Av.assign(n, Vec2::Zero());
    S.assign(n, Mat2::Zero());
    x.assign(n, Vec2::Zero());
  }
  std::size_t size() const { return b.size(); }
  int patches() const { return static_cast<int>(groups.start.size()) - 1; }
};

// A refusal saying why.
AngularSolveResult refuse(std::string why);

// The robust solve of R: LMedS start (with w_prev as one more candidate, alone when it scores
// within ransac_skip_ratio of prev_score), IRLS, inlier refit, sigma0 and the covariance (with
// the jackknife's design effect when asked).
AngularSolveResult irls(const Rows& R, const AngularSolveOptions& o, const Vec3* w_prev,
                        double prev_score = std::numeric_limits<double>::quiet_NaN());

}  // namespace twist::est::detail
