// 4-D radar by ray casting in a MuJoCo scene (DESIGN sections 1 and 3, issue 7).
//
// One scan: rays over the field of view, uniform in azimuth and sin(elevation) (equal solid
// angle per ray), stratified with a per-scan jitter; `mj_ray` from the radar's origin,
// excluding the rig's body; the hit point in the radar frame S; its Doppler (range rate,
// positive receding) from the relative velocity of the hit point,
//   d = p_hat^T (u_S - v_S),   u_S = R_WS^T u_W,
// which is d = -p_hat^T v_S for a static point; an SNR from the radar equation with the
// incidence angle; detection with a probability from that SNR; noise in spherical coordinates;
// clutter false alarms with random Doppler; a cap on detections per scan; a 2-D mode.
// Radar artefacts (issue 17), each off in none(): a per-geom RCS offset on the SNR; multipath
// ghosts (the mirror image of what a specular bounce off a mirror geom reaches); merging of
// detections that share a resolution cell; Doppler folded into [-doppler_max, doppler_max).
// A Doppler scale error and bias (issue 20), 0 in both presets.
// Several radars on one rig are several RadarSimulator objects (each its own options, index
// and seed).
#pragma once

#include <cstdint>
#include <functional>
#include <iosfwd>
#include <string>
#include <vector>

#include <mujoco/mujoco.h>

#include "twist/calibration.h"
#include "twist/frames.h"
#include "twist/io/options_fwd.h"
#include "twist/types.h"

namespace twist::sim {

// A radar cross-section rule: geoms whose name or material name starts with `prefix` get
// `db` added to their SNR (the first matching rule applies; unmatched geoms 0 dB).
struct RadarRcsRule {
  std::string prefix;
  double db = 0.0;
};

struct RadarSimOptions {
  int index = 0;                   // written to RadarScan::radar (index into sequence radars)
  int dims = 3;                    // 3, or 2: automotive radar, output elevation 0 and z = 0
  double rate_hz = 20.0;           // scans per second (scan_times)
  double azimuth_fov_deg = 60.0;   // half-width: azimuth in [-a, +a]
  double elevation_fov_deg = 15.0; // half-width: elevation in [-e, +e]; 0 gives a planar fan
  double min_range = 0.2;          // m; closer hits are blind (and block the ray)
  double max_range = 300.0;        // m
  int rays = 8000;                 // rays per scan over the FoV (used when spacing_deg <= 0)
  double spacing_deg = 0.0;        // > 0: ray spacing in azimuth (and elevation at boresight)
  bool jitter = true;              // random position of each ray in its cell, new every scan
  int geom_groups = 0x3F;          // bit g set: geoms of MuJoCo group g are seen by the radar
  RadarNoise noise;                // 1-sigma: range m, azimuth / elevation rad, Doppler m/s

  // SNR (dB) of a hit at range r with incidence angle theta (radar equation):
  //   snr = snr_ref_db - 10 range_exponent log10(r / 1 m) + 10 incidence_exponent log10(cos theta)
  double snr_ref_db = 95.0;        // SNR of a normal-incidence hit at 1 m
  double range_exponent = 4.0;     // 4: point scatterer (radar equation); 2: beam-filling surface
  double incidence_exponent = 2.0; // backscatter falls as cos^k of the incidence angle
  double snr_noise_db = 0.0;       // 1-sigma fluctuation of the reported SNR
  // Detection: P_d = pd_max / (1 + exp(-(snr - snr_threshold_db) / snr_slope_db)).
  bool detection_model = true;     // false: every hit in range is detected (P_d = 1)
  double snr_threshold_db = 10.0;  // SNR with P_d = pd_max / 2
  double snr_slope_db = 2.0;       // width of the transition; 0: hard threshold
  double pd_max = 1.0;             // P_d far above the threshold

  // Clutter: a Poisson number of false alarms per scan, uniform over the FoV solid angle.
  double clutter_rate = 0.0;       // mean false alarms per scan
  double clutter_max_range = 50.0; // m; false-alarm range uniform in [min_range, this]
  double clutter_doppler = 10.0;   // m/s; false-alarm Doppler uniform in [-this, +this]
  double clutter_snr_db = 3.0;     // mean excess of a false alarm's SNR over the threshold

  // RCS: a per-geom SNR offset (dB), relative to the surface that snr_ref_db describes.
  std::vector<RadarRcsRule> rcs;   // first matching rule by geom or material name prefix

