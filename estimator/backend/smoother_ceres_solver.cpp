// Ceres window solver: clock offsets, tight coupling or a robust loss make the window nonlinear
// (a robust loss alone: IRLS without Ceres, see affine_window()).
//
// The window keeps its measurements and, at each update, minimises over the active knots x,
// the estimated offsets delta and the patch inverse depths rho
//   E = 1/2 sum_i rho_loss(|r_i(x, delta, rho)|^2) + smoothness + 1/2 |A [x; delta] + c|^2
// by Levenberg-Marquardt. Each measurement sits in the segment of its time at the current
// offset, u = (t_rel + delta) / dt; a solve may move delta by at most dt / 2 so that u stays
// near [0, 1] (the segment is re-chosen at the next update). The information of the whole
// window at the solution, with the inverse depths eliminated (each lives in one patch),
//   H = sum J^T J  ->  H - h_l h_l^T / H_ll,
// gives the covariances and tells which directions the data determine. A newly estimated
// offset enters the prior with  r = (delta - delta_0) / sigma_delta.
#include <ceres/ceres.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <deque>

#include "smoother_marginaliser.h"
#include "smoother_solver.h"
#include "twist/est/information.h"
#include "twist/est/smoother_costs.h"

namespace twist::est::detail {
namespace {

// Sqrt of the smoothness Gram matrix of one segment: G_2 = S^T S (S = Lambda^1/2 V^T).
Eigen::Matrix4d gram_sqrt() {
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> es(Spline::derivative_gram(2));
  const Eigen::Vector4d lam = es.eigenvalues().cwiseMax(0.0);
  return lam.cwiseSqrt().asDiagonal() * es.eigenvectors().transpose();
}

std::unique_ptr<ceres::LossFunction> make_loss(const SmootherOptions& opt) {
  if (opt.loss == SmootherLoss::kHuber) return std::make_unique<ceres::HuberLoss>(opt.loss_scale);
  if (opt.loss == SmootherLoss::kCauchy) return std::make_unique<ceres::CauchyLoss>(opt.loss_scale);
  return nullptr;
}

ceres::Solver::Options solver_options(const SmootherOptions& opt) {
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  so.sparse_linear_algebra_library_type = ceres::EIGEN_SPARSE;
  so.max_num_iterations = opt.max_iterations;
  so.function_tolerance = opt.function_tolerance;
  so.gradient_tolerance = 1e-14;
  so.parameter_tolerance = 1e-14;
  so.num_threads = 1;
  so.logging_type = ceres::SILENT;
  so.minimizer_progress_to_stdout = false;
  return so;
}

class CeresWindowSolver final : public WindowSolver {
 public:
  explicit CeresWindowSolver(WindowState state) : s_(state), S2_(gram_sqrt()), loss_(make_loss(state.opt)) {}

  void add(Item&& item, TimeNs) override { items_.push_back(std::move(item)); }
  bool solve(const SolveMode& mode, WindowFactor* factor) override;
  void marginalise_front() override {
    const TimeNs s = s_.knots.first_active;
    marginalise_knot(terms_, s, s_.knots.vk(s), s_.knots.wk(s), s_.clocks, loss_.get(),
                     s_.opt.observability_eps, &prior_);
    diffuse_prior(&prior_, s_.gyro.data(), gyro_bias_step_variance(s_.opt, s_.knots.dt_s),
                  s_.opt.observability_eps);
    diffuse_prior(&prior_, s_.accel.ba.data(), accel_bias_step_variance(s_.opt, s_.knots.dt_s),
                  s_.opt.observability_eps);
    diffuse_prior(&prior_, s_.accel.g.data(), gravity_step_variance(s_.opt, s_.knots.dt_s), s_.opt.observability_eps);
    for (auto& [radar, d] : s_.scales.all()) {
      diffuse_prior(&prior_, &d.kappa, doppler_scale_step_variance(s_.opt, s_.knots.dt_s), s_.opt.observability_eps);
      diffuse_prior(&prior_, &d.beta, doppler_bias_step_variance(s_.opt, s_.knots.dt_s), s_.opt.observability_eps);
    }
  }
  void end_update() override {
    terms_.clear();  // they point into the items erased next
    items_.erase(std::remove_if(items_.begin(), items_.end(), [](const Item& it) { return it.dead; }),
                 items_.end());
  }
  void reset() override {
    items_.clear();
    prior_ = Prior();
    for (auto& [id, c] : s_.clocks.all()) c.in_prior = false;
    s_.gyro.in_prior = false;
    s_.accel.in_prior = false;
    for (auto& [radar, d] : s_.scales.all()) d.in_prior = d.beta_in_prior = false;
  }
  TimeNs held_segment() const override { return held_segment_; }

