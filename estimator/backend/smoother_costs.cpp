#include "twist/est/smoother_costs.h"

#include <ceres/ceres.h>

#include <Eigen/Cholesky>
#include <cmath>

#include "twist/est/bspline.h"

namespace twist::est {
namespace {

using Spline = UniformBSpline3<kSplineOrder>;
using Vec4 = Eigen::Matrix<double, kSplineOrder, 1>;
using RowMat3 = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;
using Jac3 = Eigen::Map<Eigen::Matrix<double, -1, 3, Eigen::RowMajor>>;

// Spline value and time derivative of one segment from its knot blocks:
//   x = sum_j B_j(u) p_j,   dx/dt = (1 / dt) sum_j B'_j(u) p_j.
struct SegmentEval {
  Vec4 B, dB, ddB;  // dB, ddB already divided by dt, dt^2 (ddB: with second())
  void weights(const SegmentTime& seg, double delta, bool second = false) {
    const double u = (seg.t_rel_s + delta) / seg.dt_s;
    B = Spline::basis(u, 0);
    dB = Spline::basis(u, 1) / seg.dt_s;
    if (second) ddB = Spline::basis(u, 2) / (seg.dt_s * seg.dt_s);
  }
  Vec3 accel(double const* const* knots) const {
    Vec3 x = Vec3::Zero();
    for (int j = 0; j < kSplineOrder; ++j) x += ddB[j] * Eigen::Map<const Vec3>(knots[j]);
    return x;
  }
  Vec3 value(double const* const* knots) const {
    Vec3 x = Vec3::Zero();
    for (int j = 0; j < kSplineOrder; ++j) x += B[j] * Eigen::Map<const Vec3>(knots[j]);
    return x;
  }
  Vec3 rate(double const* const* knots) const {
    Vec3 x = Vec3::Zero();
    for (int j = 0; j < kSplineOrder; ++j) x += dB[j] * Eigen::Map<const Vec3>(knots[j]);
    return x;
  }
};

constexpr int kV = 0;                 // first v knot block
constexpr int kW = kSplineOrder;      // first w knot block
constexpr int kDelta = 2 * kSplineOrder;
constexpr int kRho = kDelta + 1;

// Radar velocity.
//   v_S(t) = R_SB (v_B(t) + w_B(t) x t_BS),  v_B = sum_j B_j v_j,  w_B = sum_j B_j w_j,
//   r = L (kappa v_S^ + beta g - v_S(t + delta)),
// with kappa = 1 / (1 + s), s the radar's Doppler scale error, and beta = kappa b, b its Doppler
// bias (blocks when estimated, else 1 and 0): a radar whose Doppler reads (1 + s) d + b reports
// v_S^ = (1 + s) v_S - b g (g = m.bias_gain), and this form keeps r affine in (knots, kappa,
// beta). Since w x t = -[t]x w:
//   dr/dv_j = -L R_SB B_j,   dr/dw_j = L R_SB [t_BS]x B_j,
//   dr/ddelta = -L R_SB (dv_B/dt + dw_B/dt x t_BS),   dr/dkappa = L v_S^,   dr/dbeta = L g.
class RadarVelocityCost : public ceres::CostFunction {
 public:
  static ceres::CostFunction* Create(const RadarVelocityMeasurement& m,
                                     const Eigen::Matrix<double, -1, 3>& L,
                                     const SegmentTime& seg, bool scale, bool bias) {
    return new RadarVelocityCost(m, L, seg, scale, bias);
  }

