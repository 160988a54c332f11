// LIBS: twist_sim
// LABELS: sim
// The simulated world: scene + rig, ground truth from MuJoCo's state, IMU, scripted mocap bodies.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <fstream>
#include <random>

#include "test_util.h"
#include "twist/error.h"
#include "twist/sim/imu.h"
#include "twist/sim/world.h"

namespace twist::sim {
namespace {

constexpr double kG = 9.81;

// q(t) = exp(th1(t) n1) q0 exp(th2(t) n2), p(t) a Lissajous curve: every derivative analytic.
//   w_B = th1' u + th2' n2, u = R2^T R0^T n1;  w_dot_B = th1'' u - th1' th2' (n2 x u) + th2'' n2.
struct Wobble {
  Vec3 n1 = Vec3(0.2, 0.3, 1.0).normalized();
  Vec3 n2 = Vec3(1.0, -0.4, 0.1).normalized();
  Quat q0 = Quat(Eigen::AngleAxisd(0.3, Vec3(1, 1, 0).normalized()));
  double a1 = 1.2, f1 = 2.0;  // th1 = a1 sin(f1 t)
  double a2 = 0.8, f2 = 3.0;  // th2 = a2 sin(f2 t)
  Vec3 amp = Vec3(0.5, 0.4, 0.3), freq = Vec3(1.5, 2.0, 2.5), p0 = Vec3(0.0, 0.0, 1.5);

