// LIBS: twist_backend
// LABELS: unit
// The smoother's residuals: values against an independent evaluation with UniformBSpline3 and
// the DESIGN formulas, analytic Jacobians against numeric ones with ceres::GradientChecker.
#include <ceres/ceres.h>
#include <gtest/gtest.h>

#include <memory>
#include <random>

#include "twist/est/bspline.h"
#include "twist/est/smoother_costs.h"

using namespace twist;
using namespace twist::est;
using Spline = UniformBSpline3<4>;

namespace {

struct Fixture {
  std::mt19937 rng{42};
  TimeNs dt = 20'000'000;
  Spline v{dt, 0}, w{dt, 0};
  double delta = 0.0031;  // s: the measurement's clock offset
  TimeNs t_stamp = 3 * dt + 7'654'321;  // segment 3 (of the stamp plus delta)
  std::vector<std::array<double, 3>> buf;  // parameter copies
  double delta_param = 0.0;

  Fixture() {
    std::normal_distribution<double> N(0.0, 2.0);
    for (int i = 0; i < 10; ++i) {
      v.push_back(Vec3(N(rng), N(rng), N(rng)));
      w.push_back(Vec3(N(rng), N(rng), N(rng)));
    }
  }
  TimeNs tau() const { return t_stamp + s_to_ns(delta); }
  TimeNs seg() const { return tau() / dt; }
  SegmentTime st() const { return {ns_to_s(t_stamp - seg() * dt), ns_to_s(dt)}; }
  // Parameter blocks: v knots, w knots (optionally), delta, extra scalars.
  std::vector<double*> params(bool with_v, std::vector<double>* extra = nullptr) {
    buf.clear();
    if (with_v)
      for (int j = 0; j < 4; ++j) buf.push_back({v.knot(seg() + j)[0], v.knot(seg() + j)[1], v.knot(seg() + j)[2]});
    for (int j = 0; j < 4; ++j) buf.push_back({w.knot(seg() + j)[0], w.knot(seg() + j)[1], w.knot(seg() + j)[2]});
    std::vector<double*> p;
    for (auto& b : buf) p.push_back(b.data());
    delta_param = delta;
    p.push_back(&delta_param);
    if (extra)
      for (double& e : *extra) p.push_back(&e);
    return p;
  }
};

Pose random_pose(std::mt19937& rng) {
  std::normal_distribution<double> N(0.0, 1.0);
  Pose T;
  T.q = Quat(Eigen::AngleAxisd(N(rng), Vec3(N(rng), N(rng), N(rng)).normalized()));
  T.t = Vec3(N(rng), N(rng), N(rng)) * 0.3;
  return T;
}

void expect_jacobians_ok(const ceres::CostFunction& cost, const std::vector<double*>& p) {
  ceres::NumericDiffOptions nd;
  ceres::GradientChecker checker(&cost, static_cast<const std::vector<const ceres::Manifold*>*>(nullptr), nd);
  ceres::GradientChecker::ProbeResults res;
  EXPECT_TRUE(checker.Probe(p.data(), 1e-6, &res)) << res.error_log;
  EXPECT_LT(res.maximum_relative_error, 1e-6);
}

}  // namespace

TEST(SmootherCosts, RadarVelocityValueAndJacobians) {
  Fixture f;
  RadarVelocityMeasurement m;
  m.t = f.t_stamp;
  m.T_B_S = random_pose(f.rng);
  m.v_S = Vec3(1.0, -2.0, 0.5);
  Eigen::Matrix3d C;
  C << 0.04, 0.01, 0, 0.01, 0.09, 0.02, 0, 0.02, 0.16;
  Eigen::Matrix<double, -1, 3> L;
  ASSERT_EQ(whitening_3d(m.v_S, C, &L), "");
  std::unique_ptr<ceres::CostFunction> cost(make_radar_velocity_cost(m, L, f.st()));
  auto p = f.params(true);
  Eigen::Vector3d r;
  ASSERT_TRUE(cost->Evaluate(p.data(), r.data(), nullptr));
  const Vec3 vb = f.v.value(f.tau()), wb = f.w.value(f.tau());
  const Vec3 vS = m.T_B_S.R().transpose() * (vb + wb.cross(m.T_B_S.t));  // DESIGN section 1
  EXPECT_LT((r - L * (m.v_S - vS)).norm(), 1e-12);
  expect_jacobians_ok(*cost, p);
}

