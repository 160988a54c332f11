#include "smoother_solver.h"

#include <cmath>

namespace twist::est::detail {

void WindowFactor::compute(const Eigen::MatrixXd& H, int knot_params, double eps) {
  n = static_cast<int>(H.rows());
  groups.clear();
  factors.clear();
  std::vector<int> v, rest;
  for (int i = 0; i < n; ++i) ((i < knot_params && i % kKnotDim < 3) ? v : rest).push_back(i);
  if (!v.empty() && !rest.empty() && H(v, rest).isZero(0.0)) {
    groups = {v, rest};
  } else {
    std::vector<int> all(n);
    for (int i = 0; i < n; ++i) all[i] = i;
    groups = {all};
  }
  for (const auto& g : groups) factors.emplace_back(H(g, g), eps);
}

Eigen::MatrixXd WindowFactor::solve_columns(const Eigen::MatrixXd& B) const {
  Eigen::MatrixXd X = Eigen::MatrixXd::Zero(n, B.cols());
  for (std::size_t k = 0; k < groups.size(); ++k) {
    X(groups[k], Eigen::all) = factors[k].solve_columns(B(groups[k], Eigen::all));
  }
  return X;
}

Eigen::MatrixXd WindowFactor::quadratic_form(const Eigen::MatrixXd& B) const {
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(B.cols(), B.cols());
  for (std::size_t k = 0; k < groups.size(); ++k) C += factors[k].quadratic_form(B(groups[k], Eigen::all));
  return C;
}

bool WindowFactor::determined(const Eigen::VectorXd& j) const {
  for (std::size_t k = 0; k < groups.size(); ++k) {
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

double smoothness_weight(const SmootherOptions& opt, double dt_s, bool angular) {
  const double q = angular ? opt.jerk_noise_angular : opt.jerk_noise_linear;
  return q > 0.0 ? 1.0 / (q * q * dt_s * dt_s * dt_s) : 0.0;
}

}  // namespace twist::est::detail