  ReferenceState operator()(double t) const {
    ReferenceState r;
    for (int i = 0; i < 3; ++i) {
      r.p_W[i] = p0[i] + amp[i] * std::sin(freq[i] * t);
      r.v_W[i] = amp[i] * freq[i] * std::cos(freq[i] * t);
      r.a_W[i] = -amp[i] * freq[i] * freq[i] * std::sin(freq[i] * t);
    }
    const double th1 = a1 * std::sin(f1 * t), d1 = a1 * f1 * std::cos(f1 * t), dd1 = -a1 * f1 * f1 * std::sin(f1 * t);
    const double th2 = a2 * std::sin(f2 * t), d2 = a2 * f2 * std::cos(f2 * t), dd2 = -a2 * f2 * f2 * std::sin(f2 * t);
    const Quat q1(Eigen::AngleAxisd(th1, n1)), q2(Eigen::AngleAxisd(th2, n2));
    r.q_WB = q1 * q0 * q2;
    const Vec3 u = q2.conjugate() * (q0.conjugate() * n1);
    r.w_B = d1 * u + d2 * n2;
    r.w_dot_B = dd1 * u - d1 * d2 * n2.cross(u) + dd2 * n2;
    return r;
  }
};

// log(q_a^-1 q_b) as a rotation vector.
Vec3 rotvec(const Quat& qa, const Quat& qb) {
  Eigen::AngleAxisd aa(qa.conjugate() * qb);
  double ang = aa.angle();
  if (ang > M_PI) ang -= 2 * M_PI;
  return ang * aa.axis();
}

WorldOptions room_options() {
  WorldOptions o;
  o.scene = "room";
  return o;
}

TEST(SimWorld, ReferenceHelperIsConsistent) {
  // The test's own reference: finite differences of q and w match w_B and w_dot_B.
  Wobble ref;
  const double h = 1e-6;
  for (double t : {0.0, 0.37, 1.1}) {
    const auto r0 = ref(t - h), r1 = ref(t + h), r = ref(t);
    EXPECT_LT((rotvec(r0.q_WB, r1.q_WB) / (2 * h) - r.w_B).norm(), 1e-6);
    EXPECT_LT(((r1.w_B - r0.w_B) / (2 * h) - r.w_dot_B).norm(), 1e-5);
    EXPECT_LT(((r1.p_W - r0.p_W) / (2 * h) - r.v_W).norm(), 1e-6);
  }
}

TEST(SimWorld, LoadsSceneAndAddsRig) {
  World w(room_options());
  const mjModel* m = w.model();
  ASSERT_GE(w.rig_body_id(), 1);
  EXPECT_EQ(m->body_dofnum[w.rig_body_id()], 6);
  EXPECT_DOUBLE_EQ(m->body_mass[w.rig_body_id()], 1.0);
  EXPECT_EQ(w.time(), 0);
  // The rig carries no geometry: nothing of it can be seen or hit.
  for (int g = 0; g < m->ngeom; ++g) EXPECT_NE(m->geom_bodyid[g], w.rig_body_id());
  // Gravity on, along -z.
  EXPECT_NEAR(m->opt.gravity[2], -kG, 1e-12);

  const CameraCalibration c = w.camera_calibration();
  EXPECT_EQ(c.width, 346);
  EXPECT_EQ(c.height, 260);
  EXPECT_NEAR(c.fy, 130.0 / std::tan(M_PI / 6), 1e-9);
  EXPECT_EQ(c.fx, c.fy);
  EXPECT_DOUBLE_EQ(c.cx, 172.5);
  EXPECT_DOUBLE_EQ(c.cy, 129.5);
  // Default mount: optical axis along x_B, image x along -y_B, image y along -z_B.
  const Mat3 R = c.T_B_S.R();
  EXPECT_LT((R.col(2) - Vec3::UnitX()).norm(), 1e-12);
  EXPECT_LT((R.col(0) + Vec3::UnitY()).norm(), 1e-12);
  EXPECT_LT((R.col(1) + Vec3::UnitZ()).norm(), 1e-12);
  // Off-screen buffer large enough for the camera, no multisampling.
  EXPECT_GE(m->vis.global.offwidth, 346);
  EXPECT_GE(m->vis.global.offheight, 260);
  EXPECT_EQ(m->vis.quality.offsamples, 0);
}

TEST(SimWorld, SensorPosesInMujocoMatchTheApi) {
  WorldOptions o = room_options();
  RadarCalibration r2 = WorldOptions::default_radar();
  r2.name = "side";
  r2.T_B_S.t = Vec3(0.1, -0.2, 0.05);
  r2.T_B_S.q = Quat(Eigen::AngleAxisd(-M_PI / 2, Vec3::UnitZ()));
  o.radars.push_back(r2);
  World w(o, Wobble());
  w.step_to(123456789);
  const mjModel* m = w.model();
  const mjData* d = w.data();
  for (int i = 0; i < 2; ++i) {
    const Pose T = w.radar_pose_W(i);
    const int s = w.radar_site_id(i);
    const Vec3 p(d->site_xpos[3 * s], d->site_xpos[3 * s + 1], d->site_xpos[3 * s + 2]);
    Mat3 Rs;
    for (int k = 0; k < 9; ++k) Rs(k / 3, k % 3) = d->site_xmat[9 * s + k];
    EXPECT_LT((p - T.t).norm(), 1e-9) << "radar " << i;
    EXPECT_LT((Rs - T.R()).norm(), 1e-9) << "radar " << i;
  }
  // The MuJoCo camera is the OpenCV camera turned half a turn about its x axis.
  const Pose T_WC = w.body_pose_W() * w.camera_calibration().T_B_S;
  const int c = w.camera_id();
  Mat3 Rc;
  for (int k = 0; k < 9; ++k) Rc(k / 3, k % 3) = d->cam_xmat[9 * c + k];
  const Vec3 pc(d->cam_xpos[3 * c], d->cam_xpos[3 * c + 1], d->cam_xpos[3 * c + 2]);
  EXPECT_LT((pc - T_WC.t).norm(), 1e-9);
  EXPECT_LT((Rc - T_WC.R() * Vec3(1, -1, -1).asDiagonal().toDenseMatrix()).norm(), 1e-9);
  (void)m;
}

// Semi-implicit Euler: qvel_{k+1} = qvel_k + h qacc_k, then p_{k+1} = p_k + h qvel_{k+1}[0:3] and
// q_{k+1} = q_k exp(h w_{k+1} / 2). So one-step differences of T_W_B give exactly (to rounding,
// |p| eps / h ~ 1e-12) the velocities recorded after the step: this pins v_B = R^T qvel[0:3] and
// w_B = qvel[3:6] in B, the conventions of DESIGN section 1.
TEST(SimWorld, GroundTruthFiniteDifferencesGiveTheTwist) {
  World w(room_options(), Wobble());
  // Off-grid targets exercise the shorter steps too.
  for (TimeNs t : {TimeNs(250000000), TimeNs(250123457), TimeNs(400000001), TimeNs(700000000)}) w.step_to(t);
  EXPECT_EQ(w.time(), 700000000);
  const auto gt = w.take_ground_truth();
  ASSERT_GT(gt.size(), 690u);
  EXPECT_EQ(gt.front().t, 0);
  EXPECT_EQ(gt.back().t, 700000000);
  double max_v = 0, max_w = 0, speed = 0;
  int off_grid = 0;
  for (std::size_t k = 0; k + 1 < gt.size(); ++k) {
    const auto& a = gt[k];
    const auto& b = gt[k + 1];
    ASSERT_GT(b.t, a.t);
    if ((b.t - a.t) != 1000000) ++off_grid;
    const double h = ns_to_s(b.t - a.t);
    const Vec3 v_fd = b.T_W_B.q.conjugate() * ((b.T_W_B.t - a.T_W_B.t) / h);
    const Vec3 w_fd = rotvec(a.T_W_B.q, b.T_W_B.q) / h;
    max_v = std::max(max_v, (v_fd - b.v_B).norm());
    max_w = std::max(max_w, (w_fd - b.w_B).norm());
    speed = std::max(speed, b.w_B.norm());
  }
  EXPECT_GE(off_grid, 3);
  EXPECT_GT(speed, 2.0);  // the motion is not trivial
  // Rounding of |p| ~ 2 m and of unit quaternions, divided by h >= 1.2e-7 s (the shortest step):
  // a few 1e-16 / 1e-7 ~ 1e-8 at most; a frame or sign error would be O(1).
  EXPECT_LT(max_v, 1e-6);
  EXPECT_LT(max_w, 1e-6);
}

TEST(SimWorld, GroundTruthIsMujocoStateNotTheReference) {
  World w(room_options(), Wobble());
  w.step_to(300000000);
  const auto g = w.ground_truth();
  const mjData* d = w.data();
  const int j = w.model()->body_jntadr[w.rig_body_id()];
  const int qa = w.model()->jnt_qposadr[j], va = w.model()->jnt_dofadr[j];
  EXPECT_EQ(g.T_W_B.t, Vec3(d->qpos[qa], d->qpos[qa + 1], d->qpos[qa + 2]));
  EXPECT_LT((g.T_W_B.q.toRotationMatrix() * g.v_B - Vec3(d->qvel[va], d->qvel[va + 1], d->qvel[va + 2])).norm(), 1e-12);
  EXPECT_EQ(g.w_B, Vec3(d->qvel[va + 3], d->qvel[va + 4], d->qvel[va + 5]));
  // Close to the reference (the controller tracks it) but not equal to it.
  const auto r = Wobble()(0.3);
  EXPECT_LT((g.T_W_B.t - r.p_W).norm(), 1e-2);
  EXPECT_GT((g.T_W_B.t - r.p_W).norm(), 0.0);
}

// The accelerometer and gyro MuJoCo evaluates at the start of each step, against the rigid-body
// kinematics of the ground truth: a_W = (v_W,k+1 - v_W,k) / h, w_dot = (w_k+1 - w_k) / h (exact for
// semi-implicit Euler), f_S = R_BS^T R_WB^T (a_W + R_WB (w_dot x t + w x (w x t)) - g).
TEST(SimWorld, NoiseFreeImuMatchesGroundTruthKinematics) {
  WorldOptions o = room_options();
  o.imu = ImuOptions::none();
  o.imu.enabled = true;
  o.imu.rate_hz = 500;
  o.imu.T_B_S.t = Vec3(0.05, -0.03, 0.02);
  o.imu.T_B_S.q = Quat(Eigen::AngleAxisd(0.4, Vec3(0, 1, 1).normalized()));
  World w(o, Wobble());
  w.step_to(500000000);
  const auto gt = w.take_ground_truth();
  const auto imu = w.take_imu();
  ASSERT_EQ(imu.size(), 250u);  // t = 0, 2 ms, ..., 498 ms
  const Vec3 g(0, 0, -kG);
  double max_a = 0, max_g = 0, max_f = 0;
  for (std::size_t i = 0; i < imu.size(); ++i) {
    const std::size_t k = static_cast<std::size_t>(imu[i].t / 1000000);
    ASSERT_EQ(gt[k].t, imu[i].t);
    const auto& a = gt[k];
    const auto& b = gt[k + 1];
    const double h = ns_to_s(b.t - a.t);
    const Vec3 a_W = (b.T_W_B.q * b.v_B - a.T_W_B.q * a.v_B) / h;
    const Vec3 w_dot = (b.w_B - a.w_B) / h;
    Vec3 gyro, acc;
    ideal_imu(a.T_W_B.q, a_W, a.w_B, w_dot, o.imu.T_B_S, g, &gyro, &acc);
    max_g = std::max(max_g, (gyro - imu[i].gyro).norm());
    max_a = std::max(max_a, (acc - imu[i].acc).norm());
    // Distance from what gravity alone would give: the motion and the lever arm matter.
    const Vec3 f_static = o.imu.T_B_S.q.conjugate() * (a.T_W_B.q.conjugate() * (-g));
    max_f = std::max(max_f, (acc - f_static).norm());
  }
  EXPECT_GT(max_f, 1.0);
  EXPECT_LT(max_g, 1e-9);
  EXPECT_LT(max_a, 1e-6);  // velocity rounding / h ~ 1e-13 / 1e-3
}

TEST(SimWorld, SameOptionsSameBytes) {
  WorldOptions o = room_options();
  o.imu = ImuOptions::realistic();
  World a(o, Wobble()), b(o, Wobble());
  a.step_to(200000000);
  b.step_to(200000000);
  const auto ga = a.take_ground_truth(), gb = b.take_ground_truth();
  const auto ia = a.take_imu(), ib = b.take_imu();
  ASSERT_EQ(ga.size(), gb.size());
  ASSERT_EQ(ia.size(), ib.size());
  for (std::size_t k = 0; k < ga.size(); ++k) {
    EXPECT_EQ(ga[k].T_W_B.t, gb[k].T_W_B.t);
    EXPECT_EQ(ga[k].T_W_B.q.coeffs(), gb[k].T_W_B.q.coeffs());
    EXPECT_EQ(ga[k].v_B, gb[k].v_B);
    EXPECT_EQ(ga[k].w_B, gb[k].w_B);
  }
  for (std::size_t k = 0; k < ia.size(); ++k) {
    EXPECT_EQ(ia[k].gyro, ib[k].gyro);
    EXPECT_EQ(ia[k].acc, ib[k].acc);
  }
  // Draining the logs in pieces loses nothing: the pieces join to the whole.
  World c(o, Wobble());
  c.step_to(70000000);
  auto part = c.take_ground_truth();
  c.step_to(200000000);
  const auto rest = c.take_ground_truth();
  part.insert(part.end(), rest.begin(), rest.end());
  ASSERT_EQ(part.size(), ga.size());
  for (std::size_t k = 0; k < ga.size(); ++k) EXPECT_EQ(part[k].t, ga[k].t);
}

TEST(SimWorld, HoverWithoutReferenceHoldsStill) {
  WorldOptions o = room_options();
  o.initial_T_W_B.t = Vec3(0.5, -0.5, 1.2);
  World w(o);
  w.step_to(1000000000);
  const auto g = w.ground_truth();
  // Gravity compensation is exact feed-forward: no drift beyond rounding.
  EXPECT_LT((g.T_W_B.t - o.initial_T_W_B.t).norm(), 1e-9);
  EXPECT_LT(g.v_B.norm(), 1e-9);
  EXPECT_LT(g.w_B.norm(), 1e-9);
}

// A small scene: a mocap car on a line, one on a circle, a body on a slide + hinge joint.
const char* kScriptScene = R"(<mujoco>
  <custom>
    <numeric name="twist_path_car" data="0 3 -1 0 12"/>
    <numeric name="twist_path_round" data="1 5 0 0.5"/>
  </custom>
  <worldbody>
    <geom name="floor" type="plane" size="20 20 1"/>
    <body name="car" mocap="true" pos="1 2 0.5" euler="0 0 30">
      <geom type="box" size="1 0.5 0.3"/>
      <body name="roof" pos="0.2 0 0.5"><geom type="box" size="0.5 0.4 0.1"/><site name="car_pt" pos="0.3 0.2 0.1"/></body>
    </body>
    <body name="round" mocap="true" pos="5 -4 0.4">
      <geom type="box" size="1 0.5 0.3"/><site name="round_pt" pos="0.5 0.3 0.2"/>
    </body>
    <body name="slider" pos="0 -8 0.5">
      <joint name="slide" type="slide" axis="1 0 0"/>
      <joint name="spin" type="hinge" axis="0 0 1"/>
      <geom type="box" size="0.5 0.5 0.5"/><site name="slider_pt" pos="0.4 0.1 0.3"/>
    </body>
  </worldbody>
</mujoco>)";

Vec3 site_pos(const World& w, const char* name) {
  const int s = mj_name2id(w.model(), mjOBJ_SITE, name);
  return Vec3(w.data()->site_xpos[3 * s], w.data()->site_xpos[3 * s + 1], w.data()->site_xpos[3 * s + 2]);
}

TEST(SimWorld, ScriptedMocapBodiesMoveAndReportTheirVelocity) {
  WorldOptions o = room_options();
  o.scene_xml = kScriptScene;
  World w(o);
  ASSERT_EQ(w.scripted_bodies().size(), 2u);
  const int car = mj_name2id(w.model(), mjOBJ_BODY, "car");
  const int roof = mj_name2id(w.model(), mjOBJ_BODY, "roof");
  const int round = mj_name2id(w.model(), mjOBJ_BODY, "round");

  // Positions: line p0 + v t (restarting after 12 m = 3.79 s), circle about (5, 0).
  w.step_to(1000000000);
  EXPECT_LT((Vec3(w.data()->xpos[3 * car], w.data()->xpos[3 * car + 1], w.data()->xpos[3 * car + 2]) -
             Vec3(4, 1, 0.5)).norm(), 1e-12);
  const Vec3 r0 = Vec3(5, -4, 0.4) - Vec3(5, 0, 0.4);
  const Vec3 r1 = Eigen::AngleAxisd(0.5, Vec3::UnitZ()) * r0;
  EXPECT_LT((Vec3(w.data()->xpos[3 * round], w.data()->xpos[3 * round + 1], w.data()->xpos[3 * round + 2]) -
             (Vec3(5, 0, 0.4) + r1)).norm(), 1e-12);

  // Velocities at material points equal the central differences of the points' positions
  // (error of the difference: |x'''| h^2 / 6 = w^3 r h^2 / 6 ~ 1e-9 for the circle at h = 0.1 ms).
  for (const char* site : {"car_pt", "round_pt"}) {
    const int body = std::string(site) == "car_pt" ? roof : round;
    World a(o), b(o), c(o);
    a.step_to(1999900000);
    b.step_to(2000000000);
    c.step_to(2000100000);
    const Vec3 fd = (site_pos(c, site) - site_pos(a, site)) / 2e-4;
    Vec3 v;
    ASSERT_TRUE(b.body_velocity(body, site_pos(b, site), &v));
    EXPECT_LT((v - fd).norm(), 1e-8) << site;
    EXPECT_GT(v.norm(), 1.0) << site;
  }
  // A mocap car's own body and its child share the motion.
  Vec3 vc, vr;
  ASSERT_TRUE(w.body_velocity(car, Vec3(0, 0, 0), &vc));
  ASSERT_TRUE(w.body_velocity(roof, Vec3(0, 0, 0), &vr));
  EXPECT_EQ(vc, Vec3(3, -1, 0));
  EXPECT_EQ(vr, vc);
  // Static geometry does not move; an invalid id is refused.
  Vec3 v0;
  ASSERT_TRUE(w.body_velocity(0, Vec3(1, 2, 3), &v0));
  EXPECT_EQ(v0, Vec3::Zero());
  EXPECT_FALSE(w.body_velocity(-1, Vec3::Zero(), &v0));
  EXPECT_FALSE(w.body_velocity(w.model()->nbody, Vec3::Zero(), &v0));
}

TEST(SimWorld, JointedBodyVelocityFromMujoco) {
  WorldOptions o = room_options();
  o.scene_xml = kScriptScene;
  World w(o);
  mjModel* m = w.model();
  mjData* d = w.data();
  const int slide = m->jnt_dofadr[mj_name2id(m, mjOBJ_JOINT, "slide")];
  const int spin = m->jnt_dofadr[mj_name2id(m, mjOBJ_JOINT, "spin")];
  d->qvel[slide] = 1.5;
  d->qvel[spin] = 2.0;
  mj_forward(m, d);
  // Point r from the hinge axis: v = slide x + w z x r.
  const int body = mj_name2id(m, mjOBJ_BODY, "slider");
  const Vec3 axis_pt(d->xpos[3 * body], d->xpos[3 * body + 1], d->xpos[3 * body + 2]);
  const Vec3 p = site_pos(w, "slider_pt");
  Vec3 v;
  ASSERT_TRUE(w.body_velocity(body, p, &v));
  const Vec3 expect = Vec3(1.5, 0, 0) + Vec3(0, 0, 2.0).cross(p - axis_pt);
  EXPECT_LT((v - expect).norm(), 1e-12);
  // The rig itself, through the same function, moves as its ground truth says.
  World f(room_options(), Wobble());
  f.step_to(200000000);
  const auto g = f.ground_truth();
  const Vec3 r_B(0.1, 0.2, -0.1);
  Vec3 vr;
  ASSERT_TRUE(f.body_velocity(f.rig_body_id(), g.T_W_B * r_B, &vr));
  EXPECT_LT((vr - g.T_W_B.q * (g.v_B + g.w_B.cross(r_B))).norm(), 1e-12);
}

// --- IMU noise model (Kalibr): y = x + b + sigma/sqrt(dt) n, b += sigma_b sqrt(dt) m -----------------
TEST(SimImu, NoiseAndRandomWalkHaveTheConfiguredSpread) {
  ImuOptions o = ImuOptions::realistic();
  o.rate_hz = 400;
  o.seed = 7;
  ImuModel imu(o);
  const int n = 40000;
  const double dt = 1.0 / o.rate_hz;
  std::vector<double> eg, ea, dbg, dba;
  Vec3 bg = imu.gyro_bias(), ba = imu.acc_bias();
  for (int k = 0; k < n; ++k) {
    const ImuSample s = imu.measure(TimeNs(k) * 2500000, Vec3(1, 2, 3), Vec3(0, 0, kG));
    for (int i = 0; i < 3; ++i) {
      eg.push_back(s.gyro[i] - (i + 1) - bg[i]);
      ea.push_back(s.acc[i] - (i == 2 ? kG : 0.0) - ba[i]);
      dbg.push_back(imu.gyro_bias()[i] - bg[i]);
      dba.push_back(imu.acc_bias()[i] - ba[i]);
    }
    bg = imu.gyro_bias();
    ba = imu.acc_bias();
  }
  auto rms = [](const std::vector<double>& v) {
    double s = 0;
    for (double x : v) s += x * x;
    return std::sqrt(s / v.size());
  };
  // The sample RMS of N = 120000 Gaussian draws has relative spread 1/sqrt(2N) = 0.2%: 1% is 5 sigma.
  EXPECT_NEAR(rms(eg), o.gyroscope_noise_density / std::sqrt(dt), 0.01 * o.gyroscope_noise_density / std::sqrt(dt));
  EXPECT_NEAR(rms(ea), o.accelerometer_noise_density / std::sqrt(dt), 0.01 * o.accelerometer_noise_density / std::sqrt(dt));
  EXPECT_NEAR(rms(dbg), o.gyroscope_random_walk * std::sqrt(dt), 0.01 * o.gyroscope_random_walk * std::sqrt(dt));
  EXPECT_NEAR(rms(dba), o.accelerometer_random_walk * std::sqrt(dt), 0.01 * o.accelerometer_random_walk * std::sqrt(dt));
}

TEST(SimImu, FullScaleClipsEachAxisAndAKnownBiasIsAdded) {
  // A realistic gyro clips at 2000 deg/s, its accelerometer at 16 g: an axis beyond reads the
  // full scale exactly, the others are untouched (noise and bias aside). A stated bias adds to
  // the turn-on draw, which the same seed replays.
  ImuOptions o = ImuOptions::realistic();
  EXPECT_NEAR(o.gyroscope_range, 2000.0 * M_PI / 180.0, 1e-12);
  EXPECT_NEAR(o.accelerometer_range, 16.0 * 9.80665, 1e-12);
  o.seed = 9;
  ImuModel plain(o);
  o.gyroscope_bias = Vec3(0.05, -0.05, 0.02);
  ImuModel biased(o);
  EXPECT_LT((biased.gyro_bias() - plain.gyro_bias() - o.gyroscope_bias).norm(), 1e-15);
  const ImuSample s = biased.measure(0, Vec3(50.0, -40.0, 1.0), Vec3(0, 0, 200.0));
  EXPECT_EQ(s.gyro.x(), o.gyroscope_range);
  EXPECT_EQ(s.gyro.y(), -o.gyroscope_range);
  EXPECT_NEAR(s.gyro.z(), 1.0 + o.gyroscope_bias.z(), 0.05);  // turn-on bias 8.7e-3, noise 4.8e-3
  EXPECT_EQ(s.acc.z(), o.accelerometer_range);
  // The sequence's calibration says where it clips, for the estimator.
  EXPECT_EQ(o.calibration().gyro_range, o.gyroscope_range);
  EXPECT_EQ(o.calibration().acc_range, o.accelerometer_range);
}

TEST(SimImu, TurnOnBiasSpreadAndDeterminism) {
  ImuOptions o = ImuOptions::realistic();
  std::vector<double> b;
  for (int s = 0; s < 3000; ++s) {
    o.seed = 1000 + s;
    ImuModel imu(o);
    for (int i = 0; i < 3; ++i) b.push_back(imu.gyro_bias()[i]);
  }
  double ss = 0;
  for (double x : b) ss += x * x;
  // N = 9000: relative spread of the RMS 0.75%; 4% is 5 sigma.
  EXPECT_NEAR(std::sqrt(ss / b.size()), o.gyroscope_turn_on_bias, 0.04 * o.gyroscope_turn_on_bias);
  o.seed = 5;
  ImuModel a(o), c(o);
  for (int k = 0; k < 10; ++k) {
    const auto sa = a.measure(k, Vec3::Zero(), Vec3::Zero());
    const auto sc = c.measure(k, Vec3::Zero(), Vec3::Zero());
    EXPECT_EQ(sa.gyro, sc.gyro);
    EXPECT_EQ(sa.acc, sc.acc);
  }
  // With noise off the model is the identity.
  ImuModel none(ImuOptions::none());
  const auto s = none.measure(3, Vec3(1, 2, 3), Vec3(4, 5, 6));
  EXPECT_EQ(s.gyro, Vec3(1, 2, 3));
  EXPECT_EQ(s.acc, Vec3(4, 5, 6));
  EXPECT_EQ(s.t, 3);
}

TEST(SimImu, NoisyWorldImuStaysWithinItsNoise) {
  // Outlier-free noisy stream: every sample within 6 sigma of the truth plus the bias drift bound.
  WorldOptions o = room_options();
  o.imu = ImuOptions::realistic();
  o.imu.rate_hz = 1000;
  WorldOptions clean = o;
  clean.imu = ImuOptions::none();
  clean.imu.rate_hz = 1000;
  World noisy(o, Wobble()), exact(clean, Wobble());
  noisy.step_to(300000000);
  exact.step_to(300000000);
  const auto a = noisy.take_imu(), b = exact.take_imu();
  ASSERT_EQ(a.size(), b.size());
  const double T = 0.3, dt = 1e-3;
  const double sg = o.imu.gyroscope_noise_density / std::sqrt(dt);
  const double bg = 6 * o.imu.gyroscope_turn_on_bias + 6 * o.imu.gyroscope_random_walk * std::sqrt(T);
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].t, b[i].t);
    EXPECT_LT((a[i].gyro - b[i].gyro).cwiseAbs().maxCoeff(), 6 * sg + bg);
  }
}

