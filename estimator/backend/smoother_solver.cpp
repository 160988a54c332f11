#include "smoother_solver.h"

#include <algorithm>
#include <cmath>

namespace twist::est::detail {

// Connected components of H's non-zero pattern, by union-find over the coordinates: H is block
// diagonal over them, so its pseudo-inverse, null space and eigenvalues are those of the
// blocks (the same threshold on the same Jacobi-scaled entries), at a fraction of the cost.
void WindowFactor::compute(const Eigen::MatrixXd& H, double eps) {
  n = static_cast<int>(H.rows());
  groups.clear();
  factors.clear();
  std::vector<int> parent(n);
  for (int i = 0; i < n; ++i) parent[i] = i;
  auto root = [&parent](int i) {
    while (parent[i] != i) i = parent[i] = parent[parent[i]];
    return i;
  };
  for (int j = 0; j < n; ++j) {
    const double* col = H.col(j).data();
    for (int i = j + 1; i < n; ++i) {
      if (col[i] == 0.0) continue;
      const int a = root(i), b = root(j);
      if (a != b) parent[std::max(a, b)] = std::min(a, b);
    }
  }
  // Groups in order of their first coordinate, each in descending order: a group of one spline
  // component keeps the band of the knots, and the oldest knots come last in its factor, so
  // that the covariances of the outputs (taken as their knot leaves the window) need only the
  // factor's last rows (L^-1 of a vector that is zero above them).
  std::vector<int> group_of(n, -1);
  for (int i = 0; i < n; ++i) {
    const int r = root(i);
    if (group_of[r] < 0) {
      group_of[r] = static_cast<int>(groups.size());
      groups.emplace_back();
    }
    groups[group_of[r]].push_back(i);
  }
  for (auto& g : groups) std::reverse(g.begin(), g.end());
  refactor(H, eps);
}

namespace {

// A's block of the rows and columns g (in g's order): read as a reversed block when g is a
// descending run (the indexed copy cost a quarter of an IRLS step).
void gather(const Eigen::MatrixXd& H, const std::vector<int>& g, Eigen::MatrixXd* out) {
  const int m = static_cast<int>(g.size()), lo = g.back();
  if (m > 0 && g.front() - lo == m - 1) {
    *out = H.block(lo, lo, m, m).reverse();
  } else {
    *out = H(g, g);
  }
}

}  // namespace

void WindowFactor::refactor(const Eigen::MatrixXd& H, double eps) {
  factors.resize(groups.size());
  borders.assign(groups.size(), Border());
  const std::vector<char> slow = slow_mask();
  for (std::size_t k = 0; k < groups.size(); ++k) {
    const std::vector<int>& g = groups[k];
    Border& bd = borders[k];
    if (!slow.empty()) {
      for (int i : g) (slow[i] ? bd.edge : bd.core).push_back(i);
    }
    const int ne = static_cast<int>(bd.edge.size());
    if (ne > 0 && bd.core.size() >= 16 && bd.core.size() >= 4 * bd.edge.size()) {
      gather(H, bd.core, &gathered_);
      factors[k].compute(gathered_, eps);
      if (factors[k].full_rank()) {
        const Eigen::MatrixXd B = H(bd.core, bd.edge);
        bd.KinvB = factors[k].solve_columns(B);
        Eigen::MatrixXd S = H(bd.edge, bd.edge) - B.transpose() * bd.KinvB;
        S = 0.5 * (S + S.transpose()).eval();
        // The same test as PsdFactor's: pivots of the Jacobi-scaled S above eps.
        const Eigen::VectorXd d = H(bd.edge, bd.edge).diagonal();
        Eigen::LLT<Eigen::MatrixXd> llt(S);
        bool ok = llt.info() == Eigen::Success && d.minCoeff() > 0.0;
        for (int i = 0; ok && i < ne; ++i) ok = llt.matrixLLT()(i, i) * llt.matrixLLT()(i, i) / d[i] > eps;
        if (ok) {
          bd.S_L = llt.matrixL();
          bd.on = true;
          continue;
        }
      }
    }
    bd = Border();
    gather(H, g, &gathered_);
    factors[k].compute(gathered_, eps);
  }
}

Eigen::MatrixXd WindowFactor::solve_columns(const Eigen::MatrixXd& B) const {
  Eigen::MatrixXd X = Eigen::MatrixXd::Zero(n, B.cols());
  for (std::size_t k = 0; k < groups.size(); ++k) {
    const Border& bd = borders[k];
    if (!bd.on) {
      X(groups[k], Eigen::all) = factors[k].solve_columns(B(groups[k], Eigen::all));
      continue;
    }
    const Eigen::MatrixXd X0 = factors[k].solve_columns(B(bd.core, Eigen::all));  // K^-1 f
    Eigen::MatrixXd y = B(bd.edge, Eigen::all) - bd.KinvB.transpose() * B(bd.core, Eigen::all);
    bd.S_L.triangularView<Eigen::Lower>().solveInPlace(y);
    bd.S_L.transpose().triangularView<Eigen::Upper>().solveInPlace(y);
    X(bd.core, Eigen::all) = X0 - bd.KinvB * y;
    X(bd.edge, Eigen::all) = y;
  }
  return X;
}

// A column that is zero on a group adds nothing there: an output's v and w columns each touch
// one group only.
Eigen::MatrixXd WindowFactor::quadratic_form(const Eigen::MatrixXd& B) const {
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(B.cols(), B.cols());
  std::vector<int> cols;
  for (std::size_t k = 0; k < groups.size(); ++k) {
    cols.clear();
    for (Eigen::Index c = 0; c < B.cols(); ++c) {
      bool nonzero = false;
      for (int i : groups[k]) nonzero = nonzero || B(i, c) != 0.0;
      if (nonzero) cols.push_back(static_cast<int>(c));
    }
    if (cols.empty()) continue;
    const Border& bd = borders[k];
    if (!bd.on) {
      C(cols, cols) += factors[k].quadratic_form(B(groups[k], cols));
      continue;
    }
    const Eigen::MatrixXd F = B(bd.core, cols);
    Eigen::MatrixXd Z = B(bd.edge, cols) - bd.KinvB.transpose() * F;
    bd.S_L.triangularView<Eigen::Lower>().solveInPlace(Z);
    C(cols, cols) += factors[k].quadratic_form(F) + Z.transpose() * Z;
  }
  return C;
}

bool WindowFactor::determined(const Eigen::VectorXd& j) const {
  for (std::size_t k = 0; k < groups.size(); ++k) {
    if (borders[k].on || factors[k].full_rank()) continue;  // determines everything
    const Eigen::VectorXd jg = j(groups[k]);
    if (jg.squaredNorm() > 0.0 && !factors[k].determined(jg)) return false;
  }
  return true;
}

double WindowFactor::offset_sigma_ns(int clock_id) const {
  auto f = clock_index.find(clock_id);
  if (f == clock_index.end()) return nan();
  Eigen::MatrixXd e = Eigen::MatrixXd::Zero(n, 1);
  e(f->second, 0) = 1.0;
  if (!determined(e.col(0))) return nan();
  return std::sqrt(std::max(0.0, solve_columns(e)(f->second, 0))) * 1e9;
}

Vec3 WindowFactor::block_sigma(int first_row) const {
  Vec3 out = Vec3::Constant(nan());
  if (first_row < 0) return out;
  Eigen::MatrixXd E = Eigen::MatrixXd::Zero(n, 3);
  for (int c = 0; c < 3; ++c) E(first_row + c, c) = 1.0;
  const Eigen::MatrixXd C = quadratic_form(E);
  for (int c = 0; c < 3; ++c)
    if (determined(E.col(c))) out[c] = std::sqrt(std::max(0.0, C(c, c)));
  return out;
}

std::vector<char> WindowFactor::slow_mask() const {
  if (gyro_bias_row < 0 && accel_bias_row < 0 && gravity_row < 0 && scale_row.empty() && bias_row.empty()) return {};
  std::vector<char> m(n, 0);
  for (int first : {gyro_bias_row, accel_bias_row, gravity_row})
    if (first >= 0)
      for (int c = 0; c < 3; ++c) m[first + c] = 1;
  for (const auto& [radar, row] : scale_row) m[row] = 1;
  for (const auto& [radar, row] : bias_row) m[row] = 1;
  return m;
}

double WindowFactor::row_sigma(const std::map<int, int>& rows, int key) const {
  auto f = rows.find(key);
  if (f == rows.end()) return nan();
  Eigen::MatrixXd e = Eigen::MatrixXd::Zero(n, 1);
  e(f->second, 0) = 1.0;
  if (!determined(e.col(0))) return nan();
  return std::sqrt(std::max(0.0, quadratic_form(e)(0, 0)));
}

double accel_bias_step_variance(const SmootherOptions& opt, double dt_s) {
  return opt.accel_bias_random_walk * opt.accel_bias_random_walk * dt_s;
}

double gravity_step_variance(const SmootherOptions& opt, double dt_s) {
  return opt.gravity_random_walk * opt.gravity_random_walk * dt_s;
}

double doppler_scale_step_variance(const SmootherOptions& opt, double dt_s) {
  return opt.doppler_scale_random_walk * opt.doppler_scale_random_walk * dt_s;
}

double doppler_bias_step_variance(const SmootherOptions& opt, double dt_s) {
  return opt.doppler_bias_random_walk * opt.doppler_bias_random_walk * dt_s;
}

double gyro_bias_step_variance(const SmootherOptions& opt, double dt_s) {
  return opt.gyro_bias_random_walk * opt.gyro_bias_random_walk * dt_s;
}

double smoothness_weight(const SmootherOptions& opt, double dt_s, bool angular) {
  const double q = angular ? opt.jerk_noise_angular : opt.jerk_noise_linear;
  return q > 0.0 ? 1.0 / (q * q * dt_s * dt_s * dt_s) : 0.0;
}

}  // namespace twist::est::detail
