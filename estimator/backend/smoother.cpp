// The fixed-lag smoother (DESIGN 2.3): the window over the knots, and the public API.
//
// Window. Knots first_active .. last() are solved, older ones are frozen. A measurement at
// body time tau joins segment s = floor(tau / dt) and needs knots s .. s+3; one older than
// first_active is refused (its knots are already marginalised). Once more than window_knots
// knots are active, the oldest is marginalised, after its segment's output samples are taken
// at the solution: the output at t is the fixed-lag smoothed estimate with lag
// ~ window_knots dt. A silence longer than max_gap_ns restarts the window: nothing links both
// sides.
//
// Outputs. At t in segment s, with u = (t - s dt) / dt and the window's information H:
//   x(t) = sum_j B_j(u) p_{s+j} = J x_window,   Cov x(t) = J H^+ J^T,
// reported NaN where J is not orthogonal to the null space of H (direction not observed).
// Behind the window, the per-knot observability is kept instead of the covariance.
//
// The parts: smoother_knots (clocks, knots), smoother_admission (checks, whitening),
// smoother_solver (the WindowSolver interface; linear and Ceres solvers behind it) and
// smoother_marginaliser (the nonlinear prior).
#include "twist/est/smoother.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>
#include <limits>
#include <stdexcept>
#include <type_traits>
#include <utility>

#include "smoother_admission.h"
#include "smoother_knots.h"
#include "smoother_solver.h"

namespace twist::est {

using namespace detail;  // NOLINT(google-build-using-namespace): the parts' own vocabulary

namespace {
constexpr TimeNs kNever = std::numeric_limits<TimeNs>::max();

// A slow state is reported where the data have brought its sigma below half its prior's (with
// no prior, wherever it is determined at all); elsewhere its value is the prior's, not an
// estimate.
bool observed(double sigma, double prior_sigma) {
  return sigma < 0.5 * prior_sigma || (prior_sigma == 0.0 && std::isfinite(sigma));
}

// v with NaN on the components `observed` refuses.
Vec3 observed_or_nan(Vec3 v, const Vec3& sigma, double prior_sigma) {
  for (int c = 0; c < 3; ++c)
    if (!observed(sigma[c], prior_sigma)) v[c] = nan();
  return v;
}
}  // namespace

struct FixedLagSmoother::Impl {
  SmootherOptions opt;
  SmootherStats stats;
  ClockSet clocks;
  Knots knots;
  GyroBias gyro;
  AccelStates accel;
  DopplerScales scales;
  std::unique_ptr<WindowSolver> solver;
  TimeNs out_period = 0;  // 0: no output
  TimeNs update_period = 0;

  bool started = false;
  TimeNs newest = 0;  // newest measurement time on the body clock
  TimeNs newest_at_update = std::numeric_limits<TimeNs>::min();
  TimeNs solved_until = 0;
  bool has_estimate = false;
  bool final_solve = false;  // flush(): nothing is held back
  TimeNs next_out = 0;
  std::deque<TwistEstimate> out;

  WindowFactor factor;     // of the last solve, over the active knots, then the offsets
  TimeNs factor_base = 0;  // absolute index of its first knot
  int factor_knots = 0;    // knots it covers

  explicit Impl(const SmootherOptions& o) : opt(o), clocks(opt), knots(opt.knot_spacing_ns), scales(opt) {
    if (std::string bad = opt.validate(); !bad.empty())
      throw std::invalid_argument("smoother options: " + bad);
    out_period = opt.output_rate_hz > 0 ? std::max<TimeNs>(1, s_to_ns(1.0 / opt.output_rate_hz)) : 0;
    update_period = opt.update_rate_hz > 0 ? s_to_ns(1.0 / opt.update_rate_hz) : 0;
    const WindowState state{opt, stats, clocks, knots, gyro, accel, scales};
    solver = opt.linear() ? make_linear_solver(state) : make_ceres_solver(state);
  }

