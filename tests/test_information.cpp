// LIBS: twist_backend
// LABELS: unit
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <random>

#include "twist/est/information.h"

using twist::est::diffuse_block;
using twist::est::marginalize;
using twist::est::PsdFactor;
using Eigen::MatrixXd;
using Eigen::VectorXd;

namespace {

MatrixXd random_matrix(int r, int c, std::mt19937& rng) {
  std::normal_distribution<double> N(0.0, 1.0);
  MatrixXd m(r, c);
  for (int i = 0; i < r; ++i)
    for (int j = 0; j < c; ++j) m(i, j) = N(rng);
  return m;
}

}  // namespace

TEST(Information, FullRankSolveAndMarginalEqualTheCovarianceRoute) {
  std::mt19937 rng(1);
  const MatrixXd J = random_matrix(40, 12, rng);
  // Very different scales per variable, as v (m/s) and w (rad/s) knots with different weights.
  VectorXd s(12);
  for (int i = 0; i < 12; ++i) s[i] = std::pow(10.0, (i % 4) - 1.0);
  const MatrixXd H = s.asDiagonal() * J.transpose() * J * s.asDiagonal();
  const VectorXd b = random_matrix(12, 1, rng);
  const PsdFactor f(H, 1e-10);
  EXPECT_TRUE(f.full_rank());
  EXPECT_LT((H * f.solve(b) - b).norm(), 1e-9 * b.norm());

  // Marginal information of the kept block = inverse of the covariance block.
  const std::vector<int> drop = {0, 1, 2, 7};
  const auto m = marginalize(H, b, drop, 1e-10);
  const MatrixXd C = H.inverse();
  const MatrixXd Ckk = C(m.keep, m.keep);
  EXPECT_LT((m.H - Ckk.inverse()).norm(), 1e-8 * m.H.norm());
  // ... and its solution is the kept part of the full solution.
  const VectorXd x = H.ldlt().solve(b);
  EXPECT_LT((m.H.ldlt().solve(m.b) - x(m.keep)).norm(), 1e-9 * x.norm());
}

TEST(Information, RankDeficientDirectionsAreFoundAndLeftOut) {
  std::mt19937 rng(2);
  // 8 variables; measurements see only x0..x5 and the sum x6 + x7: x6 - x7 is unobserved.
  MatrixXd J = MatrixXd::Zero(30, 8);
  J.leftCols(6) = random_matrix(30, 6, rng);
  const VectorXd a = random_matrix(30, 1, rng);
  J.col(6) = a;
  J.col(7) = a;
  const MatrixXd H = J.transpose() * J;
  const VectorXd xt = random_matrix(8, 1, rng);
  const VectorXd b = J.transpose() * (J * xt);
  const PsdFactor f(H, 1e-10);
  EXPECT_EQ(f.rank(), 7);
  const VectorXd x = f.solve(b);
  EXPECT_LT((H * x - b).norm(), 1e-9 * b.norm());
  EXPECT_LT((x.head(6) - xt.head(6)).norm(), 1e-9);
  EXPECT_NEAR(x[6] + x[7], xt[6] + xt[7], 1e-9);
  VectorXd sum = VectorXd::Zero(8), diff = VectorXd::Zero(8), first = VectorXd::Zero(8);
  sum[6] = sum[7] = 1.0;
  diff[6] = 1.0;
  diff[7] = -1.0;
  first[0] = 1.0;
  EXPECT_TRUE(f.determined(sum));
  EXPECT_TRUE(f.determined(first));
  EXPECT_FALSE(f.determined(diff));
  VectorXd only6 = VectorXd::Zero(8);
  only6[6] = 1.0;
  EXPECT_FALSE(f.determined(only6));
  const MatrixXd N = f.null_space();
  ASSERT_EQ(N.cols(), 1);
  EXPECT_LT((H * N).norm(), 1e-9 * H.norm());

  // A variable nothing touches: zero row and column.
  MatrixXd H2 = MatrixXd::Zero(9, 9);
  H2.topLeftCorner(8, 8) = H;
  VectorXd e8 = VectorXd::Zero(9);
  e8[8] = 1.0;
  const PsdFactor f2(H2, 1e-10);
  EXPECT_EQ(f2.rank(), 7);
  EXPECT_FALSE(f2.determined(e8));
  EXPECT_TRUE(f2.determined(VectorXd::Unit(9, 0)));
}

