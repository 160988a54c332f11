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
// Layout: knot k's v_B at rows 6 (k - first_active) + 0..2, its w_B at + 3..5; after the knots,
// once a gyro sample has come, the gyro bias (3 rows). Each leaving knot diffuses the bias by
// its random walk (diffuse_block) over everything H holds, the window's own gyro data included:
// the Ceres solver diffuses its marginalisation prior only. The two differ by the walk over one
// window (1e-4 rad/s^2/sqrt(Hz) over 0.4 s: 6e-5 rad/s), far below the bias's own sigma.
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
  }

 private:
  int lin_index(TimeNs knot, int spline, int comp) const {
    return static_cast<int>(kKnotDim * (knot - s_.knots.first_active) + 3 * spline + comp);
  }
  void accumulate(ceres::CostFunction& cost, TimeNs seg, const std::vector<int>& spl, bool bias = false);
  int bias_row() const { return static_cast<int>(H_.rows()) - nb_; }
  void add_gyro_bias();

  WindowState s_;
  Eigen::Matrix4d G2_;  // smoothness Gram matrix of one segment
  // 1/2 x^T H x - b^T x over the active knots.
  Eigen::MatrixXd H_;
  Eigen::VectorXd b_;
  int nb_ = 0;  // rows of the gyro bias after the knots (0 or 3)
};

// The new knot completes a segment: add its smoothness c (G_2 (x) I_3) on that segment's knots.
void LinearWindowSolver::knot_added() {
  const int n = static_cast<int>(H_.rows());
  H_.conservativeResize(n + kKnotDim, n + kKnotDim);
  H_.rightCols(kKnotDim).setZero();
  H_.bottomRows(kKnotDim).setZero();
  b_.conservativeResize(n + kKnotDim);
  b_.tail(kKnotDim).setZero();
  if (nb_ > 0) {
    // The bias stays last: its rows and columns move past the new knot's.
    const int nk = n - nb_;
    H_.block(nk + kKnotDim, 0, nb_, nk) = H_.block(nk, 0, nb_, nk);
    H_.block(0, nk + kKnotDim, nk, nb_) = H_.block(0, nk, nk, nb_);
    H_.bottomRightCorner(nb_, nb_) = H_.block(nk, nk, nb_, nb_);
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
    std::unique_ptr<ceres::CostFunction> c(make_radar_velocity_cost(item.radar, item.L, st));
    accumulate(*c, seg, {0, 0, 0, 0, 1, 1, 1, 1});
  } else if (item.kind == Kind::kAngular) {
    std::unique_ptr<ceres::CostFunction> c(make_angular_velocity_cost(item.angular, item.L, st));
    accumulate(*c, seg, {1, 1, 1, 1});
  } else if (item.kind == Kind::kGyro) {
    if (nb_ == 0) add_gyro_bias();
    std::unique_ptr<ceres::CostFunction> c(make_gyro_cost(item.angular, item.L, st));
    accumulate(*c, seg, {1, 1, 1, 1}, true);
  }
  // Doppler and flows never arrive here: they make the problem nonlinear (tightly_coupled).
}

// The bias's rows, with its prior N(b_0, sigma^2) around the current estimate (at the start, or
// the one kept through a restart).
void LinearWindowSolver::add_gyro_bias() {
  const int n = static_cast<int>(H_.rows());
  nb_ = 3;
  H_.conservativeResize(n + nb_, n + nb_);
  H_.rightCols(nb_).setZero();
  H_.bottomRows(nb_).setZero();
  b_.conservativeResize(n + nb_);
  b_.tail(nb_).setZero();
  s_.gyro.used = true;
  const double sig = s_.opt.gyro_bias_prior_sigma;
  if (sig > 0.0) {
    H_.bottomRightCorner(nb_, nb_).diagonal().setConstant(1.0 / (sig * sig));
    b_.tail(nb_) = s_.gyro.b / (sig * sig);
  }
}

// H += J^T J, b -= J^T r0 for a cost evaluated at zero knots (and zero bias). `spl` gives for
// each knot block whether it is v (0) or w (1); a trailing offset block is ignored (fixed here),
// and with `bias` the block after it is the gyro bias.
void LinearWindowSolver::accumulate(ceres::CostFunction& cost, TimeNs seg, const std::vector<int>& spl, bool bias) {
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
  const int cols = 3 * nk + (bias ? 3 : 0);
  Eigen::MatrixXd J(m, cols);
  std::vector<int> idx(cols);
  for (int k = 0; k < nk; ++k) {
    J.middleCols(3 * k, 3) = Eigen::Map<Eigen::Matrix<double, -1, 3, Eigen::RowMajor>>(jac[k].data(), m, 3);
    const TimeNs knot = seg + (k % kOrder);
    for (int i = 0; i < 3; ++i) idx[3 * k + i] = lin_index(knot, spl[k], i);
  }
  if (bias) {
    J.rightCols(3) = Eigen::Map<Eigen::Matrix<double, -1, 3, Eigen::RowMajor>>(jac[nk + 1].data(), m, 3);
    for (int i = 0; i < 3; ++i) idx[3 * nk + i] = bias_row() + i;
  }
  const Eigen::MatrixXd JtJ = J.transpose() * J;
  const Eigen::VectorXd Jtr = J.transpose() * r0;
  for (int a = 0; a < cols; ++a) {
    b_[idx[a]] -= Jtr[a];
    for (int c = 0; c < cols; ++c) H_(idx[a], idx[c]) += JtJ(a, c);
  }
}

bool LinearWindowSolver::solve(const SolveMode&, WindowFactor* factor) {
  factor->gyro_bias_row = nb_ > 0 ? bias_row() : -1;  // before compute: it borders its group
  factor->compute(H_, s_.opt.observability_eps);
  factor->clock_index.clear();
  const Eigen::VectorXd x = factor->solve_columns(b_);
  Knots& K = s_.knots;
  for (TimeNs k = K.first_active; k <= K.last(); ++k) {
    K.v[K.slot(k)] = x.segment<3>(kKnotDim * (k - K.first_active));
    K.w[K.slot(k)] = x.segment<3>(kKnotDim * (k - K.first_active) + 3);
  }
  if (nb_ > 0) s_.gyro.b = x.tail<3>();
  return true;
}

void LinearWindowSolver::marginalise_front() {
  std::vector<int> drop(kKnotDim);
  for (int i = 0; i < kKnotDim; ++i) drop[i] = i;
  Marginal m = marginalize(H_, b_, drop, s_.opt.observability_eps);
  H_ = std::move(m.H);
  b_ = std::move(m.b);
  if (nb_ > 0) diffuse_block(&H_, &b_, bias_row(), nb_, gyro_bias_step_variance(s_.opt, s_.knots.dt_s));
}

}  // namespace

std::unique_ptr<WindowSolver> make_linear_solver(WindowState state) {
  return std::make_unique<LinearWindowSolver>(state);
}

}  // namespace twist::est::detail
