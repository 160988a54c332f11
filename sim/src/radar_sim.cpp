#include "twist/sim/radar_sim.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <numeric>
#include <ostream>
#include <random>
#include <sstream>
#include <thread>
#include <variant>

#include "twist/error.h"
#include "twist/io/options.h"
#include "twist/random.h"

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

// splitmix64 as a counter-based generator, so that a ray's jitter and noise depend on
// (seed, scan, ray) only, whatever thread handles the ray.
constexpr std::uint64_t mix(std::uint64_t x) { return splitmix64(x); }
double unit_from(std::uint64_t h) { return static_cast<double>(h >> 11) * 0x1.0p-53; }

// The random stream of one ray: uniforms in [0, 1) and standard normals (Marsaglia's polar
// method: no trigonometry, both values of a pair used).
class RayRng {
 public:
  explicit RayRng(std::uint64_t key) : s_(key) {}
  double uniform() { return unit_from(mix(s_++)); }
  double gauss() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    double x, y, q;
    do {
      x = 2.0 * uniform() - 1.0;
      y = 2.0 * uniform() - 1.0;
      q = x * x + y * y;
    } while (q >= 1.0 || q == 0.0);
    const double f = std::sqrt(-2.0 * std::log(q) / q);
    spare_ = y * f;
    has_spare_ = true;
    return x * f;
  }

 private:
  std::uint64_t s_;
  double spare_ = 0;
  bool has_spare_ = false;
};

bool finite(const Vec3& v) { return v.allFinite(); }

// Ray grid over the rectangle (azimuth in [-A, A]) x (s = sin elevation in [-S, S]): equal
// cells there are equal solid angles (dOmega = d(azimuth) d(sin elevation)).
void grid_size(const O& o, int* n_az, int* n_el) {
  const double a_ext = 2.0 * o.azimuth_fov_deg * kDeg;
  const double s_ext = 2.0 * std::sin(o.elevation_fov_deg * kDeg);
  if (o.spacing_deg > 0) {
    const double sp = o.spacing_deg * kDeg;
    *n_az = std::max(1, static_cast<int>(std::ceil(a_ext / sp - 1e-9)));
    // d(sin el)/d(el) = 1 at boresight: the same spacing in s there.
    *n_el = s_ext > 0 ? std::max(1, static_cast<int>(std::ceil(s_ext / sp - 1e-9))) : 1;
    return;
  }
  if (s_ext <= 0) {
    *n_az = o.rays;
    *n_el = 1;
    return;
  }
  // Square cells: n_az / n_el = a_ext / s_ext, n_az n_el = rays.
  *n_az = std::max(1, static_cast<int>(std::lround(std::sqrt(o.rays * a_ext / s_ext))));
  *n_el = std::max(1, static_cast<int>(std::lround(static_cast<double>(o.rays) / *n_az)));
}

struct RayAngles {
  std::vector<double> az, el;
  std::vector<Vec3> dir;  // unit, in S
};

Vec3 direction(double az, double el) {
  const double ce = std::cos(el);
  return Vec3(ce * std::cos(az), ce * std::sin(az), std::sin(el));
}

RayAngles angles_of_scan(const O& o, int n_az, int n_el, std::uint64_t k) {
  const double A = o.azimuth_fov_deg * kDeg;
  const double S = std::sin(o.elevation_fov_deg * kDeg);
  const std::uint64_t scan_key = mix(mix(o.seed) ^ mix(k + 0x51ED27ULL));
  RayAngles r;
  r.az.resize(static_cast<std::size_t>(n_az) * n_el);
  r.el.resize(r.az.size());
  r.dir.resize(r.az.size());
  for (int j = 0; j < n_el; ++j) {
    for (int i = 0; i < n_az; ++i) {
      const std::size_t idx = static_cast<std::size_t>(j) * n_az + i;
      double u1 = 0.5, u2 = 0.5;
      if (o.jitter) {
        const std::uint64_t h = mix(scan_key ^ mix(2 * idx));
        u1 = unit_from(h);
        u2 = unit_from(mix(h ^ 0xA5A5A5A5ULL));
      }
      r.az[idx] = -A + (i + u1) * (2.0 * A / n_az);
      const double s = -S + (j + u2) * (2.0 * S / n_el);
      r.el[idx] = std::asin(std::clamp(s, -1.0, 1.0));
      r.dir[idx] = direction(r.az[idx], r.el[idx]);
    }
  }
  return r;
}

