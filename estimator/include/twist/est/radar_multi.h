// Body twist from the velocities of several radars on one rigid body (DESIGN section 1).
//
// Radar k at T_B_Sk = (R_k, t_k) moves with
//   v_Sk = R_k^T (v_B + w_B x t_k) = R_k^T v_B - R_k^T [t_k]x w_B,
// linear in x = (v_B, w_B). Each radar adds the rows it observes (x, y for a 2-D radar),
// weighted by the inverse of its covariance. One radar cannot separate v_B from w_B: give w_B
// (from a gyro or the event front-end), or it is assumed 0 and the result says so. Two radars
// leave the rotation about their baseline unobservable (rank 5); three radars not on one line
// determine all six components.
#pragma once

#include <array>
#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

#include "twist/calibration.h"
#include "twist/est/radar_ego.h"
#include "twist/types.h"
#include "twist/io/options_fwd.h"


namespace twist::est {

using Vec6 = Eigen::Matrix<double, 6, 1>;

// One radar's velocity (from estimate_radar_velocity) and where it sits on the body. The
// measurements of all radars must refer to the same instant.
struct SensorVelocity {
  Vec3 v_S = Vec3::Zero();     // velocity of the radar in its own frame, m/s
  Mat3 cov = Mat3::Zero();     // covariance of v_S over its observed components
  bool vz_observable = true;   // false: a 2-D radar, only v_S.x(), v_S.y() are used
  Pose T_B_S;                  // pose of the radar in B
};

// The radar's SensorVelocity from an accepted ego-velocity result (precondition: res.ok).
SensorVelocity sensor_velocity(const RadarEgoResult& res, const RadarCalibration& radar);

// w_B known from elsewhere, with its covariance (zero: exact).
struct KnownAngularVelocity {
  Vec3 w_B = Vec3::Zero();  // rad/s, in B
  Mat3 cov = Mat3::Zero();  // its covariance
};

struct BodyVelocityOptions {
  double rank_tolerance = 1e-9;  // eigenvalues of the information below this times the largest
                                 // are unobservable directions
  double observable_tolerance = 1e-6;  // a component is observable when its part in the
                                       // unobservable subspace is below this

  static const io::Fields<BodyVelocityOptions>& fields();  // YAML keys, units, comments, checks
  // Reads the keys present over the defaults; InputError "file:line: body_velocity.key: problem".
  static BodyVelocityOptions from_yaml(const YAML::Node& node, const std::string& file = "options",
                                       const std::string& path = "body_velocity");
  void print(std::ostream& os, int indent = 0) const;  // YAML with comments, read back the same
  std::string validate() const;                        // empty when usable
};

struct BodyVelocityResult {
  bool ok = false;
  std::string reason;                 // why refused (empty when ok)
  std::string note;                   // assumptions made (e.g. w_B = 0 with one radar)
  Vec3 v_B = Vec3::Constant(nan());   // NaN where unobservable
  Vec3 w_B = Vec3::Constant(nan());   // the given w_B when one was given; NaN where unobservable
  Mat6 cov = Mat6::Constant(nan());   // of (v_B, w_B); NaN rows / columns where unobservable
  std::array<bool, 6> observable{};   // per component of (v_B, w_B)
  int rank = 0;                       // rank of the information over the solved unknowns
  bool w_given = false;               // w_B came from KnownAngularVelocity
  bool w_assumed_zero = false;        // one radar and no w_B: v_B assumes w_B = 0
  double chi2 = nan();                // weighted residual of the radars against the solution
  int dof = 0;                        // its degrees of freedom (rows - rank): large chi2 / dof
                                      // means the radars disagree (a bad scan or extrinsic)
};

// Least squares over all radars. With `w` given only v_B is solved (and w's covariance is
// propagated); without it, two or more radars solve (v_B, w_B) with a pseudo-inverse over the
// observable subspace and one radar gives v_B = R v_S under w_B = 0. Refuses (reason) empty
// input, non-finite values, a covariance that is not positive definite, invalid options.
BodyVelocityResult body_velocity_from_radars(const std::vector<SensorVelocity>& radars,
                                             const std::optional<KnownAngularVelocity>& w = {},
                                             const BodyVelocityOptions& opt = {});

}  // namespace twist::est