TEST(Information, MarginalOfSingularBlockIsTheLimitOfRegularisedOnes) {
  std::mt19937 rng(3);
  MatrixXd J = random_matrix(20, 6, rng);
  J.col(1) = J.col(0);  // x0 - x1 unobserved, and it is among the dropped variables
  const MatrixXd H = J.transpose() * J;
  const VectorXd b = J.transpose() * random_matrix(20, 1, rng);
  const auto m = marginalize(H, b, {0, 1}, 1e-10);
  // Regularise only the unobserved direction: the marginal of the rest must not depend on it.
  VectorXd d = VectorXd::Zero(6);
  d[0] = 1.0;
  d[1] = -1.0;
  const MatrixXd Hr = H + 1e-3 * d * d.transpose();
  const auto mr = marginalize(Hr, b, {0, 1}, 1e-10);
  EXPECT_LT((m.H - mr.H).norm(), 1e-9 * m.H.norm());
  EXPECT_LT((m.b - mr.b).norm(), 1e-9 * (1.0 + m.b.norm()));
}

TEST(Information, CovarianceMatchesMonteCarloOfNoisyLeastSquares) {
  // Noisy input: with y = J x + n, n ~ N(0, sigma^2 I), the LS estimate has covariance
  // sigma^2 (J^T J)^-1. The empirical covariance over K trials must match to sampling error.
  std::mt19937 rng(4);
  const MatrixXd J = random_matrix(25, 4, rng);
  const double sigma = 0.3;
  const MatrixXd H = J.transpose() * J / (sigma * sigma);
  const PsdFactor f(H, 1e-10);
  const MatrixXd C = f.solve_columns(MatrixXd::Identity(4, 4));
  std::normal_distribution<double> N(0.0, sigma);
  const int K = 4000;
  MatrixXd emp = MatrixXd::Zero(4, 4);
  for (int k = 0; k < K; ++k) {
    VectorXd n(25);
    for (int i = 0; i < 25; ++i) n[i] = N(rng);
    const VectorXd e = f.solve(J.transpose() * n / (sigma * sigma));
    emp += e * e.transpose() / K;
  }
  // Each entry of a sample covariance has a standard error <= sqrt(2 / K) * C_ii-ish: 5 of them.
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j < 4; ++j) {
      const double se = std::sqrt((C(i, i) * C(j, j) + C(i, j) * C(i, j)) / K);
      EXPECT_NEAR(emp(i, j), C(i, j), 5.0 * se) << i << "," << j;
    }
  }
}

TEST(Information, RefusesBadInput) {
  EXPECT_THROW(PsdFactor(MatrixXd::Zero(3, 4), 1e-10), std::invalid_argument);
  MatrixXd H = MatrixXd::Identity(3, 3);
  H(1, 1) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(PsdFactor(H, 1e-10), std::invalid_argument);
  // An infinity anywhere, in the last entry or among the first ones (the check sums in fours).
  for (int k : {0, 5, 8}) {
    MatrixXd G = MatrixXd::Identity(3, 3);
    G(k % 3, k / 3) = (k == 5 ? -1.0 : 1.0) * std::numeric_limits<double>::infinity();
    EXPECT_THROW(PsdFactor(G, 1e-10), std::invalid_argument) << k;
  }
  MatrixXd W = MatrixXd::Identity(5, 5) * 1e300;  // finite, however large or negative: accepted
  W(0, 1) = W(1, 0) = -1e299;
  EXPECT_NO_THROW(PsdFactor(W, 1e-10));
  EXPECT_THROW(marginalize(MatrixXd::Identity(3, 3), VectorXd::Zero(3), {3}, 1e-10),
               std::invalid_argument);
  EXPECT_THROW(marginalize(MatrixXd::Identity(3, 3), VectorXd::Zero(2), {0}, 1e-10),
               std::invalid_argument);
  const PsdFactor f(MatrixXd::Identity(3, 3), 1e-10);
  EXPECT_THROW(f.solve(VectorXd::Zero(4)), std::invalid_argument);
}

