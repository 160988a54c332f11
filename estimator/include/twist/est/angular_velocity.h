// Angular velocity of the camera from normal flows (DESIGN 2.2), two routes. Everything is in
// undistorted normalised coordinates x = (x, y) of the camera frame C and seconds.
//
// Motion field of a static point of inverse depth rho for the camera twist (v, w):
//   x_dot = rho A(x) v + B(x) w,  A = [[-1, 0, x], [0, -1, y]],
//                                 B = [[x y, -(1 + x^2), y], [1 + y^2, -x y, -x]].
// A normal flow is the time-surface gradient g (s per normalised unit): the surface advances
// along the flow, so g^T x_dot = 1. That is the DESIGN's n^T x_dot = s multiplied by |g|
// (n = g / |g|, s = 1 / |g|); we keep the gradient form because its error is linear in the
// plane fit's coefficients (cov_g), so the residual variance is x_dot^T cov_g x_dot.
//
// (b) General route (default), one inverse depth rho_k per patch k:
//   r_i = b_i^T w + rho_k a_i - 1,  b_i = B(x_i)^T g_i,  a_i = g_i^T A(x_i) v.
//   Minimising sum W_i r_i^2 over rho_k in closed form (Schur complement per patch):
//   H = sum W b b^T - sum_k u_k u_k^T / h_k,  y = sum W b - sum_k u_k q_k / h_k,
//   h_k = sum_k W a^2 (+ 1 / sigma_rho^2), u_k = sum_k W a b, q_k = sum_k W a;  w = H^-1 y.
//   With v = 0 every a_i = 0 and it is b_i^T w = 1: exact in pure rotation. With v != 0 (and
//   no prior) a patch of one flow fits any w through its rho and is left out.
//   An optional prior rho_k ~ N(0, sigma_rho^2) adds 1 / sigma_rho^2 to h_k (a far scene is
//   the default belief); it keeps the elimination continuous as v -> 0.
// (a) The paper's route: the flows of a patch give its full flow u_k (g_i^T u_k = 1, >= 2
//   non-parallel normals), then the continuous epipolar constraint with X = (x, y, 1):
//   (X x v)^T (u_k + w x X) = 0  <=>  (X x (X x v))^T w = -(X x v)^T u_k.
//   Every row scales with |v|: it refuses when |v| < min_speed.
// Both: a robust start, then iteratively reweighted least squares.
//   Start: LMedS over random minimal sets (3 flows, or 3 patches of 2 flows when rho must be
//   eliminated; 3 patches for the epipolar route): the hypothesis of least median |e| (with
//   the previous estimate as one more candidate). Outliers in g are leverage points (g is the
//   regressor), so a convex loss alone would not save a least-squares start.
//   IRLS: W_i = quality_i * psi(e_i) / e_i / sigma_i^2 on e_i = r_i / (s sigma_i),
//   sigma_i^2 = x_dot^T cov_g x_dot from the current motion field, s the spread of the rows
//   within c MADs (corrected for the cut: the MAD alone grows with the outlier fraction).
//   Refit: least squares on the rows with |e| <= c s (weights quality / sigma^2), repeated
//   until that set settles: a soft loss still lends gross outliers weight.
//   Covariance: sigma0^2 H^-1 / kappa(c) over the inliers, sigma0^2 = mean t^2 / kappa(c) of
//   the studentised inlier residuals t, kappa(c) = E[e^2 | |e| <= c] for Gaussian e (the
//   second 1 / kappa is the skipped mean's variance, rejection at c included), times the
//   design effect of a spatial block jackknife when the flows' errors correlate within blocks.
#pragma once

#include <cstdint>
#include <iosfwd>
#include <limits>
#include <string>
#include <vector>

#include "twist/camera.h"
#include "twist/est/normal_flow.h"
#include "twist/est/loss.h"
#include "twist/types.h"
#include "twist/io/options_fwd.h"


