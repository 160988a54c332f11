#include "twist/frames.h"

#include <cmath>

namespace twist {

VectorEstimate radar_to_body(TimeNs t, const Vec3& v_S, const Mat3& cov_S, const Pose& T_B_S, const Vec3& w_B) {
  const Mat3 R = T_B_S.R();
  Vec3 v0 = v_S;
  Mat3 c0 = cov_S;
  bool unobs[3];
  for (int i = 0; i < 3; ++i) {
    unobs[i] = !std::isfinite(v_S[i]);
    if (unobs[i]) {
      v0[i] = 0;
      c0.row(i).setZero();
      c0.col(i).setZero();
    }
  }
  VectorEstimate e;
  e.t = t;
  e.value = R * v0 - w_B.cross(T_B_S.t);
  e.cov = R * c0 * R.transpose();
  for (int i = 0; i < 3; ++i) {
    for (int k = 0; k < 3; ++k) {
      if (unobs[k] && std::abs(R(i, k)) > 1e-12) {
        e.value[i] = nan();
        e.cov.row(i).setConstant(nan());
        e.cov.col(i).setConstant(nan());
      }
    }
  }
  return e;
}

}  // namespace twist