  bool Evaluate(double const* const* p, double* residuals, double** jac) const override {
    SegmentEval e;
    e.weights(seg_, p[kDelta][0]);
    const Vec3 v = e.value(p + kV), w = e.value(p + kW);
    const int m = static_cast<int>(L_.rows());
    Eigen::Map<Eigen::VectorXd> r(residuals, m);
    const double kappa = scale_ ? p[kDelta + 1][0] : 1.0;
    const int kb = kDelta + 1 + (scale_ ? 1 : 0);
    const double beta = bias_ ? p[kb][0] : 0.0;
    r = L_ * (kappa * v_hat_ + beta * g_ - R_SB_ * (v + w.cross(t_BS_)));
    if (!jac) return true;
    const Eigen::Matrix<double, -1, 3> LR = L_ * R_SB_;
    const Eigen::Matrix<double, -1, 3> LRt = LR * skew(t_BS_);
    for (int j = 0; j < kSplineOrder; ++j) {
      if (jac[kV + j]) Jac3(jac[kV + j], m, 3) = -LR * e.B[j];
      if (jac[kW + j]) Jac3(jac[kW + j], m, 3) = LRt * e.B[j];
    }
    if (jac[kDelta]) {
      const Vec3 vd = e.rate(p + kV), wd = e.rate(p + kW);
      Eigen::Map<Eigen::VectorXd>(jac[kDelta], m) = -LR * (vd + wd.cross(t_BS_));
    }
    if (scale_ && jac[kDelta + 1]) Eigen::Map<Eigen::VectorXd>(jac[kDelta + 1], m) = L_ * v_hat_;
    if (bias_ && jac[kb]) Eigen::Map<Eigen::VectorXd>(jac[kb], m) = L_ * g_;
    return true;
  }

 private:
  RadarVelocityCost(const RadarVelocityMeasurement& m, const Eigen::Matrix<double, -1, 3>& L,
                    const SegmentTime& seg, bool scale, bool bias)
      : L_(L), R_SB_(m.T_B_S.R().transpose()), t_BS_(m.T_B_S.t), seg_(seg), scale_(scale), bias_(bias) {
    for (int i = 0; i < 3; ++i) g_[i] = std::isfinite(m.bias_gain[i]) ? m.bias_gain[i] : 0.0;
    // NaN components have zero columns in L; keep them out of the arithmetic.
    for (int i = 0; i < 3; ++i) v_hat_[i] = std::isfinite(m.v_S[i]) ? m.v_S[i] : 0.0;
    set_num_residuals(static_cast<int>(L.rows()));
    for (int j = 0; j < 2 * kSplineOrder; ++j) mutable_parameter_block_sizes()->push_back(3);
    mutable_parameter_block_sizes()->push_back(1);
    if (scale) mutable_parameter_block_sizes()->push_back(1);
    if (bias) mutable_parameter_block_sizes()->push_back(1);
  }
  Eigen::Matrix<double, -1, 3> L_;
  Vec3 v_hat_, g_;
  Mat3 R_SB_;
  Vec3 t_BS_;
  SegmentTime seg_;
  bool scale_, bias_;
};

// Angular velocity, and the gyroscope with its bias b (bias block present):
//   r = L (w_C^ - R_CB w_B(t + delta) [- b]),
//   dr/dw_j = -L R_CB B_j,   dr/ddelta = -L R_CB dw_B/dt,   dr/db = -L.
class AngularVelocityCost : public ceres::CostFunction {
 public:
  static ceres::CostFunction* Create(const AngularVelocityMeasurement& m,
                                     const Eigen::Matrix<double, -1, 3>& L,
                                     const SegmentTime& seg, bool bias) {
    return new AngularVelocityCost(m, L, seg, bias);
  }

  bool Evaluate(double const* const* p, double* residuals, double** jac) const override {
    SegmentEval e;
    e.weights(seg_, p[kSplineOrder][0]);
    const Vec3 w = e.value(p);
    const int m = static_cast<int>(L_.rows());
    Eigen::Map<Eigen::VectorXd> r(residuals, m);
    if (bias_) {
      r = L_ * (w_hat_ - R_CB_ * w - Eigen::Map<const Vec3>(p[kSplineOrder + 1]));
    } else {
      r = L_ * (w_hat_ - R_CB_ * w);
    }
    if (!jac) return true;
    const Eigen::Matrix<double, -1, 3> LR = L_ * R_CB_;
    for (int j = 0; j < kSplineOrder; ++j) {
      if (jac[j]) Jac3(jac[j], m, 3) = -LR * e.B[j];
    }
    if (jac[kSplineOrder]) Eigen::Map<Eigen::VectorXd>(jac[kSplineOrder], m) = -LR * e.rate(p);
    if (bias_ && jac[kSplineOrder + 1]) Jac3(jac[kSplineOrder + 1], m, 3) = -L_;
    return true;
  }