  // ---------------------------------------------------------------- admission
  // Every kind takes the same path: its checks, its place in time, then the solver.
  template <class Measurement>
  Admission add(const Measurement& m) {
    Whitening L;
    long count = 0;
    if (std::string why = check(m, opt, &L, &count); !why.empty()) {
      ++stats.rejected_invalid;
      return {false, why};
    }
    TimeNs seg = 0;
    if (Admission a = admit(m.t, clock_of(m), &seg); !a) return a;
    Item item = make_item(m, std::move(L));
    if constexpr (std::is_same_v<Measurement, AccelMeasurement>) {
      item.w_hat = accel.w_B;
      item.R_rB = accel.R_rB;
      if (!accel.used) {
        // Gravity's prior mean: the specific force of a still IMU, -a_S, turned into r.
        accel.g = -(accel.R_rB * (m.T_B_S.R() * m.a_S));
        for (int i = 0; i < 3; ++i)
          if (!std::isfinite(accel.g[i])) accel.g[i] = 0.0;
      }
      accel.used = true;
    }
    accepted_count(stats, item.kind) += count;
    solver->add(std::move(item), seg);
    if constexpr (std::is_same_v<Measurement, GyroMeasurement>) integrate(m);
    return {};
  }

  // The attitude R_rB at a gyro sample: R <- R Exp((w_prev + w) / 2 dt), w = R_BS (w_S - b_g)
  // with the current bias estimate; r is B at the first sample since the start.
  void integrate(const GyroMeasurement& m) {
    const Vec3 w = m.R_BS * (m.w_S - gyro.b);
    if (accel.have_gyro) {
      const Vec3 th = 0.5 * (accel.w_B + w) * ns_to_s(m.t - accel.t_gyro);
      if (th.allFinite() && th.norm() > 0.0)
        accel.R_rB = accel.R_rB * Eigen::AngleAxisd(th.norm(), th.normalized()).toRotationMatrix();
    }
    accel.have_gyro = true;
    accel.t_gyro = m.t;
    accel.w_B = w;
  }

  // An accelerometer sample needs its instant's gyro sample (w_B and the attitude).
  Admission add_accel(const AccelMeasurement& m) {
    std::string why;
    if (!accel.have_gyro || accel.t_gyro != m.t) {
      why = "accelerometer at t=" + std::to_string(m.t) + " ns: no gyro sample of its instant came before it";
    } else if (!accel.w_B.allFinite()) {
      why = "accelerometer at t=" + std::to_string(m.t) + " ns: its gyro sample is saturated (w_B unknown)";
    }
    if (!why.empty()) {
      ++stats.rejected_invalid;
      return {false, why};
    }
    return add(m);
  }

  // Places a measurement stamped t on `clock_id` in the window; returns its segment or a refusal.
  Admission admit(TimeNs t, int clock_id, TimeNs* segment) {
    const TimeNs tau = t + clocks.offset_ns(clock_id);
    if (started && tau - newest > opt.max_gap_ns) restart();
    if (!started) start(tau);
    const TimeNs seg = floor_div(tau, knots.dt);
    if (seg < knots.first_active) {
      ++stats.rejected_old;
      return {false, "measurement at t=" + std::to_string(t) + " ns (" + std::to_string(tau) +
                         " ns on the body clock) is older than the smoother window, which starts at " +
                         std::to_string(knots.first_active * knots.dt) + " ns"};
    }
    ensure_knots(seg + kOrder - 1);
    newest = std::max(newest, tau);
    *segment = seg;
    return {};
  }

  void start(TimeNs tau) {
    started = true;
    knots.start(floor_div(tau, knots.dt));
    newest = tau;
    newest_at_update = tau;  // the first solve waits for an update period of data
    if (out_period > 0) next_out = std::max(next_out, ceil_div(tau, out_period) * out_period);
  }

  // Finishes the old window and starts afresh (the offsets keep their estimates as new
  // initial values).
  void restart() {
    finish();
    ++stats.restarts;
    started = false;
    has_estimate = false;
    knots.clear();
    solver->reset();
    gyro.used = false;  // its estimate stays, the prior's mean after the gap
    const Vec3 ba = accel.ba;
    accel = AccelStates();  // the attitude starts again; the bias estimate stays
    accel.ba = ba;
    newest_at_update = std::numeric_limits<TimeNs>::min();
  }

