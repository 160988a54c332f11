// Radar front-end: the sensor's linear velocity from one Doppler scan (DESIGN 2.1).
//
// Model: a static point p_i (radar frame) seen from a radar moving with v gives the range rate
//   d_i = -h_i^T v + n_i,   h_i = p_i / |p_i|.
// Moving objects, multipath and clutter break it, so the estimate is RANSAC (minimal set of 3
// detections, 2 for a 2-D radar) followed by a weighted refit on the inliers, with a robust
// loss as an option. Each detection's residual variance accounts for the Doppler noise and for
// the noise of the point's direction (DESIGN 2.1):
//   s_i^2 = sigma_d^2 + v^T J_i Sigma_p,i J_i^T v,   J_i = (I - h_i h_i^T) / |p_i|,
// and the covariance of the refit is Sigma_v = (sum_i h_i h_i^T / s_i^2)^-1.
#pragma once

#include <cstdint>
#include <iosfwd>
#include <string>
#include <vector>

#include "twist/calibration.h"
#include "twist/est/loss.h"
#include "twist/est/measurements.h"
#include "twist/types.h"
#include "twist/io/options_fwd.h"


namespace twist::est {

// Robust loss of the refit, on the normalised residual u = r_i / s_i.
using RadarLoss = RobustLoss;

struct RadarEgoOptions {
  double inlier_sigma = 3.0;          // RANSAC inlier gate |r_i| <= inlier_sigma * s_i
  double refit_sigma = 4.0;           // gate of the refit; wider, as trimming at 3 s_i biases
                                      // the estimate towards its own error (NEES +3%)
  double success_probability = 0.999; // chance that one RANSAC sample is all inliers
  int min_iterations = 8;             // RANSAC samples drawn at least (adaptive count stops later)
  int max_iterations = 200;           // RANSAC samples drawn at most
  int min_inliers = 6;                // fewer inliers: refuse
  double min_inlier_fraction = 0.1;   // inliers / detections below this: refuse
  double max_condition = 1e4;         // refuse when cond(sum h h^T / s^2) on the inliers exceeds it
  double min_sample_det = 1e-3;       // |det| of a minimal sample's directions below this: skip it
  double max_speed = 150.0;           // m/s; faster RANSAC hypotheses are discarded as absurd
  double min_range = 0.05;            // m; a detection closer than this makes the scan invalid
  bool zero_velocity_test = true;     // test v = 0 before RANSAC (a standing radar)
  double zero_velocity_fraction = 0.5;// share of detections with |d| <= inlier_sigma*sigma_d to try v = 0
  double zero_velocity_chi2 = 0.999;  // keep v = 0 if the refit is inside this chi-square quantile
  int refit_iterations = 5;           // most IRLS steps on the final inliers (s_i depends on v)
  int reclassify_passes = 2;          // most regates of all detections with the refit v
  RadarLoss loss = RadarLoss::kHuber; // robust loss of the refit (kNone: plain weighted LS)
  double loss_scale = 2.5;            // loss knee in units of s_i (Huber 2.5: 99% efficient)
  bool planar_when_flat = true;       // a 3-D radar whose detections all have z == 0 is solved as 2-D
  bool inflate_covariance = false;    // noise larger than calibrated (chi2 / dof > 1): scale all
                                      // s_i^2 by it, regate and refit until consistent
  // A radar whose Doppler noise is unknown (noise.doppler NaN) is solved from this guess, then
  // again with the scale its inliers show (residual_scale), until that settles.
  double doppler_sigma_start = 0.1;   // m/s; a Doppler step of automotive radars (ARS408: 0.1);
                                      // what a scan finds stays within 4x of it either way
  int noise_rounds = 4;               // most re-solves with the found scale (unknown noise)
  // Doppler ambiguity: a radar that folds its Doppler into [-v_max, v_max) (one chirp
  // sequence). > 0: RANSAC scores the residual modulo 2 v_max and tries each minimal sample's
  // Dopplers on the branches -2 v_max, 0, +2 v_max; the consensus unfolds every Doppler to the
  // branch nearest its prediction, and the refit runs on those.
  double doppler_max = 0.0;           // m/s; 0: unambiguous Dopplers

