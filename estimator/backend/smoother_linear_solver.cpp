// Exact linear window solver (loosely coupled, offsets fixed, no robust loss).
//
// Every residual is affine in the knots, r(x) = J x + r(0), so the window cost is exactly
//   E(x) = 1/2 x^T H x - b^T x + const,   H = sum J^T J,   b = -sum J^T r(0),
// and each measurement is folded into (H, b) once, when it arrives; nothing is stored. The
// solution is x = H^+ b. Integrating out the oldest knot d from the Gaussian exp(-E) leaves
//   H' = H_kk - H_kd H_dd^+ H_dk,   b' = b_k - H_kd H_dd^+ b_d
// (Schur complement), which is the exact marginal: the fixed-lag result equals a batch solve
// of all the data, up to the lag.
//
// Layout: knot k's v_B at rows 6 (k - first_active) + 0..2, its w_B at + 3..5; after the knots
// the slow states in order of arrival: the gyro bias (3 rows) once a gyro sample has come, the
// accelerometer bias and gravity (3 each) once an accelerometer sample has, a radar's Doppler
// scale kappa and bias beta (1 row each) once that radar's first velocity has.
// Each leaving knot diffuses them by their random walks (diffuse_block) over everything H
// holds, the window's own data included: the Ceres solver diffuses its marginalisation prior
// only. The two differ by the walk over one window (gyro: 1e-4 rad/s^2/sqrt(Hz) over 0.4 s,
// 6e-5 rad/s), far below the bias's own sigma.
#include <ceres/ceres.h>

#include "smoother_solver.h"
#include "twist/est/smoother_costs.h"

namespace twist::est::detail {
namespace {

class LinearWindowSolver final : public WindowSolver {
 public:
  explicit LinearWindowSolver(WindowState state) : s_(state), G2_(Spline::derivative_gram(2)) {}

  void knot_added() override;
  void add(Item&& item, TimeNs seg) override;
  bool solve(const SolveMode& mode, WindowFactor* factor) override;
  void marginalise_front() override;
  void reset() override {
    H_.resize(0, 0);
    b_.resize(0);
    nb_ = 0;
    slow_.clear();
  }

 private:
  int lin_index(TimeNs knot, int spline, int comp) const {
    return static_cast<int>(kKnotDim * (knot - s_.knots.first_active) + 3 * spline + comp);
  }
  // A slow state: kGyroBias, a radar's index (its Doppler scale) or bias_id(radar) (its Doppler
  // bias), and its place in the tail.
  static constexpr int kGyroBias = -1, kAccelBias = -2, kGravity = -3;
  static constexpr int kBiasIds = 1 << 20;
  static int bias_id(int radar) { return kBiasIds + radar; }
  struct Slow {
    int id;
    int offset;  // rows after the knots
    int size;
  };
  void accumulate(ceres::CostFunction& cost, TimeNs seg, const std::vector<int>& spl,
                  const std::vector<int>& slow_ids = {});
  int tail_row() const { return static_cast<int>(H_.rows()) - nb_; }
  const Slow* find_slow(int id) const;
  int slow_row(int id) const { return tail_row() + find_slow(id)->offset; }
  // Appends the rows of a slow state at `value` with the prior N(value, sigma^2) (none for 0).
  void add_slow(int id, int size, const double* value, double sigma);