// --- options -------------------------------------------------------------------------------------
TEST(SimWorld, OptionsRoundTripThroughYaml) {
  WorldOptions o;
  o.scene = "urban";
  o.timestep_ns = 500000;
  o.rig.mass = 1.7;
  o.camera.fovy_deg = 45;
  o.camera.T_B_S.t = Vec3(0.01, 0.02, 0.03);
  o.imu = ImuOptions::realistic();
  o.imu.rate_hz = 400;
  o.controller.attitude_wn = 40;
  o.render.znear_m = 0.05;
  o.scene_dir = "/tmp/a dir: with \"odd\" #chars";
  o.radars[0].name = "front: left";
  const WorldOptions r = WorldOptions::from_yaml(YAML::Load(o.to_yaml()));
  EXPECT_EQ(r.to_yaml(), o.to_yaml());
  EXPECT_EQ(r.scene, "urban");
  EXPECT_EQ(r.scene_dir, o.scene_dir);
  EXPECT_EQ(r.radars[0].name, "front: left");
  EXPECT_EQ(r.timestep_ns, 500000);
  EXPECT_EQ(r.imu.gyroscope_noise_density, ImuOptions::realistic().gyroscope_noise_density);
  EXPECT_EQ(r.camera.T_B_S.t, Vec3(0.01, 0.02, 0.03));
}