  // Multipath: a hit on a geom of multipath_groups is a mirror; the specular ray from it, if it
  // reaches a surface at r2, echoes back the same way and shows as the mirror image of that
  // point, along the first ray at range r1 + r2, with the image's range rate.
  int multipath_groups = 0;        // bit g set: geoms of MuJoCo group g act as mirrors; 0: off
  double multipath_loss_db = 10.0; // SNR of a ghost below that of a direct echo at r1 + r2

  // Resolution cells: detections (and ghosts) in one cell of (range, azimuth, elevation,
  // Doppler) are one peak: SNR-weighted mean (linear power) position and Doppler, the
  // strongest's SNR, geom and noise. A resolution of 0 does not split along that axis; all
  // four 0 (or range 0): no merging.
  double range_resolution = 0.0;        // m
  double azimuth_resolution_deg = 0.0;  // deg
  double elevation_resolution_deg = 0.0;// deg
  double doppler_resolution = 0.0;      // m/s (cells of the folded Doppler)

  // Doppler ambiguity: the reported Doppler is folded into [-doppler_max, doppler_max)
  // (modulo 2 doppler_max); the truth stays unfolded. 0: unambiguous.
  double doppler_max = 0.0;        // m/s

  // Doppler calibration error: every real echo (direct and ghost) reports
  // (1 + doppler_scale) d + doppler_bias of its true range rate d, before noise, merging and
  // folding; false alarms and the truth stay as they are. A scale is what an error of the
  // frequency reference (carrier, chirp slope or sampling clock) does: the Doppler shift is
  // converted with the nominal wavelength and chirp timing, so every range rate is off alike.
  double doppler_scale = 0.0;      // dimensionless; 0.01: 1 % too fast; 0: none
  double doppler_bias = 0.0;       // m/s; a constant offset (uncompensated phase drift between chirps)

  int max_detections = 0;          // cap per scan (real and clutter); 0: no cap
  bool cap_strongest = false;      // true: keep the highest SNR; false: a uniform random subset

  int threads = 1;                 // ray-casting threads (0: all cores); result is the same
  std::uint64_t seed = 1;          // the whole output is a function of (seed, scan number, scene)

  // No noise, no clutter, P_d = 1, no cap, no RCS, ghosts, merging, folding or Doppler scale
  // and bias: the geometry and Doppler are exact.
  static RadarSimOptions none();
  // After a Continental ARS548 (datasheet figures, rounded): +-60 deg azimuth, +-15 deg
  // elevation, 0.2-300 m, sigma range 0.15 m, azimuth 0.3 deg, elevation 0.5 deg, Doppler
  // 0.05 m/s, P_d up to 0.95, 20 false alarms per scan, at most 800 detections; RCS by
  // material, every surface a mirror with 12 dB loss, cells of 0.22 m x 1.2 deg x 2.3 deg x
  // 0.1 m/s, Doppler folded at 25 m/s (sources in radar_sim_options.cpp); no Doppler scale or
  // bias (a calibrated radar; set them to test their estimation).
  static RadarSimOptions realistic();

  static const io::Fields<RadarSimOptions>& fields();  // YAML keys, units, comments, checks
  // YAML with the field names above (noise: {range, azimuth, elevation, doppler}); a
  // `preset: none | realistic` gives the starting values. InputError "file:line: path.key: problem".
  static RadarSimOptions from_yaml(const YAML::Node& node, const std::string& source = "<yaml>",
                                   const std::string& path = "radar_sim");
  static RadarSimOptions from_yaml_file(const std::string& path);  // keys at the root
  std::string to_yaml() const;  // block YAML with comments, read back the same