  WindowState s_;
  Eigen::Matrix4d G2_;  // smoothness Gram matrix of one segment
  // 1/2 x^T H x - b^T x over the active knots.
  Eigen::MatrixXd H_;
  Eigen::VectorXd b_;
  int nb_ = 0;  // rows of the slow states after the knots
  std::vector<Slow> slow_;
};

auto LinearWindowSolver::find_slow(int id) const -> const Slow* {
  for (const Slow& x : slow_)
    if (x.id == id) return &x;
  return nullptr;
}

// The new knot completes a segment: add its smoothness c (G_2 (x) I_3) on that segment's knots.
void LinearWindowSolver::knot_added() {
  const int n = static_cast<int>(H_.rows());
  H_.conservativeResize(n + kKnotDim, n + kKnotDim);
  H_.rightCols(kKnotDim).setZero();
  H_.bottomRows(kKnotDim).setZero();
  b_.conservativeResize(n + kKnotDim);
  b_.tail(kKnotDim).setZero();
  if (nb_ > 0) {
    // The slow states stay last: their rows and columns move past the new knot's (copies: with
    // more slow rows than a knot has, source and destination overlap).
    const int nk = n - nb_;
    H_.block(nk + kKnotDim, 0, nb_, nk) = H_.block(nk, 0, nb_, nk).eval();
    H_.block(0, nk + kKnotDim, nk, nb_) = H_.block(0, nk, nk, nb_).eval();
    H_.bottomRightCorner(nb_, nb_) = H_.block(nk, nk, nb_, nb_).eval();
    b_.tail(nb_) = b_.segment(nk, nb_).eval();
    H_.block(nk, 0, kKnotDim, n + kKnotDim).setZero();
    H_.block(0, nk, n + kKnotDim, kKnotDim).setZero();
    b_.segment(nk, kKnotDim).setZero();
  }
  const TimeNs s = s_.knots.last() - (kOrder - 1);
  if (s < s_.knots.first_active) return;
  for (int spline = 0; spline < 2; ++spline) {
    const double c = smoothness_weight(s_.opt, s_.knots.dt_s, spline == 1);
    if (c == 0.0) continue;
    for (int a = 0; a < kOrder; ++a)
      for (int bb = 0; bb < kOrder; ++bb)
        for (int i = 0; i < 3; ++i) {
          H_(lin_index(s + a, spline, i), lin_index(s + bb, spline, i)) += c * G2_(a, bb);
        }
  }
}

void LinearWindowSolver::add(Item&& item, TimeNs seg) {
  const SegmentTime st{ns_to_s(item.t + s_.clocks.offset_ns(item.clock) - seg * s_.knots.dt),
                       s_.knots.dt_s};
  if (item.kind == Kind::kRadar) {
    const int radar = item.radar.radar;
    const bool scale = s_.scales.free(radar), bias = s_.scales.bias_free(radar);
    std::vector<int> slow;
    if (scale) {
      if (!find_slow(radar)) add_slow(radar, 1, &s_.scales.scale(radar).kappa, s_.opt.doppler_scale_prior_sigma);
      slow.push_back(radar);
    }
    if (bias) {
      // beta = kappa b: its prior's sigma in m/s, as b's (kappa ~ 1).
      if (!find_slow(bias_id(radar)))
        add_slow(bias_id(radar), 1, &s_.scales.scale(radar).beta, s_.opt.doppler_bias_prior_sigma);
      slow.push_back(bias_id(radar));
    }
    std::unique_ptr<ceres::CostFunction> c(make_radar_velocity_cost(item.radar, item.L, st, scale, bias));
    accumulate(*c, seg, {0, 0, 0, 0, 1, 1, 1, 1}, slow);
  } else if (item.kind == Kind::kAngular) {
    std::unique_ptr<ceres::CostFunction> c(make_angular_velocity_cost(item.angular, item.L, st));
    accumulate(*c, seg, {1, 1, 1, 1});
  } else if (item.kind == Kind::kGyro) {
    if (!find_slow(kGyroBias)) {
      s_.gyro.used = true;
      add_slow(kGyroBias, 3, s_.gyro.data(), s_.opt.gyro_bias_prior_sigma);
    }
    std::unique_ptr<ceres::CostFunction> c(make_gyro_cost(item.angular, item.L, st));
    accumulate(*c, seg, {1, 1, 1, 1}, {kGyroBias});
  } else if (item.kind == Kind::kAccel) {
    if (!find_slow(kAccelBias)) {
      add_slow(kAccelBias, 3, s_.accel.ba.data(), s_.opt.accel_bias_prior_sigma);
      add_slow(kGravity, 3, s_.accel.g.data(), s_.opt.gravity_prior_sigma);
    }
    std::unique_ptr<ceres::CostFunction> c(make_accel_cost(item.accel, item.L, st, item.w_hat, item.R_rB));
    accumulate(*c, seg, {0, 0, 0, 0, 1, 1, 1, 1}, {kAccelBias, kGravity});
  }
  // Doppler and flows never arrive here: they make the problem nonlinear (tightly_coupled).
}

// At the start, or with the estimate kept through a restart as the prior's mean.
void LinearWindowSolver::add_slow(int id, int size, const double* value, double sigma) {
  const int n = static_cast<int>(H_.rows());
  H_.conservativeResize(n + size, n + size);
  H_.rightCols(size).setZero();
  H_.bottomRows(size).setZero();
  b_.conservativeResize(n + size);
  b_.tail(size).setZero();
  slow_.push_back({id, nb_, size});
  nb_ += size;
  if (sigma > 0.0) {
    H_.bottomRightCorner(size, size).diagonal().setConstant(1.0 / (sigma * sigma));
    b_.tail(size) = Eigen::Map<const Eigen::VectorXd>(value, size) / (sigma * sigma);
  }
}

// H += J^T J, b -= J^T r0 for a cost evaluated at zero knots (and zero slow state). `spl` gives
// for each knot block whether it is v (0) or w (1); a trailing offset block is ignored (fixed
// here), and the blocks after it are the slow states `slow_ids`.
void LinearWindowSolver::accumulate(ceres::CostFunction& cost, TimeNs seg, const std::vector<int>& spl,
                                    const std::vector<int>& slow_ids) {
  const int m = cost.num_residuals();
  const auto& sizes = cost.parameter_block_sizes();
  std::vector<std::vector<double>> values(sizes.size()), jac(sizes.size());
  std::vector<const double*> params(sizes.size());
  std::vector<double*> jptr(sizes.size());
  for (std::size_t k = 0; k < sizes.size(); ++k) {
    values[k].assign(sizes[k], 0.0);
    jac[k].assign(static_cast<std::size_t>(m) * sizes[k], 0.0);
    params[k] = values[k].data();
    jptr[k] = jac[k].data();
  }
  Eigen::VectorXd r0(m);
  cost.Evaluate(params.data(), r0.data(), jptr.data());
  const int nk = static_cast<int>(spl.size());
  std::vector<const Slow*> slow;
  int ns = 0;
  for (int id : slow_ids) {
    slow.push_back(find_slow(id));
    ns += slow.back()->size;
  }
  const int cols = 3 * nk + ns;
  Eigen::MatrixXd J(m, cols);
  std::vector<int> idx(cols);
  for (int k = 0; k < nk; ++k) {
    J.middleCols(3 * k, 3) = Eigen::Map<Eigen::Matrix<double, -1, 3, Eigen::RowMajor>>(jac[k].data(), m, 3);
    const TimeNs knot = seg + (k % kOrder);
    for (int i = 0; i < 3; ++i) idx[3 * k + i] = lin_index(knot, spl[k], i);
  }
  for (std::size_t k = 0, col = 3 * nk; k < slow.size(); col += slow[k]->size, ++k) {
    const int sz = slow[k]->size;
    J.middleCols(col, sz) = Eigen::Map<Eigen::Matrix<double, -1, -1, Eigen::RowMajor>>(jac[nk + 1 + k].data(), m, sz);
    for (int i = 0; i < sz; ++i) idx[col + i] = tail_row() + slow[k]->offset + i;
  }
  const Eigen::MatrixXd JtJ = J.transpose() * J;
  const Eigen::VectorXd Jtr = J.transpose() * r0;
  for (int a = 0; a < cols; ++a) {
    b_[idx[a]] -= Jtr[a];
    for (int c = 0; c < cols; ++c) H_(idx[a], idx[c]) += JtJ(a, c);
  }
}

bool LinearWindowSolver::solve(const SolveMode&, WindowFactor* factor) {
  // Before compute: the slow states border their groups.
  factor->gyro_bias_row = find_slow(kGyroBias) ? slow_row(kGyroBias) : -1;
  factor->accel_bias_row = find_slow(kAccelBias) ? slow_row(kAccelBias) : -1;
  factor->gravity_row = find_slow(kGravity) ? slow_row(kGravity) : -1;
  factor->scale_row.clear();
  factor->bias_row.clear();
  for (const Slow& x : slow_) {
    if (x.id < 0) continue;
    (x.id >= kBiasIds ? factor->bias_row[x.id - kBiasIds] : factor->scale_row[x.id]) = tail_row() + x.offset;
  }
  factor->compute(H_, s_.opt.observability_eps);
  factor->clock_index.clear();
  const Eigen::VectorXd x = factor->solve_columns(b_);
  Knots& K = s_.knots;
  for (TimeNs k = K.first_active; k <= K.last(); ++k) {
    K.v[K.slot(k)] = x.segment<3>(kKnotDim * (k - K.first_active));
    K.w[K.slot(k)] = x.segment<3>(kKnotDim * (k - K.first_active) + 3);
  }
  for (const Slow& x_s : slow_) {
    const int row = tail_row() + x_s.offset;
    if (x_s.id == kGyroBias) {
      s_.gyro.b = x.segment<3>(row);
    } else if (x_s.id == kAccelBias) {
      s_.accel.ba = x.segment<3>(row);
    } else if (x_s.id == kGravity) {
      s_.accel.g = x.segment<3>(row);
    } else if (x_s.id >= kBiasIds) {
      s_.scales.scale(x_s.id - kBiasIds).beta = x[row];
    } else {
      s_.scales.scale(x_s.id).kappa = x[row];
    }
  }
  return true;
}

void LinearWindowSolver::marginalise_front() {
  std::vector<int> drop(kKnotDim);
  for (int i = 0; i < kKnotDim; ++i) drop[i] = i;
  Marginal m = marginalize(H_, b_, drop, s_.opt.observability_eps);
  H_ = std::move(m.H);
  b_ = std::move(m.b);
  for (const Slow& x : slow_) {
    const double dt = s_.knots.dt_s;
    const double var = x.id == kGyroBias    ? gyro_bias_step_variance(s_.opt, dt)
                       : x.id == kAccelBias ? accel_bias_step_variance(s_.opt, dt)
                       : x.id == kGravity   ? gravity_step_variance(s_.opt, dt)
                       : x.id >= kBiasIds   ? doppler_bias_step_variance(s_.opt, dt)
                                            : doppler_scale_step_variance(s_.opt, dt);
    if (var > 0.0) diffuse_block(&H_, &b_, tail_row() + x.offset, x.size, var);
  }
}

}  // namespace

std::unique_ptr<WindowSolver> make_linear_solver(WindowState state) {
  return std::make_unique<LinearWindowSolver>(state);
}

}  // namespace twist::est::detail