  void ensure_knots(TimeNs k_needed) {
    while (knots.last() < k_needed || knots.v.empty()) {
      knots.push();
      solver->knot_added();
      // Bounded memory even if update() is never called.
      if (knots.active() > 2 * opt.window_knots) update();
    }
  }

  // ---------------------------------------------------------------- update
  bool update_due() const {
    if (!started || newest_at_update == newest) return false;
    return newest - newest_at_update >= update_period;
  }

  void update() {
    if (!started) return;
    const auto t0 = std::chrono::steady_clock::now();
    solve_window();
    const double sec = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    ++stats.updates;
    stats.update_seconds_total += sec;
    stats.update_seconds_max = std::max(stats.update_seconds_max, sec);
  }

  void solve_window() {
    if (!solver->solve({final_solve, has_estimate}, &factor)) return;
    after_solve();
    while (knots.active() > opt.window_knots) {
      // Its samples leave with the knot, even past the data (a gap longer than the window,
      // where the bounded-memory update marginalises before the next measurement is in): the
      // solve covers them, and later only their value without covariance would be left.
      emit_before((knots.first_active + 1) * knots.dt, true);
      solver->marginalise_front();
      ++knots.first_active;
      ++stats.marginalised_knots;
    }
    solver->end_update();
    knots.trim(opt.history_knots);
  }

  void after_solve() {
    // Which knot coordinates the data determine.
    for (TimeNs k = knots.first_active; k <= knots.last(); ++k) {
      for (int c = 0; c < 6; ++c) {
        Eigen::VectorXd e = Eigen::VectorXd::Zero(factor.n);
        e[kKnotDim * (k - knots.first_active) + c] = 1.0;
        knots.obs[knots.slot(k)][c] = factor.determined(e);
      }
    }
    factor_base = knots.first_active;
    factor_knots = knots.active();
    // The newest segment with all its knots solved bounds the queries.
    solved_until = std::min(newest, (knots.last() - (kOrder - 1) + 1) * knots.dt);
    if (solver->held_segment() != kNever) {
      solved_until = std::min(solved_until, solver->held_segment() * knots.dt);
    }
    has_estimate = true;
    newest_at_update = newest;
  }

  // -------------------------------------------------------------- outputs
  // Output samples before `end` that the last solve covers (all before `end` when leaving).
  void emit_before(TimeNs end, bool leaving = false) {
    if (out_period == 0 || !has_estimate) return;
    while (next_out < end && (leaving || next_out <= solved_until)) {
      if (next_out >= knots.first_stored * knots.dt) out.push_back(estimate(next_out, opt.output_covariance));
      next_out += out_period;
    }
  }

  // Everything up to the newest data (end of a sequence or before a restart).
  void finish() {
    final_solve = true;
    update();
    final_solve = false;
    emit_before(kNever);
  }

  void check_query(TimeNs t) const {
    if (!has_estimate) throw std::out_of_range("FixedLagSmoother: no estimate yet (add data, then update())");
    if (t < knots.first_stored * knots.dt || t > solved_until) {
      throw std::out_of_range("FixedLagSmoother: t = " + std::to_string(t) +
                              " ns is outside the span with an estimate [" +
                              std::to_string(knots.first_stored * knots.dt) + ", " +
                              std::to_string(solved_until) + "] ns");
    }
  }