  // Empty when valid, else "radar_sim.<field>: <problem>".
  std::string validate() const;
};

std::ostream& operator<<(std::ostream& os, const RadarSimOptions& o);

// The sequence.yaml description (DESIGN section 4) of a radar simulated with these options.
RadarCalibration radar_calibration(const RadarSimOptions& o, const std::string& name,
                                   const Pose& T_B_S, TimeNs time_offset_ns = 0);

// Model SNR (dB, before fluctuation) and detection probability, as the simulator uses them.
double radar_snr_db(const RadarSimOptions& o, double range, double cos_incidence);
double radar_detection_probability(const RadarSimOptions& o, double snr_db);

// The RCS offset (dB) of geom g under o.rcs.
double radar_rcs_db(const RadarSimOptions& o, const mjModel* m, int g);
// The Doppler the radar measures for a real echo of true range rate d (before noise and
// folding): (1 + doppler_scale) d + doppler_bias; exactly d when both are 0.
double radar_measured_doppler(const RadarSimOptions& o, double d);
// d folded into [-v_max, v_max) (unchanged for v_max <= 0).
double radar_fold_doppler(double d, double v_max);
// The resolution cell of a (range, azimuth, elevation, folded Doppler); equal cells merge.
struct RadarCell {
  long long r = 0, az = 0, el = 0, d = 0;
  bool operator<(const RadarCell& o) const;
  bool operator==(const RadarCell& o) const;
};
RadarCell radar_cell(const RadarSimOptions& o, double range, double azimuth, double elevation,
                     double doppler);
// True when o merges detections (range_resolution > 0).
bool radar_merges(const RadarSimOptions& o);

// Scan instants t_begin, t_begin + 1/rate, ... below t_end (rounded to ns from the start).
std::vector<TimeNs> radar_scan_times(const RadarSimOptions& o, TimeNs t_begin, TimeNs t_end);

// World velocity u_W of body `body_id` at world point p_W; return false to let the simulator
// use MuJoCo's (mj_objectVelocity for bodies with joints, 0 for static ones). Mocap bodies have
// no qvel: the world that scripts them supplies their velocity here. Called from one thread.
using BodyVelocityFn = std::function<bool(int body_id, const Vec3& p_W, Vec3* v_W)>;

// What the simulator knows about one detection (noise-free values), for tests and analysis.
struct RadarDetectionTruth {
  int geom = -1;           // geom hit (of a ghost: the geom mirrored); -1 for a false alarm
  int body = -1;           // its body; -1 for a false alarm
  bool ghost = false;      // a multipath ghost: the image of `geom` in mirror_geom
  int mirror_geom = -1;    // the mirror of a ghost; -1 otherwise
  int merged = 1;          // detections merged into this one (resolution cells)
  double range = 0;        // m
  double azimuth = 0;      // rad
  double elevation = 0;    // rad (of the ray, also in 2-D mode)
  double doppler = 0;      // m/s, true range rate: unfolded, without doppler_scale / doppler_bias
  double cos_incidence = 1;// |n^T ray|
  double snr_db = 0;       // model SNR before fluctuation (with RCS and multipath loss)
};

struct SimulatedScan {
  RadarScan scan;                          // what the radar reports
  std::vector<RadarDetectionTruth> truth;  // one per detection of `scan`, same order
  int rays = 0;           // rays cast
  int hits = 0;           // rays that hit a surface within [min_range, max_range]
  int missed = 0;         // hits not detected (detection model)
  int out_of_fov = 0;     // detections dropped because noise moved them out of the FoV / range
  int clutter = 0;        // false alarms generated (before the cap)
  int capped = 0;         // detections dropped by the cap
  int ghosts = 0;         // ghost echoes detected (before merging and the cap)
  int merged = 0;         // detections removed by merging into another of their cell
};

// State: the scan counter (each scan draws from its own stream of (seed, scan number)).
class RadarSimulator {
 public:
  // Throws InputError when options.validate() is not empty.
  explicit RadarSimulator(const RadarSimOptions& options);

  // One scan at time t (all rays at that instant). d must be current (mj_forward, or at least
  // mj_kinematics, mj_comPos and mj_comVel); it is only read. T_W_S: the radar's pose; v_S, w_S:
  // its twist in S (sensor_twist); w_S does not enter the range rate seen from S's origin and
  // is only checked. exclude_body: the rig's body (-1: none); its geoms are invisible to the
  // radar. Throws InputError on bad arguments.
  RadarScan scan(const mjModel* m, mjData* d, TimeNs t, const Pose& T_W_S, const Vec3& v_S,
                 const Vec3& w_S, int exclude_body, const BodyVelocityFn& body_vel = {});

  // The same scan with the truth of each detection and counters.
  SimulatedScan scan_detailed(const mjModel* m, mjData* d, TimeNs t, const Pose& T_W_S,
                              const Vec3& v_S, const Vec3& w_S, int exclude_body,
                              const BodyVelocityFn& body_vel = {});

  // Unit ray directions in S of scan number k (k = 0 is the first scan after construction).
  std::vector<Vec3> ray_directions(std::uint64_t k) const;

  const RadarSimOptions& options() const { return opt_; }
  std::uint64_t scans_done() const { return scans_; }

 private:
  RadarSimOptions opt_;
  int n_az_ = 0, n_el_ = 0;  // ray grid over (azimuth, sin elevation)
  std::uint64_t scans_ = 0;
};

}  // namespace twist::sim
