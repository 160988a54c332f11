#include "twist/est/information.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace twist::est {

namespace {

// Half-bandwidth of a symmetric matrix: the largest |i - j| of a non-zero entry.
int bandwidth_of(const Eigen::MatrixXd& S) {
  const int n = static_cast<int>(S.rows());
  int b = 0;
  for (int j = 0; j < n; ++j)
    for (int i = n - 1; i > j + b; --i)
      if (S(i, j) != 0.0) {
        b = i - j;
        break;
      }
  return b;
}

// x * 0 is 0 for every finite x and NaN for infinities and NaN, so the sums stay 0 exactly when
// all entries are finite. Four independent sums vectorise; allFinite() compared each entry on
// its own and cost two thirds of factoring a 20-knot window.
bool all_finite(const Eigen::MatrixXd& H) {
  const double* h = H.data();
  const Eigen::Index n = H.size();
  double acc[4] = {0.0, 0.0, 0.0, 0.0};
  Eigen::Index i = 0;
  for (; i + 4 <= n; i += 4)
    for (int k = 0; k < 4; ++k) acc[k] += h[i + k] * 0.0;
  for (; i < n; ++i) acc[0] += h[i] * 0.0;
  return acc[0] + acc[1] + acc[2] + acc[3] == 0.0;
}

}  // namespace

// Compact band storage: column i of band_L_ ((b + 1) x n) holds row i of L, L_ik at row
// k - i + b for k in [i - b, i]: a 20-knot window's factor is 25 KB where a dense one was
// 140 KB, above glibc's mmap threshold (every factor then cost fresh pages: page faults and
// memset were half of the smoother's time).
double PsdFactor::band(int i, int k) const { return band_L_(k - i + band_, i); }

// The band of L for S = D^-1/2 H D^-1/2, read from H; false at a non-positive pivot.
bool PsdFactor::banded_llt(const Eigen::MatrixXd& H, int b) {
  const int n = static_cast<int>(H.rows());
  band_ = b;
  band_L_.setZero(b + 1, n);
  double* base = band_L_.data();
  auto row = [&](int i) { return base + static_cast<std::ptrdiff_t>(i) * (b + 1) + b - i; };  // row(i)[k] = L_ik
  for (int j = 0; j < n; ++j) {
    double* uj = row(j);
    const int k0 = std::max(0, j - b);
    // The sums over the band as vector dot products (SIMD; the compiler keeps a scalar loop's
    // order of additions): the factor is most of an IRLS step.
    using Span = Eigen::Map<const Eigen::VectorXd>;
    double d = H(j, j) * scale_[j] * scale_[j] - Span(uj + k0, j - k0).squaredNorm();
    if (!(d > 0.0)) return false;
    const double ljj = std::sqrt(d);
    uj[j] = ljj;
    for (int i = j + 1; i <= std::min(n - 1, j + b); ++i) {
      double* ui = row(i);
      const int ki = std::max(0, i - b);
      const double v = H(i, j) * scale_[i] * scale_[j] - Span(ui + ki, j - ki).dot(Span(uj + ki, j - ki));
      ui[j] = v / ljj;
    }
  }
  return true;
}

void PsdFactor::banded_forward(Eigen::MatrixXd& Y) const {
  const int n = static_cast<int>(band_L_.cols()), b = band_;
  const double* base = band_L_.data();
  for (Eigen::Index c = 0; c < Y.cols(); ++c) {
    double* y = Y.col(c).data();
    // Rows above the first non-zero one stay zero: a covariance query at the window's newest
    // knots starts there.
    int i0 = 0;
    while (i0 < n && y[i0] == 0.0) ++i0;
    for (int i = i0; i < n; ++i) {
      const double* u = base + static_cast<std::ptrdiff_t>(i) * (b + 1) + b - i;  // u[k] = L_ik
      const int k0 = std::max(i0, i - b);
      using Span = Eigen::Map<const Eigen::VectorXd>;
      y[i] = (y[i] - Span(u + k0, i - k0).dot(Span(y + k0, i - k0))) / u[i];
    }
  }
}

void PsdFactor::banded_solve(Eigen::MatrixXd& Y) const {
  banded_forward(Y);
  const int n = static_cast<int>(band_L_.cols()), b = band_;
  const double* base = band_L_.data();
  for (Eigen::Index c = 0; c < Y.cols(); ++c) {
    double* y = Y.col(c).data();
    // L^T x = y, column by column of L^T (row i of L): x_i, then its share of the rows above.
    for (int i = n - 1; i >= 0; --i) {
      const double* u = base + static_cast<std::ptrdiff_t>(i) * (b + 1) + b - i;
      const double x = y[i] / u[i];
      y[i] = x;
      for (int k = std::max(0, i - b); k < i; ++k) y[k] -= u[k] * x;
    }
  }
}