  TwistEstimate estimate(TimeNs t, bool with_cov) const {
    TwistEstimate e;
    e.t = t;
    const TimeNs seg = std::min(floor_div(t, knots.dt), knots.last() - (kOrder - 1));
    const Vec4 B = Spline::basis(ns_to_s(t - seg * knots.dt) / knots.dt_s);
    Vec3 v, w;
    knots.value(seg, B, &v, &w);
    std::array<bool, 6> ok{};
    const bool in_factor = seg >= factor_base && seg + (kOrder - 1) < factor_base + factor_knots;
    Eigen::MatrixXd Jr;
    if (in_factor) {
      Jr.setZero(factor.n, 6);
      for (int j = 0; j < kOrder; ++j)
        for (int c = 0; c < 6; ++c) Jr(kKnotDim * (seg + j - factor_base) + c, c) = B[j];
      for (int c = 0; c < 6; ++c) ok[c] = factor.determined(Jr.col(c));
    } else {
      for (int c = 0; c < 6; ++c) {
        ok[c] = true;
        for (int j = 0; j < kOrder; ++j) ok[c] = ok[c] && (B[j] == 0.0 || knots.obs[knots.slot(seg + j)][c]);
      }
    }
    Mat6 C;
    if (with_cov && in_factor) {
      C = factor.quadratic_form(Jr);
      // Determined only through the jerk prior, far from the data: an extrapolation, not an
      // estimate (its sigma says so, but a reader of the value alone would not know).
      for (int a = 0; a < 6; ++a) {
        const double limit = a < 3 ? opt.max_sigma_linear : opt.max_sigma_angular;
        if (limit > 0 && !(C(a, a) <= limit * limit)) ok[a] = false;
      }
    }
    for (int c = 0; c < 3; ++c) {
      e.v[c] = ok[c] ? v[c] : nan();
      e.w[c] = ok[3 + c] ? w[c] : nan();
    }
    if (with_cov && in_factor) {
      for (int a = 0; a < 6; ++a)
        for (int c = 0; c < 6; ++c) e.cov(a, c) = ok[a] && ok[c] ? 0.5 * (C(a, c) + C(c, a)) : nan();
    }
    return e;
  }