 private:
  AngularVelocityCost(const AngularVelocityMeasurement& m, const Eigen::Matrix<double, -1, 3>& L,
                      const SegmentTime& seg, bool bias)
      : L_(L), R_CB_(m.R_BC.transpose()), seg_(seg), bias_(bias) {
    for (int i = 0; i < 3; ++i) w_hat_[i] = std::isfinite(m.w_C[i]) ? m.w_C[i] : 0.0;
    set_num_residuals(static_cast<int>(L.rows()));
    for (int j = 0; j < kSplineOrder; ++j) mutable_parameter_block_sizes()->push_back(3);
    mutable_parameter_block_sizes()->push_back(1);
    if (bias) mutable_parameter_block_sizes()->push_back(3);
  }
  Eigen::Matrix<double, -1, 3> L_;
  Vec3 w_hat_;
  Mat3 R_CB_;
  SegmentTime seg_;
  bool bias_;
};

// Accelerometer, with w^ (the gyro's w_B at the sample) and R_rB (the attitude it carries) known:
//   r = L (a_S^ - b_a - R_SB (dv/dt + w^ x v + dw/dt x p + w^ x (w^ x p) - R_rB^T g_r)),
// p = t_BS. With [x]x the cross-product matrix (dw/dt x p = -[p]x dw/dt):
//   dr/dv_j = -L R_SB (B'_j I + B_j [w^]x),   dr/dw_j = L R_SB [p]x B'_j,
//   dr/ddelta = -L R_SB (d2v/dt2 + w^ x dv/dt + d2w/dt2 x p),
//   dr/db_a = -L,   dr/dg_r = L R_SB R_rB^T.
class AccelCost : public ceres::CostFunction {
 public:
  static ceres::CostFunction* Create(const AccelMeasurement& m, const Eigen::Matrix<double, -1, 3>& L,
                                     const SegmentTime& seg, const Vec3& w_B, const Mat3& R_rB) {
    return new AccelCost(m, L, seg, w_B, R_rB);
  }

  bool Evaluate(double const* const* p, double* residuals, double** jac) const override {
    SegmentEval e;
    e.weights(seg_, p[kDelta][0], jac && jac[kDelta]);
    const Vec3 v = e.value(p + kV), vd = e.rate(p + kV), wd = e.rate(p + kW);
    const Eigen::Map<const Vec3> ba(p[kDelta + 1]), g(p[kDelta + 2]);
    const int m = static_cast<int>(L_.rows());
    Eigen::Map<Eigen::VectorXd> r(residuals, m);
    r = L_ * (a_hat_ - ba - R_SB_ * (vd + w_.cross(v) + wd.cross(p_) + centripetal_ - R_rB_.transpose() * g));
    if (!jac) return true;
    const Eigen::Matrix<double, -1, 3> LR = L_ * R_SB_;
    const Eigen::Matrix<double, -1, 3> LRw = LR * skew(w_), LRp = LR * skew(p_);
    for (int j = 0; j < kSplineOrder; ++j) {
      if (jac[kV + j]) Jac3(jac[kV + j], m, 3) = -(LR * e.dB[j] + LRw * e.B[j]);
      if (jac[kW + j]) Jac3(jac[kW + j], m, 3) = LRp * e.dB[j];
    }
    if (jac[kDelta]) {
      const Vec3 vdd = e.accel(p + kV), wdd = e.accel(p + kW);
      Eigen::Map<Eigen::VectorXd>(jac[kDelta], m) = -LR * (vdd + w_.cross(vd) + wdd.cross(p_));
    }
    if (jac[kDelta + 1]) Jac3(jac[kDelta + 1], m, 3) = -L_;
    if (jac[kDelta + 2]) Jac3(jac[kDelta + 2], m, 3) = LR * R_rB_.transpose();
    return true;
  }