TEST(SmootherCosts, RadarVelocityWithDopplerScaleValueAndJacobians) {
  // A radar that reads (1 + s) v_S: at kappa = 1 / (1 + s) the residual is that of the true v_S.
  Fixture f;
  RadarVelocityMeasurement m;
  m.t = f.t_stamp;
  m.T_B_S = random_pose(f.rng);
  const Vec3 vb = f.v.value(f.tau()), wb = f.w.value(f.tau());
  const Vec3 vS = m.T_B_S.R().transpose() * (vb + wb.cross(m.T_B_S.t));
  const double s = 0.013;
  m.v_S = (1.0 + s) * vS;
  Eigen::Matrix<double, -1, 3> L;
  ASSERT_EQ(whitening_3d(m.v_S, Mat3::Identity() * 0.01, &L), "");
  std::unique_ptr<ceres::CostFunction> cost(make_radar_velocity_cost(m, L, f.st(), true));
  ASSERT_EQ(cost->parameter_block_sizes().size(), 2u * kSplineOrder + 2);
  auto p = f.params(true);
  double kappa = 1.0 / (1.0 + s);
  p.push_back(&kappa);
  Eigen::Vector3d r;
  ASSERT_TRUE(cost->Evaluate(p.data(), r.data(), nullptr));
  EXPECT_LT(r.norm(), 1e-12);
  kappa = 0.97;
  expect_jacobians_ok(*cost, p);
  // And a Doppler bias b: the scan's fit reads (1 + s) v_S - b g; at beta = kappa b, zero again.
  const double b = 0.04;
  m.bias_gain = Vec3(1.1, -0.05, 0.02);
  m.v_S = (1.0 + s) * vS - b * m.bias_gain;
  std::unique_ptr<ceres::CostFunction> both(make_radar_velocity_cost(m, L, f.st(), true, true));
  kappa = 1.0 / (1.0 + s);
  double beta = kappa * b;
  p.push_back(&beta);
  ASSERT_TRUE(both->Evaluate(p.data(), r.data(), nullptr));
  EXPECT_LT(r.norm(), 1e-12);
  beta = -0.02;
  expect_jacobians_ok(*both, p);
}

TEST(SmootherCosts, AccelValueAndJacobians) {
  // At the truth (the spline's v, dv/dt, dw/dt; w^ the spline's w) the residual is zero.
  Fixture f;
  AccelMeasurement m;
  m.t = f.t_stamp;
  m.T_B_S = random_pose(f.rng);
  const TimeNs tau = f.tau();
  const Vec3 v = f.v.value(tau), dv = f.v.derivative(tau), w = f.w.value(tau), dw = f.w.derivative(tau);
  const Mat3 R_rB = Eigen::AngleAxisd(0.7, Vec3(0.3, -1.0, 0.4).normalized()).toRotationMatrix();
  Vec3 ba(0.1, -0.2, 0.05), g(1.0, -2.0, -9.5);
  const Vec3& p = m.T_B_S.t;
  m.a_S = m.T_B_S.R().transpose() * (dv + w.cross(v) + dw.cross(p) + w.cross(w.cross(p)) - R_rB.transpose() * g) + ba;
  Eigen::Matrix<double, -1, 3> L;
  ASSERT_EQ(whitening_3d(m.a_S, Mat3::Identity() * 4e-3, &L), "");
  std::unique_ptr<ceres::CostFunction> cost(make_accel_cost(m, L, f.st(), w, R_rB));
  auto q = f.params(true);
  q.push_back(ba.data());
  q.push_back(g.data());
  Eigen::Vector3d r;
  ASSERT_TRUE(cost->Evaluate(q.data(), r.data(), nullptr));
  EXPECT_LT(r.norm(), 1e-9);
  expect_jacobians_ok(*cost, q);
}

TEST(SmootherCosts, DopplerWithScaleAndBiasValueAndJacobians) {
  // A detection read as (1 + s) d + b: zero at kappa = 1 / (1 + s), beta = kappa b.
  Fixture f;
  const Pose T = random_pose(f.rng);
  const Vec3 vb = f.v.value(f.tau()), wb = f.w.value(f.tau());
  const Vec3 vS = T.R().transpose() * (vb + wb.cross(T.t));
  const Vec3 p(8.0, 1.5, -0.7);
  const double s = -0.008, b = 0.03, d = (1.0 + s) * (-p.normalized().dot(vS)) + b;
  std::unique_ptr<ceres::CostFunction> cost(make_doppler_cost(p, d, 0.05, T, f.st(), true, true));
  auto q = f.params(true);
  double kappa = 1.0 / (1.0 + s), beta = kappa * b;
  q.push_back(&kappa);
  q.push_back(&beta);
  double r = 1.0;
  ASSERT_TRUE(cost->Evaluate(q.data(), &r, nullptr));
  EXPECT_LT(std::abs(r), 1e-12);
  kappa = 1.03;
  beta = 0.01;
  expect_jacobians_ok(*cost, q);
}

