// The simulated world: a MuJoCo scene plus the rig (a free body carrying the camera, the radars
// and the IMU) flown by a wrench controller along a reference. Ground truth is MuJoCo's state at
// every physics step, never the reference (DESIGN sections 1 and 3).
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <mujoco/mujoco.h>

#include "twist/calibration.h"
#include "twist/sim/controller.h"
#include "twist/sim/imu.h"
#include "twist/sim/mujoco_util.h"
#include "twist/sim/reference.h"
#include "twist/types.h"
#include "twist/io/options_fwd.h"


namespace twist::sim {

#ifdef TWIST_SCENE_DIR
inline constexpr const char* kDefaultSceneDir = TWIST_SCENE_DIR;
#else
inline constexpr const char* kDefaultSceneDir = "scenes";
#endif

// The rig's camera: a MuJoCo camera whose pinhole model is exactly
// fx = fy = (H/2) / tan(fovy/2), cx = (W-1)/2, cy = (H-1)/2.
struct CameraMount {
  int width = 346;          // px (DAVIS346)
  int height = 260;         // px
  double fovy_deg = 60.0;   // vertical field of view; 60 deg gives fy = 225.2 px (MVSEC-like)
  Pose T_B_S = default_T_B_S();  // camera (OpenCV axes) in B

  // 3 cm behind and 4 cm above the radar, looking along x_B: z_C = x_B, x_C = -y_B, y_C = -z_B.
  static Pose default_T_B_S();
};

// The flown body. Its centre of mass is the origin of B, its principal axes are B's axes.
struct RigOptions {
  double mass = 1.0;                                   // kg
  Vec3 inertia = Vec3(0.005, 0.005, 0.009);            // kg m^2, about the centre of mass, in B
};

// Rendering settings that MuJoCo reads from the model's <visual> (applied to the loaded model).
struct RenderSetup {
  double znear_m = 0.02;   // m, near clipping plane (sets depth precision: dz ~ z^2 / znear 2^-24)
  double zfar_m = 500.0;   // m, far clipping plane
  int shadowsize = 512;    // px, shadow map (small: llvmpipe is CPU-bound)
  int offsamples = 0;      // multisampling of the off-screen buffer (0: none, exact pixels)
};

struct WorldOptions {
  std::string scene = "room";             // <scene_dir>/<scene>.xml, or a path ending in .xml
  std::string scene_dir = kDefaultSceneDir;  // where scene files live
  std::string scene_xml;                  // MJCF text used instead of a file (tests); may include files of scene_dir
  TimeNs timestep_ns = 1000000;           // physics step (semi-implicit Euler)
  RigOptions rig;                         // mass and inertia of the flown body
  CameraMount camera;                     // the event camera
  std::vector<RadarCalibration> radars = {default_radar()};  // radar mounts (noise is the radar simulator's)
  ImuOptions imu = ImuOptions::none();    // the IMU stream
  ControllerOptions controller;           // tracking gains
  RenderSetup render;                     // near / far planes, shadow map, multisampling
  Pose initial_T_W_B = default_initial_pose();  // start pose when no reference is given (hover there)
  bool record = true;                     // keep every step's ground truth and IMU until taken
  bool contacts = false;                  // collision detection (the rig has no geometry and vehicles follow scripts: off saves time)

  // An ARS548-like radar at the origin of B (B is the radar frame).
  static RadarCalibration default_radar();
  static Pose default_initial_pose();  // 1 m above the origin, level
  static const io::Fields<WorldOptions>& fields();  // YAML keys, units, comments, checks
  // Missing keys keep their defaults (scene_xml is not read); InputError "file:line: key: problem".
  static WorldOptions from_yaml(const YAML::Node& n, const std::string& file = "<yaml>");
  static WorldOptions load(const std::filesystem::path& yaml_file);
  std::string to_yaml() const;
  // The scene file these options name (not checked for existence).
  std::filesystem::path scene_path() const;
};

// Pinhole intrinsics of a MuJoCo camera rendering W x H with vertical field of view fovy.
CameraCalibration pinhole_from_fovy(int width, int height, double fovy_deg);

// A mocap body moved by a script the scene declares as a custom numeric field named
// "twist_path_<body name>": data = "0 vx vy vz L" (straight line at v, restarting after L metres;
// L = 0 never restarts) or "1 cx cy w" (rotation at w rad/s about the vertical axis through
// (cx, cy): a car on a circle, heading along the tangent). Start pose: the body's pose in the XML.
struct ScriptedBody {
  int body = -1;             // body id
  int mocap = -1;            // mocap id
  int type = 0;              // 0 line, 1 circle
  Vec3 v_W = Vec3::Zero();   // line: velocity
  double length = 0.0;       // line: restart distance (0: none)
  Vec3 c_W = Vec3::Zero();   // circle: a point of the axis
  double omega = 0.0;        // circle: rad/s about +z
  Vec3 p0_W = Vec3::Zero();  // start position
  Quat q0_WB = Quat::Identity();  // start attitude

