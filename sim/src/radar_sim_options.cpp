// RadarSimOptions: presets, checks, and YAML reading and writing (one table, below). The
// simulator itself is radar_sim.cpp.
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <ostream>
#include <sstream>

#include "twist/error.h"
#include "twist/io/options.h"
#include "twist/sim/radar_sim.h"

namespace twist::sim {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

const io::Fields<RadarNoise>& noise_fields() {
  using N = RadarNoise;
  static const io::Fields<N> f = io::Fields<N>()
      .value("range", &N::range, "m", "1-sigma range noise", io::ge(0))
      .value("azimuth", &N::azimuth, "rad", "1-sigma azimuth noise", io::ge(0))
      .value("elevation", &N::elevation, "rad", "1-sigma elevation noise", io::ge(0))
      .value("doppler", &N::doppler, "m/s", "1-sigma Doppler noise", io::ge(0));
  return f;
}

const io::Fields<RadarRcsRule>& rcs_fields() {
  using R = RadarRcsRule;
  static const io::Fields<R> f = io::Fields<R>()
      .value("prefix", &R::prefix, "", "geom or material name prefix")
      .value("db", &R::db, "dB", "added to the SNR of matching geoms", io::finite());
  return f;
}

// Rays of one scan with spacing_deg > 0: cells of `spacing` in azimuth times cells of equal
// sin(elevation) height.
double rays_of_spacing(const RadarSimOptions& o) {
  return std::ceil(2 * o.azimuth_fov_deg / o.spacing_deg) *
         std::max(1.0, std::ceil(2 * std::sin(o.elevation_fov_deg * kDeg) / (o.spacing_deg * kDeg)));
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Options

RadarSimOptions RadarSimOptions::none() {
  RadarSimOptions o;
  o.noise = RadarNoise{};
  o.snr_noise_db = 0;
  o.detection_model = false;
  o.clutter_rate = 0;
  o.max_detections = 0;
  o.rcs.clear();
  o.multipath_groups = 0;
  o.range_resolution = 0;
  o.azimuth_resolution_deg = 0;
  o.elevation_resolution_deg = 0;
  o.doppler_resolution = 0;
  o.doppler_max = 0;
  o.doppler_scale = 0;
  o.doppler_bias = 0;
  return o;
}

RadarSimOptions RadarSimOptions::realistic() {
  RadarSimOptions o;
  o.noise.range = 0.15;
  o.noise.azimuth = 0.3 * kDeg;
  o.noise.elevation = 0.5 * kDeg;
  o.noise.doppler = 0.05;
  o.snr_noise_db = 2.0;
  o.detection_model = true;
  o.pd_max = 0.95;
  o.clutter_rate = 20.0;
  o.max_detections = 800;
  // RCS relative to a building wall (what snr_ref_db describes), after 77 GHz backscatter
  // measurements: vehicles (corner-like metal) about 10 dB above it, vegetation about 5 dB and
  // asphalt about 10 dB below (before the incidence loss, which grazing ground adds). Names
  // are the materials of the shipped scenes.
  o.rcs = {{"car", 10.0}, {"truck", 10.0}, {"metal", 10.0}, {"grass", -5.0}, {"asphalt", -10.0}};
  // Multipath: the shipped scenes keep every geom in group 0; each surface is a mirror. The
  // loss stands for two specular bounces of about 6 dB each (concrete / asphalt at 77 GHz).
  o.multipath_groups = 1;
  o.multipath_loss_db = 12.0;
  // Resolution: range 0.22 m (the ARS548's near-range bandwidth); azimuth 1.2 deg and
  // elevation 2.3 deg, the ARS540 / 548 family's figures (Zuo Si Automotive Research, "Decoding
  // the Continental ARS540": 1.2 deg as designed in 2017, 1 deg later; 2.3 deg in elevation);
  // Doppler lambda / (2 T_frame) = 3.9 mm / (2 x 20 ms) = 0.1 m/s.
  o.range_resolution = 0.22;
  o.azimuth_resolution_deg = 1.2;
  o.elevation_resolution_deg = 2.3;
  o.doppler_resolution = 0.1;
  // Doppler ambiguity: the datasheet's -400..+200 km/h is after the firmware's de-aliasing over
  // several ramp configurations; one chirp sequence at 76.5 GHz (lambda 3.9 mm) with a ramp
  // repetition of 40 us is unambiguous over +-lambda / (4 T_r) = +-24.5 m/s: fold at 25 m/s,
  // a radar whose de-aliasing failed (or that reports a single ramp's Doppler).
  o.doppler_max = 25.0;
  // No Doppler scale or bias: the datasheet gives none, and the presets keep existing
  // sequences as they were; a test of their estimation sets them.
  o.doppler_scale = 0.0;
  o.doppler_bias = 0.0;
  return o;
}

const io::Fields<RadarSimOptions>& RadarSimOptions::fields() {
  using S = RadarSimOptions;
  static const io::Fields<S> f = io::Fields<S>()
      .preset("preset", {{"none", &S::none}, {"realistic", &S::realistic}})
      .value("index", &S::index, "", "written to each scan's radar column (index into sequence radars)", io::ge(0))
      .value("dims", &S::dims, "", "3, or 2: automotive radar (elevation 0, z = 0)", io::in(2, 3))
      .value("rate_hz", &S::rate_hz, "Hz", "scans per second", io::gt(0))
      .value("azimuth_fov_deg", &S::azimuth_fov_deg, "deg", "half-width of the azimuth field", io::in(0, 180, "(]"))
      .value("elevation_fov_deg", &S::elevation_fov_deg, "deg", "half-width of the elevation field (0: a fan)", io::in(0, 90))
      .value("min_range", &S::min_range, "m", "closer hits are blind (and block the ray)", io::ge(0))
      .value("max_range", &S::max_range, "m", "farthest hit", io::finite())
      .rule("max_range", [](const S& o) { return o.max_range > o.min_range; }, "must be > min_range")
      .value("rays", &S::rays, "", "rays per scan over the field (when spacing_deg is 0)")
      .value("spacing_deg", &S::spacing_deg, "deg", "> 0: ray spacing in azimuth (and elevation at boresight)", io::ge(0))
      .rule("rays", [](const S& o) { return o.spacing_deg > 0 || (o.rays >= 1 && o.rays <= 10000000); },
            "must be in [1, 1e7] (or set spacing_deg)")
      .rule("spacing_deg", [](const S& o) { return !(o.spacing_deg > 0) || rays_of_spacing(o) <= 1e7; },
            "gives more than 1e7 rays per scan")
      .value("jitter", &S::jitter, "", "random position of each ray in its cell, new every scan")
      .value("geom_groups", &S::geom_groups, "", "bit g set: geoms of MuJoCo group g are seen", io::in(0, 63))
      .section("noise", &S::noise, noise_fields(), "measurement noise")
      .value("snr_ref_db", &S::snr_ref_db, "dB", "SNR of a normal-incidence hit at 1 m", io::finite())
      .value("range_exponent", &S::range_exponent, "", "4: point scatterer; 2: beam-filling surface", io::ge(0))
      .value("incidence_exponent", &S::incidence_exponent, "", "backscatter falls as cos^k of the incidence", io::ge(0))
      .value("snr_noise_db", &S::snr_noise_db, "dB", "1-sigma fluctuation of the reported SNR", io::ge(0))
      .value("detection_model", &S::detection_model, "", "false: every hit in range is detected")
      .value("snr_threshold_db", &S::snr_threshold_db, "dB", "SNR with P_d = pd_max / 2", io::finite())
      .value("snr_slope_db", &S::snr_slope_db, "dB", "width of the transition; 0: hard threshold", io::ge(0))
      .value("pd_max", &S::pd_max, "", "P_d far above the threshold", io::in(0, 1))
      .value("clutter_rate", &S::clutter_rate, "", "mean false alarms per scan", io::in(0, 1e6))
      .value("clutter_max_range", &S::clutter_max_range, "m", "false-alarm range uniform in [min_range, this]", io::finite())
      .rule("clutter_max_range", [](const S& o) { return o.clutter_max_range > o.min_range; }, "must be > min_range")
      .value("clutter_doppler", &S::clutter_doppler, "m/s", "false-alarm Doppler uniform in [-this, this]", io::ge(0))
      .value("clutter_snr_db", &S::clutter_snr_db, "dB", "mean excess of a false alarm's SNR over the threshold", io::ge(0))
      .list<RadarRcsRule>("rcs", &S::rcs, rcs_fields(), [] { return RadarRcsRule{}; }, "SNR offsets by geom or material name prefix (first match)")
      .value("multipath_groups", &S::multipath_groups, "", "bit g set: geoms of group g are mirrors (ghosts); 0: off", io::in(0, 63))
      .value("multipath_loss_db", &S::multipath_loss_db, "dB", "SNR of a ghost below a direct echo at its range", io::ge(0))
      .value("range_resolution", &S::range_resolution, "m", "resolution cell in range; 0: no merging", io::ge(0))
      .value("azimuth_resolution_deg", &S::azimuth_resolution_deg, "deg", "resolution cell in azimuth; 0: not split", io::ge(0))
      .value("elevation_resolution_deg", &S::elevation_resolution_deg, "deg", "resolution cell in elevation; 0: not split", io::ge(0))
      .value("doppler_resolution", &S::doppler_resolution, "m/s", "resolution cell in (folded) Doppler; 0: not split", io::ge(0))
      .value("doppler_max", &S::doppler_max, "m/s", "Doppler folded into [-this, this); 0: unambiguous", io::ge(0))
      .value("doppler_scale", &S::doppler_scale, "", "real echoes report (1 + this) d + doppler_bias (frequency reference error); 0: none", io::gt(-1))
      .value("doppler_bias", &S::doppler_bias, "m/s", "constant Doppler offset of real echoes; 0: none", io::finite())
      .value("max_detections", &S::max_detections, "", "cap per scan (real and clutter); 0: no cap", io::ge(0))
      .value("cap_strongest", &S::cap_strongest, "", "true: keep the highest SNR; false: a random subset")
      .value("threads", &S::threads, "", "ray-casting threads (0: all cores); the result is the same", io::in(0, 256))
      .value("seed", &S::seed, "", "the output is a function of (seed, scan number, scene)");
  return f;
}

std::string RadarSimOptions::validate() const { return fields().problem(*this, "radar_sim"); }

std::string RadarSimOptions::to_yaml() const {
  std::ostringstream os;
  fields().print(os, *this);
  return os.str();
}

std::ostream& operator<<(std::ostream& os, const RadarSimOptions& o) { return os << o.to_yaml(); }

RadarSimOptions RadarSimOptions::from_yaml(const YAML::Node& node, const std::string& source, const std::string& path) {
  return io::read_options(fields(), node, source, path);
}

RadarSimOptions RadarSimOptions::from_yaml_file(const std::string& path) {
  RadarSimOptions o;
  io::read_options_file(fields(), path, o);
  return o;
}

}  // namespace twist::sim
