#include "twist/sim/radar_sim.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numeric>
#include <random>
#include <thread>
#include <tuple>

#include "twist/error.h"
#include "twist/random.h"

namespace twist::sim {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;
using O = RadarSimOptions;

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

// The unit surface normal (world, either sign) at a hit on geom g; zero where there is none to
// take (the beam edge of a mesh). The normal comes from the geom's shape in its own frame
// (MuJoCo 2.2's mj_ray returns no normal); meshes and height fields take it from two more rays
// offset across the beam: n = (p1 - p) x (p2 - p).
Vec3 surface_normal(const mjModel* m, const mjData* d, int g, const Vec3& origin,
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
        if (t < 0) return Vec3::Zero();  // beam edge: no neighbour to take a normal from
        q[k] = o + t * dir;
      }
      const Vec3 n = (q[0] - p).cross(q[1] - p);
      const double nn = n.norm();
      return nn > 0 ? Vec3(n / nn) : Vec3::Zero();
    }
    default:
      return Vec3::Zero();
  }
  const double nn = nl.norm();
  if (!(nn > 0)) return Vec3::Zero();
  return R * nl / nn;
}

// |n^T ray| for a normal from surface_normal (1 where there is none).
double cos_of(const Vec3& n, const Vec3& dir) {
  return n.isZero() ? 1.0 : std::min(1.0, std::abs(n.dot(dir)));
}

struct RayHit {
  double dist = -1;  // < 0: no hit in range
  int geom = -1;
  double cos_inc = 1;
  Vec3 u_W = Vec3::Zero();  // world velocity of the hit point (MuJoCo's or the world's)
  // Multipath: the specular ray from a mirror hit reaches geom2 at dist2 (< 0: no ghost).
  Vec3 n_W = Vec3::Zero();   // the mirror's unit normal
  double dist2 = -1;
  int geom2 = -1;
  double cos_inc2 = 1;       // incidence of the specular ray on geom2
  Vec3 p2_W = Vec3::Zero();  // the point it reaches
  Vec3 u2_W = Vec3::Zero();  // that point's world velocity
};

enum class RayOutcome : std::uint8_t { kNone, kMissed, kDetected };

struct RayDetection {
  RayOutcome outcome = RayOutcome::kNone;
  double r = 0, az = 0, el = 0, doppler = 0, snr_db = 0;  // as reported (noisy, folded)
  double nr = 0, naz = 0, nel = 0, nd = 0, nsnr = 0;      // the noise drawn for it
  RadarDetectionTruth truth;
};

// The reported values of a detection from its truth and noise; false when outside the field
// of view or range gates (a radar reports nothing there).
bool report(const RadarSimOptions& opt, RayDetection& o) {
  const double A = opt.azimuth_fov_deg * kDeg;
  const double E = opt.elevation_fov_deg * kDeg;
  const RadarDetectionTruth& tr = o.truth;
  o.r = tr.range + o.nr;
  o.az = tr.azimuth + o.naz;
  o.el = opt.dims == 2 ? 0.0 : tr.elevation + o.nel;
  o.doppler = radar_fold_doppler(radar_measured_doppler(opt, tr.doppler) + o.nd, opt.doppler_max);
  o.snr_db = tr.snr_db + o.nsnr;
  return std::abs(o.az) <= A && std::abs(o.el) <= E && o.r >= opt.min_range &&
         o.r <= opt.max_range;
}

// Draws the detection and noise of o (truth set) from rng; false when not detected.
bool draw(const RadarSimOptions& opt, RayRng& rng, RayDetection& o) {
  if (opt.detection_model && !(rng.uniform() < radar_detection_probability(opt, o.truth.snr_db)))
    return false;
  o.nr = opt.noise.range * rng.gauss();
  o.naz = opt.noise.azimuth * rng.gauss();
  o.nel = opt.dims == 2 ? 0.0 : opt.noise.elevation * rng.gauss();
  o.nd = opt.noise.doppler * rng.gauss();
  o.nsnr = opt.snr_noise_db * rng.gauss();
  return true;
}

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

}  // namespace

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

