// The window solver: what solves the active knots, and what integrates the leaving one out.
//
// Window cost over the active knots x (and, nonlinear, the offsets delta and depths rho):
//   E(x) = 1/2 sum_i |r_i(x)|^2                              measurements (whitened)
//        + 1/2 sum_s c (x_s..s+3)^T (G_2 (x) I_3) (x_s..s+3)    smoothness per segment
//        + 1/2 |A x + c_p|^2                                 marginalisation prior
// with the white-noise-jerk weight  c = 1 / (q^2 dt^3)  and the Gram matrix of the second
// derivative of the basis  G_2 = int_0^1 B''(u) B''(u)^T du.
//
// Two solvers sit behind one interface:
//   LinearWindowSolver  E is quadratic: keep H = sum J^T J, b = -sum J^T r(0), solve H x = b,
//                       and marginalise by the Schur complement of H (exact).
//   CeresWindowSolver   E is nonlinear: keep the measurements, solve with Levenberg-Marquardt,
//                       and marginalise into a linear prior at the solution.
// Either leaves the factor of the window's information, whose inverse is the covariance.
#pragma once

#include <Eigen/Core>
#include <limits>
#include <map>
#include <memory>
#include <vector>

#include "smoother_admission.h"
#include "smoother_knots.h"
#include "twist/est/information.h"

namespace twist::est::detail {

// Factor of the window's information, split into the groups of coordinates that nothing couples
// (without a lever arm v_B and w_B; a spline component no measurement ties to the others, such
// as w_x and w_y of a level 2-D radar alone): a few small systems cost far less than one large
// one (an eigen-decomposition of a rank-deficient 120 x 120 window was a third of a nuScenes
// radar-only run) and let an unobserved component leave the others untouched.
//
// The gyro bias couples every w knot (a Doppler scale every v knot): with it the group's band is gone, and a dense factor of a
// 123-coordinate window cost 18 times the banded one (a third of a run with a gyro). So a group
// that holds the bias is factored around it, H = [K B; B^T C] with K the knots (banded):
//   S = C - B^T K^-1 B,   H^-1 [f; g] = [K^-1 (f - B y); y],  y = S^-1 (g - B^T K^-1 f),
//   [F; G]^T H^-1 [F; G] = F^T K^-1 F + Z^T S^-1 Z,   Z = G - (K^-1 B)^T F,
// when K and S are both of full rank (else the whole group takes the general route).
struct WindowFactor {
  std::vector<std::vector<int>> groups;
  std::vector<PsdFactor> factors;  // of the group, or of its knots K when bordered
  int n = 0;
  std::map<int, int> clock_index;  // clock id -> its row, for the offsets estimated
  int gyro_bias_row = -1;          // first of the gyro bias's 3 rows; -1: not in the window
  std::map<int, int> scale_row;    // radar -> the row of its Doppler scale (kappa)
  std::map<int, int> bias_row;     // radar -> the row of its Doppler bias (beta)
  int accel_bias_row = -1;         // first of the accelerometer bias's 3 rows, and of gravity's
  int gravity_row = -1;
                                   //   (set both before compute: they border the group)
  Eigen::MatrixXd gathered_;       // refactor()'s copy of a group's block, kept for its storage
  struct Border {
    bool on = false;
    std::vector<int> core, edge;   // the group's knot rows (its order) and the slow states' rows
    Eigen::MatrixXd KinvB;         // K^-1 B
    Eigen::MatrixXd S_L;           // lower Cholesky factor of S
  };
  std::vector<Border> borders;     // per group

  void compute(const Eigen::MatrixXd& H, double eps);
  // Factors H over the groups found before (a matrix of the same non-zero pattern).
  void refactor(const Eigen::MatrixXd& H, double eps);
  Eigen::MatrixXd solve_columns(const Eigen::MatrixXd& B) const;
  Eigen::MatrixXd quadratic_form(const Eigen::MatrixXd& B) const;  // B^T H^+ B
  bool determined(const Eigen::VectorXd& j) const;
  // Standard deviation of an estimated offset; NaN when it is not in the factor or unobserved.
  double offset_sigma_ns(int clock_id) const;
  // 1-sigma of each gyro bias component; NaN when it is not in the factor or unobserved.
  Vec3 gyro_bias_sigma() const { return block_sigma(gyro_bias_row); }
  Vec3 accel_bias_sigma() const { return block_sigma(accel_bias_row); }
  Vec3 block_sigma(int first_row) const;
  // 1-sigma of radar's kappa (beta); NaN when it is not in the factor or unobserved.
  double doppler_scale_sigma(int radar) const { return row_sigma(scale_row, radar); }
  double doppler_bias_sigma(int radar) const { return row_sigma(bias_row, radar); }
  double row_sigma(const std::map<int, int>& rows, int key) const;
  // Rows of the slow states (gyro bias, scales): the border of a group.
  std::vector<char> slow_mask() const;
};

// What the solvers share with the smoother (owned by it; the references outlive the solver).
struct WindowState {
  const SmootherOptions& opt;
  SmootherStats& stats;
  ClockSet& clocks;
  Knots& knots;
  GyroBias& gyro;
  AccelStates& accel;
  DopplerScales& scales;
};

// Smoothness information weight c = 1 / (q^2 dt^3) of one spline (0: no prior).
double smoothness_weight(const SmootherOptions& opt, double dt_s, bool angular);

// Variance the gyro bias gains while one knot leaves the window: q_b^2 dt.
double gyro_bias_step_variance(const SmootherOptions& opt, double dt_s);
// The same for the accelerometer bias and gravity, and for a Doppler scale's kappa and a
// Doppler bias's beta.
double accel_bias_step_variance(const SmootherOptions& opt, double dt_s);
double gravity_step_variance(const SmootherOptions& opt, double dt_s);
double doppler_scale_step_variance(const SmootherOptions& opt, double dt_s);
double doppler_bias_step_variance(const SmootherOptions& opt, double dt_s);

struct SolveMode {
  bool flush = false;         // end of data: nothing may be held back
  bool have_factor = false;   // `factor` holds the previous solve
};

class WindowSolver {
 public:
  virtual ~WindowSolver() = default;
  // Knot last() was just appended (the linear solver grows H and adds the smoothness of the
  // segment that knot completes).
  virtual void knot_added() {}
  // An admitted measurement; its time falls in segment `seg` at the current offsets.
  virtual void add(Item&& item, TimeNs seg) = 0;
  // Solves the window into the knots and factors its information into `factor`. False when
  // there is nothing to solve (then nothing changed).
  virtual bool solve(const SolveMode& mode, WindowFactor* factor) = 0;
  // Integrates knot first_active out of the window (the caller then advances first_active).
  virtual void marginalise_front() = 0;
  // After the marginalisations of one update.
  virtual void end_update() {}
  // Forgets everything but the clock estimates (restart after a gap).
  virtual void reset() = 0;
  // First segment left out of the last solve (its data wait for the next one), or none.
  virtual TimeNs held_segment() const { return std::numeric_limits<TimeNs>::max(); }
};

std::unique_ptr<WindowSolver> make_linear_solver(WindowState state);
std::unique_ptr<WindowSolver> make_ceres_solver(WindowState state);

}  // namespace twist::est::detail
