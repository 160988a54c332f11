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
  const double* depth = nullptr;  // its patch's inverse depth (eliminated locally), if any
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
// (offset of each block in the n variables). A term's inverse depth (Term::depth, not in
// `index`) is eliminated on the fly.
void linearise(const std::vector<const Term*>& terms,
               const std::unordered_map<const double*, int>& index, int n, const ClockSet& clocks,
               const ceres::LossFunction* loss, Eigen::MatrixXd* H, Eigen::VectorXd* g);

// The terms of a window whose residuals are all affine in the variables (loosely coupled, every
// offset held), linearised once at x0: r_i(x0 + dx) = r0_i + J_i dx exactly. The robust
// weights are the only part that changes with x, so the IRLS iterations and the information at
// the solution need no further evaluation of the cost functions, and the non-robust terms
// (smoothness, prior) add the same J^T J at every x.
class AffineTerms {
 public:
  // Linearises `terms` over the variables of `index` (its storage is kept from one window to
  // the next: a 20-knot window's n x n matrices sit above glibc's trim threshold, and freeing
  // them at every update made the heap shrink and grow, a page fault per page).
  void build(const std::vector<const Term*>& terms, const std::unordered_map<const double*, int>& index, int n,
             const ClockSet& clocks);
  // What linearise() gives at x0 + dx: H = sum w_i J_i^T J_i, g = sum w_i J_i^T r_i (w_i =
  // rho'(|r_i|^2) on robust terms, 1 on the others).
  void normal_equations(const Eigen::VectorXd& dx, const ceres::LossFunction* loss, Eigen::MatrixXd* H,
                        Eigen::VectorXd* g) const;

 private:
  struct Robust {
    std::vector<int> idx;    // variable of each column
    Eigen::MatrixXd J, JtJ;  // J over the columns in idx
    Eigen::VectorXd r0, Jtr0;
  };
  std::vector<Robust> robust_;  // the first n_robust_ are in use
  std::size_t n_robust_ = 0;
  Eigen::MatrixXd H_fixed_;  // sum of J^T J and J^T r0 of the non-robust terms
  Eigen::VectorXd g_fixed_;
};

// Appends a new block of `size` values to `prior` with r = (x - x_now) / sigma on each.
void append_prior(Prior* prior, double* block, int size, double sigma);

// The random walk of `block` (when the prior holds it): its variance grows by var (diffuse_block),
// the prior then refactored as rows A, c.
void diffuse_prior(Prior* prior, const double* block, double var, double eps);

// Integrates knot s (blocks v, w) out of `terms` and `prior` into a new `prior`, and marks the
// measurements of those terms dead.
void marginalise_knot(const std::vector<Term>& terms, TimeNs s, double* v, double* w,
                      const ClockSet& clocks, const ceres::LossFunction* loss, double eps,
                      Prior* prior);

}  // namespace twist::est::detail