double radar_rcs_db(const RadarSimOptions& o, const mjModel* m, int g) {
  if (o.rcs.empty() || !m || g < 0 || g >= m->ngeom) return 0.0;
  const char* name = mj_id2name(m, mjOBJ_GEOM, g);
  const int mat = m->geom_matid[g];
  const char* mat_name = mat >= 0 ? mj_id2name(m, mjOBJ_MATERIAL, mat) : nullptr;
  auto starts = [](const char* s, const std::string& p) {
    return s && std::strncmp(s, p.c_str(), p.size()) == 0;
  };
  for (const RadarRcsRule& rule : o.rcs)
    if (starts(name, rule.prefix) || starts(mat_name, rule.prefix)) return rule.db;
  return 0.0;
}

double radar_measured_doppler(const RadarSimOptions& o, double d) {
  // Both 0: d itself (not 1.0 * d + 0.0, which turns -0 into +0), so that sequences without a
  // Doppler error keep their bytes.
  if (o.doppler_scale == 0.0 && o.doppler_bias == 0.0) return d;
  return (1.0 + o.doppler_scale) * d + o.doppler_bias;
}

double radar_fold_doppler(double d, double v_max) {
  if (!(v_max > 0)) return d;
  const double f = d - 2.0 * v_max * std::floor((d + v_max) / (2.0 * v_max));
  return f >= v_max ? f - 2.0 * v_max : f;  // rounding at the upper edge
}

bool RadarCell::operator<(const RadarCell& o) const {
  return std::tie(r, az, el, d) < std::tie(o.r, o.az, o.el, o.d);
}
bool RadarCell::operator==(const RadarCell& o) const {
  return std::tie(r, az, el, d) == std::tie(o.r, o.az, o.el, o.d);
}

bool radar_merges(const RadarSimOptions& o) { return o.range_resolution > 0; }