TEST(SmootherCosts, RadarVelocityWithUnobservableVz) {
  Fixture f;
  RadarVelocityMeasurement m;
  m.t = f.t_stamp;
  m.T_B_S = random_pose(f.rng);
  m.v_S = Vec3(1.0, -2.0, nan());
  Mat3 C = Mat3::Identity() * 0.01;
  C(2, 2) = nan();
  Eigen::Matrix<double, -1, 3> L;
  ASSERT_EQ(whitening_3d(m.v_S, C, &L), "");
  ASSERT_EQ(L.rows(), 2);
  EXPECT_EQ(L.col(2).norm(), 0.0);
  EXPECT_LT((L.transpose() * L - Eigen::DiagonalMatrix<double, 3>(100, 100, 0).toDenseMatrix()).norm(), 1e-9);
  std::unique_ptr<ceres::CostFunction> cost(make_radar_velocity_cost(m, L, f.st()));
  EXPECT_EQ(cost->num_residuals(), 2);
  expect_jacobians_ok(*cost, f.params(true));
}

TEST(SmootherCosts, AngularVelocityValueAndJacobians) {
  Fixture f;
  AngularVelocityMeasurement m;
  m.t = f.t_stamp;
  m.R_BC = random_pose(f.rng).R();
  m.w_C = Vec3(0.3, -0.2, 1.1);
  Eigen::Matrix<double, -1, 3> L;
  ASSERT_EQ(whitening_3d(m.w_C, Mat3::Identity() * 1e-4, &L), "");
  std::unique_ptr<ceres::CostFunction> cost(make_angular_velocity_cost(m, L, f.st()));
  auto p = f.params(false);
  Eigen::Vector3d r;
  ASSERT_TRUE(cost->Evaluate(p.data(), r.data(), nullptr));
  EXPECT_LT((r - L * (m.w_C - m.R_BC.transpose() * f.w.value(f.tau()))).norm(), 1e-10);
  expect_jacobians_ok(*cost, p);
}

TEST(SmootherCosts, GyroValueAndJacobians) {
  // r = L (w_S^ - R_SB w_B - b_g): the angular residual with the bias block after the offset.
  Fixture f;
  AngularVelocityMeasurement m;  // a gyro sample: w_C = w_S, R_BC = R_BS
  m.t = f.t_stamp;
  m.R_BC = random_pose(f.rng).R();
  m.w_C = Vec3(0.3, -0.2, 1.1);
  Mat3 C;
  C << 4e-4, 1e-4, 0, 1e-4, 9e-4, 0, 0, 0, 1e-4;
  Eigen::Matrix<double, -1, 3> L;
  ASSERT_EQ(whitening_3d(m.w_C, C, &L), "");
  std::unique_ptr<ceres::CostFunction> cost(make_gyro_cost(m, L, f.st()));
  ASSERT_EQ(cost->parameter_block_sizes().size(), 6u);
  EXPECT_EQ(cost->parameter_block_sizes().back(), 3);
  std::array<double, 3> b = {0.05, -0.02, 0.01};
  auto p = f.params(false);
  p.push_back(b.data());
  Eigen::Vector3d r;
  ASSERT_TRUE(cost->Evaluate(p.data(), r.data(), nullptr));
  const Vec3 bg(b[0], b[1], b[2]);
  EXPECT_LT((r - L * (m.w_C - m.R_BC.transpose() * f.w.value(f.tau()) - bg)).norm(), 1e-10);
  expect_jacobians_ok(*cost, p);
  // A saturated axis (NaN) leaves two rows, and its column out of the Jacobians.
  m.w_C.y() = nan();
  Mat3 Cn = C;
  Cn.row(1).setConstant(nan());
  Cn.col(1).setConstant(nan());
  ASSERT_EQ(whitening_3d(m.w_C, Cn, &L), "");
  std::unique_ptr<ceres::CostFunction> c2(make_gyro_cost(m, L, f.st()));
  EXPECT_EQ(c2->num_residuals(), 2);
  expect_jacobians_ok(*c2, p);
}