 private:
  AccelCost(const AccelMeasurement& m, const Eigen::Matrix<double, -1, 3>& L, const SegmentTime& seg,
            const Vec3& w_B, const Mat3& R_rB)
      : L_(L), R_SB_(m.T_B_S.R().transpose()), p_(m.T_B_S.t), w_(w_B), R_rB_(R_rB), seg_(seg) {
    for (int i = 0; i < 3; ++i) a_hat_[i] = std::isfinite(m.a_S[i]) ? m.a_S[i] : 0.0;
    centripetal_ = w_.cross(w_.cross(p_));
    set_num_residuals(static_cast<int>(L.rows()));
    for (int j = 0; j < 2 * kSplineOrder; ++j) mutable_parameter_block_sizes()->push_back(3);
    mutable_parameter_block_sizes()->push_back(1);
    mutable_parameter_block_sizes()->push_back(3);
    mutable_parameter_block_sizes()->push_back(3);
  }
  Eigen::Matrix<double, -1, 3> L_;
  Vec3 a_hat_;
  Mat3 R_SB_;
  Vec3 p_, w_, centripetal_;
  Mat3 R_rB_;
  SegmentTime seg_;
};

// One Doppler detection (tightly coupled).
//   d = -h^T v_S for a static point, read as (1 + s) d + b: kappa (d^ - b) = d, so with kappa,
//   beta = kappa b as in the radar velocity (blocks when estimated, else 1 and 0)
//   r = (kappa d - beta + h^T R_SB (v_B + w_B x t_BS)) / sigma,
//   dr/dv_j = h^T R_SB B_j / sigma,   dr/dw_j = -h^T R_SB [t_BS]x B_j / sigma,
//   dr/ddelta = h^T R_SB (dv_B/dt + dw_B/dt x t_BS) / sigma,
//   dr/dkappa = d / sigma,   dr/dbeta = -1 / sigma.
class DopplerCost : public ceres::CostFunction {
 public:
  static ceres::CostFunction* Create(const Vec3& p, double doppler, double sigma,
                                     const Pose& T_B_S, const SegmentTime& seg, bool scale, bool bias) {
    return new DopplerCost(p, doppler, sigma, T_B_S, seg, scale, bias);
  }

  bool Evaluate(double const* const* p, double* residuals, double** jac) const override {
    SegmentEval e;
    e.weights(seg_, p[kDelta][0]);
    const Vec3 v = e.value(p + kV), w = e.value(p + kW);
    const double kappa = scale_ ? p[kDelta + 1][0] : 1.0;
    const int kb = kDelta + 1 + (scale_ ? 1 : 0);
    const double beta = bias_ ? p[kb][0] : 0.0;
    residuals[0] = (kappa * d_ - beta + g_.dot(v + w.cross(t_BS_))) / sigma_;
    if (!jac) return true;
    const Vec3 gs = g_ / sigma_;
    const Vec3 gt = -(gs.transpose() * skew(t_BS_)).transpose();
    for (int j = 0; j < kSplineOrder; ++j) {
      if (jac[kV + j]) Eigen::Map<Vec3>{jac[kV + j]} = gs * e.B[j];
      if (jac[kW + j]) Eigen::Map<Vec3>{jac[kW + j]} = gt * e.B[j];
    }
    if (jac[kDelta]) {
      const Vec3 vd = e.rate(p + kV), wd = e.rate(p + kW);
      jac[kDelta][0] = gs.dot(vd + wd.cross(t_BS_));
    }
    if (scale_ && jac[kDelta + 1]) jac[kDelta + 1][0] = d_ / sigma_;
    if (bias_ && jac[kb]) jac[kb][0] = -1.0 / sigma_;
    return true;
  }

 private:
  DopplerCost(const Vec3& p, double doppler, double sigma, const Pose& T_B_S,
              const SegmentTime& seg, bool scale, bool bias)
      : g_(T_B_S.R() * p.normalized()), t_BS_(T_B_S.t), d_(doppler), sigma_(sigma), seg_(seg), scale_(scale),
        bias_(bias) {
    set_num_residuals(1);
    for (int j = 0; j < 2 * kSplineOrder; ++j) mutable_parameter_block_sizes()->push_back(3);
    mutable_parameter_block_sizes()->push_back(1);
    if (scale) mutable_parameter_block_sizes()->push_back(1);
    if (bias) mutable_parameter_block_sizes()->push_back(1);
  }
  Vec3 g_;  // R_BS h, so that h^T R_SB x = g^T x
  Vec3 t_BS_;
  double d_, sigma_;
  SegmentTime seg_;
  bool scale_, bias_;
};

// One normal flow (tightly coupled), DESIGN 2.2: the motion field of a static point at inverse
// depth rho is x_dot = rho A(x) v_C + B(x) w_C with w_C = R_CB w_B, v_C = R_CB (v_B + w_B x t_BC).
// Along the normal n the measured speed is s:
//   r = (b^T w_C + rho a^T v_C - s) / sigma,   b^T = n^T B(x),  a^T = n^T A(x),
//   dr/dv_j = rho a^T R_CB B_j / sigma,
//   dr/dw_j = (b^T R_CB - rho a^T R_CB [t_BC]x) B_j / sigma,
//   dr/drho = a^T v_C / sigma,
//   dr/ddelta = (b^T R_CB dw/dt + rho a^T R_CB (dv/dt + dw/dt x t_BC)) / sigma.
class NormalFlowCost : public ceres::SizedCostFunction<1, 3, 3, 3, 3, 3, 3, 3, 3, 1, 1> {
 public:
  static ceres::CostFunction* Create(const NormalFlowObservation& f, const Pose& T_B_C,
                                     const SegmentTime& seg) {
    return new NormalFlowCost(f, T_B_C, seg);
  }