void PsdFactor::compute(const Eigen::MatrixXd& H, double eps) {
  if (H.rows() != H.cols()) throw std::invalid_argument("PsdFactor: H is not square");
  if (!all_finite(H)) throw std::invalid_argument("PsdFactor: H has NaN or infinite entries");
  const int n = static_cast<int>(H.rows());
  V_.resize(0, 0);
  inv_lambda_.resize(0);
  null_.resize(n, 0);
  band_ = -1;
  // An LLT that never computed holds an indeterminate status, which copying the factor reads
  // (UBSan: invalid ComputationInfo): keep it computed, on an empty matrix unless used below.
  llt_.compute(Eigen::MatrixXd(0, 0));
  scale_.resize(n);
  // A diagonal entry at round-off level of the largest one carries no information.
  const double dmax = n ? H.diagonal().cwiseAbs().maxCoeff() : 0.0;
  const double floor = 1e-14 * dmax;
  for (int i = 0; i < n; ++i) {
    const double d = H(i, i);
    scale_[i] = d > floor && d > 0.0 ? 1.0 / std::sqrt(d) : 0.0;
  }
  bool zero_diag = false;
  for (int i = 0; i < n; ++i) zero_diag |= scale_[i] == 0.0;
  if (!zero_diag) {
    // Banded when that saves at least half of the dense factor's work. Each squared pivot is
    // the information of one variable given the previous ones (<= 1 after scaling): a tiny
    // pivot means a direction that is not observed. The dense factor has the same pivots, so
    // it is only tried when the banded one was not.
    const int b = n >= 16 ? bandwidth_of(H) : n;  // H and S share their zeros
    auto min_pivot = [n](auto&& diag) {
      double m = 1.0;
      for (int i = 0; i < n; ++i) m = std::min(m, diag(i) * diag(i));
      return m;
    };
    if (4 * b <= n) {
      if (banded_llt(H, b) && min_pivot([&](int i) { return band(i, i); }) > eps) {
        rank_ = n;
        return;
      }
      band_ = -1;
      band_L_.resize(0, 0);
    } else {
      llt_.compute(scale_.asDiagonal() * H * scale_.asDiagonal());
      if (llt_.info() == Eigen::Success) {
        const auto& L = llt_.matrixLLT();
        if (min_pivot([&](int i) { return L(i, i); }) > eps) {
          rank_ = n;
          return;
        }
      }
    }
  }
  // Rank-deficient: S = V diag(lambda) V^T, pseudo-inverse on lambda > eps. Variables with a
  // zero diagonal are exactly unobserved and get unit columns in the null space.
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(scale_.asDiagonal() * H * scale_.asDiagonal());
  const Eigen::VectorXd& lam = es.eigenvalues();
  int kept = 0;
  for (int i = 0; i < n; ++i) kept += lam[i] > eps ? 1 : 0;
  V_.resize(n, kept);
  inv_lambda_.resize(kept);
  null_.resize(n, n - kept);
  for (int i = 0, a = 0, z = 0; i < n; ++i) {
    if (lam[i] > eps) {
      V_.col(a) = es.eigenvectors().col(i);
      inv_lambda_[a++] = 1.0 / lam[i];
    } else {
      null_.col(z++) = es.eigenvectors().col(i);
    }
  }
  rank_ = kept;
  // Rows of zero-diagonal variables are zero in S, so their unit vectors are eigenvectors with
  // eigenvalue 0 and already sit in null_ (up to the solver's choice of basis).
}

Eigen::VectorXd PsdFactor::solve(const Eigen::VectorXd& b) const {
  return solve_columns(b).col(0);
}

Eigen::MatrixXd PsdFactor::solve_columns(const Eigen::MatrixXd& B) const {
  if (B.rows() != size()) throw std::invalid_argument("PsdFactor::solve: size mismatch");
  const Eigen::MatrixXd Bs = scale_.asDiagonal() * B;
  Eigen::MatrixXd Ys;
  if (full_rank() && band_ >= 0) {
    Ys = Bs;
    banded_solve(Ys);
  } else if (full_rank()) {
    Ys = llt_.solve(Bs);
  } else {
    Ys = V_ * (inv_lambda_.asDiagonal() * (V_.transpose() * Bs));
  }
  return scale_.asDiagonal() * Ys;
}

Eigen::MatrixXd PsdFactor::quadratic_form(const Eigen::MatrixXd& B) const {
  if (B.rows() != size()) throw std::invalid_argument("PsdFactor::quadratic_form: size mismatch");
  Eigen::MatrixXd Y = scale_.asDiagonal() * B;
  if (full_rank() && band_ >= 0) {
    banded_forward(Y);
  } else if (full_rank()) {
    llt_.matrixL().solveInPlace(Y);
  } else {
    Y = inv_lambda_.cwiseSqrt().asDiagonal() * (V_.transpose() * Y);
  }
  return Y.transpose() * Y;
}