// |n^T ray| at a hit on geom g. The normal comes from the geom's shape in its own frame
// (MuJoCo 2.2's mj_ray returns no normal); meshes and height fields take it from two more rays
// offset across the beam: n = (p1 - p) x (p2 - p).
double cos_incidence(const mjModel* m, const mjData* d, int g, const Vec3& origin,
                     const Vec3& dir, double dist) {
  const Vec3 p = origin + dist * dir;
  const Eigen::Map<const Eigen::Matrix<mjtNum, 3, 3, Eigen::RowMajor>> R(d->geom_xmat + 9 * g);
  const Eigen::Map<const Vec3> pos(d->geom_xpos + 3 * g);
  const mjtNum* size = m->geom_size + 3 * g;
  const Vec3 pl = R.transpose() * (p - pos);
  Vec3 nl;
  switch (m->geom_type[g]) {
    case mjGEOM_PLANE:
      nl = Vec3::UnitZ();
      break;
    case mjGEOM_SPHERE:
      nl = pl;
      break;
    case mjGEOM_ELLIPSOID:  // gradient of sum (x_i / s_i)^2
      nl = Vec3(pl.x() / (size[0] * size[0]), pl.y() / (size[1] * size[1]),
                pl.z() / (size[2] * size[2]));
      break;
    case mjGEOM_BOX: {  // the face the point lies on: largest |x_i| / s_i
      int i = 0;
      double best = -1;
      for (int a = 0; a < 3; ++a) {
        const double f = std::abs(pl[a]) / size[a];
        if (f > best) best = f, i = a;
      }
      nl = Vec3::Zero();
      nl[i] = pl[i] >= 0 ? 1.0 : -1.0;
      break;
    }
    case mjGEOM_CAPSULE:  // away from the nearest point of the axis segment
      nl = pl - Vec3(0, 0, std::clamp(pl.z(), -size[1], size[1]));
      break;
    case mjGEOM_CYLINDER: {
      const double rho = std::hypot(pl.x(), pl.y());
      if (std::abs(size[0] - rho) < std::abs(size[1] - std::abs(pl.z())))
        nl = Vec3(pl.x(), pl.y(), 0);
      else
        nl = Vec3(0, 0, pl.z() >= 0 ? 1.0 : -1.0);
      break;
    }
    case mjGEOM_MESH:
    case mjGEOM_HFIELD: {
      const Vec3 e1 = dir.unitOrthogonal();
      const Vec3 e2 = dir.cross(e1);
      const double eps = 1e-4 * std::max(1.0, dist);
      Vec3 q[2];
      const Vec3 e[2] = {e1, e2};
      for (int k = 0; k < 2; ++k) {
        const Vec3 o = origin + eps * e[k];
        const double t = m->geom_type[g] == mjGEOM_MESH ? mj_rayMesh(m, d, g, o.data(), dir.data())
                                                        : mj_rayHfield(m, d, g, o.data(), dir.data());
        if (t < 0) return 1.0;  // beam edge: no neighbour to take a normal from
        q[k] = o + t * dir;
      }
      const Vec3 n = (q[0] - p).cross(q[1] - p);
      const double nn = n.norm();
      return nn > 0 ? std::min(1.0, std::abs(n.dot(dir)) / nn) : 1.0;
    }
    default:
      return 1.0;
  }
  const double nn = nl.norm();
  if (!(nn > 0)) return 1.0;
  return std::min(1.0, std::abs((R * nl).dot(dir)) / nn);
}

struct RayHit {
  double dist = -1;  // < 0: no hit in range
  int geom = -1;
  double cos_inc = 1;
  Vec3 u_W = Vec3::Zero();  // world velocity of the hit point (MuJoCo's or the world's)
};

enum class RayOutcome : std::uint8_t { kNone, kMissed, kOutOfFov, kDetected };

struct RayDetection {
  RayOutcome outcome = RayOutcome::kNone;
  double r = 0, az = 0, el = 0, doppler = 0, snr_db = 0;  // as reported (noisy)
  RadarDetectionTruth truth;
};