TEST(SimWorld, BadOptionsAreRefusedWithTheirName) {
  auto expect_error = [](const std::string& yaml, const std::string& word) {
    try {
      WorldOptions::from_yaml(YAML::Load(yaml), "world.yaml");
      ADD_FAILURE() << "accepted: " << yaml;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(word), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("world.yaml"), std::string::npos) << e.what();
    }
  };
  expect_error("timestep_ns: 0", "timestep_ns");
  expect_error("rig: {mass: -1}", "rig.mass");
  expect_error("rig: {inertia: [1, 1, 5]}", "triangle");
  expect_error("camera: {fovy_deg: 200}", "fovy");
  expect_error("imu: {rate_hz: 333}", "nanoseconds");
  expect_error("imu: {preset: cheap}", "preset");
  expect_error("imu: {gyroscope_noise_density: -1}", ">= 0");
  expect_error("render: {znear_m: 0}", "znear");
  expect_error("radars: [{name: a, dims: 4}]", "dims");
  expect_error("scene: room\nbogus: 1", "bogus");
  expect_error("camera: {T_B_S: {q_xyzw: [0, 0, 0, 2], t: [0, 0, 0]}}", "unit quaternion");
  expect_error("rig: {mass: abc}", "rig.mass: expected a number, read 'abc'");
  const auto dir = test::temp_dir("sim_world_yaml");
  std::ofstream(dir / "w.yaml") << "scene: room\ncamera: {width: -3}\n";
  EXPECT_THROW(WorldOptions::load(dir / "w.yaml"), InputError);
  EXPECT_THROW(WorldOptions::load(dir / "missing.yaml"), InputError);
}