RadarCell radar_cell(const RadarSimOptions& o, double range, double azimuth, double elevation,
                     double doppler) {
  auto bin = [](double x, double res) {
    return res > 0 ? static_cast<long long>(std::floor(x / res)) : 0LL;
  };
  RadarCell c;
  c.r = bin(range, o.range_resolution);
  c.az = bin(azimuth, o.azimuth_resolution_deg * kDeg);
  c.el = o.dims == 2 ? 0 : bin(elevation, o.elevation_resolution_deg * kDeg);
  c.d = bin(radar_fold_doppler(doppler, o.doppler_max), o.doppler_resolution);
  return c;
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

namespace {

// Steps 1 and 2 of a scan: each ray's hit (distance, geom, incidence) and the velocity of the
// hit point in W, MuJoCo's or the world's (body_vel) where it supplies one.
std::vector<RayHit> cast_rays(const mjModel* m, mjData* d, const RadarSimOptions& opt,
                              const RayAngles& ang, const Mat3& R_WS, const Vec3& origin,
                              int exclude_body, unsigned threads, const BodyVelocityFn& body_vel,
                              const char* who) {
  const std::size_t n = ang.az.size();
  // MuJoCo's 6-D velocity of each body at its inertial frame xipos, world axes: (w, v).
  // A point p of the body moves at v + w x (p - xipos); static bodies give exact zeros.
  std::vector<mjtNum> bvel(6 * static_cast<std::size_t>(m->nbody), 0.0);
  for (int b = 1; b < m->nbody; ++b) mj_objectVelocity(m, d, mjOBJ_BODY, b, &bvel[6 * b], 0);

  mjtByte groups[mjNGROUP];
  for (int g = 0; g < mjNGROUP; ++g) groups[g] = (opt.geom_groups >> g) & 1;

  auto point_velocity = [&](int b, const Vec3& p_W) -> Vec3 {
    const Eigen::Map<const Vec3> w(&bvel[6 * b]), v(&bvel[6 * b + 3]);
    const Eigen::Map<const Vec3> c(d->xipos + 3 * b);
    return v + w.cross(p_W - c);
  };

  // 1. Geometry, in parallel: hit, incidence, MuJoCo's velocity of the hit point; the
  // specular ray of a mirror hit.
  std::vector<RayHit> hits(n);
  parallel_for(n, threads, [&](std::size_t i0, std::size_t i1) {
    for (std::size_t i = i0; i < i1; ++i) {
      const Vec3 dir_W = R_WS * ang.dir[i];
      int g = -1;
      const double dist =
          mj_ray(m, d, origin.data(), dir_W.data(), groups, 1, exclude_body, &g);
      if (dist < 0 || g < 0 || dist < opt.min_range || dist > opt.max_range) continue;
      RayHit& h = hits[i];
      h.dist = dist;
      h.geom = g;
      const Vec3 n_W = surface_normal(m, d, g, origin, dir_W, dist);
      h.cos_inc = cos_of(n_W, dir_W);
      const Vec3 p_W = origin + dist * dir_W;
      h.u_W = point_velocity(m->geom_bodyid[g], p_W);
      if (!((opt.multipath_groups >> m->geom_group[g]) & 1) || n_W.isZero()) continue;
      // The specular ray, from just off the mirror: a convex geom (MuJoCo's meshes are convex
      // hulls) is not hit again by a ray leaving its surface.
      const Vec3 dir2 = dir_W - 2.0 * dir_W.dot(n_W) * n_W;
      const double eps = 1e-6 * std::max(1.0, dist);
      const Vec3 o2 = p_W + eps * dir2;
      int g2 = -1;
      const double t2 = mj_ray(m, d, o2.data(), dir2.data(), groups, 1, exclude_body, &g2);
      if (t2 < 0 || g2 < 0 || dist + eps + t2 > opt.max_range) continue;
      h.n_W = n_W;
      h.dist2 = eps + t2;
      h.geom2 = g2;
      h.p2_W = o2 + t2 * dir2;
      h.cos_inc2 = cos_of(surface_normal(m, d, g2, o2, dir2, t2), dir2);
      h.u2_W = point_velocity(m->geom_bodyid[g2], h.p2_W);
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
    for (std::size_t i = 0; i < n; ++i) {
      RayHit& h = hits[i];
      if (h.dist2 < 0) continue;
      const int body = m->geom_bodyid[h.geom2];
      Vec3 supplied;
      if (!body_vel(body, h.p2_W, &supplied)) continue;
      if (!finite(supplied))
        throw InputError(who, "", "body_vel gave a non-finite velocity for body " +
                                      std::to_string(body));
      h.u2_W = supplied;
    }
  }

  return hits;
}

// Step 3: Doppler, detection and noise of every hit: det[i] the direct echo of ray i,
// det[n + i] its ghost. The field of view is checked later, on what the radar reports.
std::vector<RayDetection> detect(const mjModel* m, const RadarSimOptions& opt, const RayAngles& ang,
                                 const std::vector<RayHit>& hits, const std::vector<double>& rcs_db,
                                 const Mat3& R_WS, const Vec3& v_S, std::uint64_t k,
                                 unsigned threads) {
  const std::size_t n = ang.az.size();
  // 3. Doppler, detection and noise, in parallel; each ray draws from its own stream.
  const std::uint64_t noise_key = mix(mix(opt.seed + 0x7A3D) ^ mix(k));
  const Mat3 R_SW = R_WS.transpose();
  std::vector<RayDetection> det(2 * n);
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
      tr.snr_db = radar_snr_db(opt, h.dist, h.cos_inc) + rcs_db[h.geom];
      RayRng rng(mix(noise_key ^ mix(i)));
      o.outcome = draw(opt, rng, o) ? RayOutcome::kDetected : RayOutcome::kMissed;
      if (h.dist2 < 0) continue;
      // The ghost: the mirror image of the point the specular ray reaches, which lies along
      // this ray at r1 + r2; it moves with the image of that point's velocity in the mirror
      // plane (moving with the mirror point's): u' = u2 - 2 n n^T (u2 - u1).
      RayDetection& g = det[n + i];
      RadarDetectionTruth& gt = g.truth;
      gt.geom = h.geom2;
      gt.body = m->geom_bodyid[h.geom2];
      gt.ghost = true;
      gt.mirror_geom = h.geom;
      gt.range = h.dist + h.dist2;
      gt.azimuth = tr.azimuth;
      gt.elevation = tr.elevation;
      const Vec3 u_img = h.u2_W - 2.0 * h.n_W * h.n_W.dot(h.u2_W - h.u_W);
      gt.doppler = ang.dir[i].dot(R_SW * u_img - v_S);
      gt.cos_incidence = h.cos_inc2;
      gt.snr_db = radar_snr_db(opt, gt.range, h.cos_inc2) + rcs_db[h.geom2] - opt.multipath_loss_db;
      RayRng grng(mix(noise_key ^ mix(i) ^ 0x6A057ULL));
      g.outcome = draw(opt, grng, g) ? RayOutcome::kDetected : RayOutcome::kMissed;
    }
  });
  return det;
}

// Resolution cells: the detections of each cell as one, in the order of their first member.
// Position and Doppler are the SNR-weighted (linear power) means of the noise-free values, the
// Doppler taken around the strongest's modulo 2 doppler_max (the radar sees the folded value);
// geom, SNR and noise are the strongest's. Cells and the Doppler mean are those of the measured
// (scaled and biased) Doppler, which is what the radar resolves; the merged truth is its true
// value, so that the report's measured Doppler is the mean the radar formed.
std::vector<RayDetection> merge_cells(const RadarSimOptions& opt,
                                      const std::vector<RayDetection*>& cand) {
  std::vector<std::pair<RadarCell, std::size_t>> key(cand.size());
  for (std::size_t j = 0; j < cand.size(); ++j) {
    const RadarDetectionTruth& t = cand[j]->truth;
    key[j] = {radar_cell(opt, t.range, t.azimuth, t.elevation, radar_measured_doppler(opt, t.doppler)), j};
  }
  std::stable_sort(key.begin(), key.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<std::pair<std::size_t, RayDetection>> cells;  // (first member, merged)
  for (std::size_t a = 0; a < key.size();) {
    std::size_t b = a, first = key[a].second, s = key[a].second;
    for (; b < key.size() && key[b].first == key[a].first; ++b) {
      first = std::min(first, key[b].second);
      if (cand[key[b].second]->truth.snr_db > cand[s]->truth.snr_db ||
          (cand[key[b].second]->truth.snr_db == cand[s]->truth.snr_db && key[b].second < s))
        s = key[b].second;
    }
    RayDetection out = *cand[s];
    const RadarDetectionTruth& ts = cand[s]->truth;
    double sw = 0, r = 0, az = 0, el = 0, dd = 0;
    for (std::size_t c = a; c < b; ++c) {
      const RadarDetectionTruth& t = cand[key[c].second]->truth;
      const double w = std::pow(10.0, 0.1 * (t.snr_db - ts.snr_db));  // <= 1: no overflow
      sw += w;
      r += w * t.range;
      az += w * t.azimuth;
      el += w * t.elevation;
      dd += w * radar_fold_doppler(radar_measured_doppler(opt, t.doppler) - radar_measured_doppler(opt, ts.doppler),
                                   opt.doppler_max);
    }
    out.truth.range = r / sw;
    out.truth.azimuth = az / sw;
    out.truth.elevation = el / sw;
    // dd is measured: back to a true range rate (the bias cancels in the differences).
    out.truth.doppler = ts.doppler + dd / sw / (1.0 + opt.doppler_scale);
    out.truth.merged = static_cast<int>(b - a);
    cells.emplace_back(first, out);
    a = b;
  }
  std::sort(cells.begin(), cells.end(),
            [](const auto& x, const auto& y) { return x.first < y.first; });
  std::vector<RayDetection> merged;
  merged.reserve(cells.size());
  for (auto& c : cells) merged.push_back(c.second);
  return merged;
}

// False alarms of scan k into `clutter` (pointers appended to keep), then the detection cap.
void clutter_and_cap(const RadarSimOptions& opt, std::uint64_t k, std::vector<RayDetection>& clutter,
                     std::vector<const RayDetection*>& keep, SimulatedScan& out) {
  const double A = opt.azimuth_fov_deg * kDeg;
  const double E = opt.elevation_fov_deg * kDeg;
  std::mt19937_64 rng(mix(mix(opt.seed) ^ mix(k)));
  std::uniform_real_distribution<double> unif(0.0, 1.0);

  // False alarms: uniform over the FoV solid angle and the clutter range, random Doppler.
  if (opt.clutter_rate > 0) {
    out.clutter = std::poisson_distribution<int>(opt.clutter_rate)(rng);
    clutter.resize(static_cast<std::size_t>(out.clutter));
    const double S = std::sin(E);
    const double r_hi = std::min(opt.clutter_max_range, opt.max_range);
    for (RayDetection& c : clutter) {
      RadarDetectionTruth& tr = c.truth;
      tr.azimuth = A * (2 * unif(rng) - 1);
      tr.elevation = std::asin(S * (2 * unif(rng) - 1));
      tr.range = opt.min_range + (r_hi - opt.min_range) * unif(rng);
      tr.doppler = opt.clutter_doppler * (2 * unif(rng) - 1);
      tr.snr_db = opt.snr_threshold_db - opt.clutter_snr_db * std::log1p(-unif(rng));
      c.r = tr.range, c.az = tr.azimuth, c.el = tr.elevation;
      c.doppler = radar_fold_doppler(tr.doppler, opt.doppler_max);
      c.snr_db = tr.snr_db;
    }
    for (const RayDetection& c : clutter) keep.push_back(&c);
  }

  // Cap: keep max_detections, the strongest or a uniform subset, in their original order.
  const std::size_t cap = static_cast<std::size_t>(opt.max_detections);
  const std::size_t nd = keep.size();
  if (cap > 0 && nd > cap) {
    std::vector<std::size_t> idx(nd);
    std::iota(idx.begin(), idx.end(), 0);
    if (opt.cap_strongest) {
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

}

}  // namespace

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

  const unsigned threads = opt_.threads == 0
                              ? std::max(1u, std::thread::hardware_concurrency())
                              : static_cast<unsigned>(opt_.threads);

  const std::vector<RayHit> hits =
      cast_rays(m, d, opt_, ang, R_WS, origin, exclude_body, threads, body_vel, who);
  std::vector<double> rcs_db(static_cast<std::size_t>(m->ngeom), 0.0);
  for (int g = 0; g < m->ngeom && !opt_.rcs.empty(); ++g) rcs_db[g] = radar_rcs_db(opt_, m, g);
  std::vector<RayDetection> det = detect(m, opt_, ang, hits, rcs_db, R_WS, v_S, k, threads);
  const bool planar = opt_.dims == 2;

  // 4. Collect in ray order (each echo, then its ghost); merge cells; report what falls in
  // the field of view; then false alarms and the cap from the scan's own stream.
  SimulatedScan out;
  out.rays = static_cast<int>(n);
  std::vector<RayDetection*> cand;
  for (std::size_t i = 0; i < n; ++i) {
    RayDetection& o = det[i];
    if (o.outcome == RayOutcome::kNone) continue;
    ++out.hits;
    if (o.outcome == RayOutcome::kMissed) ++out.missed;
    if (o.outcome == RayOutcome::kDetected) cand.push_back(&o);
    RayDetection& g = det[n + i];
    if (g.outcome == RayOutcome::kDetected) {
      ++out.ghosts;
      cand.push_back(&g);
    }
  }
  std::vector<RayDetection> merged;
  if (radar_merges(opt_)) {
    merged = merge_cells(opt_, cand);
    out.merged = static_cast<int>(cand.size() - merged.size());
    cand.clear();
    for (RayDetection& o : merged) cand.push_back(&o);
  }
  std::vector<const RayDetection*> keep;
  keep.reserve(cand.size());
  for (RayDetection* o : cand) {
    if (report(opt_, *o))
      keep.push_back(o);
    else
      ++out.out_of_fov;
  }
  std::vector<RayDetection> clutter;
  clutter_and_cap(opt_, k, clutter, keep, out);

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