// fn(i0, i1) over [0, n) in contiguous slices, one per thread.
template <class Fn>
void parallel_for(std::size_t n, unsigned threads, const Fn& fn) {
  const unsigned nt =
      static_cast<unsigned>(std::min<std::size_t>(threads, std::max<std::size_t>(1, n / 256)));
  if (nt <= 1) {
    fn(std::size_t{0}, n);
    return;
  }
  std::vector<std::thread> pool;
  const std::size_t chunk = (n + nt - 1) / nt;
  for (unsigned j = 1; j < nt; ++j)
    pool.emplace_back(fn, std::min(n, j * chunk), std::min(n, (j + 1) * chunk));
  fn(std::size_t{0}, std::min(n, chunk));
  for (auto& th : pool) th.join();
}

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

// ---------------------------------------------------------------------------------------------
// Free functions

RadarCalibration radar_calibration(const RadarSimOptions& o, const std::string& name,
                                   const Pose& T_B_S, TimeNs time_offset_ns) {
  RadarCalibration c;
  c.name = name;
  c.dims = o.dims;
  c.T_B_S = T_B_S;
  c.time_offset_ns = time_offset_ns;
  c.noise = o.noise;
  if (o.dims == 2) c.noise.elevation = 0;
  return c;
}

double radar_snr_db(const RadarSimOptions& o, double range, double cos_incidence) {
  const double r = std::max(range, 1e-6);
  const double c = std::clamp(cos_incidence, 1e-12, 1.0);
  return o.snr_ref_db - 10.0 * o.range_exponent * std::log10(r) +
         10.0 * o.incidence_exponent * std::log10(c);
}

double radar_detection_probability(const RadarSimOptions& o, double snr_db) {
  if (!o.detection_model) return 1.0;
  if (o.snr_slope_db <= 0) return snr_db >= o.snr_threshold_db ? o.pd_max : 0.0;
  return o.pd_max / (1.0 + std::exp(-(snr_db - o.snr_threshold_db) / o.snr_slope_db));
}

std::vector<TimeNs> radar_scan_times(const RadarSimOptions& o, TimeNs t_begin, TimeNs t_end) {
  if (!std::isfinite(o.rate_hz) || o.rate_hz <= 0)
    throw InputError("RadarSimOptions", "", "rate_hz: must be > 0");
  std::vector<TimeNs> t;
  for (std::int64_t k = 0;; ++k) {
    const TimeNs tk = t_begin + s_to_ns(static_cast<double>(k) / o.rate_hz);
    if (tk >= t_end) break;
    t.push_back(tk);
  }
  return t;
}

// ---------------------------------------------------------------------------------------------
// Simulator

RadarSimulator::RadarSimulator(const RadarSimOptions& options) : opt_(options) {
  const std::string err = opt_.validate();
  if (!err.empty()) throw InputError("RadarSimOptions", "", err);
  grid_size(opt_, &n_az_, &n_el_);
}

std::vector<Vec3> RadarSimulator::ray_directions(std::uint64_t k) const {
  return angles_of_scan(opt_, n_az_, n_el_, k).dir;
}

RadarScan RadarSimulator::scan(const mjModel* m, mjData* d, TimeNs t, const Pose& T_W_S,
                               const Vec3& v_S, const Vec3& w_S, int exclude_body,
                               const BodyVelocityFn& body_vel) {
  return scan_detailed(m, d, t, T_W_S, v_S, w_S, exclude_body, body_vel).scan;
}

