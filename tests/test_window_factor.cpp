// LIBS: twist_backend
// LABELS: unit
// The smoother's window factor (estimator/backend/smoother_solver.h, a private header read here
// for a white-box test): a group that holds the gyro bias is factored around it (banded knots,
// Schur complement of the bias). Its solves, quadratic forms and observability must equal the
// general route's and the dense inverse's.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <random>

#include "../estimator/backend/smoother_solver.h"

using namespace twist;
using namespace twist::est::detail;
using Eigen::MatrixXd;

namespace {

// Information of a window of `knots` knots (6 coordinates each) with a 4-knot band, plus the
// gyro bias's 3 rows at the end coupled to every w coordinate (rows 6k + 3..5) as gyro
// residuals r = w_S - w - b couple them. `bias_info` is a prior's information on the bias;
// without `w_seen` the segment measurements see v only (the gyro is all that measures w).
MatrixXd window_information(int knots, double bias_info, std::uint32_t seed, bool w_seen = true) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> N(0.0, 1.0);
  const int n = 6 * knots + 3;
  MatrixXd H = MatrixXd::Zero(n, n);
  for (int s = 0; s + 4 <= knots; ++s) {  // a measurement per segment, 24 columns
    for (int m = 0; m < 8; ++m) {
      Eigen::VectorXd j = Eigen::VectorXd::Zero(n);
      for (int c = 0; c < 24; ++c) j[6 * s + c] = (w_seen || c % 6 < 3) ? N(rng) : 0.0;
      H += j * j.transpose();
    }
  }
  for (int k = 0; k < knots; ++k) {  // a gyro sample per knot on w_k and the bias
    for (int a = 0; a < 3; ++a) {
      Eigen::VectorXd j = Eigen::VectorXd::Zero(n);
      j[6 * k + 3 + a] = 1.0;
      j[6 * knots + a] = 1.0;
      H += 100.0 * j * j.transpose();
    }
  }
  H.bottomRightCorner(3, 3).diagonal().array() += bias_info;
  return H;
}

WindowFactor factor(const MatrixXd& H, int bias_row) {
  WindowFactor f;
  f.gyro_bias_row = bias_row;
  f.compute(H, 1e-10);
  return f;
}

}  // namespace

TEST(WindowFactor, BorderedGroupEqualsTheDenseInverse) {
  const int knots = 20;
  const MatrixXd H = window_information(knots, 1.0, 3);
  const int bias = 6 * knots;
  const WindowFactor bordered = factor(H, bias), general = factor(H, -1);
  ASSERT_EQ(bordered.groups.size(), 1u);
  ASSERT_TRUE(bordered.borders[0].on);
  EXPECT_FALSE(general.borders[0].on);
  std::mt19937 rng(5);
  std::normal_distribution<double> N(0.0, 1.0);
  MatrixXd B(H.rows(), 6);
  for (int i = 0; i < B.rows(); ++i)
    for (int j = 0; j < B.cols(); ++j) B(i, j) = N(rng);
  const MatrixXd Hinv = H.inverse();
  const MatrixXd X = bordered.solve_columns(B);
  EXPECT_LT((X - Hinv * B).norm(), 1e-9 * (Hinv * B).norm());
  EXPECT_LT((X - general.solve_columns(B)).norm(), 1e-9 * X.norm());
  // An output's covariance: spline weights on one knot's coordinates, and the bias itself.
  MatrixXd J = MatrixXd::Zero(H.rows(), 6);
  for (int c = 0; c < 6; ++c) J(6 * 7 + c, c) = 0.6, J(6 * 8 + c, c) = 0.4;
  const MatrixXd C = bordered.quadratic_form(J), Cref = J.transpose() * Hinv * J;
  EXPECT_LT((C - Cref).norm(), 1e-9 * Cref.norm());
  const Vec3 sd = bordered.gyro_bias_sigma();
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(sd[c], std::sqrt(Hinv(bias + c, bias + c)), 1e-9 * sd[c]);
  EXPECT_TRUE(bordered.determined(B.col(0)));
}

TEST(WindowFactor, UnobservedBiasTakesTheGeneralRoute) {
  // Nothing but the gyro touches the bias and no prior holds it: the bias and w share one
  // unobserved direction per axis. The bordered route refuses (S singular), and the general one
  // says which functions are determined: v yes, w and the bias no.
  const int knots = 20;
  const MatrixXd Hg = window_information(knots, 0.0, 4, false);
  const WindowFactor f = factor(Hg, 6 * knots);
  for (const auto& b : f.borders) EXPECT_FALSE(b.on);
  Eigen::VectorXd ev = Eigen::VectorXd::Zero(Hg.rows()), ew = ev, eb = ev;
  ev[6 * 5] = 1.0;
  ew[6 * 5 + 3] = 1.0;
  eb[6 * knots] = 1.0;
  EXPECT_TRUE(f.determined(ev));
  EXPECT_FALSE(f.determined(ew));
  EXPECT_FALSE(f.determined(eb));
  EXPECT_TRUE(std::isnan(f.gyro_bias_sigma().x()));
  // w plus the bias is what the gyro measures: determined.
  EXPECT_TRUE(f.determined(ew + eb));
}