TEST(SmootherCosts, DopplerIsZeroForAStaticPointAndJacobiansMatch) {
  Fixture f;
  const Pose T = random_pose(f.rng);
  const Vec3 vb = f.v.value(f.tau()), wb = f.w.value(f.tau());
  const Vec3 vS = T.R().transpose() * (vb + wb.cross(T.t));
  const Vec3 p(12.0, -3.0, 1.5);
  const double d = -p.normalized().dot(vS);  // DESIGN: a static point gives d = -p_hat^T v_S
  std::unique_ptr<ceres::CostFunction> cost(make_doppler_cost(p, d, 0.05, T, f.st()));
  auto par = f.params(true);
  double r = 1.0;
  ASSERT_TRUE(cost->Evaluate(par.data(), &r, nullptr));
  EXPECT_NEAR(r, 0.0, 1e-10);
  std::unique_ptr<ceres::CostFunction> off(make_doppler_cost(p, d + 0.1, 0.05, T, f.st()));
  ASSERT_TRUE(off->Evaluate(par.data(), &r, nullptr));
  EXPECT_NEAR(r, 0.1 / 0.05, 1e-9);
  expect_jacobians_ok(*cost, par);
}

TEST(SmootherCosts, NormalFlowIsZeroOnTheMotionFieldAndJacobiansMatch) {
  Fixture f;
  const Pose T = random_pose(f.rng);
  const Vec3 vb = f.v.value(f.tau()), wb = f.w.value(f.tau());
  const Vec3 wc = T.R().transpose() * wb, vc = T.R().transpose() * (vb + wb.cross(T.t));
  const double rho = 0.4;
  // Motion field of a static point: project X at depth 1/rho, differentiate numerically in
  // time with X_dot = -v_C - w_C x X (the scene moves relative to the camera).
  const Vec2 x(0.2, -0.15);
  const Vec3 X = Vec3(x.x(), x.y(), 1.0) / rho;
  const Vec3 Xd = -vc - wc.cross(X);
  const Vec2 xdot((Xd.x() * X.z() - X.x() * Xd.z()) / (X.z() * X.z()),
                  (Xd.y() * X.z() - X.y() * Xd.z()) / (X.z() * X.z()));
  NormalFlowObservation o;
  o.x = x;
  o.n = Vec2(0.6, 0.8);
  o.s = o.n.dot(xdot);
  o.sigma = 0.02;
  std::unique_ptr<ceres::CostFunction> cost(make_normal_flow_cost(o, T, f.st()));
  std::vector<double> extra = {rho};
  auto par = f.params(true, &extra);
  double r = 1.0;
  ASSERT_TRUE(cost->Evaluate(par.data(), &r, nullptr));
  EXPECT_NEAR(r, 0.0, 1e-10);
  expect_jacobians_ok(*cost, par);
}

TEST(SmootherCosts, LinearCostJacobians) {
  std::mt19937 rng(3);
  std::normal_distribution<double> N(0.0, 1.0);
  Eigen::MatrixXd A(5, 7);
  for (int i = 0; i < 5; ++i)
    for (int j = 0; j < 7; ++j) A(i, j) = N(rng);
  Eigen::VectorXd c(5);
  for (int i = 0; i < 5; ++i) c[i] = N(rng);
  std::unique_ptr<ceres::CostFunction> cost(make_linear_cost(A, c, {3, 3, 1}));
  std::array<double, 3> a{1, 2, 3}, b{-1, 0.5, 2};
  double d = 0.7;
  std::vector<double*> p = {a.data(), b.data(), &d};
  Eigen::VectorXd r(5);
  ASSERT_TRUE(cost->Evaluate(p.data(), r.data(), nullptr));
  Eigen::VectorXd x(7);
  x << 1, 2, 3, -1, 0.5, 2, 0.7;
  EXPECT_LT((r - (A * x + c)).norm(), 1e-12);
  expect_jacobians_ok(*cost, p);
  EXPECT_THROW(make_linear_cost(A, c, {3, 3}), std::invalid_argument);
}

TEST(SmootherCosts, WhiteningRefusesBadCovariances) {
  Eigen::Matrix<double, -1, 3> L;
  EXPECT_NE(whitening_3d(Vec3(1, 2, 3), -Mat3::Identity(), &L), "");
  Mat3 C = Mat3::Identity();
  C(0, 1) = 0.5;  // not symmetric
  EXPECT_NE(whitening_3d(Vec3(1, 2, 3), C, &L), "");
  EXPECT_NE(whitening_3d(Vec3(nan(), nan(), nan()), Mat3::Identity(), &L), "");
  EXPECT_NE(whitening_3d(Vec3(1, std::numeric_limits<double>::infinity(), 3), Mat3::Identity(), &L), "");
  Mat3 S = Mat3::Zero();
  S(0, 0) = 1.0;
  EXPECT_NE(whitening_3d(Vec3(1, 2, 3), S, &L), "");  // singular
  Mat3 Cn = Mat3::Identity();
  Cn(1, 1) = nan();
  EXPECT_NE(whitening_3d(Vec3(1, 2, 3), Cn, &L), "");  // NaN on a finite component
}
