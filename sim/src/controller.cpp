#include "twist/sim/controller.h"

#include "twist/io/options.h"

namespace twist::sim {

const io::Fields<ControllerOptions>& ControllerOptions::fields() {
  using S = ControllerOptions;
  static const io::Fields<S> f = io::Fields<S>()
      .value("position_wn", &S::position_wn, "rad/s", "natural frequency of the position error", io::ge(0))
      .value("position_zeta", &S::position_zeta, "", "damping ratio of the position error", io::ge(0))
      .value("attitude_wn", &S::attitude_wn, "rad/s", "natural frequency of the attitude error", io::ge(0))
      .value("attitude_zeta", &S::attitude_zeta, "", "damping ratio of the attitude error", io::ge(0));
  return f;
}

ControllerOptions ControllerOptions::from_yaml(const YAML::Node& n, const std::string& file, const std::string& path) {
  return io::read_options(fields(), n, file, path);
}

std::string ControllerOptions::to_yaml() const { return fields().flow(*this); }

namespace {
Vec3 vee(const Mat3& S) { return Vec3(S(2, 1), S(0, 2), S(1, 0)); }
}  // namespace

Vec3 attitude_error(const Quat& q_WB, const Quat& q_WBref) {
  const Mat3 R = q_WB.toRotationMatrix();
  const Mat3 Rd = q_WBref.toRotationMatrix();
  return 0.5 * vee(Rd.transpose() * R - R.transpose() * Rd);
}

Wrench compute_wrench(const ControllerOptions& o, const RigState& s, const ReferenceState& ref,
                      double mass, const Mat3& J, const Vec3& g_W) {
  const double kp_p = o.position_wn * o.position_wn;
  const double kd_p = 2.0 * o.position_zeta * o.position_wn;
  const double kp_r = o.attitude_wn * o.attitude_wn;
  const double kd_r = 2.0 * o.attitude_zeta * o.attitude_wn;

  Wrench out;
  const Vec3 a_cmd = ref.a_W + kp_p * (ref.p_W - s.p_W) + kd_p * (ref.v_W - s.v_W);
  out.force_W = mass * (a_cmd - g_W);

  const Mat3 R = s.q_WB.toRotationMatrix();
  const Mat3 RtRd = R.transpose() * ref.q_WB.toRotationMatrix();
  const Vec3 e_R = 0.5 * vee(RtRd.transpose() - RtRd);  // vee(Rd^T R - R^T Rd) / 2
  const Vec3 wd = RtRd * ref.w_B;                       // reference rate seen in B
  const Vec3 e_w = s.w_B - wd;
  const Vec3 w_dot_cmd = -kp_r * e_R - kd_r * e_w - s.w_B.cross(wd) + RtRd * ref.w_dot_B;
  const Vec3 tau_B = J * w_dot_cmd + s.w_B.cross(J * s.w_B);
  out.torque_W = R * tau_B;
  return out;
}

}  // namespace twist::sim
