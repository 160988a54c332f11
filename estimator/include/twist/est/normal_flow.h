// Normal flow from a local plane fit on the SAE (DESIGN 2.2).
//
// Around an event at pixel (x_e, y_e), time t_e, the fresh same-polarity SAE stamps of the
// (2r+1)^2 neighbourhood give points (dx, dy, tau = t - t_e). Fit tau = a dx + b dy + c:
//   g = (a, b) (s/px), normal flow = g / |g|^2 (px/s), direction g / |g|, speed 1 / |g|.
// Stale or outlying neighbours (an older edge, a pixel that fired again, noise) are removed
// robustly: "trim" refits after dropping the worst point while it exceeds the threshold;
// "ransac" first picks, among the planes through the event and two neighbours (all of them
// for 3x3, max_hypotheses for 5x5), the one of least MSAC cost sum min(r^2, thr^2) with a
// threshold set by their median slope, then refits on its inliers and trims. Threshold: |residual| > threshold_ns + threshold_px |g| (a time, or
// a distance along the flow). Noise: sigma^2 = (SSR + nu0 sigma0^2) / (n - 3 + nu0) pools
// the fit's residuals with a prior (sigma0, nu0), so that a fit with 2 degrees of freedom
// does not claim an accidental near-zero variance; cov(a, b, c) = sigma^2 (X^T X)^-1, plus
// (relative_sigma |g|)^2 I for what a plane cannot model (curved or crossing edges).
#pragma once

#include <iosfwd>
#include <optional>
#include <string>

#include "twist/camera.h"
#include "twist/est/sae.h"
#include "twist/types.h"
#include "twist/io/options_fwd.h"


namespace twist::est {

struct PlaneFitOptions {
  enum class Method { kTrim, kRansac };
  int radius = 1;                    // neighbourhood half-size: 1 -> 3x3, 2 -> 5x5
  Method method = Method::kRansac;   // "trim" or "ransac"
  int min_support = 0;               // inliers needed, the event included; 0: 6 (3x3) or 10 (5x5)
  TimeNs threshold_ns = 200'000;     // residual threshold, time part
  double threshold_px = 0.5;         // residual threshold, distance part (px along the flow)
  int max_hypotheses = 64;           // ransac: planes tried (all of them for 3x3), <= 276
  double min_speed_px_s = 2.0;       // slower fits are refused (stale surfaces)
  double max_speed_px_s = 2e4;       // faster fits are refused (flat: flicker, bursts)
  TimeNs prior_sigma_ns = 100'000;   // prior timestamp noise sigma0
  double prior_dof = 2.0;            // its weight nu0 in degrees of freedom
  double relative_sigma = 0.0;       // model error of g as a fraction of |g| (non-planar surfaces)

  int support_needed() const { return min_support > 0 ? min_support : (radius == 1 ? 6 : 10); }

  static const io::Fields<PlaneFitOptions>& fields();  // YAML keys, units, comments, checks
  // Reads the keys present over the defaults; InputError "file:line: events.plane.key: problem".
  static PlaneFitOptions from_yaml(const YAML::Node& node, const std::string& file = "options",
                          const std::string& path = "events.plane");
  void print(std::ostream& os, int indent = 0) const;  // YAML with comments, read back the same
  void validate() const;
};

// Why a fit gave nothing (for statistics; kOk when it succeeded).
enum class FitStatus { kOk, kOutside, kTooFewPoints, kDegenerate, kTooFewInliers, kTooFast, kTooSlow };
const char* to_string(FitStatus s);

struct NormalFlow {
  Vec2 g = Vec2::Zero();        // time-surface gradient dt/du (s/px)
  Mat2 cov_g = Mat2::Zero();    // its covariance (s^2/px^2)
  double residual_rms = 0.0;    // RMS residual of the inliers (s)
  double sigma = 0.0;           // pooled timestamp noise used for cov_g (s)
  int support = 0;              // inliers, the event included
  int candidates = 0;           // fresh neighbours offered to the fit, the event included

  Vec2 direction() const { return g.normalized(); }
  double speed() const { return 1.0 / g.norm(); }          // px/s
  Vec2 flow() const { return g / g.squaredNorm(); }        // px/s
};

// The robust plane fit around `e`, which must already be in `sae`.
std::optional<NormalFlow> fit_normal_flow(const Sae& sae, const Event& e,
                                          const PlaneFitOptions& options,
                                          FitStatus* status = nullptr);

// The same fit on explicit points (dx, dy, tau), e.g. for tests; n <= 25.
std::optional<NormalFlow> fit_plane_points(const double* dx, const double* dy, const double* tau,
                                           int n, const PlaneFitOptions& options,
                                           FitStatus* status = nullptr);

}  // namespace twist::est