// A spline window's information: 20 knots of 6 variables, each measurement coupling the 4 knots
// of its segment (half-bandwidth 23 of 120), scales differing by 10^4 as v and w do.
MatrixXd banded_window(std::mt19937& rng, int knots, double rank_loss_scale = 1.0) {
  const int n = 6 * knots;
  MatrixXd H = MatrixXd::Zero(n, n);
  for (int seg = 0; seg + 4 <= knots; ++seg) {
    const MatrixXd J = random_matrix(30, 24, rng);
    H.block(6 * seg, 6 * seg, 24, 24) += J.transpose() * J;
  }
  VectorXd s(n);
  for (int i = 0; i < n; ++i) s[i] = (i % 6 < 3 ? 1.0 : 100.0) * rank_loss_scale;
  return s.asDiagonal() * H * s.asDiagonal();
}

TEST(Information, BandedFactorMatchesTheDenseOne) {
  // The banded Cholesky is the same factor as the dense one (only the zeros outside the band are
  // skipped): solves and quadratic forms agree with a dense LDLT to round-off.
  std::mt19937 rng(11);
  for (int trial = 0; trial < 5; ++trial) {
    const MatrixXd H = banded_window(rng, 20);
    const PsdFactor f(H, 1e-10);
    ASSERT_TRUE(f.full_rank());
    EXPECT_EQ(f.half_bandwidth(), 23);
    const MatrixXd B = random_matrix(120, 6, rng);
    const MatrixXd X = H.ldlt().solve(B);
    EXPECT_LT((f.solve_columns(B) - X).norm(), 1e-9 * X.norm());
    const MatrixXd Q = B.transpose() * X;
    EXPECT_LT((f.quadratic_form(B) - Q).norm(), 1e-9 * Q.norm());
    // The marginal of the oldest knot (a leading block: the fast path) equals the general one's
    // formula, the inverse of the kept covariance block.
    const VectorXd b = random_matrix(120, 1, rng);
    const auto m = marginalize(H, b, {0, 1, 2, 3, 4, 5}, 1e-10);
    const MatrixXd C = H.inverse();
    const MatrixXd Ckk = C(m.keep, m.keep);
    EXPECT_LT((m.H - Ckk.inverse()).norm(), 1e-7 * m.H.norm());
    EXPECT_LT((m.H.ldlt().solve(m.b) - H.ldlt().solve(b)(m.keep)).norm(), 1e-8 * b.norm() * C.norm());
  }
}

TEST(Information, BandedRankDeficientFallsBackToThePseudoInverse) {
  // A banded H with one unobserved direction: the banded factor's tiny pivot sends it to the
  // eigen-decomposition, which finds the null direction and gives the minimum-norm solution.
  std::mt19937 rng(12);
  MatrixXd H = banded_window(rng, 20);
  VectorXd z = VectorXd::Zero(120);
  z[60] = 1.0;
  z[61] = -1.0;  // two variables of one knot that no measurement tells apart
  z.normalize();
  const MatrixXd P = MatrixXd::Identity(120, 120) - z * z.transpose();
  H = P * H * P;  // still banded: rows 60 and 61 couple to the same knots
  H = 0.5 * (H + H.transpose()).eval();
  const PsdFactor f(H, 1e-10);
  EXPECT_EQ(f.rank(), 119);
  EXPECT_EQ(f.half_bandwidth(), -1);  // the banded factor was tried and refused
  const VectorXd b = P * random_matrix(120, 1, rng);
  const VectorXd x = f.solve(b);
  EXPECT_LT((H * x - b).norm(), 1e-6 * b.norm());
  EXPECT_FALSE(f.determined(z));
}

