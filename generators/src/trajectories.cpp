#include "twist/gen/trajectories.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <random>
#include <stdexcept>

namespace twist::gen {
namespace {

constexpr double kG = 9.81;

// f(t) = c0 + c1 t + sum_k a_k sin(w_k t + p_k), with the n-th derivative
//   f^(n)(t) = [n == 1] c1 + sum_k a_k w_k^n sin(w_k t + p_k + n pi / 2)   (n >= 1).
struct SinSum {
  double c0 = 0, c1 = 0;
  struct Term {
    double a, w, p;
  };
  std::vector<Term> terms;
  double d(double t, int n = 0) const {
    double f = n == 0 ? c0 + c1 * t : (n == 1 ? c1 : 0.0);
    for (const auto& k : terms) f += k.a * std::pow(k.w, n) * std::sin(k.w * t + k.p + n * M_PI / 2);
    return f;
  }
  void scale(double s) {
    for (auto& k : terms) k.a *= s;
  }
};

// Random sum of `n` sinusoids with frequencies in [f_lo, f_hi] Hz, each of amplitude `amp`
// divided by its angular frequency^order (so that the order-th derivative has amplitude amp).
SinSum random_sines(std::mt19937_64& rng, int n, double f_lo, double f_hi, double amp, int order = 0) {
  std::uniform_real_distribution<double> uf(f_lo, f_hi), up(0, 2 * M_PI), ua(0.6, 1.0);
  SinSum s;
  for (int i = 0; i < n; ++i) {
    const double w = 2 * M_PI * uf(rng);
    s.terms.push_back({amp * ua(rng) / std::pow(w, order) / n, w, up(rng)});
  }
  return s;
}

Mat3 rot_x(double a) { return Eigen::AngleAxisd(a, Vec3::UnitX()).toRotationMatrix(); }
Mat3 rot_y(double a) { return Eigen::AngleAxisd(a, Vec3::UnitY()).toRotationMatrix(); }
Mat3 rot_z(double a) { return Eigen::AngleAxisd(a, Vec3::UnitZ()).toRotationMatrix(); }

// A trajectory in closed form: position with derivatives, attitude as a function of time.
struct Curve {
  std::function<Vec3(double t, int order)> p;  // order 0..2 used
  std::function<Mat3(double t)> R;
};

// w_B = vee(log(R(t-h)^T R(t+h))) / 2h: exact for a constant rate, O(h^2) otherwise.
Vec3 body_rate(const Curve& c, double t, double h = 1e-5) {
  const Eigen::AngleAxisd aa(Mat3(c.R(t - h).transpose() * c.R(t + h)));
  // The relative rotation over 2h is expressed in the frame at t - h; carried to t it changes by
  // O(h |w|^2), which the central difference cancels to second order.
  return aa.axis() * aa.angle() / (2 * h);
}

sim::ReferenceState state_of(const Curve& c, double t) {
  sim::ReferenceState s;
  s.p_W = c.p(t, 0);
  s.v_W = c.p(t, 1);
  s.a_W = c.p(t, 2);
  s.q_WB = Quat(c.R(t)).normalized();
  s.w_B = body_rate(c, t);
  const double h = 1e-4;
  s.w_dot_B = (body_rate(c, t + h) - body_rate(c, t - h)) / (2 * h);
  return s;
}

MotionStats stats_of(const Curve& c, double duration, double dt = 1e-3, bool angular = true) {
  MotionStats m;
  int n = 0;
  for (double t = 0; t <= duration + 1e-12; t += dt, ++n) {
    const double v = c.p(t, 1).norm(), w = angular ? body_rate(c, t).norm() : 0.0;
    m.lin_max = std::max(m.lin_max, v);
    m.ang_max = std::max(m.ang_max, w);
    m.lin_mean += v;
    m.ang_mean += w;
  }
  m.lin_mean /= n;
  m.ang_mean /= n;
  return m;
}

// Places a local curve (start at the origin heading +x, level) at the start pose.
Curve place(const Curve& local, const Pose& start) {
  const Mat3 R0 = start.R();
  const Vec3 t0 = start.t;
  return {[=](double t, int k) { return Vec3((k == 0 ? t0 : Vec3::Zero()) + R0 * local.p(t, k)); },
          [=](double t) { return Mat3(R0 * local.R(t)); }};
}

// Rest at both ends: the body holds its start pose for `rest`, eases into the profile over Tr,
// eases out over Tr and holds its last pose until D. The profile runs on a warped clock
//   tau(t) = int_0^t s,   s = 0 (rest), S((t - rest) / Tr) (ease in), 1, S((t_e - t) / Tr) (ease
// out), 0 (rest after t_e = D - rest), with S the quintic smoothstep, so tau is C3 and the motion
// stays C2. Rates are the profile's times s <= 1: the plateau keeps the profile's peak.
//   p(t) = p(tau), v = p'(tau) s, a = p''(tau) s^2 + p'(tau) s'.
constexpr double kRestRamp = 0.2;  // s, ease in and out of a rest (at most a quarter of the motion)

struct RestWarp {
  double rest = 0, Tr = 0, D = 0;
  bool on() const { return rest > 0; }
  double active() const { return D - 2 * rest - Tr; }  // profile time tau(D)
  static double S(double u) { return u * u * u * (u * (6 * u - 15) + 10); }
  static double dS(double u) { return 30 * u * u * (u - 1) * (u - 1); }
  static double iS(double u) { return u * u * u * u * (u * u - 3 * u + 2.5); }  // int_0^u S
  double tau(double t) const {
    const double te = D - rest;
    if (t <= rest) return 0.0;
    if (t < rest + Tr) return Tr * iS((t - rest) / Tr);
    if (t <= te - Tr) return 0.5 * Tr + (t - rest - Tr);
    if (t < te) return active() - Tr * iS((te - t) / Tr);
    return active();
  }
  double speed(double t) const {  // s = dtau/dt
    const double te = D - rest;
    if (t <= rest || t >= te) return 0.0;
    if (t < rest + Tr) return S((t - rest) / Tr);
    if (t > te - Tr) return S((te - t) / Tr);
    return 1.0;
  }
  double accel(double t) const {  // s'
    const double te = D - rest;
    if (t <= rest || t >= te) return 0.0;
    if (t < rest + Tr) return dS((t - rest) / Tr) / Tr;
    if (t > te - Tr) return -dS((te - t) / Tr) / Tr;
    return 0.0;
  }
  Curve apply(const Curve& c) const {
    const RestWarp w = *this;
    return {[=](double t, int k) {
              const double u = w.tau(t), s = w.speed(t);
              if (k == 0) return c.p(u, 0);
              if (k == 1) return Vec3(c.p(u, 1) * s);
              return Vec3(c.p(u, 2) * s * s + c.p(u, 1) * w.accel(t));
            },
            [=](double t) { return c.R(w.tau(t)); }};
  }
};

// --- paper twins ------------------------------------------------------------------------------
// Each draws its shape from the seed, then fits two scales so that the mean and the max of
// the linear speed hit the middle of the paper's ranges, and one scale so that the mean
// angular speed does; it redraws (deterministically) until the max angular speed falls in range.
struct TwinShape {
  SinSum x, y, z;           // local position: x along the street / corridor / road
  SinSum yaw, pitch, roll;  // looking around (dji, hand); unused for road (heading from velocity)
};

Vec3 pos(const TwinShape& s, double t, int k) { return Vec3(s.x.d(t, k), s.y.d(t, k), s.z.d(t, k)); }

// The thrust axis of a multirotor is along a + g e_z; yaw about it gives the attitude.
Mat3 multirotor_attitude(const Vec3& a, double yaw) {
  const Vec3 zb = (a + Vec3(0, 0, kG)).normalized();
  const Vec3 xc(std::cos(yaw), std::sin(yaw), 0);
  const Vec3 yb = zb.cross(xc).normalized();
  Mat3 R;
  R << yb.cross(zb), yb, zb;
  return R;
}

Curve twin_curve(const std::string& profile, const TwinShape& s) {
  if (profile == "dji") {
    return {[s](double t, int k) { return pos(s, t, k); },
            [s](double t) { return multirotor_attitude(pos(s, t, 2), s.yaw.d(t)); }};
  }
  if (profile == "hand") {
    return {[s](double t, int k) { return pos(s, t, k); },
            [s](double t) { return Mat3(rot_z(s.yaw.d(t)) * rot_y(s.pitch.d(t)) * rot_x(s.roll.d(t))); }};
  }
  // road: the car heads along its velocity (no side slip); small pitch / roll from the suspension.
  return {[s](double t, int k) { return pos(s, t, k); },
          [s](double t) {
            const double heading = std::atan2(s.y.d(t, 1), s.x.d(t, 1));
            return Mat3(rot_z(heading) * rot_y(s.pitch.d(t)) * rot_x(s.roll.d(t)));
          }};
}

TwinShape draw_twin(const std::string& profile, std::mt19937_64& rng) {
  TwinShape s;
  if (profile == "dji") {
    s.x = random_sines(rng, 2, 0.04, 0.12, 1.5, 1);  // speed modulation (amplitude in m/s)
    s.x.c1 = 3.75;
    s.y = random_sines(rng, 2, 0.05, 0.15, 1.5);    // weave in the street, m
    s.z = random_sines(rng, 2, 0.05, 0.2, 0.6);     // climb and sink, m
    s.yaw = random_sines(rng, 3, 0.03, 0.15, 1.0);  // looking around, rad (scaled by the fit)
  } else if (profile == "hand") {
    s.x = random_sines(rng, 3, 0.1, 0.5, 1.0, 1);
    s.x.c1 = 1.0;
    SinSum sway = random_sines(rng, 2, 0.3, 0.8, 0.12);
    s.y = sway;
    SinSum bob = random_sines(rng, 1, 1.6, 2.0, 0.03);  // steps
    SinSum slow = random_sines(rng, 1, 0.1, 0.3, 0.15);
    s.z = bob;
    s.z.terms.insert(s.z.terms.end(), slow.terms.begin(), slow.terms.end());
    s.yaw = random_sines(rng, 3, 0.05, 0.4, 1.0);
    s.pitch = random_sines(rng, 2, 0.05, 0.4, 0.5);
    s.roll = random_sines(rng, 2, 0.05, 0.4, 0.3);
  } else {  // road
    s.x = random_sines(rng, 2, 0.03, 0.1, 1.2, 1);
    s.x.c1 = 5.85;
    s.y = random_sines(rng, 2, 0.12, 0.25, 1.0);  // lane weaving, m (scaled by the fit)
    s.pitch = random_sines(rng, 2, 0.8, 1.5, 0.004);
    s.roll = random_sines(rng, 2, 0.8, 1.5, 0.004);
  }
  return s;
}

// Fits (c1, modulation scale) of x so that mean / max speed hit the targets: bisection of the
// forward speed c1 >= 0 on the mean (mean |v| grows with c1 there), then the modulation's scale
// on the spread max - mean.
void fit_speed(const std::string& profile, TwinShape& s, double duration, double mean_t, double max_t) {
  auto stats = [&] { return stats_of(twin_curve(profile, s), duration, 1e-2, false); };
  for (int it = 0; it < 8; ++it) {
    double lo = 0.0, hi = 3.0 * mean_t;
    for (int k = 0; k < 40 && hi - lo > 1e-3; ++k) {
      s.x.c1 = 0.5 * (lo + hi);
      (stats().lin_mean < mean_t ? lo : hi) = s.x.c1;
    }
    const MotionStats m = stats();
    if (std::abs(m.lin_max - max_t) < 1e-3) return;
    const double spread = m.lin_max - m.lin_mean;
    if (spread > 1e-6) s.x.scale(std::clamp((max_t - mean_t) / spread, 0.5, 2.0));
  }
}

// Fits the amplitude of the angular motion (yaw, pitch, roll or the lateral weave) to the mean.
void fit_angular(const std::string& profile, TwinShape& s, double duration, double mean_t) {
  for (int it = 0; it < 30; ++it) {
    const MotionStats m = stats_of(twin_curve(profile, s), duration, 1e-2);
    if (std::abs(m.ang_mean - mean_t) < 5e-4) return;
    const double f = std::clamp(mean_t / std::max(m.ang_mean, 1e-6), 0.5, 2.0);
    if (profile == "road") {
      s.y.scale(f);
    } else {
      s.yaw.scale(f);
      s.pitch.scale(f);
      s.roll.scale(f);
    }
  }
}

Curve make_twin(const TrajectoryOptions& o, double* peak, MotionStats* stats) {
  const StatsRange r = paper_range(o.profile);
  std::mt19937_64 rng(o.seed * 0x9E3779B97F4A7C15ULL + std::hash<std::string>{}(o.profile));
  const double lin_mean = 0.5 * (r.lin_mean_lo + r.lin_mean_hi), lin_max = 0.5 * (r.lin_max_lo + r.lin_max_hi);
  const double ang_mean = 0.5 * (r.ang_mean_lo + r.ang_mean_hi);
  // Keep a margin inside the ranges: the controller's tracking error moves the statistics a bit.
  StatsRange inner = r;
  const double m_ang = 0.15 * (r.ang_max_hi - r.ang_max_lo);
  inner.ang_max_lo += m_ang;
  inner.ang_max_hi -= m_ang;
  TwinShape best;
  for (int attempt = 0; attempt < 40; ++attempt) {
    TwinShape s = draw_twin(o.profile, rng);
    fit_speed(o.profile, s, o.duration_s, lin_mean, lin_max);
    fit_angular(o.profile, s, o.duration_s, ang_mean);
    fit_speed(o.profile, s, o.duration_s, lin_mean, lin_max);  // the weave changes the speed a bit
    best = s;
    const MotionStats m = stats_of(twin_curve(o.profile, s), o.duration_s, 2e-3);
    if (inner.contains(m)) break;
  }
  // Start at the origin of the start pose (and, looking around, facing its +x).
  best.x.c0 -= best.x.d(0);
  best.y.c0 -= best.y.d(0);
  best.z.c0 -= best.z.d(0);
  best.yaw.c0 -= best.yaw.d(0);
  Curve c = place(twin_curve(o.profile, best), o.start);
  *stats = stats_of(c, o.duration_s);
  *peak = stats->ang_max;
  return c;
}

// --- agile profiles -------------------------------------------------------------------------
// A flip: rate W sin^4(pi u / T) over T, whose integral 3 W T / 8 is the angle turned:
//   theta(u) = W (3u/8 - T sin(2 pi u/T) / (4 pi) + T sin(4 pi u/T) / (32 pi)).
// One turn (T = 16 pi / (3 W)) when that takes at most kMaxFlip; slower rates rock instead
// (T = kMaxFlip, +theta then -theta), so that every rate reaches its peak early.
constexpr double kMaxFlip = 1.5;  // s

double flip_angle(double u, double W, double T) {
  u = std::clamp(u, 0.0, T);
  return W * (3 * u / 8 - T * std::sin(2 * M_PI * u / T) / (4 * M_PI) + T * std::sin(4 * M_PI * u / T) / (32 * M_PI));
}

Curve make_flip(const TrajectoryOptions& o, double W) {
  const bool full = 16 * M_PI / (3 * W) <= kMaxFlip;
  // With rest phases of its own (o.rest_s) the flip needs no lead-in still time.
  const double T = full ? 16 * M_PI / (3 * W) : kMaxFlip, rest = o.rest_s > 0 ? 0.0 : 0.3, period = T + rest;
  std::mt19937_64 rng(o.seed);
  std::uniform_real_distribution<double> u(0, 2 * M_PI);
  const double ph1 = u(rng), ph2 = u(rng);
  const Vec3 first_axis = (rng() & 1) ? Vec3::UnitX() : Vec3::UnitY();
  const Vec3 second_axis(first_axis.y(), first_axis.x(), 0);
  Curve local{[=](double t, int k) {
                // A gentle hover drift (0.2 m) so that the radar sees a changing v.
                const double w1 = 2 * M_PI * 0.3, w2 = 2 * M_PI * 0.23;
                const double a1 = 0.2 * std::pow(w1, k), a2 = 0.15 * std::pow(w2, k);
                return Vec3(a1 * std::sin(w1 * t + ph1 + k * M_PI / 2) - (k == 0 ? 0.2 * std::sin(ph1) : 0.0),
                            a2 * std::sin(w2 * t + ph2 + k * M_PI / 2) - (k == 0 ? 0.15 * std::sin(ph2) : 0.0), 0.0);
              },
              [=](double t) {
                const double tt = t - rest;
                if (tt <= 0) return Mat3(Mat3::Identity());
                const long k = static_cast<long>(std::floor(tt / period));
                const double a = flip_angle(tt - k * period, W, T);
                if (full) {
                  // Roll flip, loop, roll flip, ...: each a whole turn, back to level.
                  return Mat3(Eigen::AngleAxisd(a, k % 2 == 0 ? first_axis : second_axis).toRotationMatrix());
                }
                // Rocking: +theta, back, then about the other axis.
                const Vec3 axis = (k / 2) % 2 == 0 ? first_axis : second_axis;
                const double base = k % 2 == 0 ? 0.0 : flip_angle(T, W, T);
                return Mat3(Eigen::AngleAxisd(k % 2 == 0 ? a : base - a, axis).toRotationMatrix());
              }};
  return place(local, o.start);
}

// Spin: the yaw rate ramps up with the quintic smoothstep S(u) = 6u^5 - 15u^4 + 10u^3 over Tr,
// holds W, and ramps down at the end; int_0^u S = u^6 - 3u^5 + 2.5u^4.
Curve make_spin(const TrajectoryOptions& o, double W) {
  const double D = o.duration_s, Tr = std::min(0.5, D / 4);
  auto iS = [](double u) { return u * u * u * u * (u * u - 3 * u + 2.5); };
  auto angle = [=](double t) {
    if (t <= 0) return 0.0;
    if (t < Tr) return W * Tr * iS(t / Tr);
    const double up = W * Tr * 0.5;
    if (t <= D - Tr) return up + W * (t - Tr);
    const double hold = up + W * (D - 2 * Tr);
    const double tc = std::min(t, D);
    return hold + W * Tr * (0.5 - iS((D - tc) / Tr));
  };
  const double dir = (o.seed & 1) ? 1.0 : -1.0;
  Curve local{[=](double t, int k) {
                const double w1 = 2 * M_PI * 0.2;
                return Vec3(0, 0, 0.1 * std::pow(w1, k) * std::sin(w1 * t + k * M_PI / 2));
              },
              [=](double t) { return rot_z(dir * angle(t)); }};
  return place(local, o.start);
}

// Scales the time of an attitude curve: rates scale linearly with the frequency factor, so a few
// secant steps on it put the peak |w_B| on W. With rest phases the peak is fitted on the
// warped curve, so that a peak the ease-in would cut is found elsewhere.
// The peak is not quite proportional to f when the motion lasts less than a period (a rest
// shortens it): the secant steps then bisect between the last f below and above W, where the
// continuous peak(f) - W changes sign.
Curve fit_peak(const std::function<Curve(double)>& make, double duration, double W, const RestWarp& warp) {
  auto curve = [&](double f) { return warp.on() ? warp.apply(make(f)) : make(f); };
  auto err = [&](double f) { return stats_of(curve(f), duration, 1e-3).ang_max - W; };
  const double tol = 1e-4 * W;
  double f = 1.0, e = err(f);
  double lo = nan(), hi = nan();  // last f with peak below / above W
  for (int it = 0; it < 12 && std::abs(e) >= tol; ++it) {
    (e < 0 ? lo : hi) = f;
    f *= W / (e + W);
    e = err(f);
  }
  if (std::abs(e) >= tol) (e < 0 ? lo : hi) = f;
  for (int it = 0; it < 60 && std::abs(e) >= tol && std::isfinite(lo) && std::isfinite(hi); ++it) {
    f = 0.5 * (lo + hi);
    e = err(f);
    (e < 0 ? lo : hi) = f;
  }
  return curve(f);
}

Curve make_lissajous(const TrajectoryOptions& o, double W, const RestWarp& warp) {
  std::mt19937_64 rng(o.seed);
  std::uniform_real_distribution<double> up(0, 2 * M_PI);
  const double p1 = up(rng), p2 = up(rng), p3 = up(rng);
  auto make = [=](double f) {
    Curve local{[=](double t, int k) {
                  const double w1 = 2 * M_PI * 0.25, w2 = 2 * M_PI * 0.35, w3 = 2 * M_PI * 0.15;
                  auto s = [&](double a, double w, double p) {
                    return a * std::pow(w, k) * (std::sin(w * t + p + k * M_PI / 2) - (k == 0 ? std::sin(p) : 0.0));
                  };
                  return Vec3(s(0.8, w1, 0), s(0.6, w2, p1), s(0.25, w3, p2));
                },
                [=](double t) {
                  const double w = 2 * M_PI * 0.25 * f;
                  return Mat3(rot_z(1.0 * std::sin(5 * w * t / 4 + p3)) * rot_y(0.5 * std::sin(w * t)) *
                              rot_x(0.7 * std::sin(3 * w * t / 4 + p1)));
                }};
    return place(local, o.start);
  };
  return fit_peak(make, o.duration_s, W, warp);
}

Curve make_random(const TrajectoryOptions& o, double W, const RestWarp& warp) {
  std::mt19937_64 rng(o.seed ^ 0x5DEECE66DULL);
  SinSum phi[3];
  for (auto& p : phi) p = random_sines(rng, 4, 0.1, 0.5, 1.2);
  auto make = [=](double f) {
    Curve local{[](double, int) { return Vec3::Zero(); },
                [=](double t) {
                  const Vec3 r(phi[0].d(f * t) - phi[0].d(0), phi[1].d(f * t) - phi[1].d(0), phi[2].d(f * t) - phi[2].d(0));
                  const double a = r.norm();
                  return a < 1e-12 ? Mat3(Mat3::Identity()) : Mat3(Eigen::AngleAxisd(a, r / a).toRotationMatrix());
                }};
    return place(local, o.start);
  };
  return fit_peak(make, o.duration_s, W, warp);
}

}  // namespace

bool StatsRange::contains(const MotionStats& s) const {
  return s.lin_max >= lin_max_lo && s.lin_max <= lin_max_hi && s.lin_mean >= lin_mean_lo && s.lin_mean <= lin_mean_hi &&
         s.ang_max >= ang_max_lo && s.ang_max <= ang_max_hi && s.ang_mean >= ang_mean_lo && s.ang_mean <= ang_mean_hi;
}

StatsRange paper_range(const std::string& profile) {
  // Linear speed max / mean (m/s) and angular speed max / mean (rad/s) of the paper's recordings.
  if (profile == "dji") return {4.5, 6.3, 3.5, 4.0, 0.34, 0.65, 0.16, 0.28};
  if (profile == "hand") return {2.3, 4.4, 0.9, 1.2, 0.34, 0.65, 0.16, 0.28};
  if (profile == "road") return {7.5, 7.8, 5.4, 6.3, 0.34, 0.65, 0.16, 0.28};
  throw std::invalid_argument("profile '" + profile + "' has no paper statistics (dji, hand, road)");
}

std::vector<std::string> profile_names() { return {"dji", "hand", "road", "flip", "spin", "lissajous", "random"}; }

bool is_agile(const std::string& p) { return p == "flip" || p == "spin" || p == "lissajous" || p == "random"; }

double default_peak_rate(const std::string& p) {
  if (p == "flip" || p == "spin") return 10.0;
  if (p == "lissajous" || p == "random") return 5.0;
  return 0.0;
}

Trajectory make_trajectory(const TrajectoryOptions& o) {
  const auto names = profile_names();
  if (std::find(names.begin(), names.end(), o.profile) == names.end()) {
    std::string list;
    for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
    throw std::invalid_argument("unknown profile '" + o.profile + "' (" + list + ")");
  }
  if (!(o.duration_s > 0) || !std::isfinite(o.duration_s)) throw std::invalid_argument("duration must be positive");
  if (!(o.peak_rate_rad_s >= 0) || !std::isfinite(o.peak_rate_rad_s)) throw std::invalid_argument("peak rate must be >= 0");
  if (!(o.rest_s >= 0) || !(2 * o.rest_s < o.duration_s)) {
    throw std::invalid_argument("rest must be >= 0 and leave time to move (2 rest < duration)");
  }
  if (o.rest_s > 0 && !is_agile(o.profile)) {
    throw std::invalid_argument("--rest applies to flip, spin, lissajous and random, not '" + o.profile + "'");
  }
  if (o.peak_rate_rad_s > 0 && !is_agile(o.profile)) {
    throw std::invalid_argument("--peak-rate applies to flip, spin, lissajous and random, not '" + o.profile + "'");
  }
  Trajectory tr;
  tr.options = o;
  Curve c;
  if (is_agile(o.profile)) {
    const double W = o.peak_rate_rad_s > 0 ? o.peak_rate_rad_s : default_peak_rate(o.profile);
    tr.options.peak_rate_rad_s = W;
    RestWarp warp;
    TrajectoryOptions active = o;  // flip and spin are built on the profile's own clock
    if (o.rest_s > 0) {
      warp = {o.rest_s, std::min(kRestRamp, (o.duration_s - 2 * o.rest_s) / 4), o.duration_s};
      active.duration_s = warp.active();
    }
    if (o.profile == "flip") c = make_flip(active, W);
    if (o.profile == "spin") c = make_spin(active, W);
    if (o.profile == "lissajous") c = make_lissajous(o, W, warp);
    if (o.profile == "random") c = make_random(o, W, warp);
    if (warp.on() && (o.profile == "flip" || o.profile == "spin")) c = warp.apply(c);
    tr.stats = stats_of(c, o.duration_s);
    tr.peak_rate = tr.stats.ang_max;
  } else {
    c = make_twin(o, &tr.peak_rate, &tr.stats);
  }
  tr.reference = [c](double t) { return state_of(c, t); };
  return tr;
}

MotionStats motion_stats(const sim::Reference& ref, double duration_s, double dt_s) {
  MotionStats m;
  int n = 0;
  for (double t = 0; t <= duration_s + 1e-12; t += dt_s, ++n) {
    const auto s = ref(t);
    m.lin_max = std::max(m.lin_max, s.v_W.norm());
    m.ang_max = std::max(m.ang_max, s.w_B.norm());
    m.lin_mean += s.v_W.norm();
    m.ang_mean += s.w_B.norm();
  }
  m.lin_mean /= std::max(n, 1);
  m.ang_mean /= std::max(n, 1);
  return m;
}

MotionStats motion_stats(const std::vector<GroundTruthSample>& gt) {
  MotionStats m;
  for (const auto& g : gt) {
    m.lin_max = std::max(m.lin_max, g.v_B.norm());
    m.ang_max = std::max(m.ang_max, g.w_B.norm());
    m.lin_mean += g.v_B.norm();
    m.ang_mean += g.w_B.norm();
  }
  if (!gt.empty()) {
    m.lin_mean /= gt.size();
    m.ang_mean /= gt.size();
  }
  return m;
}

}  // namespace twist::gen
