// The event front-end's options: YAML loading, printing and validation, all in one place.
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <iomanip>
#include <ostream>
#include <set>
#include <sstream>

#include "twist/error.h"
#include "twist/est/angular_velocity.h"
#include "twist/est/event_frontend.h"
#include "twist/est/normal_flow.h"
#include "twist/est/sae.h"

namespace twist::est {

namespace {

[[noreturn]] void bad(const std::string& where, const std::string& problem) {
  throw InputError("options", where, problem);
}

std::string at(const std::string& path, const YAML::Node& n) {
  const YAML::Mark m = n.Mark();
  if (m.line >= 0) return path + " (line " + std::to_string(m.line + 1) + ")";
  return path;
}

// Refuses keys nobody reads: a typo must not silently keep a default.
void check_keys(const YAML::Node& node, const std::string& path, std::set<std::string> known) {
  if (!node) return;
  if (!node.IsMap()) bad(at(path.empty() ? "<root>" : path, node), "expected a map of options");
  for (const auto& kv : node) {
    const std::string key = kv.first.as<std::string>();
    if (!known.count(key)) {
      std::string list;
      for (const auto& k : known) list += (list.empty() ? "" : ", ") + k;
      bad(at(path.empty() ? key : path + "." + key, kv.first), "unknown key (known: " + list + ")");
    }
  }
}

template <class T>
void get(const YAML::Node& node, const std::string& path, const char* key, T& out) {
  if (!node || !node[key]) return;
  const YAML::Node v = node[key];
  try {
    out = v.as<T>();
  } catch (const YAML::Exception&) {
    bad(at(path.empty() ? key : path + "." + key, v), "cannot read the value \"" +
                                                          (v.IsScalar() ? v.Scalar() : "?") + "\"");
  }
}

void positive(double v, const std::string& name) {
  if (!(v > 0) || !std::isfinite(v)) bad(name, "must be a positive number (got " + std::to_string(v) + ")");
}
void non_negative(double v, const std::string& name) {
  if (!(v >= 0) || !std::isfinite(v)) bad(name, "must be >= 0 (got " + std::to_string(v) + ")");
}
void at_least(long v, long lo, const std::string& name) {
  if (v < lo) bad(name, "must be >= " + std::to_string(lo) + " (got " + std::to_string(v) + ")");
}

std::string pad(int indent) { return std::string(static_cast<std::size_t>(indent), ' '); }

}  // namespace

// ---------------------------------------------------------------------------------- SAE
SaeOptions SaeOptions::from_yaml(const YAML::Node& n) {
  SaeOptions o;
  const std::string p = "sae";
  check_keys(n, p, {"window_s", "adaptive", "events_per_pixel", "min_window_s", "max_window_s",
                    "rate_time_constant_s", "refractory_s"});
  get(n, p, "window_s", o.window_s);
  get(n, p, "adaptive", o.adaptive);
  get(n, p, "events_per_pixel", o.events_per_pixel);
  get(n, p, "min_window_s", o.min_window_s);
  get(n, p, "max_window_s", o.max_window_s);
  get(n, p, "rate_time_constant_s", o.rate_time_constant_s);
  get(n, p, "refractory_s", o.refractory_s);
  o.validate();
  return o;
}

void SaeOptions::validate() const {
  positive(window_s, "sae.window_s");
  positive(events_per_pixel, "sae.events_per_pixel");
  positive(min_window_s, "sae.min_window_s");
  positive(max_window_s, "sae.max_window_s");
  positive(rate_time_constant_s, "sae.rate_time_constant_s");
  non_negative(refractory_s, "sae.refractory_s");
  if (min_window_s > max_window_s) bad("sae.min_window_s", "must not exceed sae.max_window_s");
}

void SaeOptions::print(std::ostream& os, int indent) const {
  const std::string s = pad(indent);
  os << std::setprecision(12);
  os << s << "window_s: " << window_s << "  # fixed window (s): older entries are stale\n"
     << s << "adaptive: " << (adaptive ? "true" : "false") << "  # adapt the window to the event rate\n"
     << s << "events_per_pixel: " << events_per_pixel << "  # adaptive: events per pixel the window holds\n"
     << s << "min_window_s: " << min_window_s << "  # adaptive: lower clamp (s)\n"
     << s << "max_window_s: " << max_window_s << "  # adaptive: upper clamp (s)\n"
     << s << "rate_time_constant_s: " << rate_time_constant_s << "  # adaptive: rate smoothing (s)\n"
     << s << "refractory_s: " << refractory_s << "  # drop a pixel's events this soon after its last (s)\n";
}

// ---------------------------------------------------------------------------- plane fit
PlaneFitOptions PlaneFitOptions::from_yaml(const YAML::Node& n) {
  PlaneFitOptions o;
  const std::string p = "plane";
  check_keys(n, p, {"radius", "method", "min_support", "threshold_s", "threshold_px",
                    "max_hypotheses", "min_speed_px_s", "max_speed_px_s", "prior_sigma_s",
                    "prior_dof", "relative_sigma"});
  get(n, p, "radius", o.radius);
  if (n && n["method"]) {
    std::string m;
    get(n, p, "method", m);
    if (m == "trim") o.method = Method::kTrim;
    else if (m == "ransac") o.method = Method::kRansac;
    else bad(at("plane.method", n["method"]), "unknown method \"" + m + "\" (expected trim or ransac)");
  }
  get(n, p, "min_support", o.min_support);
  get(n, p, "threshold_s", o.threshold_s);
  get(n, p, "threshold_px", o.threshold_px);
  get(n, p, "max_hypotheses", o.max_hypotheses);
  get(n, p, "min_speed_px_s", o.min_speed_px_s);
  get(n, p, "max_speed_px_s", o.max_speed_px_s);
  get(n, p, "prior_sigma_s", o.prior_sigma_s);
  get(n, p, "prior_dof", o.prior_dof);
  get(n, p, "relative_sigma", o.relative_sigma);
  o.validate();
  return o;
}

void PlaneFitOptions::validate() const {
  if (radius != 1 && radius != 2) bad("plane.radius", "must be 1 (3x3) or 2 (5x5), got " + std::to_string(radius));
  if (min_support != 0) at_least(min_support, 3, "plane.min_support");
  if (support_needed() > (2 * radius + 1) * (2 * radius + 1))
    bad("plane.min_support", "exceeds the neighbourhood size");
  non_negative(threshold_s, "plane.threshold_s");
  non_negative(threshold_px, "plane.threshold_px");
  if (threshold_s == 0 && threshold_px == 0) bad("plane.threshold_s", "both thresholds are zero");
  at_least(max_hypotheses, 1, "plane.max_hypotheses");
  if (max_hypotheses > 276) bad("plane.max_hypotheses", "must be <= 276 (all pairs of a 5x5)");
  positive(min_speed_px_s, "plane.min_speed_px_s");
  positive(max_speed_px_s, "plane.max_speed_px_s");
  if (min_speed_px_s >= max_speed_px_s) bad("plane.min_speed_px_s", "must be below plane.max_speed_px_s");
  non_negative(prior_sigma_s, "plane.prior_sigma_s");
  non_negative(prior_dof, "plane.prior_dof");
  non_negative(relative_sigma, "plane.relative_sigma");
}

void PlaneFitOptions::print(std::ostream& os, int indent) const {
  const std::string s = pad(indent);
  os << std::setprecision(12);
  os << s << "radius: " << radius << "  # 1: 3x3 neighbourhood, 2: 5x5\n"
     << s << "method: " << (method == Method::kTrim ? "trim" : "ransac") << "  # trim or ransac\n"
     << s << "min_support: " << min_support << "  # inliers needed, the event included\n"
     << s << "threshold_s: " << threshold_s << "  # residual threshold, time part (s)\n"
     << s << "threshold_px: " << threshold_px << "  # residual threshold, px along the flow\n"
     << s << "max_hypotheses: " << max_hypotheses << "  # ransac: planes tried\n"
     << s << "min_speed_px_s: " << min_speed_px_s << "  # slower fits refused (stale)\n"
     << s << "max_speed_px_s: " << max_speed_px_s << "  # faster fits refused (flat)\n"
     << s << "prior_sigma_s: " << prior_sigma_s << "  # prior timestamp noise (s)\n"
     << s << "prior_dof: " << prior_dof << "  # its weight in degrees of freedom\n"
     << s << "relative_sigma: " << relative_sigma << "  # model error of g, fraction of |g|\n";
}

// ------------------------------------------------------------------------------- solver
AngularSolveOptions AngularSolveOptions::from_yaml(const YAML::Node& n) {
  AngularSolveOptions o;
  const std::string p = "solver";
  check_keys(n, p, {"loss", "loss_scale", "robust_scale", "huber_iterations", "ransac_hypotheses",
                    "ransac_score_flows", "seed", "max_iterations",
                    "tolerance", "min_flows", "max_condition", "min_speed", "min_patch_flows",
                    "max_patch_condition", "inverse_depth_prior_sigma", "scale_covariance",
                    "jackknife_blocks"});
  if (n && n["loss"]) {
    std::string l;
    get(n, p, "loss", l);
    if (l == "none") o.loss = Loss::kNone;
    else if (l == "huber") o.loss = Loss::kHuber;
    else if (l == "cauchy") o.loss = Loss::kCauchy;
    else bad(at("solver.loss", n["loss"]), "unknown loss \"" + l + "\" (expected none, huber or cauchy)");
  }
  get(n, p, "loss_scale", o.loss_scale);
  get(n, p, "robust_scale", o.robust_scale);
  get(n, p, "huber_iterations", o.huber_iterations);
  get(n, p, "ransac_hypotheses", o.ransac_hypotheses);
  get(n, p, "ransac_score_flows", o.ransac_score_flows);
  get(n, p, "seed", o.seed);
  get(n, p, "max_iterations", o.max_iterations);
  get(n, p, "tolerance", o.tolerance);
  get(n, p, "min_flows", o.min_flows);
  get(n, p, "max_condition", o.max_condition);
  get(n, p, "min_speed", o.min_speed);
  get(n, p, "min_patch_flows", o.min_patch_flows);
  get(n, p, "max_patch_condition", o.max_patch_condition);
  get(n, p, "inverse_depth_prior_sigma", o.inverse_depth_prior_sigma);
  get(n, p, "scale_covariance", o.scale_covariance);
  get(n, p, "jackknife_blocks", o.jackknife_blocks);
  o.validate();
  return o;
}

void AngularSolveOptions::validate() const {
  positive(loss_scale, "solver.loss_scale");
  at_least(huber_iterations, 0, "solver.huber_iterations");
  at_least(ransac_hypotheses, 0, "solver.ransac_hypotheses");
  at_least(ransac_score_flows, 10, "solver.ransac_score_flows");
  at_least(max_iterations, 1, "solver.max_iterations");
  non_negative(tolerance, "solver.tolerance");
  at_least(min_flows, 3, "solver.min_flows");
  positive(max_condition, "solver.max_condition");
  non_negative(min_speed, "solver.min_speed");
  at_least(min_patch_flows, 2, "solver.min_patch_flows");
  positive(max_patch_condition, "solver.max_patch_condition");
  non_negative(inverse_depth_prior_sigma, "solver.inverse_depth_prior_sigma");
  if (jackknife_blocks > 32) bad("solver.jackknife_blocks", "must be <= 32");
}

void AngularSolveOptions::print(std::ostream& os, int indent) const {
  const std::string s = pad(indent);
  const char* l = loss == Loss::kNone ? "none" : loss == Loss::kHuber ? "huber" : "cauchy";
  os << std::setprecision(12);
  os << s << "loss: " << l << "  # none, huber or cauchy\n"
     << s << "loss_scale: " << loss_scale << "  # loss width in (robustly scaled) sigmas\n"
     << s << "robust_scale: " << (robust_scale ? "true" : "false") << "  # MAD scale of the residuals\n"
     << s << "huber_iterations: " << huber_iterations << "  # convex warm-up (no robust start)\n"
     << s << "ransac_hypotheses: " << ransac_hypotheses << "  # LMedS start hypotheses; 0: none\n"
     << s << "ransac_score_flows: " << ransac_score_flows << "  # flows scoring a hypothesis\n"
     << s << "seed: " << seed << "  # hypothesis sampling\n"
     << s << "max_iterations: " << max_iterations << "  # IRLS iterations in all\n"
     << s << "tolerance: " << tolerance << "  # stop when |dw| is below (rad/s)\n"
     << s << "min_flows: " << min_flows << "  # fewer flows (patches, epipolar): refuse\n"
     << s << "max_condition: " << max_condition << "  # refuse worse-conditioned systems\n"
     << s << "min_speed: " << min_speed << "  # epipolar: refuse below this |v| (m/s)\n"
     << s << "min_patch_flows: " << min_patch_flows << "  # epipolar: flows per full flow\n"
     << s << "max_patch_condition: " << max_patch_condition << "  # epipolar: near-parallel normals\n"
     << s << "inverse_depth_prior_sigma: " << inverse_depth_prior_sigma << "  # prior N(0, sigma^2) on rho (1/m), 0: none\n"
     << s << "scale_covariance: " << (scale_covariance ? "true" : "false") << "  # scale by sigma0^2; false: trust cov_g\n"
     << s << "jackknife_blocks: " << jackknife_blocks << "  # B x B block jackknife inflation; <= 1: off\n";
}

// ---------------------------------------------------------------------------- front-end
EventFrontEndOptions EventFrontEndOptions::from_yaml(const YAML::Node& n) {
  EventFrontEndOptions o;
  const std::string p;
  check_keys(n, p, {"route", "output_rate_hz", "fits_per_slice", "fit_delay_s", "fit_delay_px",
                    "max_fit_delay_s", "refractory_px", "max_refractory_s", "patch_size_px", "solve_slices",
                    "velocity_timeout_s", "warm_start", "consistency_scale", "consistency_time_constant_s",
                    "sae", "plane", "solver"});
  if (n && n["route"]) {
    std::string r;
    get(n, p, "route", r);
    if (r == "normal_flow") o.route = Route::kNormalFlow;
    else if (r == "epipolar") o.route = Route::kEpipolar;
    else bad(at("route", n["route"]), "unknown route \"" + r + "\" (expected normal_flow or epipolar)");
  }
  get(n, p, "output_rate_hz", o.output_rate_hz);
  get(n, p, "fits_per_slice", o.fits_per_slice);
  get(n, p, "fit_delay_s", o.fit_delay_s);
  get(n, p, "fit_delay_px", o.fit_delay_px);
  get(n, p, "max_fit_delay_s", o.max_fit_delay_s);
  get(n, p, "refractory_px", o.refractory_px);
  get(n, p, "max_refractory_s", o.max_refractory_s);
  get(n, p, "patch_size_px", o.patch_size_px);
  get(n, p, "solve_slices", o.solve_slices);
  get(n, p, "velocity_timeout_s", o.velocity_timeout_s);
  get(n, p, "warm_start", o.warm_start);
  get(n, p, "consistency_scale", o.consistency_scale);
  get(n, p, "consistency_time_constant_s", o.consistency_time_constant_s);
  if (n && n["sae"]) o.sae = SaeOptions::from_yaml(n["sae"]);
  if (n && n["plane"]) o.plane = PlaneFitOptions::from_yaml(n["plane"]);
  if (n && n["solver"]) o.solver = AngularSolveOptions::from_yaml(n["solver"]);
  o.validate();
  return o;
}

void EventFrontEndOptions::validate() const {
  positive(output_rate_hz, "output_rate_hz");
  if (output_rate_hz > 1e5) bad("output_rate_hz", "above 100 kHz: slices would be shorter than 10 us");
  at_least(fits_per_slice, 1, "fits_per_slice");
  non_negative(fit_delay_s, "fit_delay_s");
  if (fit_delay_s > 1.0) bad("fit_delay_s", "above 1 s");
  non_negative(fit_delay_px, "fit_delay_px");
  non_negative(max_fit_delay_s, "max_fit_delay_s");
  if (max_fit_delay_s > 1.0) bad("max_fit_delay_s", "above 1 s");
  non_negative(refractory_px, "refractory_px");
  non_negative(max_refractory_s, "max_refractory_s");
  at_least(patch_size_px, 1, "patch_size_px");
  at_least(solve_slices, 1, "solve_slices");
  if (solve_slices > 1000) bad("solve_slices", "must be <= 1000");
  positive(velocity_timeout_s, "velocity_timeout_s");
  positive(consistency_time_constant_s, "consistency_time_constant_s");
  sae.validate();
  plane.validate();
  solver.validate();
}

void EventFrontEndOptions::print(std::ostream& os, int indent) const {
  const std::string s = pad(indent);
  os << std::setprecision(12);
  os << s << "route: " << (route == Route::kNormalFlow ? "normal_flow" : "epipolar")
     << "  # normal_flow (general) or epipolar (the paper's)\n"
     << s << "output_rate_hz: " << output_rate_hz << "  # one estimate per slice of 1 / rate\n"
     << s << "fits_per_slice: " << fits_per_slice << "  # plane-fit budget per slice\n"
     << s << "fit_delay_s: " << fit_delay_s << "  # fit delay until the speed is known, or fixed\n"
     << s << "fit_delay_px: " << fit_delay_px << "  # adaptive delay: px of edge travel; 0: fixed\n"
     << s << "max_fit_delay_s: " << max_fit_delay_s << "  # clamp of the adaptive delay (s)\n"
     << s << "refractory_px: " << refractory_px << "  # adaptive SAE refractory (px); 0: fixed\n"
     << s << "max_refractory_s: " << max_refractory_s << "  # clamp of the adaptive refractory (s)\n"
     << s << "patch_size_px: " << patch_size_px << "  # patches sharing an inverse depth\n"
     << s << "solve_slices: " << solve_slices << "  # slices of flows in each solve\n"
     << s << "velocity_timeout_s: " << velocity_timeout_s << "  # older linear velocity: v = 0\n"
     << s << "warm_start: " << (warm_start ? "true" : "false") << "  # seed with the previous w\n"
     << s << "consistency_scale: " << (consistency_scale ? "true" : "false")
     << "  # scale covariances by the estimates' own consistency\n"
     << s << "consistency_time_constant_s: " << consistency_time_constant_s << "  # its averaging time (s)\n"
     << s << "sae:\n";
  sae.print(os, indent + 2);
  os << s << "plane:\n";
  plane.print(os, indent + 2);
  os << s << "solver:\n";
  solver.print(os, indent + 2);
}

}  // namespace twist::est