SimulatedScan RadarSimulator::scan_detailed(const mjModel* m, mjData* d, TimeNs t,
                                            const Pose& T_W_S, const Vec3& v_S, const Vec3& w_S,
                                            int exclude_body, const BodyVelocityFn& body_vel) {
  const char* who = "RadarSimulator::scan";
  if (!m || !d) throw InputError(who, "", "null mjModel or mjData");
  if (exclude_body < -1 || exclude_body >= m->nbody)
    throw InputError(who, "", "exclude_body " + std::to_string(exclude_body) +
                                  " is not a body of the model (nbody " +
                                  std::to_string(m->nbody) + ", -1 for none)");
  if (!finite(T_W_S.t) || !T_W_S.q.coeffs().allFinite() ||
      std::abs(T_W_S.q.norm() - 1.0) > 1e-6)
    throw InputError(who, "", "T_W_S is not a finite pose with a unit quaternion");
  if (!finite(v_S) || !finite(w_S)) throw InputError(who, "", "v_S or w_S is not finite");

  const std::uint64_t k = scans_++;
  const RayAngles ang = angles_of_scan(opt_, n_az_, n_el_, k);
  const std::size_t n = ang.az.size();
  const Mat3 R_WS = T_W_S.R();
  const Vec3 origin = T_W_S.t;

  // MuJoCo's 6-D velocity of each body at its inertial frame xipos, world axes: (w, v).
  // A point p of the body moves at v + w x (p - xipos); static bodies give exact zeros.
  std::vector<mjtNum> bvel(6 * static_cast<std::size_t>(m->nbody), 0.0);
  for (int b = 1; b < m->nbody; ++b) mj_objectVelocity(m, d, mjOBJ_BODY, b, &bvel[6 * b], 0);

  mjtByte groups[mjNGROUP];
  for (int g = 0; g < mjNGROUP; ++g) groups[g] = (opt_.geom_groups >> g) & 1;

  const unsigned threads = opt_.threads == 0
                              ? std::max(1u, std::thread::hardware_concurrency())
                              : static_cast<unsigned>(opt_.threads);

  // 1. Geometry, in parallel: hit, incidence, MuJoCo's velocity of the hit point.
  std::vector<RayHit> hits(n);
  parallel_for(n, threads, [&](std::size_t i0, std::size_t i1) {
    for (std::size_t i = i0; i < i1; ++i) {
      const Vec3 dir_W = R_WS * ang.dir[i];
      int g = -1;
      const double dist =
          mj_ray(m, d, origin.data(), dir_W.data(), groups, 1, exclude_body, &g);
      if (dist < 0 || g < 0 || dist < opt_.min_range || dist > opt_.max_range) continue;
      RayHit& h = hits[i];
      h.dist = dist;
      h.geom = g;
      h.cos_inc = cos_incidence(m, d, g, origin, dir_W, dist);
      const int b = m->geom_bodyid[g];
      const Eigen::Map<const Vec3> w(&bvel[6 * b]), v(&bvel[6 * b + 3]);
      const Eigen::Map<const Vec3> c(d->xipos + 3 * b);
      h.u_W = v + w.cross(origin + dist * dir_W - c);
    }
  });

  // 2. The world's velocities (mocap bodies), serially: body_vel need not be thread-safe.
  if (body_vel) {
    for (std::size_t i = 0; i < n; ++i) {
      RayHit& h = hits[i];
      if (h.dist < 0) continue;
      const int body = m->geom_bodyid[h.geom];
      Vec3 supplied;
      if (!body_vel(body, origin + h.dist * (R_WS * ang.dir[i]), &supplied)) continue;
      if (!finite(supplied))
        throw InputError(who, "", "body_vel gave a non-finite velocity for body " +
                                      std::to_string(body));
      h.u_W = supplied;
    }
  }

  // 3. Doppler, detection and noise, in parallel; each ray draws from its own stream.
  const double A = opt_.azimuth_fov_deg * kDeg;
  const double E = opt_.elevation_fov_deg * kDeg;
  const bool planar = opt_.dims == 2;
  const std::uint64_t noise_key = mix(mix(opt_.seed + 0x7A3D) ^ mix(k));
  const Mat3 R_SW = R_WS.transpose();
  std::vector<RayDetection> det(n);
  parallel_for(n, threads, [&](std::size_t i0, std::size_t i1) {
    for (std::size_t i = i0; i < i1; ++i) {
      const RayHit& h = hits[i];
      if (h.dist < 0) continue;
      RayDetection& o = det[i];
      RadarDetectionTruth& tr = o.truth;
      tr.geom = h.geom;
      tr.body = m->geom_bodyid[h.geom];
      tr.range = h.dist;
      tr.azimuth = ang.az[i];
      tr.elevation = ang.el[i];
      // Range rate of the hit point: d = p_hat^T (u_S - v_S) (DESIGN section 1).
      tr.doppler = ang.dir[i].dot(R_SW * h.u_W - v_S);
      tr.cos_incidence = h.cos_inc;
      tr.snr_db = radar_snr_db(opt_, h.dist, h.cos_inc);
      RayRng rng(mix(noise_key ^ mix(i)));
      if (opt_.detection_model && !(rng.uniform() < radar_detection_probability(opt_, tr.snr_db))) {
        o.outcome = RayOutcome::kMissed;
        continue;
      }
      o.r = tr.range + opt_.noise.range * rng.gauss();
      o.az = tr.azimuth + opt_.noise.azimuth * rng.gauss();
      o.el = planar ? 0.0 : tr.elevation + opt_.noise.elevation * rng.gauss();
      o.doppler = tr.doppler + opt_.noise.doppler * rng.gauss();
      o.snr_db = tr.snr_db + opt_.snr_noise_db * rng.gauss();
      // A radar reports nothing outside its field of view and range gates.
      const bool inside = std::abs(o.az) <= A && std::abs(o.el) <= E && o.r >= opt_.min_range &&
                          o.r <= opt_.max_range;
      o.outcome = inside ? RayOutcome::kDetected : RayOutcome::kOutOfFov;
    }
  });

  // 4. Collect in ray order; then false alarms and the cap from the scan's own stream.
  SimulatedScan out;
  out.rays = static_cast<int>(n);
  std::vector<const RayDetection*> keep;
  for (std::size_t i = 0; i < n; ++i) {
    const RayDetection& o = det[i];
    if (o.outcome == RayOutcome::kNone) continue;
    ++out.hits;
    if (o.outcome == RayOutcome::kMissed) ++out.missed;
    if (o.outcome == RayOutcome::kOutOfFov) ++out.out_of_fov;
    if (o.outcome == RayOutcome::kDetected) keep.push_back(&o);
  }
  std::mt19937_64 rng(mix(mix(opt_.seed) ^ mix(k)));
  std::uniform_real_distribution<double> unif(0.0, 1.0);

  // False alarms: uniform over the FoV solid angle and the clutter range, random Doppler.
  std::vector<RayDetection> clutter;
  if (opt_.clutter_rate > 0) {
    out.clutter = std::poisson_distribution<int>(opt_.clutter_rate)(rng);
    clutter.resize(static_cast<std::size_t>(out.clutter));
    const double S = std::sin(E);
    const double r_hi = std::min(opt_.clutter_max_range, opt_.max_range);
    for (RayDetection& c : clutter) {
      RadarDetectionTruth& tr = c.truth;
      tr.azimuth = A * (2 * unif(rng) - 1);
      tr.elevation = std::asin(S * (2 * unif(rng) - 1));
      tr.range = opt_.min_range + (r_hi - opt_.min_range) * unif(rng);
      tr.doppler = opt_.clutter_doppler * (2 * unif(rng) - 1);
      tr.snr_db = opt_.snr_threshold_db - opt_.clutter_snr_db * std::log1p(-unif(rng));
      c.r = tr.range, c.az = tr.azimuth, c.el = tr.elevation, c.doppler = tr.doppler;
      c.snr_db = tr.snr_db;
    }
    for (const RayDetection& c : clutter) keep.push_back(&c);
  }

  // Cap: keep max_detections, the strongest or a uniform subset, in their original order.
  const std::size_t cap = static_cast<std::size_t>(opt_.max_detections);
  const std::size_t nd = keep.size();
  if (cap > 0 && nd > cap) {
    std::vector<std::size_t> idx(nd);
    std::iota(idx.begin(), idx.end(), 0);
    if (opt_.cap_strongest) {
      std::stable_sort(idx.begin(), idx.end(), [&](std::size_t a, std::size_t b) {
        return keep[a]->snr_db > keep[b]->snr_db;
      });
    } else {
      for (std::size_t j = 0; j < cap; ++j)
        std::swap(idx[j], idx[j + std::uniform_int_distribution<std::size_t>(0, nd - 1 - j)(rng)]);
    }
    idx.resize(cap);
    std::sort(idx.begin(), idx.end());
    std::vector<const RayDetection*> kept(cap);
    for (std::size_t j = 0; j < cap; ++j) kept[j] = keep[idx[j]];
    keep.swap(kept);
    out.capped = static_cast<int>(nd - cap);
  }

  out.scan.t = t;
  out.scan.radar = opt_.index;
  out.scan.points.reserve(keep.size());
  out.scan.doppler.reserve(keep.size());
  out.scan.snr_db.reserve(keep.size());
  out.truth.reserve(keep.size());
  for (const RayDetection* o : keep) {
    out.scan.points.push_back(o->r * direction(o->az, planar ? 0.0 : o->el));
    out.scan.doppler.push_back(o->doppler);
    out.scan.snr_db.push_back(o->snr_db);
    out.truth.push_back(o->truth);
  }
  return out;
}

}  // namespace twist::sim
