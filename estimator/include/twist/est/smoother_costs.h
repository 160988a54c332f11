// Residuals of the fixed-lag smoother as Ceres cost functions with analytic Jacobians. This
// header needs no Ceres include (forward declaration): the smoother's users never compile Ceres;
// tests include <ceres/ceres.h> themselves to check the Jacobians with ceres::GradientChecker.
//
// Every measurement sits in one spline segment i: its knots are blocks, in this order,
//   radar velocity, Doppler:  v_i..v_{i+3} (3 each), w_i..w_{i+3} (3 each), delta (1)
//   angular velocity:         w_i..w_{i+3} (3 each), delta (1)
//   gyroscope:                w_i..w_{i+3} (3 each), delta (1), b_g (3)
//   normal flow:              v_i..v_{i+3}, w_i..w_{i+3}, delta (1), rho (1)
// delta is the clock offset of the measurement's stream in seconds. The time inside the segment
// is u = (t_rel_s + delta) / dt_s; while delta moves inside one solve u may leave [0, 1] by a
// little and the segment's polynomial is extended (the segment is re-chosen at the next update).
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "twist/est/smoother.h"

namespace ceres {
class CostFunction;
}

namespace twist::est {

constexpr int kSplineOrder = 4;  // cubic B-splines for v_B and w_B

struct SegmentTime {
  double t_rel_s = 0.0;  // stamp minus the start of the segment (both on the stamp's clock), s
  double dt_s = 0.0;     // knot spacing, s
};

// Whitening of a 3-vector measurement whose NaN components are unobservable: L (m x 3, m the
// number of finite components) with L^T L = the inverse covariance of the finite components,
// zero columns for the others. Returns an empty string, or why the covariance is unusable.
std::string whitening_3d(const Vec3& value, const Mat3& cov, Eigen::Matrix<double, -1, 3>* L);

// r = L (kappa v_S^ + beta g - R_SB (v_B + w_B x t_BS)); L as from whitening_3d (or weight * I),
// g = m.bias_gain. With `scale` a block after the offset holds kappa = 1 / (1 + s), s the radar's
// Doppler scale error (else 1); with `bias` a last one beta = kappa b, b its Doppler bias (else 0).
ceres::CostFunction* make_radar_velocity_cost(const RadarVelocityMeasurement& m,
                                              const Eigen::Matrix<double, -1, 3>& L,
                                              const SegmentTime& seg, bool scale = false, bool bias = false);
// r = L (w_C^ - R_CB w_B).
ceres::CostFunction* make_angular_velocity_cost(const AngularVelocityMeasurement& m,
                                                const Eigen::Matrix<double, -1, 3>& L,
                                                const SegmentTime& seg);
// r = L (w_S^ - R_SB w_B - b_g): a gyro sample given as w_C = w_S, R_BC = R_BS.
ceres::CostFunction* make_gyro_cost(const AngularVelocityMeasurement& m,
                                    const Eigen::Matrix<double, -1, 3>& L, const SegmentTime& seg);
// r = (kappa d - beta + h^T R_SB (v_B + w_B x t_BS)) / sigma, h = p / |p|; kappa and beta
// blocks with `scale` and `bias` as in the radar velocity.
ceres::CostFunction* make_doppler_cost(const Vec3& p, double doppler, double sigma,
                                       const Pose& T_B_S, const SegmentTime& seg, bool scale = false,
                                       bool bias = false);
// r = L (a_S^ - b_a - R_SB (dv_B/dt + w^ x v_B + dw_B/dt x t_BS + w^ x (w^ x t_BS) - R_rB^T g_r)),
// w^ = w_B and R_rB the attitude at the sample (known); blocks: the v and w knots, the IMU's
// offset, b_a, g_r.
ceres::CostFunction* make_accel_cost(const AccelMeasurement& m, const Eigen::Matrix<double, -1, 3>& L,
                                     const SegmentTime& seg, const Vec3& w_B, const Mat3& R_rB);
// r = (n^T B(x) w_C + rho n^T A(x) v_C - s) / sigma.
ceres::CostFunction* make_normal_flow_cost(const NormalFlowObservation& f, const Pose& T_B_C,
                                           const SegmentTime& seg);
// r = A [x_1; ..; x_k] + c over blocks of the given sizes (priors: smoothness, marginalisation).
ceres::CostFunction* make_linear_cost(const Eigen::MatrixXd& A, const Eigen::VectorXd& c,
                                      const std::vector<int>& block_sizes);

}  // namespace twist::est
