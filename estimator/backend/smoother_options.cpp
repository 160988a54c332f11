#include <yaml-cpp/yaml.h>

#include <ostream>

#include "twist/est/smoother.h"
#include "twist/io/options.h"

namespace twist::est {

using io::ge;
using io::gt;
using io::in;

const io::Fields<SmootherOptions>& SmootherOptions::fields() {
  using S = SmootherOptions;
  static const io::Fields<S> f = io::Fields<S>()
      .time("knot_spacing_ns", &S::knot_spacing_ns, "dt of both splines (1 ms .. 10 s)", in(1e6, 1e10))
      .value("window_knots", &S::window_knots, "", "active knots per spline (two more than a segment)", in(6, 1000))
      .value("history_knots", &S::history_knots, "", "marginalised knots kept for queries", ge(4))
      .value("update_rate_hz", &S::update_rate_hz, "Hz", "update cadence in data time; 0: always due", ge(0))
      .value("output_rate_hz", &S::output_rate_hz, "Hz", "rate of output samples; 0: none", in(0, 1e6))
      .value("output_covariance", &S::output_covariance, "", "6x6 covariance of output samples")
      .choice("weights", &S::weights, {{"covariance", SmootherWeights::kCovariance}, {"fixed", SmootherWeights::kFixed}},
              "front-end covariances or fixed weights")
      .value("radar_weight", &S::radar_weight, "", "fixed: weight of a radar velocity residual", gt(0))
      .value("angular_weight", &S::angular_weight, "", "fixed: weight of an angular residual", gt(0))
      .value("jerk_noise_linear", &S::jerk_noise_linear, "m/s^3/sqrt(Hz)", "white-jerk prior on v_B; 0: none", ge(0))
      .value("jerk_noise_angular", &S::jerk_noise_angular, "rad/s^3/sqrt(Hz)", "white-jerk prior on w_B; 0: none", ge(0))
      .value("estimate_time_offsets", &S::estimate_time_offsets, "", "estimate the camera clock offset")
      .value("estimate_radar_time_offsets", &S::estimate_radar_time_offsets, "", "also those of the radars")
      .value("estimate_imu_time_offset", &S::estimate_imu_time_offset, "", "also the IMU's")
      .value("reference_radar", &S::reference_radar, "", "its clock is the time base", ge(0))
      .time("time_offset_prior_sigma_ns", &S::time_offset_prior_sigma_ns, "prior on an estimated offset", gt(0))
      .value("tightly_coupled", &S::tightly_coupled, "", "Doppler and normal-flow residuals")
      .value("inverse_depth_init", &S::inverse_depth_init, "1/m", "when a patch's depth cannot be solved", gt(0))
      .value("inverse_depth_prior_sigma", &S::inverse_depth_prior_sigma, "1/m", "prior around the initial inverse depth; 0: none", ge(0))
      .choice("loss", &S::loss, loss_names(),
              "robust loss on the measurement residuals")
      .value("loss_scale", &S::loss_scale, "", "loss knee, in whitened residual units", gt(0))
      .time("max_gap_ns", &S::max_gap_ns, "a longer silence restarts the smoother")
      .value("robust_irls", &S::robust_irls, "", "robust loss, loose coupling, offsets held: IRLS, not Ceres")
      .value("max_iterations", &S::max_iterations, "", "Ceres (or IRLS) iterations per update", ge(1))
      .value("function_tolerance", &S::function_tolerance, "", "Ceres relative cost change to stop", in(0, 1, "()"))
      .value("observability_eps", &S::observability_eps, "", "eigenvalue of the scaled information deemed zero", in(0, 1e-2, "()"))
      .value("max_sigma_angular", &S::max_sigma_angular, "rad/s", "outputs of w_B less certain than this are NaN (0: no limit)", ge(0))
      .value("max_sigma_linear", &S::max_sigma_linear, "m/s", "the same for v_B", ge(0))
      .value("gyro_bias_prior_sigma", &S::gyro_bias_prior_sigma, "rad/s", "prior on the gyro bias at its first sample; 0: none", ge(0))
      .value("gyro_bias_random_walk", &S::gyro_bias_random_walk, "rad/s^2/sqrt(Hz)", "the gyro bias's drift", ge(0))
      .value("accel_bias_prior_sigma", &S::accel_bias_prior_sigma, "m/s^2", "prior on the accelerometer bias; 0: none", ge(0))
      .value("accel_bias_random_walk", &S::accel_bias_random_walk, "m/s^3/sqrt(Hz)", "the accelerometer bias's drift", ge(0))
      .value("gravity_prior_sigma", &S::gravity_prior_sigma, "m/s^2", "prior on gravity in B at the first sample", gt(0))
      .value("gravity_random_walk", &S::gravity_random_walk, "m/s^2/sqrt(s)", "drift of the integrated attitude", ge(0))
      .value("estimate_doppler_scales", &S::estimate_doppler_scales, "", "estimate each radar's Doppler scale error")
      .value("doppler_scale_reference", &S::doppler_scale_reference, "", "radar whose scale is held at 0; -1: none", ge(-1))
      .value("doppler_scale_prior_sigma", &S::doppler_scale_prior_sigma, "", "prior on each scale error around 0; 0: none", ge(0))
      .value("doppler_scale_random_walk", &S::doppler_scale_random_walk, "1/sqrt(s)", "the scales' drift; 0: constants", ge(0))
      .value("estimate_doppler_biases", &S::estimate_doppler_biases, "", "estimate each radar's Doppler bias")
      .value("doppler_bias_prior_sigma", &S::doppler_bias_prior_sigma, "m/s", "prior on each bias around 0; 0: none", ge(0))
      .value("doppler_bias_random_walk", &S::doppler_bias_random_walk, "m/s/sqrt(s)", "the biases' drift; 0: constants", ge(0))
      .rule("estimate_doppler_biases",
            [](const S& o) { return !o.estimate_doppler_biases || o.weights == SmootherWeights::kCovariance; },
            "needs weights: covariance (the bias's prior is in m/s)")
      .rule("estimate_doppler_scales",
            [](const S& o) { return !o.estimate_doppler_scales || o.weights == SmootherWeights::kCovariance; },
            "needs weights: covariance (the scale's prior is in absolute units)")
      .rule("max_gap_ns", [](const S& o) { return o.max_gap_ns > 2 * o.knot_spacing_ns; },
            "must exceed two knot spacings");
  return f;
}

std::string SmootherOptions::validate() const { return fields().problem(*this, "smoother"); }

SmootherOptions SmootherOptions::from_yaml(const YAML::Node& node, const std::string& file, const std::string& path) {
  return io::read_options(fields(), node, file, path);
}

void SmootherOptions::print(std::ostream& os, int indent) const { fields().print(os, *this, indent); }

void SmootherStats::print(std::ostream& os) const {
  os << "smoother: " << radar_velocities << " radar velocities, " << angular_velocities
     << " angular velocities, " << gyro_samples << " gyro samples, " << accel_samples << " accelerometer samples, "
     << doppler_detections << " Doppler detections, " << normal_flows
     << " normal flows used; rejected " << rejected_old << " too old, " << rejected_invalid
     << " invalid; " << updates << " updates";
  if (updates > 0) {
    os << " (mean " << 1e3 * update_seconds_total / static_cast<double>(updates) << " ms, max "
       << 1e3 * update_seconds_max << " ms)";
  }
  os << ", " << marginalised_knots << " knots marginalised";
  if (restarts) os << ", " << restarts << " restarts after gaps";
  if (solver_iterations) os << ", " << solver_iterations << " solver iterations";
  os << "\n";
}

}  // namespace twist::est
