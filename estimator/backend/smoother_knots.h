// Clocks and knots of the fixed-lag smoother (DESIGN 2.3): the state every other part reads.
//
// Time. A measurement stamped t on clock c happened at  tau = t + delta_c  on the body clock
// (delta_c in seconds, a Ceres block when estimated). Knot k sits at k dt, so tau falls in
// segment  s = floor(tau / dt)  at  u = (tau - s dt) / dt in [0, 1).
//
// Knots. Both splines are uniform cubic B-splines over the same knot indices:
//   v_B(tau) = sum_{j=0}^{3} B_j(u) v_{s+j},   w_B(tau) = sum_{j=0}^{3} B_j(u) w_{s+j},
// so segment s depends on knots s .. s+3. The store is one index line:
//   first_stored .. first_active-1   frozen history (marginalised, kept for queries)
//   first_active .. last()           the active window (solved)
// Absolute indices never wrap: a slot is k - first_stored.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <deque>
#include <map>

#include "twist/est/bspline.h"
#include "twist/est/smoother.h"
#include "twist/est/smoother_costs.h"

namespace twist::est::detail {

using Spline = UniformBSpline3<kSplineOrder>;
constexpr int kOrder = kSplineOrder;
constexpr int kKnotDim = 6;  // v (3) then w (3) per knot index in the dense layouts
using Vec4 = Eigen::Matrix<double, kOrder, 1>;

// Rounding towards -infinity: a stamp before 0 still lands in the segment that holds it.
TimeNs floor_div(TimeNs a, TimeNs b);
TimeNs ceil_div(TimeNs a, TimeNs b);

// Clock ids: the IMU's (-1), the camera's, then one per radar. A radar index beyond kMaxRadar is a corrupt
// input rather than a radar (each index makes a clock).
constexpr int kImuClock = -1;
constexpr int kCameraClock = 0;
constexpr int kMaxRadar = 1000;
inline int radar_clock(int radar) { return 1 + radar; }
inline bool radar_index_ok(int radar) { return radar >= 0 && radar <= kMaxRadar; }

struct Clock {
  double offset_s = 0.0;  // current estimate (a Ceres parameter block in the nonlinear case)
  bool free = false;      // to be estimated
  bool active = false;    // estimated in this update (free and observable)
  bool in_prior = false;  // its initial prior has been put into the marginalisation prior
};

// std::map: a Clock's offset_s is a Ceres block, so its address must survive new clocks.
class ClockSet {
 public:
  explicit ClockSet(const SmootherOptions& opt);
  Clock& clock(int id);  // created on first use, free as the options say
  const Clock* find(int id) const;
  TimeNs offset_ns(int id) { return static_cast<TimeNs>(std::llround(clock(id).offset_s * 1e9)); }
  bool is_clock(const double* p) const;
  // A held offset: a block Ceres and the linearisation treat as a constant.
  bool is_constant(const double* p) const;
  std::map<int, Clock>& all() { return clocks_; }
  const std::map<int, Clock>& all() const { return clocks_; }

 private:
  bool camera_free_ = false;
  bool imu_free_ = false;
  bool radars_free_ = false;
  int reference_radar_ = 0;
  std::map<int, Clock> clocks_;
};

// The gyro bias b_g (rad/s): a 3-vector Ceres block like an offset, one value over the window.
struct GyroBias {
  Vec3 b = Vec3::Zero();  // current estimate
  bool used = false;      // a gyro sample has arrived (since the last restart)
  bool in_prior = false;  // its initial prior has been put into the marginalisation prior
  double* data() { return b.data(); }
};

// The accelerometer's states: its bias b_a (m/s^2) and gravity g_r (m/s^2) in the frame r of B
// at the first gyro sample since the start, both 3-vector blocks like the gyro bias. The gyro's
// samples carry the attitude R_rB(t) (integrated at each sample with the current gyro bias), so
// that g_B(t) = R_rB(t)^T g_r; gravity's walk absorbs that integration's drift.
struct AccelStates {
  Vec3 ba = Vec3::Zero();
  Vec3 g = Vec3::Zero();
  bool used = false;       // an accelerometer sample has arrived (since the last restart)
  bool in_prior = false;   // their priors are in the marginalisation prior
  // The attitude integrator.
  bool have_gyro = false;
  TimeNs t_gyro = 0;       // stamp of the last gyro sample
  Vec3 w_B = Vec3::Zero(); // its w_B, bias removed (NaN: a saturated axis)
  Mat3 R_rB = Mat3::Identity();
};

// Doppler scale of one radar: kappa = 1 / (1 + s), s the error of its Doppler's scale (a radar
// reading (1 + s) times the range rate), a scalar Ceres block like an offset, one value over
// the window. Estimating kappa rather than s keeps the radar residual affine (smoother_costs).
//   beta = kappa b, b the radar's Doppler bias (m/s; it reads (1 + s) d + b), likewise.
struct DopplerScale {
  double kappa = 1.0;     // current estimate
  double beta = 0.0;      // m/s
  bool in_prior = false;  // kappa's initial prior has been put into the marginalisation prior
  bool beta_in_prior = false;
};

// The radars' scales: which are estimated, and their values (std::map: stable addresses).
class DopplerScales {
 public:
  explicit DopplerScales(const SmootherOptions& opt)
      : on_(opt.estimate_doppler_scales), bias_on_(opt.estimate_doppler_biases),
        reference_(opt.doppler_scale_reference) {}
  bool free(int radar) const { return on_ && radar != reference_; }
  bool bias_free(int) const { return bias_on_; }
  DopplerScale& scale(int radar) { return scales_[radar]; }
  const DopplerScale* find(int radar) const {
    auto f = scales_.find(radar);
    return f == scales_.end() ? nullptr : &f->second;
  }
  std::map<int, DopplerScale>& all() { return scales_; }

 private:
  bool on_ = false, bias_on_ = false;
  int reference_ = -1;
  std::map<int, DopplerScale> scales_;
};

class Knots {
 public:
  explicit Knots(TimeNs dt) : dt(dt), dt_s(ns_to_s(dt)) {}

  const TimeNs dt;
  const double dt_s;
  TimeNs first_stored = 0, first_active = 0;  // absolute knot indices (knot k at time k dt)
  std::deque<Vec3> v, w;                      // stored knots: frozen history, then active
  std::deque<std::array<bool, 6>> obs;        // per knot: are v (0..2), w (3..5) determined

  void start(TimeNs k) { first_stored = first_active = k; }
  TimeNs last() const { return first_stored + static_cast<TimeNs>(v.size()) - 1; }
  // Clamped at 0: after a restart first_active can lie past the emptied store.
  int active() const { return static_cast<int>(std::max<TimeNs>(0, last() - first_active + 1)); }
  std::size_t slot(TimeNs k) const { return static_cast<std::size_t>(k - first_stored); }
  double* vk(TimeNs k) { return v[slot(k)].data(); }
  double* wk(TimeNs k) { return w[slot(k)].data(); }
  // Appends a knot at the value of the last one: the best guess before data reach it.
  void push();
  void clear();
  // Drops frozen knots beyond `history` so that memory stays bounded.
  void trim(int history);
  // v_B, w_B of segment s at basis weights B.
  void value(TimeNs s, const Vec4& B, Vec3* vv, Vec3* ww) const;
};

}  // namespace twist::est::detail