  Pose pose(double t_s) const;
  // Velocity in W of the body's material point now at p_W.
  Vec3 velocity_at(double t_s, const Vec3& p_W) const;
};

// Real state: MuJoCo model and data, the reference, the IMU model and the recorded streams.
class World {
 public:
  // Loads the scene, adds the rig, starts at t = 0 on the reference (or hovering at
  // options.initial_T_W_B without one). Throws InputError for a missing or bad scene or options.
  explicit World(const WorldOptions& options, Reference reference = {});
  ~World();
  World(const World&) = delete;
  World& operator=(const World&) = delete;

  // Replaces the reference; with reset_state the rig jumps onto it at the current time, and the
  // ground-truth log restarts there (differences across the jump would be meaningless).
  void set_reference(Reference reference, bool reset_state = true);
  ReferenceState reference_at(TimeNs t) const;

  // Integrates to exactly t (>= time()): whole steps on the grid k * timestep_ns, a shorter last
  // step when t is off the grid. Records ground truth after every step and the IMU at its rate.
  // Afterwards every derived MuJoCo quantity (poses, sites, velocities) is that of time t.
  // Throws std::invalid_argument for t < time() and MujocoError if the simulation diverges.
  void step_to(TimeNs t);
  TimeNs time() const { return t_ns_; }
  TimeNs timestep_ns() const { return options_.timestep_ns; }

  // T_W_B, v_B = R_WB^T qvel[0:3], w_B = qvel[3:6] (DESIGN section 1), now.
  GroundTruthSample ground_truth() const;
  // qacc[0:3] of the last step: the acceleration of B's origin in W that took the rig from the
  // previous step's velocity to this one's.
  Vec3 acceleration_W() const;
  // Every sample since the last take (the first holds t = 0); empty when options.record is off.
  std::vector<GroundTruthSample> take_ground_truth();
  // IMU samples since the last take; a sample at t is taken when the step from t is taken.
  std::vector<ImuSample> take_imu();

  // The camera (intrinsics exactly those of the rendering, T_B_S in OpenCV axes).
  CameraCalibration camera_calibration() const;
  const std::vector<RadarCalibration>& radar_calibrations() const { return options_.radars; }
  // T_W_S of radar i now.
  Pose radar_pose_W(int i = 0) const;
  Pose body_pose_W() const;

  const mjModel* model() const { return m_.get(); }
  mjModel* model() { return m_.get(); }
  const mjData* data() const { return d_.get(); }
  mjData* data() { return d_.get(); }
  int rig_body_id() const { return rig_body_; }
  int camera_id() const { return cam_id_; }
  int radar_site_id(int i = 0) const;
  int imu_site_id() const { return imu_site_; }
  double rig_mass() const { return options_.rig.mass; }
  Mat3 rig_inertia() const { return options_.rig.inertia.asDiagonal(); }
  const WorldOptions& options() const { return options_; }
  const std::vector<ScriptedBody>& scripted_bodies() const { return scripted_; }

  // World velocity, at the point p_W, of the body `body_id` (static geometry: 0; mocap bodies
  // on scripts and their children: the script's; jointed bodies: MuJoCo's cvel). False for an
  // invalid id. This is what the radar simulator needs for Doppler of moving objects.
  bool body_velocity(int body_id, const Vec3& p_W, Vec3* v_W) const;
  std::function<bool(int, const Vec3&, Vec3*)> body_velocity_fn() const;

  // MuJoCo warnings raised while loading or stepping, since the last take.
  std::vector<std::string> take_warnings();

 private:
  void load();
  void parse_scripts();
  void apply_scripts();
  void reset_rig_to(const ReferenceState& r);
  void step_once(TimeNs dt);
  void record_ground_truth();
  RigState rig_state() const;

  WorldOptions options_;
  Reference reference_;
  ModelPtr m_;
  DataPtr d_;
  int rig_body_ = -1;
  int rig_qpos_ = -1;
  int rig_dof_ = -1;
  int cam_id_ = -1;
  int imu_site_ = -1;
  int gyro_adr_ = -1;
  int acc_adr_ = -1;
  std::vector<int> radar_sites_;
  std::vector<ScriptedBody> scripted_;
  TimeNs t_ns_ = 0;
  TimeNs imu_period_ns_ = 0;
  TimeNs next_imu_ns_ = 0;
  ImuModel imu_;
  Vec3 last_acc_W_ = Vec3::Zero();
  std::vector<GroundTruthSample> gt_log_;
  std::vector<ImuSample> imu_log_;
  std::vector<std::string> warnings_;
};

}  // namespace twist::sim
