// Admission of measurements into the smoother's window: the checks that refuse a measurement
// with a reason, and the whitening that turns the kept ones into unit-variance residuals:
//   r = L (z^ - h(x)),   L^T L = Sigma^-1   (kCovariance, NaN components dropped)
//   r = w (z^ - h(x))                       (kFixed, the paper's weights 400 / 800)
// so that every solver works on plain least squares  1/2 sum |r|^2.
#pragma once

#include <Eigen/Core>
#include <string>

#include "twist/est/smoother.h"

namespace twist::est::detail {

using Whitening = Eigen::Matrix<double, -1, 3>;

enum class Kind { kRadar, kAngular, kGyro, kAccel, kDoppler, kFlow };

// A measurement that passed its checks, as the solvers keep it (the Ceres solver stores it for
// relinearisation; the linear solver folds it into the normal equations at once).
struct Item {
  Kind kind = Kind::kRadar;
  TimeNs t = 0;
  int clock = 0;
  RadarVelocityMeasurement radar;
  AngularVelocityMeasurement angular;  // kAngular; kGyro as w_C = w_S, R_BC = R_BS
  DopplerScanMeasurement doppler;
  NormalFlowPatchMeasurement flow;
  AccelMeasurement accel;
  Vec3 w_hat = Vec3::Zero();         // kAccel: the gyro's w_B at its instant
  Mat3 R_rB = Mat3::Identity();      //   and the attitude it carries
  Whitening L;
  double rho = 0.0, rho0 = 0.0;  // patch inverse depth and its initial value
  bool rho_set = false;
  bool dead = false;             // marginalised in this update
};

// The checks of each kind: an empty string, or why the measurement is unusable. They fill the
// whitening L (velocity measurements; the others whiten per residual) and `count`, what the
// measurement adds to its kind's count in the statistics: 1, the detections of a scan or the
// flows of a patch.
std::string check(const RadarVelocityMeasurement& m, const SmootherOptions& opt, Whitening* L, long* count);
std::string check(const AngularVelocityMeasurement& m, const SmootherOptions& opt, Whitening* L, long* count);
std::string check(const GyroMeasurement& m, const SmootherOptions& opt, Whitening* L, long* count);
std::string check(const AccelMeasurement& m, const SmootherOptions& opt, Whitening* L, long* count);
std::string check(const DopplerScanMeasurement& m, const SmootherOptions& opt, Whitening* L, long* count);
std::string check(const NormalFlowPatchMeasurement& m, const SmootherOptions& opt, Whitening* L, long* count);

// The clock a measurement is stamped on.
int clock_of(const RadarVelocityMeasurement& m);
int clock_of(const AngularVelocityMeasurement& m);
int clock_of(const GyroMeasurement& m);
int clock_of(const AccelMeasurement& m);
int clock_of(const DopplerScanMeasurement& m);
int clock_of(const NormalFlowPatchMeasurement& m);

// A checked measurement as the solvers take it.
Item make_item(const RadarVelocityMeasurement& m, Whitening&& L);
Item make_item(const AngularVelocityMeasurement& m, Whitening&& L);
Item make_item(const GyroMeasurement& m, Whitening&& L);
Item make_item(const AccelMeasurement& m, Whitening&& L);
Item make_item(const DopplerScanMeasurement& m, Whitening&& L);
Item make_item(const NormalFlowPatchMeasurement& m, Whitening&& L);

// The per-kind counter of accepted measurements in `stats`.
long& accepted_count(SmootherStats& stats, Kind kind);

}  // namespace twist::est::detail
