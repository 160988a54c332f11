// The event front-end's options: one table per struct (twist/io/options.h).
#include <yaml-cpp/yaml.h>

#include <ostream>

#include "twist/est/angular_velocity.h"
#include "twist/est/event_frontend.h"
#include "twist/est/normal_flow.h"
#include "twist/est/sae.h"
#include "twist/io/options.h"

namespace twist::est {

using io::ge;
using io::gt;
using io::in;

// ---------------------------------------------------------------------------------- SAE
const io::Fields<SaeOptions>& SaeOptions::fields() {
  using S = SaeOptions;
  static const io::Fields<S> f = io::Fields<S>()
      .time("window_ns", &S::window_ns, "fixed window: older entries are stale", in(0, Sae::kHorizonNs, "(]"))
      .value("adaptive", &S::adaptive, "", "adapt the window to the event rate")
      .value("events_per_pixel", &S::events_per_pixel, "", "adaptive: events per pixel the window holds", gt(0))
      .time("min_window_ns", &S::min_window_ns, "adaptive: lower clamp", gt(0))
      .time("max_window_ns", &S::max_window_ns, "adaptive: upper clamp", in(0, Sae::kHorizonNs, "(]"))
      .time("rate_time_constant_ns", &S::rate_time_constant_ns, "adaptive: rate smoothing", gt(0))
      .time("refractory_ns", &S::refractory_ns, "drop a pixel's events this soon after its last", in(0, Sae::kHorizonNs))
      .rule("min_window_ns", [](const S& o) { return o.min_window_ns <= o.max_window_ns; },
            "must not exceed max_window_ns");
  return f;
}

SaeOptions SaeOptions::from_yaml(const YAML::Node& node, const std::string& file, const std::string& path) {
  return io::read_options(fields(), node, file, path);
}
void SaeOptions::print(std::ostream& os, int indent) const { fields().print(os, *this, indent); }
void SaeOptions::validate() const { io::check_options(fields(), *this, "events.sae"); }

// ---------------------------------------------------------------------------- plane fit
const io::Fields<PlaneFitOptions>& PlaneFitOptions::fields() {
  using S = PlaneFitOptions;
  static const io::Fields<S> f = io::Fields<S>()
      .value("radius", &S::radius, "px", "1: 3x3 neighbourhood, 2: 5x5", in(1, 2))
      .choice("method", &S::method, {{"trim", Method::kTrim}, {"ransac", Method::kRansac}}, "robust fit")
      .value("min_support", &S::min_support, "", "inliers needed, the event included; 0: 6 (3x3) or 10 (5x5)")
      .time("threshold_ns", &S::threshold_ns, "residual threshold, time part", ge(0))
      .value("threshold_px", &S::threshold_px, "px", "residual threshold along the flow", ge(0))
      .value("max_hypotheses", &S::max_hypotheses, "", "ransac: planes tried (all pairs of a 5x5: 276)", in(1, 276))
      .value("min_speed_px_s", &S::min_speed_px_s, "px/s", "slower fits refused (stale)", gt(0))
      .value("max_speed_px_s", &S::max_speed_px_s, "px/s", "faster fits refused (flat)", gt(0))
      .time("prior_sigma_ns", &S::prior_sigma_ns, "prior timestamp noise", ge(0))
      .value("prior_dof", &S::prior_dof, "", "its weight in degrees of freedom", ge(0))
      .value("relative_sigma", &S::relative_sigma, "", "model error of g, fraction of |g|", ge(0))
      .rule("min_support", [](const S& o) { return o.min_support == 0 || o.min_support >= 3; },
            "must be 0 or >= 3")
      .rule("min_support",
            [](const S& o) { return o.support_needed() <= (2 * o.radius + 1) * (2 * o.radius + 1); },
            "exceeds the neighbourhood size")
      .rule("threshold_ns", [](const S& o) { return o.threshold_ns > 0 || o.threshold_px > 0; },
            "both thresholds are zero")
      .rule("min_speed_px_s", [](const S& o) { return o.min_speed_px_s < o.max_speed_px_s; },
            "must be below max_speed_px_s");
  return f;
}

PlaneFitOptions PlaneFitOptions::from_yaml(const YAML::Node& node, const std::string& file, const std::string& path) {
  return io::read_options(fields(), node, file, path);
}
void PlaneFitOptions::print(std::ostream& os, int indent) const { fields().print(os, *this, indent); }
void PlaneFitOptions::validate() const { io::check_options(fields(), *this, "events.plane"); }

// ------------------------------------------------------------------------------- solver
const io::Fields<AngularSolveOptions>& AngularSolveOptions::fields() {
  using S = AngularSolveOptions;
  static const io::Fields<S> f = io::Fields<S>()
      .choice("loss", &S::loss, loss_names(),
              "robust loss")
      .value("loss_scale", &S::loss_scale, "", "loss width in (robustly scaled) sigmas", gt(0))
      .value("robust_scale", &S::robust_scale, "", "MAD scale of the residuals")
      .value("huber_iterations", &S::huber_iterations, "", "convex warm-up (no robust start)", ge(0))
      .value("ransac_hypotheses", &S::ransac_hypotheses, "", "LMedS start hypotheses; 0: none", ge(0))
      .value("ransac_score_flows", &S::ransac_score_flows, "", "flows scoring a hypothesis", ge(10))
      .value("ransac_skip_ratio", &S::ransac_skip_ratio, "", "no hypotheses while the warm start scores within this ratio; 0: always", ge(0))
      .value("ransac_search_every", &S::ransac_search_every, "", "hypotheses at least every N solves", ge(1))
      .value("seed", &S::seed, "", "hypothesis sampling")
      .value("max_iterations", &S::max_iterations, "", "IRLS iterations in all", ge(1))
      .value("tolerance", &S::tolerance, "rad/s", "stop when |dw| is below", ge(0))
      .value("relative_tolerance", &S::relative_tolerance, "", "or below this many sigmas of w; 0: off", ge(0))
      .value("min_flows", &S::min_flows, "", "fewer flows (patches, epipolar): refuse", ge(3))
      .value("max_condition", &S::max_condition, "", "refuse worse-conditioned systems", gt(0))
      .value("min_speed", &S::min_speed, "m/s", "epipolar: refuse below this |v|", ge(0))
      .value("min_patch_flows", &S::min_patch_flows, "", "epipolar: flows per full flow", ge(2))
      .value("max_patch_condition", &S::max_patch_condition, "", "epipolar: near-parallel normals", gt(0))
      .value("inverse_depth_prior_sigma", &S::inverse_depth_prior_sigma, "1/m", "prior N(0, sigma^2) on rho; 0: none", ge(0))
      .value("scale_covariance", &S::scale_covariance, "", "scale by sigma0^2; false: trust cov_g")
      .value("jackknife_blocks", &S::jackknife_blocks, "", "B x B block jackknife inflation; <= 1: off", io::le(32));
  return f;
}

AngularSolveOptions AngularSolveOptions::from_yaml(const YAML::Node& node, const std::string& file,
                                                   const std::string& path) {
  return io::read_options(fields(), node, file, path);
}
void AngularSolveOptions::print(std::ostream& os, int indent) const { fields().print(os, *this, indent); }
void AngularSolveOptions::validate() const { io::check_options(fields(), *this, "events.solver"); }

// ---------------------------------------------------------------------------- still phases
const io::Fields<EventStillOptions>& EventStillOptions::fields() {
  using S = EventStillOptions;
  static const io::Fields<S> f = io::Fields<S>()
      .value("enabled", &S::enabled, "", "quiet windows of a view with known texture give w = 0")
      .value("entry_rate", &S::entry_rate, "rad/s", "only after a solve slower than this; larger bounds unused", gt(0))
      .value("texture_rate", &S::texture_rate, "rad/s", "solves at least this fast measure the view's events per radian", gt(0))
      .value("texture_solves", &S::texture_solves, "", "that is the least of the last this many", ge(1))
      .value("safety", &S::safety, "", "factor on the event-count bound (axes fire unequally)", ge(1))
      .value("min_sigma", &S::min_sigma, "rad/s", "floor of sigma", gt(0))
      .value("backfill_slices", &S::backfill_slices, "", "quiet slices before the first solve, written then", ge(0))
      .value("entry_solves", &S::entry_solves, "", "a start at rest: the median of |w| - 3 sigma of this many first solves decides", ge(1));
  return f;
}

// ---------------------------------------------------------------------------- front-end
const io::Fields<EventFrontEndOptions>& EventFrontEndOptions::fields() {
  using S = EventFrontEndOptions;
  static const io::Fields<S> f = io::Fields<S>()
      .choice("route", &S::route, {{"normal_flow", Route::kNormalFlow}, {"epipolar", Route::kEpipolar}},
              "general or the paper's")
      .value("output_rate_hz", &S::output_rate_hz, "Hz", "one estimate per slice of 1 / rate", in(0, 1e5, "(]"))
      .value("fits_per_slice", &S::fits_per_slice, "", "plane-fit budget per slice", ge(1))
      .time("fit_delay_ns", &S::fit_delay_ns, "fit delay until the speed is known, or fixed", in(0, 1e9))
      .value("fit_delay_px", &S::fit_delay_px, "px", "adaptive delay: edge travel; 0: fixed", ge(0))
      .time("max_fit_delay_ns", &S::max_fit_delay_ns, "clamp of the adaptive delay", in(0, 1e9))
      .value("refractory_px", &S::refractory_px, "px", "adaptive SAE refractory; 0: fixed", ge(0))
      .time("max_refractory_ns", &S::max_refractory_ns, "clamp of the adaptive refractory", ge(0))
      .value("patch_size_px", &S::patch_size_px, "px", "patches sharing an inverse depth", ge(1))
      .value("solve_slices", &S::solve_slices, "", "slices of flows in each solve", in(1, 1000))
      .time("velocity_timeout_ns", &S::velocity_timeout_ns, "older linear velocity: v = 0", gt(0))
      .value("warm_start", &S::warm_start, "", "seed with the previous w")
      .value("consistency_scale", &S::consistency_scale, "", "scale covariances by the estimates' own consistency")
      .time("consistency_time_constant_ns", &S::consistency_time_constant_ns, "its averaging time", gt(0))
      .value("solve_thread", &S::solve_thread, "", "solves on a second thread (the same estimates, bit for bit)")
      .section("sae", &S::sae, SaeOptions::fields(), "surface of active events")
      .section("plane", &S::plane, PlaneFitOptions::fields(), "local plane fit")
      .section("solver", &S::solver, AngularSolveOptions::fields(), "angular-velocity solve")
      .section("still", &S::still, EventStillOptions::fields(), "a quiet view after slow motion: w = 0 with a bound");
  return f;
}

EventFrontEndOptions EventFrontEndOptions::from_yaml(const YAML::Node& node, const std::string& file,
                                                     const std::string& path) {
  return io::read_options(fields(), node, file, path);
}
void EventFrontEndOptions::print(std::ostream& os, int indent) const { fields().print(os, *this, indent); }
void EventFrontEndOptions::validate() const { io::check_options(fields(), *this, "events"); }

}  // namespace twist::est
