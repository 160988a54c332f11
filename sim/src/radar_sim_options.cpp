// RadarSimOptions: presets, checks, and YAML reading and writing (one table of the scalar
// fields, below). The simulator itself is radar_sim.cpp.
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <fstream>
#include <map>
#include <ostream>
#include <sstream>
#include <variant>

#include "twist/error.h"
#include "twist/io/options.h"
#include "twist/sim/radar_sim.h"

namespace twist::sim {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;
using O = RadarSimOptions;

// One table of the scalar options: YAML reading and writing both walk it, so a new field is
// added in one place (noise and preset are handled beside it).
struct Field {
  const char* name;
  std::variant<double O::*, int O::*, bool O::*, std::uint64_t O::*> member;
};
const Field kFields[] = {
    {"index", &O::index},
    {"dims", &O::dims},
    {"rate_hz", &O::rate_hz},
    {"azimuth_fov_deg", &O::azimuth_fov_deg},
    {"elevation_fov_deg", &O::elevation_fov_deg},
    {"min_range", &O::min_range},
    {"max_range", &O::max_range},
    {"rays", &O::rays},
    {"spacing_deg", &O::spacing_deg},
    {"jitter", &O::jitter},
    {"geom_groups", &O::geom_groups},
    {"snr_ref_db", &O::snr_ref_db},
    {"range_exponent", &O::range_exponent},
    {"incidence_exponent", &O::incidence_exponent},
    {"snr_noise_db", &O::snr_noise_db},
    {"detection_model", &O::detection_model},
    {"snr_threshold_db", &O::snr_threshold_db},
    {"snr_slope_db", &O::snr_slope_db},
    {"pd_max", &O::pd_max},
    {"clutter_rate", &O::clutter_rate},
    {"clutter_max_range", &O::clutter_max_range},
    {"clutter_doppler", &O::clutter_doppler},
    {"clutter_snr_db", &O::clutter_snr_db},
    {"max_detections", &O::max_detections},
    {"cap_strongest", &O::cap_strongest},
    {"threads", &O::threads},
    {"seed", &O::seed},
};

void set_line(const YAML::Node& n, std::map<std::string, int>* lines, const std::string& key) {
  (*lines)[key] = n.Mark().line + 1;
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
  return o;
}

std::string RadarSimOptions::validate() const {
  auto bad = [](const char* f, const std::string& why) { return std::string(f) + ": " + why; };
  auto fin = [](double x) { return std::isfinite(x); };
  if (dims != 2 && dims != 3) return bad("dims", "must be 2 or 3, got " + std::to_string(dims));
  if (index < 0) return bad("index", "must be >= 0");
  if (!fin(rate_hz) || rate_hz <= 0) return bad("rate_hz", "must be > 0");
  if (!fin(azimuth_fov_deg) || azimuth_fov_deg <= 0 || azimuth_fov_deg > 180)
    return bad("azimuth_fov_deg", "must be in (0, 180]");
  if (!fin(elevation_fov_deg) || elevation_fov_deg < 0 || elevation_fov_deg > 90)
    return bad("elevation_fov_deg", "must be in [0, 90]");
  if (!fin(min_range) || min_range < 0) return bad("min_range", "must be >= 0");
  if (!fin(max_range) || max_range <= min_range) return bad("max_range", "must be > min_range");
  if (!fin(spacing_deg) || spacing_deg < 0) return bad("spacing_deg", "must be >= 0");
  if (spacing_deg <= 0 && (rays <= 0 || rays > 10000000))
    return bad("rays", "must be in [1, 1e7] (or set spacing_deg)");
  if (spacing_deg > 0) {
    const double n = std::ceil(2 * azimuth_fov_deg / spacing_deg) *
                     std::max(1.0, std::ceil(2 * std::sin(elevation_fov_deg * kDeg) /
                                             (spacing_deg * kDeg)));
    if (n > 1e7) return bad("spacing_deg", "gives more than 1e7 rays per scan");
  }
  if (geom_groups < 0 || geom_groups > 63) return bad("geom_groups", "must be a 6-bit mask");
  if (!fin(noise.range) || noise.range < 0) return bad("noise.range", "must be >= 0");
  if (!fin(noise.azimuth) || noise.azimuth < 0) return bad("noise.azimuth", "must be >= 0");
  if (!fin(noise.elevation) || noise.elevation < 0) return bad("noise.elevation", "must be >= 0");
  if (!fin(noise.doppler) || noise.doppler < 0) return bad("noise.doppler", "must be >= 0");
  if (!fin(snr_ref_db)) return bad("snr_ref_db", "must be finite");
  if (!fin(range_exponent) || range_exponent < 0) return bad("range_exponent", "must be >= 0");
  if (!fin(incidence_exponent) || incidence_exponent < 0)
    return bad("incidence_exponent", "must be >= 0");
  if (!fin(snr_noise_db) || snr_noise_db < 0) return bad("snr_noise_db", "must be >= 0");
  if (!fin(snr_threshold_db)) return bad("snr_threshold_db", "must be finite");
  if (!fin(snr_slope_db) || snr_slope_db < 0) return bad("snr_slope_db", "must be >= 0");
  if (!fin(pd_max) || pd_max < 0 || pd_max > 1) return bad("pd_max", "must be in [0, 1]");
  if (!fin(clutter_rate) || clutter_rate < 0 || clutter_rate > 1e6)
    return bad("clutter_rate", "must be in [0, 1e6]");
  if (!fin(clutter_max_range) || clutter_max_range <= min_range)
    return bad("clutter_max_range", "must be > min_range");
  if (!fin(clutter_doppler) || clutter_doppler < 0) return bad("clutter_doppler", "must be >= 0");
  if (!fin(clutter_snr_db) || clutter_snr_db < 0) return bad("clutter_snr_db", "must be >= 0");
  if (max_detections < 0) return bad("max_detections", "must be >= 0 (0: no cap)");
  if (threads < 0 || threads > 256) return bad("threads", "must be in [0, 256]");
  return {};
}

std::string RadarSimOptions::to_yaml() const {
  std::ostringstream os;
  for (const Field& f : kFields) {
    os << f.name << ": ";
    std::visit(
        [&](auto mp) {
          using T = std::decay_t<decltype(this->*mp)>;
          if constexpr (std::is_same_v<T, bool>)
            os << (this->*mp ? "true" : "false");
          else if constexpr (std::is_floating_point_v<T>)
            os << io::number_text(this->*mp);
          else
            os << this->*mp;
        },
        f.member);
    os << "\n";
  }
  os << "noise: {range: " << io::number_text(noise.range) << ", azimuth: " << io::number_text(noise.azimuth)
     << ", elevation: " << io::number_text(noise.elevation) << ", doppler: " << io::number_text(noise.doppler) << "}\n";
  return os.str();
}

std::ostream& operator<<(std::ostream& os, const RadarSimOptions& o) { return os << o.to_yaml(); }

RadarSimOptions RadarSimOptions::from_yaml_string(const std::string& text,
                                                  const std::string& name) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw InputError(name, e.mark.line + 1, "not YAML: " + e.msg);
  }
  RadarSimOptions o;
  if (!root || root.IsNull()) return o;
  if (!root.IsMap()) throw InputError(name, root.Mark().line + 1, "expected a map of options");

  std::map<std::string, int> lines;  // field -> line, to place validation errors
  if (const YAML::Node p = root["preset"]) {
    const std::string preset = p.IsScalar() ? p.Scalar() : "";
    if (preset == "none")
      o = none();
    else if (preset == "realistic")
      o = realistic();
    else
      throw InputError(name, p.Mark().line + 1,
                       "preset: expected 'none' or 'realistic', got '" + preset + "'");
  }
  for (const auto& kv : root) {
    const std::string key = kv.first.Scalar();
    const YAML::Node& val = kv.second;
    const long line = kv.first.Mark().line + 1;
    if (key == "preset") continue;
    try {
      if (key == "noise") {
        if (!val.IsMap()) throw InputError(name, line, "noise: expected a map");
        for (const auto& nv : val) {
          const std::string nk = nv.first.Scalar();
          double* dst = nk == "range"       ? &o.noise.range
                        : nk == "azimuth"   ? &o.noise.azimuth
                        : nk == "elevation" ? &o.noise.elevation
                        : nk == "doppler"   ? &o.noise.doppler
                                            : nullptr;
          if (!dst)
            throw InputError(name, nv.first.Mark().line + 1,
                             "unknown key 'noise." + nk +
                                 "' (expected range, azimuth, elevation, doppler)");
          *dst = nv.second.as<double>();
          set_line(nv.first, &lines, "noise." + nk);
        }
        continue;
      }
      const Field* f = nullptr;
      for (const Field& c : kFields)
        if (key == c.name) f = &c;
      if (!f) throw InputError(name, line, "unknown key '" + key + "'");
      if (!val.IsScalar()) throw InputError(name, line, key + ": expected a scalar");
      std::visit([&](auto mp) { o.*mp = val.as<std::decay_t<decltype(o.*mp)>>(); }, f->member);
      set_line(kv.first, &lines, key);
    } catch (const YAML::Exception& e) {
      throw InputError(name, line, key + ": bad value (" + e.msg + ")");
    }
  }
  const std::string err = o.validate();
  if (!err.empty()) {
    const auto it = lines.find(err.substr(0, err.find(':')));
    if (it != lines.end()) throw InputError(name, it->second, err);
    throw InputError(name, "", err);
  }
  return o;
}

RadarSimOptions RadarSimOptions::from_yaml_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path, "", "cannot open the radar options file");
  std::stringstream ss;
  ss << in.rdbuf();
  return from_yaml_string(ss.str(), path);
}

}  // namespace twist::sim
