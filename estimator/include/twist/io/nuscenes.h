// Reader of the nuScenes radar layout (one CSV per scan and per radar, the vehicle's CAN pose and
// IMU), as the public nuScenes exports and ../shared/data/nuscenes-scene0061-5radars hold it, into
// the parts of a twist sequence (DESIGN section 4). twist-convert writes them as a folder.
//
//   DIR/radar/<name>/K.csv            K = 1.., one scan: x,y,vx,vy,...,rcs,...,ambig_state,valid_state
//   DIR/radar/<name>/time_stamps_sec.csv   row K-1 is scan K's time (s)
//   DIR/radar/<name>_calib_extrinsic.csv   Tx,Ty,Tz,q1,q2,q3,q4: the radar in the vehicle frame
//   DIR/can/gt_pose.csv                (optional) pose, vehicle-frame velocity, yaw rate
//   DIR/can/imu_signal.csv             (optional) the vehicle's IMU
//
// A detection's range rate (DESIGN's Doppler, positive receding) is (vx x + vy y) / |(x, y)|:
// vx, vy are the radar's raw, uncompensated radial velocity vector. The columns vx_comp,
// vy_comp and dyn_prop are never read: the ARS408 derives them from the vehicle's own speed,
// so they contain the answer. The ARS408 states no Doppler noise: the radars' noise is left
// unknown (absent in sequence.yaml), for the estimator to find from the data.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "twist/calibration.h"
#include "twist/types.h"

namespace twist::io {

struct NuscenesOptions {
  // The ARS408's own per-detection flags, used as a user of the sensor would. Empty: keep all.
  // ambig_state (Doppler ambiguity): 0 invalid, 1 ambiguous, 2 staggered ramp, 3 unambiguous,
  // 4 stationary candidates. Only 3 is a Doppler the sensor vouches for (the nuScenes devkit's
  // default too); 4 is left out because the sensor decides it from the vehicle's own speed.
  std::vector<int> ambig_states = {3};
  // valid_state: 0 valid; the ARS408's codes that still mark a valid cluster (low RCS 4,
  // elevation-corrected azimuth 8, high child probability 9, 50 deg artefact 10, no local
  // maximum 11, artefact 12, beyond 95 m in near range 15, multi-target 16, suspicious angle 17).
  // Left out: low RCS 1, near-field artefact 2, far range not confirmed 3, mirror 6, outside the
  // field of view 7, harmonics 14.
  std::vector<int> valid_states = {0, 4, 8, 9, 10, 11, 12, 15, 16, 17};
  std::vector<std::string> radars;  // radar folder names to read; empty: every radar/<name>/
};

struct NuscenesRecording {
  SequenceInfo info;                  // the radars (noise unknown), duration; no camera
  std::vector<RadarScan> scans;       // all radars merged in time order (scan.radar indexes info.radars)
  std::vector<GroundTruthSample> gt;  // empty without can/gt_pose.csv
  std::vector<ImuSample> imu;         // empty without can/imu_signal.csv
  std::size_t detections_read = 0;    // before the flag filter
  std::size_t detections_kept = 0;
};

// True when dir looks like this layout (radar/<name>_calib_extrinsic.csv beside radar/<name>/).
bool is_nuscenes_layout(const std::filesystem::path& dir);

// Reads the whole recording. Throws twist::InputError naming the file, the line and the problem
// (a missing file or column, a non-number, NaN, time going back, a non-unit quaternion).
NuscenesRecording read_nuscenes(const std::filesystem::path& dir, const NuscenesOptions& opt = {});

}  // namespace twist::io
