// Marginalisation of the nonlinear window (the marginalisation-based smoothing of DESIGN 2.3).
//
// Linearise every term that touches the leaving knot d at the current estimate x0 (Gauss-
// Newton, robust terms reweighted):
//   E(x0 + dx) ~ 1/2 dx^T H dx + g^T dx,   H = sum J^T J,   g = sum J^T r
// integrate out d (and the inverse depths of its patches) by the Schur complement
//   H' = H_kk - H_kd H_dd^+ H_dk,   g' = g_k - H_kd H_dd^+ g_d,
// and keep the result as a residual over the kept blocks x_k,
//   r_p(x_k) = A (x_k - x0_k) + c,   A^T A = H',   A^T c = g' (on the range of H'),
// from the eigen-decomposition of the Jacobi-scaled H' (directions below eps are dropped, so
// the prior adds no information the data did not give).
#pragma once

#include <Eigen/Core>
#include <memory>
#include <unordered_map>
#include <vector>

#include "smoother_knots.h"

namespace ceres {
class CostFunction;
class LossFunction;
}  // namespace ceres

namespace twist::est::detail {

// One residual block of the window problem.
struct Term {
  std::unique_ptr<ceres::CostFunction> cost;
  bool robust = false;
  std::vector<double*> blocks;
  TimeNs segment = -1;   // segment whose first knot it touches; -1: the marginalisation prior
  bool* dead = nullptr;  // its measurement's flag: set once the term is marginalised
};

// The marginalisation prior r = A x + c over `blocks` (knots and offsets).
struct Prior {
  std::vector<double*> blocks;
  std::vector<int> sizes;
  Eigen::MatrixXd A;
  Eigen::VectorXd c;
  bool empty() const { return blocks.empty(); }
};

// Rows A (m x n) and c with r = A dx + c reproducing 1/2 dx^T H dx + g^T dx (+ const).
void sqrt_information(const Eigen::MatrixXd& H, const Eigen::VectorXd& g, double eps,
                      Eigen::MatrixXd* A, Eigen::VectorXd* c);

// Gauss-Newton linearisation of `terms` at the current values over the blocks in `index`
// (offset of each block in the n variables). Scalar blocks not in `index` that `clocks` does
// not hold constant are patch inverse depths: eliminated on the fly.
void linearise(const std::vector<const Term*>& terms,
               const std::unordered_map<const double*, int>& index, int n, const ClockSet& clocks,
               const ceres::LossFunction* loss, Eigen::MatrixXd* H, Eigen::VectorXd* g);

// Integrates knot s (blocks v, w) out of `terms` and `prior` into a new `prior`, and marks the
// measurements of those terms dead.
void marginalise_knot(const std::vector<Term>& terms, TimeNs s, double* v, double* w,
                      const ClockSet& clocks, const ceres::LossFunction* loss, double eps,
                      Prior* prior);

}  // namespace twist::est::detail
