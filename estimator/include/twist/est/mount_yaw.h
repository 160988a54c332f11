// Mount yaw of level 2-D radars on a road vehicle, found from the radars themselves.
//
// A mount turned by d about z from its stated pose (R_true = R_k Rz(d)) rotates what the radar
// measures but not its length: v_Sk = Rz(-d_k) R_k^T u_k. On a road vehicle whose B origin is the
// rear axle, B does not slip sideways (v_B = (s, 0, 0)), so the mount of radar k at (x_k, y_k)
// moves with u_k = (s - w_z y_k, w_z x_k) = U_k theta, theta = (s, w_z), and
//   v_Sk = Rz(-d_k) A_k theta,   A_k = R_k^T U_k   (the x, y rows).
// Scans of several radars close in time share theta. Linearised at d^ (e = d - d^, J the
// rotation by +90 deg),
//   Rz(d^_k) v_Sk = A_k theta - e_k J A_k theta^ + noise,
// linear in (theta, e). Each group's theta is eliminated (Schur complement) and the information
// on d summed over the groups kept: Gauss-Newton, relinearised at every iteration. The no-slip condition fixes what the radars alone leave
// free (a common turn of every mount looks like side slip); the yaw rate's trace in the
// longitudinal velocities of radars side by side separates it from turns that grow with x_k.
// One radar alone gets no information: a turned mount and a yaw rate look alike.
#pragma once

#include <Eigen/Core>
#include <deque>
#include <optional>
#include <vector>

#include "twist/calibration.h"
#include "twist/types.h"

namespace twist::est {

// A 2-D radar whose plane is level in B (its z axis within 5 deg of B's): the radars a road
// vehicle's yaw calibration and the radar-only planar model take.
bool level_2d(const RadarCalibration& radar);

struct MountYawOptions {
  TimeNs group_window_ns = 60'000'000;  // scans of other radars at most this older join a group
  double group_sigma = 0.05;            // m/s, per axis: the group's timing (the vehicle moves
                                        // between its scans: 60 ms at 1 m/s^2) and model error,
                                        // added to each scan's covariance
  double gate = 5.0;                    // a scan whose whitened residual in its group exceeds
                                        // this (a lock onto a moving object) leaves the group
  double min_speed = 1.0;               // m/s; slower groups say little about a yaw
  int max_groups = 3000;                // the newest groups kept (bounded memory and time)
  int solve_every = 16;                 // groups between two solves (Gauss-Newton over all kept)
};

class MountYawCalibrator {
 public:
  // Only level 2-D radars (dims 2, z within 5 deg of B's) are calibrated; the others are ignored.
  MountYawCalibrator(std::vector<RadarCalibration> radars, const MountYawOptions& opt = {});

  // A solved scan of radar k at body time t: its velocity in its plane and that covariance.
  void add(std::size_t k, TimeNs t, const Eigen::Vector2d& v_S, const Eigen::Matrix2d& cov);

  // The yaw error of radar k's mount (rad; true = stated * Rz(yaw)) and its 1-sigma; NaN where
  // the groups so far do not determine it.
  double yaw(std::size_t k) const;
  double sigma(std::size_t k) const;
  long groups() const { return groups_; }

 private:
  struct Group {
    std::vector<std::size_t> radar;
    std::vector<Eigen::Matrix2d> A, W;
    std::vector<Eigen::Vector2d> v;
  };
  void solve();
  bool group_theta(const Group& g, Eigen::Vector2d& theta) const;

  struct Latest {
    TimeNs t = 0;
    Eigen::Vector2d v = Eigen::Vector2d::Zero();
    Eigen::Matrix2d W = Eigen::Matrix2d::Zero();  // inverse covariance incl. group_sigma
    bool valid = false;
  };
  std::vector<RadarCalibration> radars_;
  std::vector<bool> level_;
  MountYawOptions opt_;
  std::vector<Latest> latest_;
  std::deque<Group> groups_list_;
  Eigen::VectorXd yaw_, sigma_;
  long groups_ = 0;
};

}  // namespace twist::est
