// Wrench controller: feed-forward of the reference plus PD on the errors, for a free rigid body
// whose centre of mass is at the origin of B (the rig). No MuJoCo inside: plain math.
#pragma once

#include <string>

#include "twist/sim/reference.h"
#include "twist/types.h"
#include "twist/io/options_fwd.h"


namespace twist::io {
template <class S>
class Fields;
}

namespace twist::sim {

// Gains are given as second-order error dynamics e'' + 2 zeta wn e' + wn^2 e = 0, scaled by
// the rig's mass and inertia, so that they do not depend on the rig.
struct ControllerOptions {
  double position_wn = 10.0;     // rad/s, natural frequency of the position error
  double position_zeta = 1.0;    // damping ratio of the position error
  double attitude_wn = 30.0;     // rad/s, natural frequency of the attitude error
  double attitude_zeta = 1.0;    // damping ratio of the attitude error

  static const io::Fields<ControllerOptions>& fields();  // YAML keys, units, comments, checks
  // Missing keys keep their defaults; InputError "file:line: world.controller.key: problem".
  static ControllerOptions from_yaml(const YAML::Node& n, const std::string& file = "<yaml>",
                                     const std::string& path = "world.controller");
  std::string to_yaml() const;  // one-line flow map, read back the same
};

// The rig's state as the controller sees it (MuJoCo free joint: qvel = (v_W, w_B)).
struct RigState {
  Vec3 p_W = Vec3::Zero();
  Quat q_WB = Quat::Identity();
  Vec3 v_W = Vec3::Zero();
  Vec3 w_B = Vec3::Zero();
};

// Force and torque at the centre of mass, both in W (as MuJoCo's xfrc_applied wants them).
struct Wrench {
  Vec3 force_W = Vec3::Zero();
  Vec3 torque_W = Vec3::Zero();
};

// Translation (gravity g_W is MuJoCo's opt.gravity, e.g. (0, 0, -9.81)):
//   F_W = m (a_ref + Kp (p_ref - p) + Kd (v_ref - v) - g_W),  Kp = wn^2, Kd = 2 zeta wn.
// Rotation (Lee, Leok, McClamroch 2010, geometric tracking on SO(3)), R = R_WB, Rd = R_WBref:
//   e_R = vee(Rd^T R - R^T Rd) / 2,   e_w = w - R^T Rd w_d,
//   tau_B = J (-Kp e_R - Kd e_w - [w]x R^T Rd w_d + R^T Rd w_dot_d) + w x J w,
// which makes e_w' = -Kp e_R - Kd e_w exactly for the rigid body J w' + w x J w = tau_B.
// J is the inertia about the centre of mass in B.
Wrench compute_wrench(const ControllerOptions& o, const RigState& s, const ReferenceState& ref,
                      double mass, const Mat3& J, const Vec3& g_W);

// Attitude error vee(Rd^T R - R^T Rd) / 2 (about sin(angle) * axis for small errors), in B.
Vec3 attitude_error(const Quat& q_WB, const Quat& q_WBref);

}  // namespace twist::sim