bool PsdFactor::determined(const Eigen::VectorXd& j, double tol) const {
  if (full_rank()) return true;
  const Eigen::VectorXd js = scale_.asDiagonal() * j;
  // A variable that no information touches (scale 0) makes every function of it undetermined.
  for (int i = 0; i < size(); ++i) {
    if (scale_[i] == 0.0 && j[i] != 0.0) return false;
  }
  const double n = js.norm();
  if (n == 0.0) return true;
  return (null_.transpose() * js).norm() <= tol * n;
}

Eigen::MatrixXd PsdFactor::null_space() const {
  Eigen::MatrixXd N = null_;
  for (int c = 0; c < N.cols(); ++c) {
    for (int i = 0; i < size(); ++i) N(i, c) *= scale_[i] > 0.0 ? scale_[i] : 1.0;
    if (N.col(c).norm() > 0) N.col(c).normalize();
  }
  return N;
}

Marginal marginalize(const Eigen::MatrixXd& H, const Eigen::VectorXd& b,
                     const std::vector<int>& drop, double eps) {
  const int n = static_cast<int>(H.rows());
  if (H.cols() != n || b.size() != n) throw std::invalid_argument("marginalize: size mismatch");
  std::vector<char> is_drop(n, 0);
  for (int i : drop) {
    if (i < 0 || i >= n) throw std::invalid_argument("marginalize: index out of range");
    is_drop[i] = 1;
  }
  Marginal m;
  std::vector<int> d;
  for (int i = 0; i < n; ++i) (is_drop[i] ? d : m.keep).push_back(i);
  const int nd = static_cast<int>(d.size()), nk = n - nd;
  // The smoother drops the oldest knot: a leading block, read as blocks (an indexed copy of
  // the kept block cost more than the Schur complement itself).
  bool leading = true;
  for (int i = 0; i < nd && leading; ++i) leading = d[i] == i;
  const Eigen::MatrixXd Hdd = leading ? Eigen::MatrixXd(H.topLeftCorner(nd, nd)) : Eigen::MatrixXd(H(d, d));
  const Eigen::MatrixXd Hkd = leading ? Eigen::MatrixXd(H.bottomLeftCorner(nk, nd)) : Eigen::MatrixXd(H(m.keep, d));
  const PsdFactor f(Hdd, eps);
  // X = H_dd^+ [H_dk b_d]
  Eigen::MatrixXd rhs(nd, nk + 1);
  rhs.leftCols(nk) = Hkd.transpose();
  rhs.rightCols(1) = leading ? Eigen::VectorXd(b.head(nd)) : Eigen::VectorXd(b(d));
  const Eigen::MatrixXd X = f.solve_columns(rhs);
  m.H = leading ? Eigen::MatrixXd(H.bottomRightCorner(nk, nk)) : Eigen::MatrixXd(H(m.keep, m.keep));
  // Only the kept variables that H_kd couples to change (in a banded H, the next few knots).
  int reach = nk;
  while (reach > 0 && Hkd.row(reach - 1).isZero(0.0)) --reach;
  m.H.topLeftCorner(reach, reach).noalias() -= Hkd.topRows(reach) * X.leftCols(reach);
  m.H = 0.5 * (m.H + m.H.transpose()).eval();
  m.b = leading ? Eigen::VectorXd(b.tail(nk)) : Eigen::VectorXd(b(m.keep));
  m.b.noalias() -= Hkd * X.rightCols(1);
  return m;
}

void diffuse_block(Eigen::MatrixXd* H, Eigen::VectorXd* b, int first, int size, double var) {
  const int n = static_cast<int>(H->rows());
  if (H->cols() != n || b->size() != n || first < 0 || size < 0 || first + size > n)
    throw std::invalid_argument("diffuse_block: block out of range");
  if (!(var > 0.0) || size == 0) return;
  Eigen::MatrixXd M = H->block(first, first, size, size);
  M.diagonal().array() += 1.0 / var;
  const Eigen::LLT<Eigen::MatrixXd> llt(M);
  const Eigen::MatrixXd Hs = H->middleCols(first, size);  // H_:s
  const Eigen::MatrixXd X = llt.solve(Hs.transpose());    // M^-1 H_s:
  const Eigen::VectorXd y = llt.solve(b->segment(first, size));
  H->noalias() -= Hs * X;
  *H = 0.5 * (*H + H->transpose()).eval();
  b->noalias() -= Hs * y;
}

}  // namespace twist::est