namespace twist::est {

// One normal flow in undistorted normalised coordinates.
struct FlowMeasurement {
  TimeNs t = 0;
  Vec2 x = Vec2::Zero();      // undistorted normalised position
  Vec2 g = Vec2::Zero();      // time-surface gradient g_n = J^T g_px (s per normalised unit)
  Mat2 cov_g = Mat2::Zero();  // its covariance
  double weight = 1.0;        // quality weight multiplying the inverse variance (1: none)
  int patch = 0;              // flows of one patch share one inverse depth (or full flow)
};

// Carries a pixel-space fit at event e into normalised coordinates (g_n = J^T g,
// cov_n = J^T cov J). The pixel must be valid in the table.
FlowMeasurement to_measurement(const NormalFlow& f, const Event& e, const UndistortionTable& table,
                               int patch);

struct AngularSolveOptions {
  using Loss = RobustLoss;
  Loss loss = Loss::kCauchy;         // robust loss: "none", "huber" or "cauchy"
  double loss_scale = 2.5;           // loss width in units of the (robustly scaled) sigma
  bool robust_scale = true;          // divide residuals by a MAD estimate of their spread
  int huber_iterations = 3;          // convex warm-up iterations (only without a robust start)
  int ransac_hypotheses = 40;        // minimal-set hypotheses of the LMedS start; 0: none
  int ransac_score_flows = 400;      // flows (or patches) scoring each hypothesis, at most
  double ransac_skip_ratio = 1.25;   // no hypotheses when the warm start scores within this
                                     // ratio of the previous solve's score; 0: always drawn.
                                     // The median of ~400 |e| has a relative error of about 6%,
                                     // so at 1.0 noise alone sent half the solves to the search;
                                     // 1.25 is ~4 of those errors, and a failed warm start scores
                                     // several times worse. 10 s twins (twist-bench accuracy),
                                     // TE back rad/s, 1.25 against 1.0: -1.7% (road1) to +1.5%
                                     // (road2); searches 52% -> 12% of the solves. (1.5 once
                                     // lost hand2 2 s: 0.073 -> 0.13.)
  int ransac_search_every = 10;      // the front-end asks for the hypotheses at least every N solves
  std::uint32_t seed = 1;            // of the hypothesis sampling (deterministic)
  int max_iterations = 20;           // IRLS iterations in all
  double tolerance = 1e-7;           // stop when |dw| < tolerance (rad/s)
  double relative_tolerance = 0.05;  // or when |dw| < this many standard deviations of w
  int min_flows = 30;                // fewer flows (or patches, epipolar route): refuse
  double max_condition = 1e8;        // refuse an ill-conditioned normal matrix
  double min_speed = 1e-3;           // epipolar route: refuse when |v| is below (m/s)
  int min_patch_flows = 2;           // epipolar route: flows needed for a patch's full flow
  double max_patch_condition = 1e3;  // epipolar route: refuse near-parallel normals in a patch
  double inverse_depth_prior_sigma = 1.0;  // general route: prior N(0, sigma^2) on each rho (1/m); 0: none.
                                           // Without it, a flow along the lever arm's velocity
                                           // (w x t_BC) is explained by a patch 1-3 cm away as
                                           // well as by w: a 10 rad/s spin read as 3-8 rad/s
  bool scale_covariance = true;      // scale the covariance by sigma0^2; false: trust cov_g
  int jackknife_blocks = 4;          // B: inflate it by a B x B spatial block jackknife; <= 1: off

  static const io::Fields<AngularSolveOptions>& fields();  // YAML keys, units, comments, checks
  // Reads the keys present over the defaults; InputError "file:line: events.solver.key: problem".
  static AngularSolveOptions from_yaml(const YAML::Node& node, const std::string& file = "options",
                          const std::string& path = "events.solver");
  void print(std::ostream& os, int indent = 0) const;  // YAML with comments, read back the same
  void validate() const;
};

struct AngularSolveResult {
  bool ok = false;
  std::string reason;            // why it refused (empty when ok)
  Vec3 w = Vec3::Zero();         // w_C (rad/s)
  Mat3 cov = Mat3::Zero();       // its covariance
  int used = 0;                  // flows (general) or patches (epipolar) in the solve
  int inliers = 0;               // of them, those inside the loss scale at the end
  int iterations = 0;
  double sigma0 = 1.0;           // a-posteriori standard deviation of unit weight (inliers)
  double design_effect = 1.0;    // the jackknife's inflation of the covariance (>= 1)
  std::vector<std::uint8_t> inlier;  // per flow (general) or per flow of a used patch (epipolar)
  double score = std::numeric_limits<double>::quiet_NaN();  // LMedS score of w on its rows (the
                                                            // next solve's prev score); NaN: off
  bool searched = false;         // the LMedS hypotheses were drawn (the warm start did not fit)
};

// (b) The general route: normal flows with one inverse depth per patch, eliminated. v_C is the
// camera's linear velocity (zero when unknown: rotation only). w_init (optional) seeds the
// noise model of the first iteration; with w_init_score (the previous solve's score) it alone
// starts the IRLS while it scores within ransac_skip_ratio of it (NaN: always draw hypotheses).
AngularSolveResult solve_rotation_normal_flow(const FlowMeasurement* flows, std::size_t n,
                                              const Vec3& v_C, const AngularSolveOptions& options,
                                              const Vec3* w_init = nullptr,
                                              double w_init_score = std::numeric_limits<double>::quiet_NaN());
// (a) The paper's route: full flow per patch and the continuous epipolar constraint.
AngularSolveResult solve_rotation_epipolar(const FlowMeasurement* flows, std::size_t n,
                                           const Vec3& v_C, const AngularSolveOptions& options);

inline AngularSolveResult solve_rotation_normal_flow(const std::vector<FlowMeasurement>& f,
                                                     const Vec3& v_C,
                                                     const AngularSolveOptions& options) {
  return solve_rotation_normal_flow(f.data(), f.size(), v_C, options);
}
inline AngularSolveResult solve_rotation_epipolar(const std::vector<FlowMeasurement>& f,
                                                  const Vec3& v_C,
                                                  const AngularSolveOptions& options) {
  return solve_rotation_epipolar(f.data(), f.size(), v_C, options);
}

}  // namespace twist::est
