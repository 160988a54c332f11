// Reference trajectories for the rig (DESIGN section 3): smooth (position C-infinity, attitude
// at least C2, so that the reference jerk and angular acceleration are continuous), seeded, and
// built from closed-form curves so that the reference is a pure function of time.
//
// Profiles (the first three are synthetic twins of the paper's recordings, with their motion
// statistics; the others go beyond them in angular rate):
//   dji        forward flight along a street, yawing to look around, tilting to accelerate
//   hand       hand-held walk along a corridor, swaying and looking around
//   road       a car on a street: nonholonomic, heading along the velocity, lane weaving
//   flip       alternating roll flips and loops (pitch flips) while hovering
//   spin       yaw spin ramped up to the peak rate and held
//   lissajous  Lissajous position and attitude
//   random     band-limited random rotation vector
// For the agile profiles peak_rate_rad_s sets the peak |w_B| exactly (to sampling accuracy).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "twist/sim/reference.h"
#include "twist/types.h"

namespace twist::gen {

struct TrajectoryOptions {
  std::string profile = "flip";   // one of profile_names()
  double duration_s = 10.0;       // s
  std::uint64_t seed = 1;         // same seed, same trajectory
  double peak_rate_rad_s = 0.0;   // agile profiles: peak |w_B|; 0 = the profile's default
  double rest_s = 0.0;            // agile profiles: still for this long at both ends (eased in
                                  // and out over 0.2 s), as a real manoeuvre starts and stops
  Pose start;                     // T_W_B at t = 0 heading along +x of this pose (from the scene)
};

// Motion statistics of a twist time series (speeds in m/s and rad/s).
struct MotionStats {
  double lin_max = 0, lin_mean = 0;
  double ang_max = 0, ang_mean = 0;
};

// The target ranges of the paper's recordings (issue 8) for dji, hand and road.
struct StatsRange {
  double lin_max_lo, lin_max_hi, lin_mean_lo, lin_mean_hi;
  double ang_max_lo, ang_max_hi, ang_mean_lo, ang_mean_hi;
  bool contains(const MotionStats& s) const;
};
// Throws std::invalid_argument for a profile without a target range.
StatsRange paper_range(const std::string& profile);

struct Trajectory {
  sim::Reference reference;  // t in seconds from the start of the sequence
  TrajectoryOptions options;
  double peak_rate = 0;      // rad/s, of the reference
  MotionStats stats;         // of the reference, sampled at 1 kHz
};

std::vector<std::string> profile_names();
bool is_agile(const std::string& profile);
double default_peak_rate(const std::string& profile);

// Throws std::invalid_argument (naming the profile or option) for bad options.
Trajectory make_trajectory(const TrajectoryOptions& options);

MotionStats motion_stats(const sim::Reference& ref, double duration_s, double dt_s = 1e-3);
MotionStats motion_stats(const std::vector<GroundTruthSample>& gt);

}  // namespace twist::gen