  bool Evaluate(double const* const* p, double* residuals, double** jac) const override {
    SegmentEval e;
    e.weights(seg_, p[kDelta][0]);
    const double rho = p[kRho][0];
    const Vec3 v = e.value(p + kV), w = e.value(p + kW);
    const Vec3 vb = v + w.cross(t_BC_);  // v_C = R_CB vb
    residuals[0] = (bR_.dot(w) + rho * aR_.dot(vb) - s_) / sigma_;
    if (!jac) return true;
    const Vec3 jv = rho * aR_ / sigma_;
    const Vec3 jw = (bR_ - rho * (aR_.transpose() * skew(t_BC_)).transpose()) / sigma_;
    for (int j = 0; j < kSplineOrder; ++j) {
      if (jac[kV + j]) Eigen::Map<Vec3>{jac[kV + j]} = jv * e.B[j];
      if (jac[kW + j]) Eigen::Map<Vec3>{jac[kW + j]} = jw * e.B[j];
    }
    if (jac[kDelta]) {
      const Vec3 vd = e.rate(p + kV), wd = e.rate(p + kW);
      jac[kDelta][0] = (bR_.dot(wd) + rho * aR_.dot(vd + wd.cross(t_BC_))) / sigma_;
    }
    if (jac[kRho]) jac[kRho][0] = aR_.dot(vb) / sigma_;
    return true;
  }

 private:
  NormalFlowCost(const NormalFlowObservation& f, const Pose& T_B_C, const SegmentTime& seg)
      : t_BC_(T_B_C.t), s_(f.s), sigma_(f.sigma), seg_(seg) {
    const double x = f.x.x(), y = f.x.y();
    Eigen::Matrix<double, 2, 3> A, B;
    A << -1, 0, x, 0, -1, y;
    B << x * y, -(1 + x * x), y, 1 + y * y, -x * y, -x;
    const Mat3 R_CB = T_B_C.R().transpose();
    aR_ = (f.n.transpose() * A * R_CB).transpose();
    bR_ = (f.n.transpose() * B * R_CB).transpose();
  }
  Vec3 aR_, bR_;  // (n^T A R_CB)^T, (n^T B R_CB)^T
  Vec3 t_BC_;
  double s_, sigma_;
  SegmentTime seg_;
};

// r = A x + c over the concatenated blocks; dr/dx_k = the k-th column block of A.
class LinearCost : public ceres::CostFunction {
 public:
  static ceres::CostFunction* Create(const Eigen::MatrixXd& A, const Eigen::VectorXd& c,
                                     const std::vector<int>& sizes) {
    return new LinearCost(A, c, sizes);
  }

  bool Evaluate(double const* const* p, double* residuals, double** jac) const override {
    const int m = static_cast<int>(A_.rows());
    Eigen::Map<Eigen::VectorXd> r(residuals, m);
    r = c_;
    for (std::size_t k = 0, col = 0; k < sizes_.size(); col += sizes_[k], ++k) {
      const int n = sizes_[k];
      r += A_.middleCols(col, n) * Eigen::Map<const Eigen::VectorXd>(p[k], n);
      if (jac && jac[k]) {
        Eigen::Map<Eigen::Matrix<double, -1, -1, Eigen::RowMajor>>(jac[k], m, n) =
            A_.middleCols(col, n);
      }
    }
    return true;
  }

