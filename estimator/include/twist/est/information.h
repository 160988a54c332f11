// Gaussians in information form, as the fixed-lag smoother keeps them: the cost
//   c(x) = 1/2 x^T H x - b^T x,   H symmetric positive semi-definite,
// whose minimiser solves H x = b and whose covariance is H^-1. A rank-deficient H means that
// some directions of x are not observed at all (w_B from a single radar): they are found, kept
// out of the solution (minimum-norm) and reported, never filled with an invented value.
#pragma once

#include <Eigen/Core>
#include <Eigen/Cholesky>
#include <vector>

namespace twist::est {

// Factor of a symmetric PSD matrix H. The test is done on the Jacobi-scaled matrix
// S = D^-1/2 H D^-1/2 (D = diag H), so that the threshold does not depend on units: a direction
// is unobserved when its eigenvalue of S is below eps (S has a unit diagonal). Full rank: one
// Cholesky factor. Otherwise: an eigen-decomposition and the pseudo-inverse.
// A spline window's information is banded (a measurement couples the 4 knots of its segment):
// with half-bandwidth b << n the Cholesky factor keeps the band,
//   L_ij = (S_ij - sum_{k = max(0, i - b)}^{j - 1} L_ik L_jk) / L_jj,   |i - j| <= b,
// at n b^2 / 2 instead of n^3 / 6 operations, and each solve costs 4 n b instead of 2 n^2.
class PsdFactor {
 public:
  PsdFactor() = default;
  PsdFactor(const Eigen::MatrixXd& H, double eps) { compute(H, eps); }
  void compute(const Eigen::MatrixXd& H, double eps);

  int size() const { return static_cast<int>(scale_.size()); }
  int rank() const { return rank_; }
  bool full_rank() const { return rank_ == size(); }
  int half_bandwidth() const { return band_; }  // of the banded factor in use; -1: dense or eigen
  // Minimum-norm (in the scaled variables) solution of H x = b: x = H^+ b.
  Eigen::VectorXd solve(const Eigen::VectorXd& b) const;
  Eigen::MatrixXd solve_columns(const Eigen::MatrixXd& B) const;
  // B^T H^+ B (e.g. a covariance J H^-1 J^T): with H = D^1/2 L L^T D^1/2 it is Y^T Y for
  // Y = L^-1 D^-1/2 B, one triangular solve instead of two.
  Eigen::MatrixXd quadratic_form(const Eigen::MatrixXd& B) const;
  // Is the linear function j^T x determined by H (j orthogonal to the null space)?
  // tol is relative to |D^-1/2 j|.
  bool determined(const Eigen::VectorXd& j, double tol = 1e-6) const;
  // Basis of the null space in x (columns, D^-1/2-scaled directions), empty when full rank.
  Eigen::MatrixXd null_space() const;

 private:
  bool banded_llt(const Eigen::MatrixXd& H, int b);
  double band(int i, int k) const;  // L_ik of the banded factor
  void banded_forward(Eigen::MatrixXd& Y) const;  // Y <- L^-1 Y
  void banded_solve(Eigen::MatrixXd& Y) const;    // Y <- S^-1 Y

  Eigen::VectorXd scale_;        // D^-1/2 (1 where the diagonal is 0)
  Eigen::LLT<Eigen::MatrixXd> llt_;
  Eigen::MatrixXd band_L_;       // banded Cholesky factor of S, (b + 1) x n: column i holds
                                 // row i of L (the substitutions read it contiguously)
  int band_ = -1;                // its half-bandwidth; -1: dense llt_
  Eigen::MatrixXd V_;            // eigenvectors of S kept (rank-deficient case)
  Eigen::VectorXd inv_lambda_;   // their inverse eigenvalues
  Eigen::MatrixXd null_;         // eigenvectors of S with eigenvalue below eps
  int rank_ = 0;
};

// Information of the variables kept after integrating out `drop` (indices into x):
//   H' = H_kk - H_kd H_dd^+ H_dk,   b' = b_k - H_kd H_dd^+ b_d   (Schur complement).
// For PSD H the range of H_dk lies in the range of H_dd, so the pseudo-inverse gives the exact
// marginal even when some dropped directions are unobserved. `keep` lists the indices kept, in
// the order of the result.
struct Marginal {
  Eigen::MatrixXd H;
  Eigen::VectorXd b;
  std::vector<int> keep;
};
Marginal marginalize(const Eigen::MatrixXd& H, const Eigen::VectorXd& b,
                     const std::vector<int>& drop, double eps);

// A random walk of the variables [first, first + size) of the Gaussian 1/2 x^T H x - b^T x:
// their covariance grows by var I while the mean stays. In information form (Woodbury),
//   M = H_ss + I / var,   H' = H - H_:s M^-1 H_s:,   b' = b - H_:s M^-1 b_s,
// exact for any PSD H (it is the marginal of x, x_s' = x_s + n over the old x_s), and no change
// for var = 0.
void diffuse_block(Eigen::MatrixXd* H, Eigen::VectorXd* b, int first, int size, double var);

}  // namespace twist::est