 private:
  TimeNs choose_held_segment(bool flush);
  TimeNs item_segment(const Item& it, SegmentTime* st);
  void init_rho(Item& it, TimeNs seg, const SegmentTime& st);
  std::vector<double*> knot_blocks(TimeNs seg, bool with_v);
  void add_item_terms(Item& it, std::vector<Term>* terms);
  void add_smoothness_terms(std::vector<Term>* terms);
  void add_clock_priors();
  void add_gyro_bias_prior();
  void add_scale_priors();
  void add_accel_priors();
  std::vector<Term> build_terms(bool flush);
  bool offset_observable(int id) const;
  void minimise(ceres::Problem& problem, const std::vector<double*>& free_clocks, bool settled);
  bool affine_window() const;
  void minimise_irls(WindowFactor* factor);
  std::unordered_map<const double*, int> window_index(WindowFactor* factor, int* knot_params, int* n) const;
  void window_information(WindowFactor* factor);

  WindowState s_;
  Eigen::Matrix4d S2_;  // sqrt of the smoothness Gram matrix
  std::unique_ptr<ceres::LossFunction> loss_;
  std::deque<Item> items_;
  Prior prior_;
  std::vector<Term> terms_;  // of the current update, kept for the marginalisations
  TimeNs held_segment_ = std::numeric_limits<TimeNs>::max();
  // IRLS storage, kept across updates (see AffineTerms::build).
  AffineTerms affine_;
  Eigen::MatrixXd H_, Hd_;
  Eigen::VectorXd g_;
};

// The newest knot enters the newest segment with weight u^3 / 6 only. While the data there
// cover little of the segment (u < 1/2) it is nearly unobserved, and with the bilinear normal
// flows (rho_k v) Levenberg-Marquardt crawls along that direction: the measurements of that
// segment wait for the next update instead.
TimeNs CeresWindowSolver::choose_held_segment(bool flush) {
  const Knots& K = s_.knots;
  const TimeNs s_new = K.last() - (kOrder - 1);
  double u_new = 0.0;
  bool flows_new = false;
  for (const auto& it : items_) {
    const double u = static_cast<double>(it.t + s_.clocks.offset_ns(it.clock) - s_new * K.dt) /
                     static_cast<double>(K.dt);
    u_new = std::max(u_new, u);
    flows_new |= it.kind == Kind::kFlow && u >= 0.0;
  }
  return (!flush && s_new > K.first_active && flows_new && u_new < 0.5) ? s_new
                                                                       : std::numeric_limits<TimeNs>::max();
}

// Segment of a stored measurement at the current clock offset, inside the active knots.
TimeNs CeresWindowSolver::item_segment(const Item& it, SegmentTime* st) {
  const Knots& K = s_.knots;
  const TimeNs tau = it.t + s_.clocks.offset_ns(it.clock);
  TimeNs seg = floor_div(tau, K.dt);
  seg = std::clamp(seg, K.first_active, K.last() - (kOrder - 1));
  *st = {ns_to_s(it.t - seg * K.dt), K.dt_s};
  return seg;
}

// rho = argmin sum ((b^T w + rho a^T v - s) / sigma)^2 at the current knots, kept only when
// well conditioned (enough translation, a plausible depth).
void CeresWindowSolver::init_rho(Item& it, TimeNs seg, const SegmentTime& st) {
  const Vec4 B = Spline::basis((st.t_rel_s + s_.clocks.clock(it.clock).offset_s) / s_.knots.dt_s);
  Vec3 v, w;
  s_.knots.value(seg, B, &v, &w);
  const Mat3 R_CB = it.flow.T_B_C.R().transpose();
  const Vec3 wc = R_CB * w, vc = R_CB * (v + w.cross(it.flow.T_B_C.t));
  double num = 0.0, den = 0.0, vnorm = vc.norm();
  for (const auto& f : it.flow.flows) {
    const double x = f.x.x(), y = f.x.y();
    Eigen::Matrix<double, 2, 3> A, Bm;
    A << -1, 0, x, 0, -1, y;
    Bm << x * y, -(1 + x * x), y, 1 + y * y, -x * y, -x;
    const double a = f.n.dot(A * vc), bw = f.n.dot(Bm * wc);
    num += a * (f.s - bw) / (f.sigma * f.sigma);
    den += a * a / (f.sigma * f.sigma);
  }
  double rho = s_.opt.inverse_depth_init;
  if (vnorm > 1e-3 && den > 0.0) {
    const double r = num / den;
    if (std::isfinite(r) && r > 1e-3 && r < 1e3) rho = r;
  }
  it.rho = it.rho0 = rho;
  it.rho_set = true;
}

std::vector<double*> CeresWindowSolver::knot_blocks(TimeNs seg, bool with_v) {
  std::vector<double*> bl;
  if (with_v)
    for (int j = 0; j < kOrder; ++j) bl.push_back(s_.knots.vk(seg + j));
  for (int j = 0; j < kOrder; ++j) bl.push_back(s_.knots.wk(seg + j));
  return bl;
}

// Block order as smoother_costs.h lists it: knots, then the offset, then the inverse depth.
void CeresWindowSolver::add_item_terms(Item& it, std::vector<Term>* terms) {
  SegmentTime st;
  const TimeNs seg = item_segment(it, &st);
  if (seg >= held_segment_) return;
  double* delta = &s_.clocks.clock(it.clock).offset_s;
  auto push = [&](ceres::CostFunction* c, std::vector<double*> bl, bool robust) {
    Term t;
    t.cost.reset(c);
    t.blocks = std::move(bl);
    t.robust = robust && loss_ != nullptr;
    t.segment = seg;
    t.dead = &it.dead;
    terms->push_back(std::move(t));
  };
  auto blocks = [&](bool with_v) {
    auto bl = knot_blocks(seg, with_v);
    bl.push_back(delta);
    return bl;
  };
  switch (it.kind) {
    case Kind::kRadar: {
      const int radar = it.radar.radar;
      const bool scale = s_.scales.free(radar), bias = s_.scales.bias_free(radar);
      auto bl = blocks(true);
      if (scale) bl.push_back(&s_.scales.scale(radar).kappa);
      if (bias) bl.push_back(&s_.scales.scale(radar).beta);
      push(make_radar_velocity_cost(it.radar, it.L, st, scale, bias), bl, true);
      break;
    }
    case Kind::kAngular: push(make_angular_velocity_cost(it.angular, it.L, st), blocks(false), true); break;
    case Kind::kGyro: {
      auto bl = blocks(false);
      bl.push_back(s_.gyro.data());
      push(make_gyro_cost(it.angular, it.L, st), bl, true);
      break;
    }
    case Kind::kAccel: {
      auto bl = blocks(true);
      bl.push_back(s_.accel.ba.data());
      bl.push_back(s_.accel.g.data());
      push(make_accel_cost(it.accel, it.L, st, it.w_hat, it.R_rB), bl, true);
      break;
    }
    case Kind::kDoppler: {
      const auto& m = it.doppler;
      const bool scale = s_.scales.free(m.radar), bias = s_.scales.bias_free(m.radar);
      auto bl = blocks(true);
      if (scale) bl.push_back(&s_.scales.scale(m.radar).kappa);
      if (bias) bl.push_back(&s_.scales.scale(m.radar).beta);
      for (std::size_t i = 0; i < m.points.size(); ++i) {
        const double s = m.sigma.size() == 1 ? m.sigma[0] : m.sigma[i];
        push(make_doppler_cost(m.points[i], m.doppler[i], s, m.T_B_S, st, scale, bias), bl, true);
      }
      break;
    }
    case Kind::kFlow: {
      if (!it.rho_set) init_rho(it, seg, st);
      for (const auto& f : it.flow.flows) {
        auto bl = blocks(true);
        bl.push_back(&it.rho);
        push(make_normal_flow_cost(f, it.flow.T_B_C, st), bl, true);
        terms->back().depth = &it.rho;
      }
      if (s_.opt.inverse_depth_prior_sigma > 0.0) {
        Eigen::MatrixXd A(1, 1);
        A(0, 0) = 1.0 / s_.opt.inverse_depth_prior_sigma;
        Eigen::VectorXd c(1);
        c[0] = -it.rho0 / s_.opt.inverse_depth_prior_sigma;
        push(make_linear_cost(A, c, {1}), {&it.rho}, false);
        terms->back().depth = &it.rho;
      }
      break;
    }
  }
}

// Smoothness per segment: r = sqrt(c) (S_2 (x) I_3) [p_s .. p_s+3].
void CeresWindowSolver::add_smoothness_terms(std::vector<Term>* terms) {
  Knots& K = s_.knots;
  for (TimeNs s = K.first_active; s + (kOrder - 1) <= K.last() && s < held_segment_; ++s) {
    for (int spline = 0; spline < 2; ++spline) {
      const double c = smoothness_weight(s_.opt, K.dt_s, spline == 1);
      if (c == 0.0) continue;
      Eigen::MatrixXd A = Eigen::MatrixXd::Zero(3 * kOrder, 3 * kOrder);
      for (int a = 0; a < kOrder; ++a)
        for (int bb = 0; bb < kOrder; ++bb)
          for (int i = 0; i < 3; ++i) A(3 * a + i, 3 * bb + i) = std::sqrt(c) * S2_(a, bb);
      std::vector<double*> bl;
      for (int j = 0; j < kOrder; ++j) bl.push_back(spline == 0 ? K.vk(s + j) : K.wk(s + j));
      Term t;
      t.cost.reset(make_linear_cost(A, Eigen::VectorXd::Zero(3 * kOrder), {3, 3, 3, 3}));
      t.blocks = std::move(bl);
      t.segment = s;
      terms->push_back(std::move(t));
    }
  }
}

// An offset is estimated once something observes it (and from then on); before that it is
// held: letting an unobserved offset wander lets relinearisation invent information. The
// initial prior of an offset seen for the first time joins the marginalisation prior.
void CeresWindowSolver::add_clock_priors() {
  for (auto& [id, c] : s_.clocks.all()) c.active = c.free && (c.in_prior || offset_observable(id));
  for (auto& [id, c] : s_.clocks.all()) {
    if (!c.active || c.in_prior) continue;
    bool used = false;
    for (const auto& it : items_) used |= it.clock == id;
    if (!used) continue;
    append_prior(&prior_, &c.offset_s, 1, s_.opt.time_offset_prior_sigma_ns * 1e-9);
    c.in_prior = true;
  }
}

// The gyro bias's prior N(b_0, sigma^2) joins the marginalisation prior with its first sample.
void CeresWindowSolver::add_gyro_bias_prior() {
  GyroBias& g = s_.gyro;
  if (g.in_prior) return;
  bool used = false;
  for (const auto& it : items_) used |= it.kind == Kind::kGyro;
  if (!used) return;
  g.used = true;
  if (s_.opt.gyro_bias_prior_sigma > 0.0) {
    append_prior(&prior_, g.data(), 3, s_.opt.gyro_bias_prior_sigma);
    g.in_prior = true;
  }
}

// The accelerometer bias's prior N(b_0, sigma^2) and gravity's N(g_0, sigma_g^2) join with the
// first accelerometer sample.
void CeresWindowSolver::add_accel_priors() {
  AccelStates& a = s_.accel;
  if (a.in_prior) return;
  bool used = false;
  for (const auto& it : items_) used |= it.kind == Kind::kAccel;
  if (!used) return;
  if (s_.opt.accel_bias_prior_sigma > 0.0) append_prior(&prior_, a.ba.data(), 3, s_.opt.accel_bias_prior_sigma);
  append_prior(&prior_, a.g.data(), 3, s_.opt.gravity_prior_sigma);
  a.in_prior = true;
}

// A radar's Doppler scale prior N(1, sigma^2) on kappa, and its bias's N(0, sigma_b^2) on beta,
// join with its first measurement.
void CeresWindowSolver::add_scale_priors() {
  for (const auto& it : items_) {
    const int radar = it.kind == Kind::kRadar ? it.radar.radar : it.kind == Kind::kDoppler ? it.doppler.radar : -1;
    if (radar < 0) continue;
    DopplerScale& d = s_.scales.scale(radar);
    if (s_.scales.free(radar) && !d.in_prior && s_.opt.doppler_scale_prior_sigma > 0.0) {
      append_prior(&prior_, &d.kappa, 1, s_.opt.doppler_scale_prior_sigma);
      d.in_prior = true;
    }
    if (s_.scales.bias_free(radar) && !d.beta_in_prior && s_.opt.doppler_bias_prior_sigma > 0.0) {
      append_prior(&prior_, &d.beta, 1, s_.opt.doppler_bias_prior_sigma);
      d.beta_in_prior = true;
    }
  }
}

std::vector<Term> CeresWindowSolver::build_terms(bool flush) {
  std::vector<Term> terms;
  held_segment_ = choose_held_segment(flush);
  for (auto& it : items_) add_item_terms(it, &terms);
  add_smoothness_terms(&terms);
  add_clock_priors();
  add_gyro_bias_prior();
  add_accel_priors();
  add_scale_priors();
  if (!prior_.empty()) {
    Term t;
    t.cost.reset(make_linear_cost(prior_.A, prior_.c, prior_.sizes));
    t.blocks = prior_.blocks;
    t.segment = -1;
    terms.push_back(std::move(t));
  }
  return terms;
}

// Structural observability of a clock offset against the radar time base. The camera's: its
// angular velocities must be compared with w_B seen on the radar clock (radars at two
// different mounts) or on the IMU's (held), or its normal flows with v_B from the radar. The
// IMU's: its w_B likewise against the radars', or the camera's on a clock that is held or tied
// to the radars by flows (camera and IMU free with nothing else would only fix their
// difference). A radar's: another radar must see the same v_B.
bool CeresWindowSolver::offset_observable(int id) const {
  std::vector<Vec3> arms;
  bool flows = false, camera = false, radar_other = false, radar_self = false, gyro = false;
  for (const auto& it : items_) {
    if (it.clock == kImuClock) {
      gyro = true;
      continue;
    }
    if (it.clock == kCameraClock) {
      camera = true;
      flows |= it.kind == Kind::kFlow;
      continue;
    }
    (it.clock == id ? radar_self : radar_other) = true;
    const Vec3 t = it.kind == Kind::kRadar ? it.radar.T_B_S.t : it.doppler.T_B_S.t;
    bool known = false;
    for (const auto& a : arms) known |= (a - t).norm() < 1e-6;
    if (!known) arms.push_back(t);
  }
  const Clock* imu = s_.clocks.find(kImuClock);
  const Clock* cam = s_.clocks.find(kCameraClock);
  const bool imu_free = imu && imu->free, cam_free = cam && cam->free;
  const bool cam_tied = flows && !arms.empty();
  if (id == kCameraClock) return camera && ((gyro && !imu_free) || arms.size() >= 2 || cam_tied);
  if (id == kImuClock) return gyro && (arms.size() >= 2 || (camera && (!cam_free || cam_tied)));
  return radar_self && radar_other;
}

void CeresWindowSolver::minimise(ceres::Problem& problem, const std::vector<double*>& free_clocks,
                                 bool settled) {
  const ceres::Solver::Options so = solver_options(s_.opt);
  ceres::Solver::Summary summary;
  if (!free_clocks.empty() && !settled) {
    // The problem is bilinear in (knots, offsets): while an offset is still poorly known,
    // knots first with the offsets held, which is linear and converges at once, then both.
    for (double* p : free_clocks) problem.SetParameterBlockConstant(p);
    ceres::Solve(so, &problem, &summary);
    s_.stats.solver_iterations += static_cast<long>(summary.iterations.size());
    for (double* p : free_clocks) problem.SetParameterBlockVariable(p);
  }
  ceres::Solve(so, &problem, &summary);
  s_.stats.solver_iterations += static_cast<long>(summary.iterations.size());
}

// Loosely coupled with every offset held, each residual (radar velocity, angular velocity,
// smoothness, prior) is affine in the knots and only the robust loss makes the window
// nonlinear. Then iteratively reweighted least squares solves it: at x, the weights rho'(|r|^2)
// that linearise() applies give the normal equations H dx = -g of the reweighted problem, and
// x + dx minimises that. For Huber and Cauchy rho is concave in |r|^2, so each step minimises a
// majoriser of E and E never rises; the fixed point is the stationary point of E that
// Levenberg-Marquardt finds, without building a Ceres problem at every update.
bool CeresWindowSolver::affine_window() const {
  if (!s_.opt.robust_irls) return false;
  for (const auto& [id, c] : s_.clocks.all())
    if (c.active) return false;
  for (const auto& it : items_)
    if (it.kind == Kind::kDoppler || it.kind == Kind::kFlow) return false;
  return true;
}

// IRLS converges linearly: it stops once a step is a thousandth of a standard deviation
// (dx^T H dx is its squared length in them), far below anything an output shows. The terms
// are evaluated once, at the knots the update starts from (AffineTerms); each step then only
// reweights them. Leaves the information at the solution in *factor.
void CeresWindowSolver::minimise_irls(WindowFactor* factor) {
  int knot_params = 0, n = 0;
  const auto index = window_index(factor, &knot_params, &n);
  std::vector<const Term*> all;
  for (const auto& t : terms_) all.push_back(&t);
  AffineTerms& affine = affine_;
  affine.build(all, index, n, s_.clocks);
  Knots& K = s_.knots;
  Eigen::MatrixXd& H = H_;
  Eigen::VectorXd& g = g_;
  Eigen::MatrixXd& Hd = Hd_;
  Eigen::VectorXd x = Eigen::VectorXd::Zero(n);  // from the knots at the start
  WindowFactor step;
  step.gyro_bias_row = factor->gyro_bias_row;
  step.scale_row = factor->scale_row;
  step.accel_bias_row = factor->accel_bias_row;
  step.gravity_row = factor->gravity_row;
  step.bias_row = factor->bias_row;
  for (int it = 0; it < std::max(1, s_.opt.max_iterations); ++it) {
    affine.normal_equations(x, loss_.get(), &H, &g);
    // The step solves (H + lambda D) dx = -g with a Levenberg damping of 1e-8 of each diagonal
    // (1 where it is 0): g lies in the range of H, so the unobserved directions (w of radars
    // alone, whose H is singular) get no step, and the damped matrix keeps its band and a
    // Cholesky factor; the pseudo-inverse's eigen-decomposition at every step was 70% of a
    // 5-radar run. The fixed point (g = 0) does not depend on the damping.
    // The reweighting keeps the pattern of H (rho' > 0), so its groups are found once.
    Hd = H;
    for (int i = 0; i < n; ++i) Hd(i, i) += H(i, i) > 0.0 ? 1e-8 * H(i, i) : 1.0;
    if (it == 0) {
      step.compute(Hd, s_.opt.observability_eps);
    } else {
      step.refactor(Hd, s_.opt.observability_eps);
    }
    const Eigen::VectorXd dx = step.solve_columns(-g).col(0);
    if (!dx.allFinite()) break;
    x += dx;
    for (TimeNs k = K.first_active; k <= K.last(); ++k) {
      const int o = kKnotDim * static_cast<int>(k - K.first_active);
      for (int c = 0; c < 3; ++c) {
        K.vk(k)[c] += dx[o + c];
        K.wk(k)[c] += dx[o + 3 + c];
      }
    }
    if (factor->gyro_bias_row >= 0) s_.gyro.b += dx.segment<3>(factor->gyro_bias_row);
    if (factor->accel_bias_row >= 0) s_.accel.ba += dx.segment<3>(factor->accel_bias_row);
    if (factor->gravity_row >= 0) s_.accel.g += dx.segment<3>(factor->gravity_row);
    for (const auto& [radar, row] : factor->scale_row) s_.scales.scale(radar).kappa += dx[row];
    for (const auto& [radar, row] : factor->bias_row) s_.scales.scale(radar).beta += dx[row];
    ++s_.stats.solver_iterations;
    if (!(dx.dot(H * dx) > 1e-6)) break;
  }
  affine.normal_equations(x, loss_.get(), &H, &g);
  if (step.groups.empty()) {
    factor->compute(H, s_.opt.observability_eps);
  } else {
    factor->groups = step.groups;  // the damping only touched the diagonal
    factor->n = n;
    factor->refactor(H, s_.opt.observability_eps);
  }
}

// Rows of the active knots (v, w of each), after them the estimated offsets that a term holds,
// then the gyro bias, the accelerometer bias and gravity, the Doppler scales and biases; those
// rows go into factor->clock_index, gyro_bias_row, accel_bias_row, gravity_row, scale_row and
// bias_row when a factor is given.
std::unordered_map<const double*, int> CeresWindowSolver::window_index(WindowFactor* factor, int* knot_params,
                                                                     int* n_out) const {
  Knots& K = s_.knots;
  std::unordered_map<const double*, int> index;
  int n = 0;
  for (TimeNs k = K.first_active; k <= K.last(); ++k) {
    index[K.vk(k)] = n;
    index[K.wk(k)] = n + 3;
    n += kKnotDim;
  }
  *knot_params = n;
  // Whether a term holds block p (what Problem::HasParameterBlock said).
  auto used = [this](const double* p) {
    for (const auto& t : terms_)
      if (std::find(t.blocks.begin(), t.blocks.end(), p) != t.blocks.end()) return true;
    return false;
  };
  if (factor) {
    factor->clock_index.clear();
    factor->scale_row.clear();
    factor->bias_row.clear();
    factor->gyro_bias_row = factor->accel_bias_row = factor->gravity_row = -1;
  }
  for (auto& [id, c] : s_.clocks.all()) {
    if (!c.active || !used(&c.offset_s)) continue;
    if (factor) factor->clock_index[id] = n;
    index[&c.offset_s] = n++;
  }
  if (used(s_.gyro.data())) {
    if (factor) factor->gyro_bias_row = n;
    index[s_.gyro.data()] = n;
    n += 3;
  }
  if (used(s_.accel.ba.data())) {
    if (factor) factor->accel_bias_row = n;
    index[s_.accel.ba.data()] = n;
    n += 3;
    if (factor) factor->gravity_row = n;
    index[s_.accel.g.data()] = n;
    n += 3;
  }
  for (auto& [radar, d] : s_.scales.all()) {
    if (used(&d.kappa)) {
      if (factor) factor->scale_row[radar] = n;
      index[&d.kappa] = n++;
    }
    if (used(&d.beta)) {
      if (factor) factor->bias_row[radar] = n;
      index[&d.beta] = n++;
    }
  }
  *n_out = n;
  return index;
}

// Information of the whole window at the solution: covariance and observability, in the layout
// of window_index.
void CeresWindowSolver::window_information(WindowFactor* factor) {
  int knot_params = 0, n = 0;
  const auto index = window_index(factor, &knot_params, &n);
  std::vector<const Term*> all;
  for (const auto& t : terms_) all.push_back(&t);
  Eigen::MatrixXd Hw;
  Eigen::VectorXd gw;
  linearise(all, index, n, s_.clocks, loss_.get(), &Hw, &gw);
  factor->compute(Hw, s_.opt.observability_eps);
}

bool CeresWindowSolver::solve(const SolveMode& mode, WindowFactor* factor) {
  terms_ = build_terms(mode.flush);
  if (terms_.empty()) return false;
  if (affine_window()) {
    minimise_irls(factor);
    return true;
  }
  ceres::Problem::Options po;
  po.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  po.enable_fast_removal = false;
  ceres::Problem problem(po);
  for (auto& t : terms_) problem.AddResidualBlock(t.cost.get(), t.robust ? loss_.get() : nullptr, t.blocks);
  std::vector<double*> free_clocks;
  for (auto& [id, c] : s_.clocks.all()) {
    if (!problem.HasParameterBlock(&c.offset_s)) continue;
    if (!c.active) {
      problem.SetParameterBlockConstant(&c.offset_s);
      continue;
    }
    free_clocks.push_back(&c.offset_s);
    // A slow state moves by at most half a knot per update: the measurements' segments were
    // chosen for the current offset and the segment polynomials are only extended that far.
    problem.SetParameterLowerBound(&c.offset_s, 0, c.offset_s - 0.5 * s_.knots.dt_s);
    problem.SetParameterUpperBound(&c.offset_s, 0, c.offset_s + 0.5 * s_.knots.dt_s);
  }
  bool settled = mode.have_factor;
  for (auto& [id, c] : s_.clocks.all()) {
    if (c.active) settled = settled && factor->offset_sigma_ns(id) < 0.25 * static_cast<double>(s_.knots.dt);
  }
  minimise(problem, free_clocks, settled);
  window_information(factor);
  return true;
}

}  // namespace

std::unique_ptr<WindowSolver> make_ceres_solver(WindowState state) {
  return std::make_unique<CeresWindowSolver>(state);
}

}  // namespace twist::est::detail