  static const io::Fields<RadarEgoOptions>& fields();  // YAML keys, units, comments, checks
  // Reads the keys present over the defaults; InputError "file:line: radar.key: problem".
  static RadarEgoOptions from_yaml(const YAML::Node& node, const std::string& file = "options",
                                   const std::string& path = "radar");
  void print(std::ostream& os, int indent = 0) const;  // YAML with comments, read back the same
  // Empty when usable, otherwise what is wrong ("radar.key: problem").
  std::string validate() const;
};

struct RadarEgoResult {
  bool ok = false;              // false: see reason; v_S and cov are NaN
  std::string reason;           // why the scan was refused (empty when ok)
  Vec3 v_S = Vec3::Constant(nan());  // radar velocity w.r.t. the static world, in the radar frame
  Mat3 cov = Mat3::Constant(nan());  // its covariance; NaN rows/columns where unobservable
  bool zero_velocity = false;   // the scan was recognised as standing still (v_S = 0)
  bool vz_observable = true;    // false for a 2-D radar: v_S.z() and its covariance are NaN
  std::vector<std::uint8_t> inlier;  // 1 per detection used in the final fit
  int num_inliers = 0;
  int iterations = 0;           // RANSAC samples drawn
  double condition = nan();     // condition number of the information matrix on the inliers
  double chi2 = nan();          // sum of squared normalised residuals of the inliers
  double noise_scale = 1.0;     // factor on every s_i found by inflate_covariance (else 1)
  double doppler_sigma = nan(); // m/s: the Doppler noise of the final fit (found, when unknown)
  double doppler_max = 0.0;     // > 0: the Dopplers were unfolded at this v_max (doppler_measurement
                                // unfolds them the same way around v_S)
  double residual_scale = nan();// sqrt(chi2 / (inliers - unknowns)), the RMS of the normalised
                                // inlier residuals: ~1 when the noise is as assumed; doppler_sigma * residual_scale is this scan's own
                                // estimate of the Doppler noise (exact without position noise)
};

// The Doppler noise of a radar that states none, tracked over its scans: the inlier-weighted
// median of the last scans' own estimates (doppler_sigma * residual_scale). A median, so that a
// scan with a wrong consensus moves it little.
class DopplerNoiseTracker {
 public:
  explicit DopplerNoiseTracker(int memory_scans = 30) : memory_(memory_scans) {}
  // An accepted scan's estimate and how many inliers it rests on.
  void add(double scan_sigma, int inliers);
  bool has_estimate() const { return !hist_.empty(); }
  double sigma() const;  // NaN before the first scan
  int scans() const { return scans_; }

 private:
  int memory_;
  int scans_ = 0;
  std::vector<std::pair<double, int>> hist_;  // (sigma, inliers), oldest first
};

// One detection's residual standard deviation s_i for velocity v (DESIGN 2.1), with Sigma_p
// from the range / azimuth / elevation noise (p != 0). Exposed for tests and for tightly
// coupled users.
double radar_residual_sigma(const Vec3& p, const Vec3& v, const RadarNoise& noise);

// Cartesian covariance of a detection at p from its spherical noise:
//   Sigma_p = G diag(s_r^2, s_az^2, s_el^2) G^T, G = d(x, y, z) / d(r, az, el).
Mat3 radar_point_covariance(const Vec3& p, const RadarNoise& noise);

// RANSAC + weighted refit. Deterministic for a seed. A radar.noise.doppler of NaN means
// unknown: the scan is solved with opt.doppler_sigma_start, then again with its own residual
// scale (at most opt.noise_rounds times, until it moves by less than 5%); doppler_sigma says what
// it found. Never throws on bad data: refuses with a
// reason (empty scan, size mismatch, NaN / inf, a point at range ~0, a non-positive Doppler
// noise, too few inliers, ill-conditioned geometry, invalid options). A 2-D radar
// (radar.dims == 2, or every z == 0 with planar_when_flat) is solved in its x-y plane: z of
// its points is ignored, v_S.z() is NaN. Scan order does not matter; snr_db is not used.
RadarEgoResult estimate_radar_velocity(const RadarScan& scan, const RadarCalibration& radar,
                                       const RadarEgoOptions& opt, std::uint64_t seed);

// Baseline: unweighted least squares on every detection, no outlier rejection; cov is
// sigma_d^2 (H^T H)^-1, the optimistic textbook covariance. Same refusals for bad input.
RadarEgoResult estimate_radar_velocity_lsq(const RadarScan& scan, const RadarCalibration& radar,
                                           const RadarEgoOptions& opt = {});

// The smoother's measurements of a scan the front-end solved (result.ok), stamped on the radar's
// clock. Loosely coupled: v_S with the front-end's covariance, and the bias gain of its inliers
// (what a Doppler bias does to v_S: RadarVelocityMeasurement::bias_gain). Tightly coupled: each inlier
// detection a residual of its own, d_i = -h_i^T v_S, with s_i = radar_residual_sigma at the
// front-end's v_S (vz = 0 where unobservable); empty points when the scan has no inlier. A
// folded scan (result.doppler_max > 0) gives each Doppler on the branch nearest -h_i^T v_S.
RadarVelocityMeasurement velocity_measurement(const RadarScan& scan, const RadarEgoResult& result,
                                              const RadarCalibration& radar);
DopplerScanMeasurement doppler_measurement(const RadarScan& scan, const RadarEgoResult& result,
                                           const RadarCalibration& radar);

}  // namespace twist::est