TEST(Information, DiffusedBlockAddsItsVarianceToTheCovariance) {
  // Full rank: the covariance form of a random walk is C' = C + var I on the block, the mean stays.
  std::mt19937 rng(7);
  const MatrixXd J = random_matrix(30, 9, rng);
  MatrixXd H = J.transpose() * J;
  VectorXd b = random_matrix(9, 1, rng);
  const MatrixXd C = H.inverse();
  const VectorXd x = H.ldlt().solve(b);
  const double var = 0.37;
  diffuse_block(&H, &b, 6, 3, var);
  MatrixXd Cexp = C;
  Cexp.bottomRightCorner(3, 3).diagonal().array() += var;
  EXPECT_LT((H.inverse() - Cexp).norm(), 1e-9 * Cexp.norm());
  EXPECT_LT((H.ldlt().solve(b) - x).norm(), 1e-9 * x.norm());
}

TEST(Information, DiffusedBlockOfASingularMatrixIsTheAugmentedMarginal) {
  // Rank-deficient H (a direction no datum reached): the closed form must equal the definition,
  // x_s' = x_s + n with n ~ N(0, var I), then x_s integrated out (an independent computation
  // with marginalize()).
  std::mt19937 rng(8);
  const MatrixXd J = random_matrix(5, 8, rng);  // rank 5 of 8
  const MatrixXd H0 = J.transpose() * J;
  const VectorXd b0 = J.transpose() * random_matrix(5, 1, rng);
  const double var = 0.05;
  const int first = 2, size = 3;
  // Augmented over (x, x_s'): + 1/2 (x_s' - x_s)^T (x_s' - x_s) / var.
  MatrixXd Ha = MatrixXd::Zero(11, 11);
  Ha.topLeftCorner(8, 8) = H0;
  VectorXd ba = VectorXd::Zero(11);
  ba.head(8) = b0;
  for (int i = 0; i < size; ++i) {
    Ha(first + i, first + i) += 1.0 / var;
    Ha(8 + i, 8 + i) += 1.0 / var;
    Ha(first + i, 8 + i) -= 1.0 / var;
    Ha(8 + i, first + i) -= 1.0 / var;
  }
  const auto m = marginalize(Ha, ba, {first, first + 1, first + 2}, 1e-12);
  // m.keep is 0, 1, 5, 6, 7, then 8, 9, 10 (the new x_s): put x_s' back in its place.
  const std::vector<int> order = {0, 1, 5, 6, 7, 2, 3, 4};
  MatrixXd Hexp(8, 8);
  VectorXd bexp(8);
  for (int i = 0; i < 8; ++i) {
    bexp[order[i]] = m.b[i];
    for (int j = 0; j < 8; ++j) Hexp(order[i], order[j]) = m.H(i, j);
  }
  MatrixXd H = H0;
  VectorXd b = b0;
  diffuse_block(&H, &b, first, size, var);
  EXPECT_LT((H - Hexp).norm(), 1e-10 * Hexp.norm());
  EXPECT_LT((b - bexp).norm(), 1e-10 * bexp.norm());
  // No walk, no change; a block outside the matrix is refused.
  MatrixXd H2 = H0;
  VectorXd b2 = b0;
  diffuse_block(&H2, &b2, first, size, 0.0);
  EXPECT_EQ((H2 - H0).norm(), 0.0);
  EXPECT_THROW(diffuse_block(&H2, &b2, 6, 3, var), std::invalid_argument);
}