// --- bad input ------------------------------------------------------------------------------------
std::string error_of(const WorldOptions& o) {
  try {
    World w(o);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(SimWorld, BadScenesAreRefusedWithTheirName) {
  WorldOptions o = room_options();
  o.scene = "no_such_scene";
  EXPECT_NE(error_of(o).find("no_such_scene.xml"), std::string::npos);

  o = room_options();
  o.scene_xml = "<mujoco><worldbody><geom type='sphere' size='1' bogus='2'/></worldbody></mujoco>";
  const std::string e1 = error_of(o);
  EXPECT_NE(e1.find("bogus"), std::string::npos) << e1;
  o.scene_xml = "<mujoco><worldbody><geom type='sphere' size='1'/></mujoco>";
  EXPECT_FALSE(error_of(o).empty());
  o.scene_xml = "<mujoco></mujoco>";
  EXPECT_NE(error_of(o).find("worldbody"), std::string::npos);
  o.scene_xml = "<mujoco><worldbody><body name='twist_rig'/></worldbody></mujoco>";
  EXPECT_NE(error_of(o).find("twist_rig"), std::string::npos) << error_of(o);
  o.scene_xml = "<mujoco><custom><numeric name='twist_path_x' data='0 1 0 0 5'/></custom><worldbody><body name='x'><geom size='1'/></body></worldbody></mujoco>";
  EXPECT_NE(error_of(o).find("not a mocap body"), std::string::npos);
  o.scene_xml = "<mujoco><custom><numeric name='twist_path_y' data='0 1 0 0 5'/></custom><worldbody/></mujoco>";
  EXPECT_NE(error_of(o).find("names no body"), std::string::npos) << error_of(o);
  o.scene_xml = "<mujoco><custom><numeric name='twist_path_x' data='2 1'/></custom><worldbody><body name='x' mocap='true'><geom size='1'/></body></worldbody></mujoco>";
  EXPECT_NE(error_of(o).find("must be"), std::string::npos);
  o.scene_xml = "<mujoco><option gravity='0 0 0'/><worldbody/></mujoco>";
  EXPECT_NE(error_of(o).find("gravity"), std::string::npos);
  o.scene_xml = "<mujoco><compiler boundmass='5'/><worldbody/></mujoco>";
  EXPECT_NE(error_of(o).find("mass"), std::string::npos) << error_of(o);
  // MuJoCo's own fatal errors (here: a stack too small to compile) come back as errors, not exit().
  o.scene_xml = "<mujoco><size nstack='1'/><worldbody/></mujoco>";
  EXPECT_NE(error_of(o).find("Stack"), std::string::npos) << error_of(o);
}

TEST(SimWorld, MujocoErrorsThrowInsteadOfExiting) {
  World w(room_options());
  EXPECT_THROW(mju_error("provoked"), MujocoError);
  try {
    mju_error("provoked again");
  } catch (const MujocoError& e) {
    EXPECT_NE(std::string(e.what()).find("provoked again"), std::string::npos);
  }
  mju_warning("a warning");
  const auto warn = w.take_warnings();
  ASSERT_FALSE(warn.empty());
  EXPECT_NE(warn.back().find("a warning"), std::string::npos);
}

TEST(SimWorld, BadSteppingIsRefused) {
  World w(room_options(), Wobble());
  w.step_to(10000000);
  EXPECT_THROW(w.step_to(9000000), std::invalid_argument);
  EXPECT_THROW(w.radar_pose_W(3), std::out_of_range);
  // A reference that turns to NaN is caught before it reaches MuJoCo.
  w.set_reference([](double t) {
    ReferenceState r;
    r.p_W = Vec3(0, 0, 1);
    if (t > 0.02) r.a_W = Vec3(nan(), 0, 0);
    return r;
  });
  EXPECT_THROW(w.step_to(50000000), std::invalid_argument);
  // A reference whose acceleration blows the simulation up is reported, not silently reset.
  World b(room_options());
  b.set_reference([](double) {
    ReferenceState r;
    r.p_W = Vec3(0, 0, 1);
    r.a_W = Vec3(1e300, 0, 0);
    return r;
  });
  EXPECT_THROW(b.step_to(5000000), MujocoError);
  EXPECT_THROW(b.set_reference(Reference()), std::invalid_argument);
}

}  // namespace
}  // namespace twist::sim