  double offset_sigma_ns(int id) const { return has_estimate ? factor.offset_sigma_ns(id) : nan(); }
  Vec3 gyro_bias_sigma() const { return has_estimate ? factor.gyro_bias_sigma() : Vec3::Constant(nan()); }
  // Of kappa = 1 / (1 + s): sigma_s = sigma_kappa / kappa^2.
  double doppler_scale_sigma(int radar) const {
    if (!opt.estimate_doppler_scales) return nan();
    if (!scales.free(radar)) return 0.0;  // the reference: held
    const DopplerScale* d = scales.find(radar);
    if (!has_estimate || d == nullptr) return nan();
    return factor.doppler_scale_sigma(radar) / (d->kappa * d->kappa);
  }
  double offset_ns(int id) const {
    const Clock* c = clocks.find(id);
    return c == nullptr ? 0.0 : c->offset_s * 1e9;
  }
};

// ------------------------------------------------------------------ public API

FixedLagSmoother::FixedLagSmoother(const SmootherOptions& options)
    : impl_(std::make_unique<Impl>(options)) {}
FixedLagSmoother::~FixedLagSmoother() = default;
FixedLagSmoother::FixedLagSmoother(FixedLagSmoother&&) noexcept = default;
FixedLagSmoother& FixedLagSmoother::operator=(FixedLagSmoother&&) noexcept = default;

void FixedLagSmoother::set_camera_time_offset(TimeNs offset_ns) {
  if (impl_->started) throw std::logic_error("set_camera_time_offset: call it before the first add()");
  impl_->clocks.clock(kCameraClock).offset_s = ns_to_s(offset_ns);
}
void FixedLagSmoother::set_radar_time_offset(int radar, TimeNs offset_ns) {
  if (!radar_index_ok(radar)) throw std::invalid_argument("set_radar_time_offset: radar index out of range");
  if (impl_->started) throw std::logic_error("set_radar_time_offset: call it before the first add()");
  impl_->clocks.clock(radar_clock(radar)).offset_s = ns_to_s(offset_ns);
}
void FixedLagSmoother::set_imu_time_offset(TimeNs offset_ns) {
  if (impl_->started) throw std::logic_error("set_imu_time_offset: call it before the first add()");
  impl_->clocks.clock(kImuClock).offset_s = ns_to_s(offset_ns);
}
double FixedLagSmoother::camera_time_offset_ns() const { return impl_->offset_ns(kCameraClock); }
double FixedLagSmoother::radar_time_offset_ns(int radar) const { return impl_->offset_ns(radar_clock(radar)); }
double FixedLagSmoother::camera_time_offset_sigma_ns() const { return impl_->offset_sigma_ns(kCameraClock); }
double FixedLagSmoother::imu_time_offset_ns() const { return impl_->offset_ns(kImuClock); }
double FixedLagSmoother::imu_time_offset_sigma_ns() const { return impl_->offset_sigma_ns(kImuClock); }
double FixedLagSmoother::radar_time_offset_sigma_ns(int radar) const {
  return impl_->offset_sigma_ns(radar_clock(radar));
}

Admission FixedLagSmoother::add(const RadarVelocityMeasurement& m) { return impl_->add(m); }
Admission FixedLagSmoother::add(const AngularVelocityMeasurement& m) { return impl_->add(m); }
Admission FixedLagSmoother::add(const GyroMeasurement& m) { return impl_->add(m); }
Admission FixedLagSmoother::add(const AccelMeasurement& m) { return impl_->add_accel(m); }
Admission FixedLagSmoother::add(const DopplerScanMeasurement& m) { return impl_->add(m); }
Admission FixedLagSmoother::add(const NormalFlowPatchMeasurement& m) { return impl_->add(m); }

bool FixedLagSmoother::update_due() const { return impl_->update_due(); }
void FixedLagSmoother::update() { impl_->update(); }
void FixedLagSmoother::flush() { impl_->finish(); }

std::vector<TwistEstimate> FixedLagSmoother::take_output() {
  std::vector<TwistEstimate> v(impl_->out.begin(), impl_->out.end());
  impl_->out.clear();
  return v;
}

bool FixedLagSmoother::has_estimate() const { return impl_->has_estimate; }
TimeNs FixedLagSmoother::query_begin_ns() const {
  impl_->check_query(impl_->solved_until);
  return impl_->knots.first_stored * impl_->knots.dt;
}
TimeNs FixedLagSmoother::query_end_ns() const {
  impl_->check_query(impl_->solved_until);
  return impl_->solved_until;
}
TwistSample FixedLagSmoother::twist_at(TimeNs t) const {
  impl_->check_query(t);
  return impl_->estimate(t, false).sample();
}
TwistEstimate FixedLagSmoother::estimate_at(TimeNs t) const {
  impl_->check_query(t);
  return impl_->estimate(t, true);
}
Vec3 FixedLagSmoother::gyro_bias_sigma() const { return impl_->gyro_bias_sigma(); }
Vec3 FixedLagSmoother::gyro_bias() const {
  return observed_or_nan(impl_->gyro.b, impl_->gyro_bias_sigma(), impl_->opt.gyro_bias_prior_sigma);
}
Vec3 FixedLagSmoother::accel_bias_sigma() const {
  return impl_->has_estimate ? impl_->factor.accel_bias_sigma() : Vec3::Constant(nan());
}
Vec3 FixedLagSmoother::accel_bias() const {
  return observed_or_nan(impl_->accel.ba, accel_bias_sigma(), impl_->opt.accel_bias_prior_sigma);
}
Vec3 FixedLagSmoother::gravity_body() const {
  const AccelStates& a = impl_->accel;
  if (!a.used || !impl_->has_estimate) return Vec3::Constant(nan());
  return a.R_rB.transpose() * a.g;
}
double FixedLagSmoother::doppler_scale_sigma(int radar) const { return impl_->doppler_scale_sigma(radar); }
// b = beta / kappa; sigma_b ~ sigma_beta / kappa.
double FixedLagSmoother::doppler_bias_sigma(int radar) const {
  const DopplerScale* d = impl_->scales.find(radar);
  if (!impl_->opt.estimate_doppler_biases || !impl_->has_estimate || d == nullptr) return nan();
  return impl_->factor.doppler_bias_sigma(radar) / d->kappa;
}
double FixedLagSmoother::doppler_bias(int radar) const {
  if (!observed(doppler_bias_sigma(radar), impl_->opt.doppler_bias_prior_sigma)) return nan();
  const DopplerScale* d = impl_->scales.find(radar);
  return d->beta / d->kappa;
}
double FixedLagSmoother::doppler_scale(int radar) const {
  const double sd = impl_->doppler_scale_sigma(radar);
  if (sd == 0.0) return 0.0;  // the reference
  if (!observed(sd, impl_->opt.doppler_scale_prior_sigma)) return nan();
  return 1.0 / impl_->scales.find(radar)->kappa - 1.0;
}
const SmootherOptions& FixedLagSmoother::options() const { return impl_->opt; }
const SmootherStats& FixedLagSmoother::stats() const { return impl_->stats; }

}  // namespace twist::est