 private:
  LinearCost(const Eigen::MatrixXd& A, const Eigen::VectorXd& c, const std::vector<int>& sizes)
      : A_(A), c_(c), sizes_(sizes) {
    set_num_residuals(static_cast<int>(A.rows()));
    int total = 0;
    for (int s : sizes) {
      mutable_parameter_block_sizes()->push_back(s);
      total += s;
    }
    if (total != A.cols() || c.size() != A.rows()) {
      throw std::invalid_argument("make_linear_cost: block sizes do not match A and c");
    }
  }
  Eigen::MatrixXd A_;
  Eigen::VectorXd c_;
  std::vector<int> sizes_;
};

}  // namespace

std::string whitening_3d(const Vec3& value, const Mat3& cov, Eigen::Matrix<double, -1, 3>* L) {
  int idx[3], m = 0;
  for (int i = 0; i < 3; ++i) {
    if (std::isfinite(value[i])) idx[m++] = i;
    else if (!std::isnan(value[i])) return "infinite component " + std::to_string(i);
  }
  if (m == 0) return "no finite component";
  Eigen::MatrixXd C(m, m);
  for (int a = 0; a < m; ++a)
    for (int b = 0; b < m; ++b) C(a, b) = cov(idx[a], idx[b]);
  if (!C.allFinite()) return "covariance of the finite components has NaN or infinite entries";
  if ((C - C.transpose()).norm() > 1e-9 * C.norm()) return "covariance is not symmetric";
  Eigen::LLT<Eigen::MatrixXd> llt(0.5 * (C + C.transpose()));
  if (llt.info() != Eigen::Success) return "covariance is not positive definite";
  for (int a = 0; a < m; ++a) {
    if (llt.matrixL()(a, a) <= 1e-12 * std::sqrt(C.diagonal().maxCoeff())) {
      return "covariance is singular";
    }
  }
  // C = L_c L_c^T, so the whitened residual is L_c^-1 r: L = L_c^-1 on the finite rows.
  const Eigen::MatrixXd W = llt.matrixL().solve(Eigen::MatrixXd::Identity(m, m));
  L->setZero(m, 3);
  for (int a = 0; a < m; ++a)
    for (int b = 0; b < m; ++b) (*L)(a, idx[b]) = W(a, b);
  return "";
}

ceres::CostFunction* make_radar_velocity_cost(const RadarVelocityMeasurement& m,
                                              const Eigen::Matrix<double, -1, 3>& L,
                                              const SegmentTime& seg, bool scale, bool bias) {
  return RadarVelocityCost::Create(m, L, seg, scale, bias);
}
ceres::CostFunction* make_angular_velocity_cost(const AngularVelocityMeasurement& m,
                                                const Eigen::Matrix<double, -1, 3>& L,
                                                const SegmentTime& seg) {
  return AngularVelocityCost::Create(m, L, seg, false);
}
ceres::CostFunction* make_gyro_cost(const AngularVelocityMeasurement& m, const Eigen::Matrix<double, -1, 3>& L,
                                    const SegmentTime& seg) {
  return AngularVelocityCost::Create(m, L, seg, true);
}
ceres::CostFunction* make_doppler_cost(const Vec3& p, double doppler, double sigma,
                                       const Pose& T_B_S, const SegmentTime& seg, bool scale, bool bias) {
  return DopplerCost::Create(p, doppler, sigma, T_B_S, seg, scale, bias);
}
ceres::CostFunction* make_accel_cost(const AccelMeasurement& m, const Eigen::Matrix<double, -1, 3>& L,
                                     const SegmentTime& seg, const Vec3& w_B, const Mat3& R_rB) {
  return AccelCost::Create(m, L, seg, w_B, R_rB);
}
ceres::CostFunction* make_normal_flow_cost(const NormalFlowObservation& f, const Pose& T_B_C,
                                           const SegmentTime& seg) {
  return NormalFlowCost::Create(f, T_B_C, seg);
}
ceres::CostFunction* make_linear_cost(const Eigen::MatrixXd& A, const Eigen::VectorXd& c,
                                      const std::vector<int>& block_sizes) {
  return LinearCost::Create(A, c, block_sizes);
}

}  // namespace twist::est
