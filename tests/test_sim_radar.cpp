// LIBS: twist_sim
// LABELS: sim
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <memory>
#include <set>
#include <sstream>
#include <string>
#include <tuple>
#include <utility>

#include "sim_fixtures.h"
#include "test_util.h"
#include "twist/error.h"
#include "twist/sim/radar_sim.h"

using namespace twist;
using namespace twist::sim;

namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

using Scene = test::MjScene;

// A closed box room: inner faces at x = +-10, y = +-10, z = +-5; a rig with a small sphere at
// the origin that the radar must not see.
const char* kRoom = R"(
<mujoco>
  <worldbody>
    <geom name="front" type="box" pos="10.5 0 0" size="0.5 40 40"/>
    <geom name="back"  type="box" pos="-10.5 0 0" size="0.5 40 40"/>
    <geom name="left"  type="box" pos="0 10.5 0" size="40 0.5 40"/>
    <geom name="right" type="box" pos="0 -10.5 0" size="40 0.5 40"/>
    <geom name="floor" type="box" pos="0 0 -5.5" size="40 40 0.5"/>
    <geom name="ceil"  type="box" pos="0 0 5.5" size="40 40 0.5"/>
    <body name="rig"><freejoint/><geom type="sphere" size="0.1"/></body>
  </worldbody>
</mujoco>)";

// Static background (and a static mesh), a box on a slide joint, a box on a hinge (geom off
// the axis) and a mocap body whose velocity only the world knows.
const char* kMoving = R"(
<mujoco>
  <asset><mesh name="tetra" vertex="0 0 0  1 0 0  0 1 0  0 0 1"/></asset>
  <worldbody>
    <geom name="wall" type="box" pos="30.5 0 0" size="0.5 100 100"/>
    <geom name="rock" type="mesh" mesh="tetra" pos="10 -8 -0.5"/>
    <body name="slider" pos="8 -4 0">
      <joint name="slide" type="slide" axis="1 0 0"/>
      <geom type="box" size="0.5 1 1"/>
    </body>
    <body name="spinner" pos="8 3 0">
      <joint name="hinge" type="hinge" axis="0 0 1"/>
      <geom type="box" pos="0.5 0 0" size="0.6 0.6 1"/>
    </body>
    <body name="car" mocap="true" pos="14 0 0"><geom type="box" size="1 0.8 0.8"/></body>
    <body name="rig"><freejoint/><geom type="sphere" size="0.1"/></body>
  </worldbody>
</mujoco>)";

RadarSimOptions exact_options(int rays) {
  RadarSimOptions o = RadarSimOptions::none();
  o.rays = rays;
  return o;
}

Pose make_pose(const Vec3& rpy, const Vec3& t) {
  return {Quat(Eigen::AngleAxisd(rpy.z(), Vec3::UnitZ()) * Eigen::AngleAxisd(rpy.y(), Vec3::UnitY()) *
               Eigen::AngleAxisd(rpy.x(), Vec3::UnitX())),
          t};
}

// Largest |x_i| / s_i of a world point in a box geom's frame: 1 on its surface.
double box_surface_coordinate(const Scene& s, int g, const Vec3& p_W) {
  const Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> R(s.d->geom_xmat + 9 * g);
  const Eigen::Map<const Vec3> c(s.d->geom_xpos + 3 * g);
  const Vec3 pl = R.transpose() * (p_W - c);
  double f = 0;
  for (int a = 0; a < 3; ++a) f = std::max(f, std::abs(pl[a]) / s.m->geom_size[3 * g + a]);
  return f;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Exact geometry and Doppler

TEST(SimRadar, StaticSceneDopplerAndGeometryAreExact) {
  Scene s(kRoom);
  const int rig = s.body("rig"), front = s.geom("front");
  // Sensor off-centre, yawed and pitched; arbitrary twist.
  const Pose T_W_S = make_pose(Vec3(0.1, -0.05, 0.3), Vec3(1.0, 2.0, 0.5));
  const Vec3 v_S(3.0, -1.0, 0.5), w_S(0.2, -0.4, 1.1);
  RadarSimulator sim(exact_options(6000));
  const SimulatedScan sc = sim.scan_detailed(s.m, s.d, 123, T_W_S, v_S, w_S, rig);
  ASSERT_GT(sc.rays, 5000);
  EXPECT_EQ(sc.hits, sc.rays);  // a closed room: every ray hits a wall
  ASSERT_EQ(static_cast<int>(sc.scan.size()), sc.rays);
  EXPECT_EQ(sc.scan.t, 123);
  int on_front = 0;
  for (std::size_t i = 0; i < sc.scan.size(); ++i) {
    const Vec3& p = sc.scan.points[i];
    EXPECT_NEAR(sc.scan.doppler[i], -p.normalized().dot(v_S), 1e-9);
    const Vec3 p_W = T_W_S * p;
    EXPECT_NEAR(box_surface_coordinate(s, sc.truth[i].geom, p_W), 1.0, 1e-9);
    if (sc.truth[i].geom == front) {
      EXPECT_NEAR(p_W.x(), 10.0, 1e-9);
      ++on_front;
    }
  }
  EXPECT_GT(on_front, sc.rays / 2);
}

TEST(SimRadar, BoresightWallRangeIsTheDistance) {
  Scene s(kRoom);
  RadarSimOptions o = exact_options(100);
  o.azimuth_fov_deg = 0.01;
  o.elevation_fov_deg = 0.01;
  RadarSimulator sim(o);
  const Pose T_W_S = make_pose(Vec3(0, 0, 0), Vec3(2.5, 0, 0));  // 7.5 m from the front wall
  const RadarScan sc = sim.scan(s.m, s.d, 0, T_W_S, Vec3::Zero(), Vec3::Zero(), s.body("rig"));
  ASSERT_EQ(sc.size(), 100u);
  for (const Vec3& p : sc.points) {
    EXPECT_NEAR(p.x(), 7.5, 1e-9);
    EXPECT_LT(std::abs(p.y()), 7.5 * 0.01 * kDeg * 1.0001);
  }
}

TEST(SimRadar, RigIsExcludedAndBlindZoneHidesCloseHits) {
  Scene s(kRoom);
  RadarSimulator a(exact_options(500)), b(exact_options(500));
  const Pose I;
  // Without excluding the rig every ray hits its own 0.1 m sphere, inside the 0.2 m blind zone.
  const SimulatedScan self = a.scan_detailed(s.m, s.d, 0, I, Vec3::Zero(), Vec3::Zero(), -1);
  EXPECT_EQ(self.scan.size(), 0u);
  EXPECT_EQ(self.hits, 0);
  const SimulatedScan ok = b.scan_detailed(s.m, s.d, 0, I, Vec3::Zero(), Vec3::Zero(), s.body("rig"));
  EXPECT_EQ(static_cast<int>(ok.scan.size()), ok.rays);
}

TEST(SimRadar, MovingTargetsCarryTheirRelativeVelocity) {
  Scene s(kMoving);
  const int rig = s.body("rig"), slider = s.body("slider"), spinner = s.body("spinner"),
            car = s.body("car"), world = 0;
  const double v_slide = 2.0, w_hinge = 1.5;
  s.d->qvel[s.m->jnt_dofadr[mj_name2id(s.m, mjOBJ_JOINT, "slide")]] = v_slide;
  s.d->qvel[s.m->jnt_dofadr[mj_name2id(s.m, mjOBJ_JOINT, "hinge")]] = w_hinge;
  mj_forward(s.m, s.d);
  const Vec3 car_v(-1.5, 0.4, 0.0);
  const BodyVelocityFn world_vel = [&](int body, const Vec3&, Vec3* v) {
    if (body != car) return false;
    *v = car_v;
    return true;
  };
  const Pose T_W_S = make_pose(Vec3(0, 0, 0.05), Vec3(0, 0, 0.2));
  const Vec3 v_S(1.0, 0.3, -0.2);
  const Mat3 R_SW = T_W_S.R().transpose();
  const Vec3 hinge_axis_point(8, 3, 0);
  RadarSimulator sim(exact_options(20000));
  const SimulatedScan sc =
      sim.scan_detailed(s.m, s.d, 0, T_W_S, v_S, Vec3(0.1, 0.2, 0.3), rig, world_vel);
  std::map<int, int> count;
  for (std::size_t i = 0; i < sc.scan.size(); ++i) {
    const Vec3& p = sc.scan.points[i];
    const Vec3 p_W = T_W_S * p;
    const int b = sc.truth[i].body;
    Vec3 u_W = Vec3::Zero();
    if (b == slider) u_W = Vec3(v_slide, 0, 0);
    if (b == spinner) u_W = (w_hinge * Vec3::UnitZ()).cross(p_W - hinge_axis_point);
    if (b == car) u_W = car_v;
    EXPECT_NEAR(sc.scan.doppler[i], p.normalized().dot(R_SW * u_W - v_S), 1e-9) << "body " << b;
    ++count[b];
  }
  for (int b : {world, slider, spinner, car}) EXPECT_GT(count[b], 20) << "body " << b;
  int on_mesh = 0;
  for (const auto& tr : sc.truth) on_mesh += tr.geom == s.geom("rock");
  EXPECT_GT(on_mesh, 20);

  // Without the world's velocity a mocap body is static to MuJoCo.
  RadarSimulator sim2(exact_options(20000));
  const SimulatedScan sc2 = sim2.scan_detailed(s.m, s.d, 0, T_W_S, v_S, Vec3::Zero(), rig);
  int car_hits = 0;
  for (std::size_t i = 0; i < sc2.scan.size(); ++i) {
    if (sc2.truth[i].body != car) continue;
    EXPECT_NEAR(sc2.scan.doppler[i], -sc2.scan.points[i].normalized().dot(v_S), 1e-9);
    ++car_hits;
  }
  EXPECT_GT(car_hits, 20);
}

TEST(SimRadar, SensorTwistMatchesFiniteDifferenceOfTheSensorPose) {
  const Pose T_W_B = make_pose(Vec3(0.3, -0.2, 1.0), Vec3(1, 2, 3));
  const Pose T_B_S = make_pose(Vec3(-0.4, 0.1, 2.0), Vec3(0.3, -0.1, 0.05));
  const Vec3 v_B(1.2, -0.7, 0.4), w_B(0.5, -1.1, 2.0);
  const SensorTwist st = sensor_twist(v_B, w_B, T_B_S);
  // B moves with constant twist: p_WB(t) = p_WB + R_WB v_B t, R_WB(t) = R_WB exp(t [w_B]x).
  auto T_W_S_at = [&](double t) {
    Pose T_W_Bt{T_W_B.q * Quat(Eigen::AngleAxisd(t * w_B.norm(), w_B.normalized())),
                T_W_B.t + T_W_B.R() * v_B * t};
    return T_W_Bt * T_B_S;
  };
  const double h = 1e-6;
  const Pose Tp = T_W_S_at(h), Tm = T_W_S_at(-h), T0 = T_W_S_at(0);
  const Vec3 v_fd = T0.R().transpose() * (Tp.t - Tm.t) / (2 * h);
  const Eigen::AngleAxisd dR(T0.q.conjugate() * Tp.q);
  const Vec3 w_fd = dR.axis() * dR.angle() / h;
  EXPECT_LT((st.v - v_fd).norm(), 1e-6);
  EXPECT_LT((st.w - w_fd).norm(), 1e-6);
}

TEST(SimRadar, SeveralRadarsOnOneRig) {
  Scene s(kRoom);
  const Pose T_W_B = make_pose(Vec3(0.05, 0.02, -0.3), Vec3(-1, 0.5, 0));
  const Vec3 v_B(2.0, 0.5, -0.3), w_B(0.3, -0.2, 0.8);
  const Pose T_B_S[2] = {make_pose(Vec3(0, 0, 0), Vec3(0.2, 0, 0.1)),
                         make_pose(Vec3(0, 0, 1.5707963267948966), Vec3(0, 0.2, 0.1))};
  for (int r = 0; r < 2; ++r) {
    RadarSimOptions o = exact_options(2000);
    o.index = r;
    o.seed = 10 + r;
    RadarSimulator sim(o);
    const SensorTwist st = sensor_twist(v_B, w_B, T_B_S[r]);
    const RadarScan sc = sim.scan(s.m, s.d, 5, T_W_B * T_B_S[r], st.v, st.w, s.body("rig"));
    EXPECT_EQ(sc.radar, r);
    ASSERT_GT(sc.size(), 1000u);
    for (std::size_t i = 0; i < sc.size(); ++i)
      EXPECT_NEAR(sc.doppler[i], -sc.points[i].normalized().dot(st.v), 1e-9);
  }
}

TEST(SimRadar, PlanarModeHasNoElevation) {
  Scene s(kRoom);
  const Vec3 v_S(1.5, -0.5, 0.7);
  RadarSimOptions o = exact_options(720);
  o.dims = 2;
  o.elevation_fov_deg = 0;  // a planar fan: the 2-D model is then exact
  RadarSimulator sim(o);
  const RadarScan sc = sim.scan(s.m, s.d, 0, Pose{}, v_S, Vec3::Zero(), s.body("rig"));
  ASSERT_EQ(sc.size(), 720u);
  for (std::size_t i = 0; i < sc.size(); ++i) {
    EXPECT_EQ(sc.points[i].z(), 0.0);
    EXPECT_NEAR(sc.doppler[i], -sc.points[i].normalized().dot(v_S), 1e-9);
  }
  // With a vertical beam the reported points still lie in the plane; the Doppler is the true
  // range rate of the 3-D ray.
  o.elevation_fov_deg = 10;
  RadarSimulator sim3(o);
  const SimulatedScan sd = sim3.scan_detailed(s.m, s.d, 0, Pose{}, v_S, Vec3::Zero(), s.body("rig"));
  double max_el = 0;
  for (std::size_t i = 0; i < sd.scan.size(); ++i) {
    EXPECT_EQ(sd.scan.points[i].z(), 0.0);
    EXPECT_NEAR(sd.scan.points[i].norm(), sd.truth[i].range, 1e-9);
    max_el = std::max(max_el, std::abs(sd.truth[i].elevation));
  }
  EXPECT_GT(max_el, 8 * kDeg);
}

// ---------------------------------------------------------------------------------------------
// Ray pattern

TEST(SimRadar, RaysAreUniformOverTheSolidAngleAndJitteredPerScan) {
  RadarSimOptions o = exact_options(20000);
  RadarSimulator sim(o);
  const double A = o.azimuth_fov_deg * kDeg, S = std::sin(o.elevation_fov_deg * kDeg);
  const int nb = 8;
  std::vector<int> h_az(nb, 0), h_s(nb, 0);
  const auto dirs = sim.ray_directions(0);
  for (const Vec3& v : dirs) {
    const double az = std::atan2(v.y(), v.x()), s = v.z();
    ASSERT_LE(std::abs(az), A + 1e-12);
    ASSERT_LE(std::abs(s), S + 1e-12);
    h_az[std::min(nb - 1, static_cast<int>((az + A) / (2 * A) * nb))]++;
    h_s[std::min(nb - 1, static_cast<int>((s + S) / (2 * S) * nb))]++;
  }
  // Equal bins of azimuth and of sin(elevation) hold equal shares: the grid is stratified, so a
  // bin misses its share only by the binomial split of the one row / column straddling its edge
  // (about 0.3 % here). Rays uniform in elevation angle instead would put 1.7 % more in the
  // outer sin(elevation) bins, so the 1 % bound tells them apart.
  const double per_bin = static_cast<double>(dirs.size()) / nb;
  for (int b = 0; b < nb; ++b) {
    EXPECT_NEAR(h_az[b], per_bin, 0.01 * per_bin);
    EXPECT_NEAR(h_s[b], per_bin, 0.01 * per_bin);
  }
  const auto next = sim.ray_directions(1);
  ASSERT_EQ(next.size(), dirs.size());
  EXPECT_GT((next[0] - dirs[0]).norm(), 0.0);
  o.jitter = false;
  RadarSimulator fixed(o);
  EXPECT_EQ((fixed.ray_directions(0)[7] - fixed.ray_directions(5)[7]).norm(), 0.0);
}

TEST(SimRadar, SpacingGivesTheRayGrid) {
  RadarSimOptions o = exact_options(1);
  o.spacing_deg = 1.0;
  RadarSimulator sim(o);
  // 120 deg / 1 deg columns; 2 sin(15 deg) / (1 deg in rad) = 29.7 -> 30 rows.
  EXPECT_EQ(sim.ray_directions(0).size(), 120u * 30u);
}

TEST(SimRadar, ResultDoesNotDependOnThreadCount) {
  Scene s(kMoving);  // boxes and a mesh (mj_ray and mj_rayMesh of 2.2.2 only read mjData)
  s.d->qvel[s.m->jnt_dofadr[mj_name2id(s.m, mjOBJ_JOINT, "hinge")]] = 1.0;
  mj_forward(s.m, s.d);
  RadarSimOptions o = RadarSimOptions::realistic();
  o.rays = 6000;
  o.max_detections = 0;
  o.range_resolution = 0;  // merging is serial; keep every ray's echo (and ghost) to compare
  std::vector<RadarScan> res;
  for (int th : {1, 2, 3, 0}) {
    o.threads = th;
    RadarSimulator sim(o);
    sim.scan(s.m, s.d, 0, Pose{}, Vec3(1, 0, 0), Vec3::Zero(), s.body("rig"));
    res.push_back(sim.scan(s.m, s.d, 50000000, Pose{}, Vec3(1, 0, 0), Vec3::Zero(), s.body("rig")));
  }
  ASSERT_GT(res[0].size(), 1000u);
  for (std::size_t k = 1; k < res.size(); ++k) {
    ASSERT_EQ(res[k].size(), res[0].size());
    for (std::size_t i = 0; i < res[0].size(); ++i) {
      EXPECT_EQ(res[k].points[i], res[0].points[i]);
      EXPECT_EQ(res[k].doppler[i], res[0].doppler[i]);
      EXPECT_EQ(res[k].snr_db[i], res[0].snr_db[i]);
    }
  }
}

TEST(SimRadar, CalibrationDescribesTheSimulatedRadar) {
  RadarSimOptions o = RadarSimOptions::realistic();
  o.dims = 2;
  const Pose T_B_S = make_pose(Vec3(0, 0, 0.5), Vec3(0.1, 0.2, 0.3));
  const RadarCalibration c = radar_calibration(o, "front", T_B_S, 1500);
  EXPECT_EQ(c.name, "front");
  EXPECT_EQ(c.dims, 2);
  EXPECT_EQ(c.time_offset_ns, 1500);
  EXPECT_EQ(c.T_B_S.t, T_B_S.t);
  EXPECT_EQ(c.noise.range, o.noise.range);
  EXPECT_EQ(c.noise.azimuth, o.noise.azimuth);
  EXPECT_EQ(c.noise.elevation, 0.0);  // a 2-D radar reports no elevation
  EXPECT_EQ(c.noise.doppler, o.noise.doppler);
}

TEST(SimRadar, ScanTimesFollowTheRate) {
  RadarSimOptions o;
  o.rate_hz = 20;
  const auto t = radar_scan_times(o, 1000, 1000 + kNsPerS);
  ASSERT_EQ(t.size(), 20u);
  for (std::size_t k = 0; k < t.size(); ++k) EXPECT_EQ(t[k], 1000 + static_cast<TimeNs>(k) * 50000000);
  o.rate_hz = 3;  // 1/3 s is not a whole number of ns: no drift, each rounded from the start
  const auto t3 = radar_scan_times(o, 0, 10 * kNsPerS);
  ASSERT_EQ(t3.size(), 30u);
  EXPECT_EQ(t3[29], 9666666667);
}

// ---------------------------------------------------------------------------------------------
// Incidence and detection probability

TEST(SimRadar, IncidenceMatchesNumericalNormalsOfEveryGeomType) {
  Scene s(R"(
<mujoco>
  <asset><mesh name="cube" vertex="-.5 -.5 -.5  .5 -.5 -.5  -.5 .5 -.5  .5 .5 -.5
                                     -.5 -.5 .5   .5 -.5 .5   -.5 .5 .5   .5 .5 .5"/></asset>
  <worldbody>
    <geom name="wall" type="box" pos="20.5 0 0" size="0.5 40 40"/>
    <geom name="floor" type="plane" pos="0 0 -2" size="0 0 1"/>
    <geom name="sphere" type="sphere" pos="6 -3 0" size="1"/>
    <geom name="capsule" type="capsule" pos="6 -0.5 0" size="0.5 1" euler="30 0 0"/>
    <geom name="cylinder" type="cylinder" pos="6 2 0" size="0.6 0.8" euler="0 60 0"/>
    <geom name="ellipsoid" type="ellipsoid" pos="7 4.5 0" size="0.5 1 1.5"/>
    <geom name="box" type="box" pos="7 -6 0" size="1 1 1" euler="20 30 40"/>
    <geom name="mesh" type="mesh" mesh="cube" pos="8 7.5 1" euler="0 0 25"/>
    <body name="rig"><freejoint/><geom type="sphere" size="0.1"/></body>
  </worldbody>
</mujoco>)");
  RadarSimulator sim(exact_options(20000));
  const SimulatedScan sc = sim.scan_detailed(s.m, s.d, 0, Pose{}, Vec3::Zero(), Vec3::Zero(),
                                             s.body("rig"));
  std::map<int, int> checked;
  for (std::size_t i = 0; i < sc.scan.size(); ++i) {
    const RadarDetectionTruth& tr = sc.truth[i];
    const Vec3 dir = sc.scan.points[i].normalized();
    // Normal from three parallel rays 1e-5 m apart, all on the same geom.
    const Vec3 e1 = dir.unitOrthogonal(), e2 = dir.cross(e1);
    Vec3 q[3];
    bool same = true;
    const Vec3 origins[3] = {Vec3::Zero(), 1e-5 * e1, 1e-5 * e2};
    for (int k = 0; k < 3; ++k) {
      int g = -1;
      const double t = mj_ray(s.m, s.d, origins[k].data(), dir.data(), nullptr, 1, s.body("rig"), &g);
      same = same && g == tr.geom && t > 0;
      q[k] = origins[k] + t * dir;
    }
    if (!same) continue;  // an edge between faces or geoms
    const Vec3 n = (q[1] - q[0]).cross(q[2] - q[0]).normalized();
    EXPECT_NEAR(tr.cos_incidence, std::abs(n.dot(dir)), 1e-3)
        << mj_id2name(s.m, mjOBJ_GEOM, tr.geom);
    ++checked[s.m->geom_type[tr.geom]];
  }
  for (int type : {mjGEOM_PLANE, mjGEOM_SPHERE, mjGEOM_CAPSULE, mjGEOM_ELLIPSOID, mjGEOM_CYLINDER,
                   mjGEOM_BOX, mjGEOM_MESH})
    EXPECT_GT(checked[type], 10) << "geom type " << type;
}

// Expected number of detections of a plane wall (unit normal n away from the sensor, through
// q) over the given ray directions, from the model; and its binomial variance.
static void expected_detections(const RadarSimOptions& o, const std::vector<Vec3>& dirs,
                                const Vec3& n, const Vec3& q, double* mean, double* var) {
  for (const Vec3& dir : dirs) {
    const double c = n.dot(dir);
    const double pd = radar_detection_probability(o, radar_snr_db(o, n.dot(q) / c, c));
    *mean += pd;
    *var += pd * (1 - pd);
  }
}

TEST(SimRadar, DetectionProbabilityFollowsRangeAndIncidence) {
  RadarSimOptions o = RadarSimOptions::none();
  o.detection_model = true;
  o.pd_max = 0.9;
  o.snr_ref_db = 95;
  o.range_exponent = 4;
  o.incidence_exponent = 2;
  o.snr_threshold_db = 10;
  o.snr_slope_db = 2;
  o.azimuth_fov_deg = 0.5;
  o.elevation_fov_deg = 0.5;
  o.rays = 400;
  // Normal wall at D with SNR 11 dB (95 - 40 log10 D = 11), and a wall tilted by 60 deg whose
  // boresight range X gives the same SNR after the cos^2(60 deg) loss.
  const double D = std::pow(10.0, 84.0 / 40.0);
  const double X = std::pow(10.0, (95.0 + 20.0 * std::log10(0.5) - 11.0) / 40.0);
  const double th = 60 * kDeg;
  const Vec3 n_tilt(std::cos(th), std::sin(th), 0), q_tilt(X, 0, 0);
  const Vec3 c_tilt = q_tilt + 0.5 * n_tilt;
  char xml[1024];
  std::snprintf(xml, sizeof xml, R"(
<mujoco><worldbody>
  <geom name="normal" type="box" pos="%.12f 0 0" size="0.5 50 50"/>
  <geom name="tilted" type="box" pos="%.12f %.12f 0" size="0.5 500 50" euler="0 0 60" group="1"/>
  <body name="rig"><freejoint/><geom type="sphere" size="0.1"/></body>
</worldbody></mujoco>)", D + 0.5, c_tilt.x(), c_tilt.y());
  Scene s(xml);
  struct Case {
    int groups;
    Vec3 n, q;
  } cases[2] = {{1, Vec3::UnitX(), Vec3(D, 0, 0)}, {2, n_tilt, q_tilt}};
  for (const Case& c : cases) {
    o.geom_groups = c.groups;  // group 0: the normal wall only; group 1: the tilted one only
    RadarSimulator sim(o);
    double mean = 0, var = 0;
    int detected = 0, hits = 0;
    for (int k = 0; k < 30; ++k) {
      expected_detections(o, sim.ray_directions(k), c.n, c.q, &mean, &var);
      const SimulatedScan sc = sim.scan_detailed(s.m, s.d, 0, Pose{}, Vec3::Zero(),
                                                 Vec3::Zero(), s.body("rig"));
      detected += static_cast<int>(sc.scan.size());
      hits += sc.hits;
      for (const auto& tr : sc.truth) EXPECT_NEAR(tr.cos_incidence, std::abs(c.n.dot(
          Vec3(std::cos(tr.elevation) * std::cos(tr.azimuth),
               std::cos(tr.elevation) * std::sin(tr.azimuth), std::sin(tr.elevation)))), 1e-9);
    }
    EXPECT_EQ(hits, 30 * 400);
    EXPECT_NEAR(mean / hits, 0.9 / (1 + std::exp(-0.5)), 0.02);  // about 11 dB everywhere
    EXPECT_NEAR(detected, mean, 5 * std::sqrt(var)) << "groups " << c.groups;
  }
}

// ---------------------------------------------------------------------------------------------
// Noise, clutter, cap, field of view (Monte-Carlo)

TEST(SimRadar, MeasuredNoiseMatchesConfiguredSigmas) {
  Scene s(kRoom);
  RadarSimOptions o = RadarSimOptions::none();
  o.rays = 20000;
  o.noise.range = 0.1;
  o.noise.azimuth = 0.5 * kDeg;
  o.noise.elevation = 0.4 * kDeg;
  o.noise.doppler = 0.08;
  o.snr_noise_db = 1.5;
  RadarSimulator sim(o);
  const Vec3 v_S(2.0, 1.0, -0.5);
  double sum[5] = {0}, sum2[5] = {0};
  std::size_t n = 0;
  for (int k = 0; k < 2; ++k) {
    const SimulatedScan sc =
        sim.scan_detailed(s.m, s.d, 0, Pose{}, v_S, Vec3::Zero(), s.body("rig"));
    for (std::size_t i = 0; i < sc.scan.size(); ++i) {
      const Vec3& p = sc.scan.points[i];
      const RadarDetectionTruth& tr = sc.truth[i];
      const double e[5] = {p.norm() - tr.range, std::atan2(p.y(), p.x()) - tr.azimuth,
                           std::asin(p.z() / p.norm()) - tr.elevation,
                           sc.scan.doppler[i] - tr.doppler, sc.scan.snr_db[i] - tr.snr_db};
      for (int c = 0; c < 5; ++c) sum[c] += e[c], sum2[c] += e[c] * e[c];
      ++n;
    }
  }
  ASSERT_GT(n, 35000u);
  // Standard error of a sample sigma is sigma / sqrt(2 n) (0.4 % here): 5 % is > 10 of them.
  const double sig[5] = {o.noise.range, o.noise.azimuth, o.noise.elevation, o.noise.doppler,
                         o.snr_noise_db};
  const char* name[5] = {"range", "azimuth", "elevation", "doppler", "snr"};
  for (int c = 0; c < 5; ++c) {
    const double mean = sum[c] / n;
    const double sd = std::sqrt(sum2[c] / n - mean * mean);
    EXPECT_NEAR(sd / sig[c], 1.0, 0.05) << name[c];
    EXPECT_LT(std::abs(mean), 5 * sig[c] / std::sqrt(static_cast<double>(n))) << name[c];
  }
}

TEST(SimRadar, ClutterRateAndDopplerAsConfigured) {
  Scene s("<mujoco><worldbody><body name=\"rig\"><freejoint/>"
          "<geom type=\"sphere\" size=\"0.1\"/></body></worldbody></mujoco>");
  RadarSimOptions o = RadarSimOptions::none();
  o.rays = 64;  // an empty world: every detection is a false alarm
  o.clutter_rate = 20;
  o.clutter_max_range = 40;
  o.clutter_doppler = 10;
  RadarSimulator sim(o);
  const int scans = 500;
  double sum = 0, sum2 = 0, d2 = 0;
  std::size_t nd = 0;
  for (int k = 0; k < scans; ++k) {
    const SimulatedScan sc =
        sim.scan_detailed(s.m, s.d, 0, Pose{}, Vec3(3, 0, 0), Vec3::Zero(), s.body("rig"));
    EXPECT_EQ(static_cast<int>(sc.scan.size()), sc.clutter);
    sum += sc.clutter;
    sum2 += static_cast<double>(sc.clutter) * sc.clutter;
    for (std::size_t i = 0; i < sc.scan.size(); ++i) {
      const Vec3& p = sc.scan.points[i];
      EXPECT_EQ(sc.truth[i].geom, -1);
      EXPECT_LE(std::abs(sc.scan.doppler[i]), 10.0);
      EXPECT_GE(p.norm(), o.min_range - 1e-12);
      EXPECT_LE(p.norm(), 40.0 + 1e-12);
      EXPECT_GE(sc.scan.snr_db[i], o.snr_threshold_db);
      d2 += sc.scan.doppler[i] * sc.scan.doppler[i];
      ++nd;
    }
  }
  // Poisson(20): the mean of 500 scans has sigma sqrt(20 / 500) = 0.2, so 5 % (1.0) is 5 sigma;
  // the sample variance has sigma sqrt((lambda + 2 lambda^2) / n) = 1.28.
  const double mean = sum / scans, var = sum2 / scans - mean * mean;
  EXPECT_NEAR(mean, 20.0, 1.0);
  EXPECT_NEAR(var, 20.0, 5 * 1.28);
  // Uniform Doppler in [-10, 10]: E[d^2] = 100 / 3; sd of the mean of d^2 is 29.8 / sqrt(n).
  EXPECT_NEAR(d2 / nd, 100.0 / 3.0, 5 * 29.8 / std::sqrt(static_cast<double>(nd)));
}

TEST(SimRadar, DetectionCapKeepsTheConfiguredNumber) {
  Scene s(kRoom);
  RadarSimOptions o = RadarSimOptions::none();
  o.rays = 4000;
  o.snr_noise_db = 3;  // distinct SNRs, so that "strongest" is well defined
  o.clutter_rate = 30;
  RadarSimulator full(o);
  const SimulatedScan all = full.scan_detailed(s.m, s.d, 0, Pose{}, Vec3(1, 0, 0), Vec3::Zero(),
                                               s.body("rig"));
  ASSERT_GT(all.scan.size(), 3500u);
  std::set<std::pair<double, double>> all_set;  // (doppler, snr) identifies a detection
  for (std::size_t i = 0; i < all.scan.size(); ++i)
    all_set.insert({all.scan.doppler[i], all.scan.snr_db[i]});
  for (bool strongest : {false, true}) {
    o.max_detections = 500;
    o.cap_strongest = strongest;
    RadarSimulator capped(o);
    const SimulatedScan sc = capped.scan_detailed(s.m, s.d, 0, Pose{}, Vec3(1, 0, 0),
                                                  Vec3::Zero(), s.body("rig"));
    ASSERT_EQ(sc.scan.size(), 500u);
    EXPECT_EQ(sc.capped, static_cast<int>(all.scan.size()) - 500);
    double min_kept = 1e9;
    int clutter_kept = 0;
    for (std::size_t i = 0; i < sc.scan.size(); ++i) {
      EXPECT_TRUE(all_set.count({sc.scan.doppler[i], sc.scan.snr_db[i]}));
      min_kept = std::min(min_kept, sc.scan.snr_db[i]);
      clutter_kept += sc.truth[i].geom < 0;
    }
    if (strongest) {
      std::vector<double> snr = all.scan.snr_db;
      std::sort(snr.rbegin(), snr.rend());
      EXPECT_EQ(min_kept, snr[499]);
    } else {
      // A uniform subset keeps clutter in proportion: about 500 * 30 / 4000 = 3.8 expected.
      EXPECT_LE(clutter_kept, 15);
    }
  }
}

TEST(SimRadar, NoDetectionOutsideTheFieldOfView) {
  Scene s(kRoom);
  RadarSimOptions o = RadarSimOptions::realistic();
  o.rays = 20000;
  o.max_detections = 0;
  o.range_resolution = 0;  // every ray's echo, so that many lie at the edges
  o.noise.azimuth = 1.0 * kDeg;  // large, so that noise pushes edge hits outside
  o.noise.elevation = 1.0 * kDeg;
  o.clutter_rate = 200;
  RadarSimulator sim(o);
  const SimulatedScan sc = sim.scan_detailed(s.m, s.d, 0, make_pose(Vec3(0, 0.1, 0.5), Vec3::Zero()),
                                             Vec3(1, 1, 0), Vec3::Zero(), s.body("rig"));
  ASSERT_GT(sc.scan.size(), 10000u);
  EXPECT_GT(sc.out_of_fov, 0);
  EXPECT_GT(sc.missed, 0);
  for (const Vec3& p : sc.scan.points) {
    const double r = p.norm();
    EXPECT_LE(std::abs(std::atan2(p.y(), p.x())), 60 * kDeg + 1e-12);
    EXPECT_LE(std::abs(std::asin(p.z() / r)), 15 * kDeg + 1e-12);
    EXPECT_GE(r, o.min_range);
    EXPECT_LE(r, o.max_range);
  }
}

TEST(SimRadar, MaxRangeLimitsDetections) {
  Scene s(kRoom);
  RadarSimOptions o = exact_options(3000);
  o.max_range = 10.5;  // the front wall (10 m) but not the corners (up to 11.2 m at the edges)
  RadarSimulator sim(o);
  const SimulatedScan sc = sim.scan_detailed(s.m, s.d, 0, Pose{}, Vec3::Zero(), Vec3::Zero(),
                                             s.body("rig"));
  EXPECT_LT(sc.hits, sc.rays);
  EXPECT_GT(sc.hits, 0);
  for (const Vec3& p : sc.scan.points) EXPECT_LE(p.norm(), 10.5);
}

// ---------------------------------------------------------------------------------------------
// Options and bad input

TEST(SimRadar, OptionsRoundTripThroughYaml) {
  const RadarSimOptions r = RadarSimOptions::realistic();
  const RadarSimOptions back = RadarSimOptions::from_yaml(YAML::Load(r.to_yaml()));
  EXPECT_EQ(back.to_yaml(), r.to_yaml());
  EXPECT_EQ(back.noise.azimuth, r.noise.azimuth);
  const RadarSimOptions p = RadarSimOptions::from_yaml(YAML::Load(
      "preset: realistic\nrays: 1234\ndims: 2\nnoise: {doppler: 0.2}\n"));
  EXPECT_EQ(p.rays, 1234);
  EXPECT_EQ(p.dims, 2);
  EXPECT_EQ(p.noise.doppler, 0.2);
  EXPECT_EQ(p.noise.range, r.noise.range);
  EXPECT_EQ(p.max_detections, 800);
  std::ostringstream os;
  os << RadarSimOptions::none();
  EXPECT_NE(os.str().find("detection_model: false"), std::string::npos);

  const auto dir = twist::test::temp_dir("sim_radar_yaml");
  const auto path = (dir / "radar.yaml").string();
  std::ofstream(path) << "preset: none\nrate_hz: 13\n";
  EXPECT_EQ(RadarSimOptions::from_yaml_file(path).rate_hz, 13.0);
}

static std::string error_of(const std::string& yaml) {
  try {
    RadarSimOptions::from_yaml(YAML::Load(yaml), "radar.yaml", "");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(SimRadar, BadOptionsAreRefusedWithTheirName) {
  EXPECT_EQ(error_of("rays: 10\nfov: 3\n").rfind("radar.yaml:2: fov: unknown key (known: preset, index,", 0), 0u)
      << error_of("rays: 10\nfov: 3\n");
  EXPECT_EQ(error_of("rays: ten\n"), "radar.yaml:1: rays: expected an integer, read 'ten'");
  EXPECT_EQ(error_of("rate_hz: 5\nmax_range: 0.1\n"), "radar.yaml:2: max_range: must be > min_range");
  EXPECT_EQ(error_of("preset: fancy\n"), "radar.yaml:1: preset: must be one of none, realistic, read 'fancy'");
  EXPECT_EQ(error_of("noise: {range: 1, speed: 2}\n").rfind("radar.yaml:1: noise.speed: unknown key (known: range,", 0), 0u);
  EXPECT_EQ(error_of("noise: {range: -1}\n"), "radar.yaml:1: noise.range: must be >= 0, read -1");
  EXPECT_EQ(error_of("dims: 4\n"), "radar.yaml:1: dims: must be in [2, 3], read 4");
  EXPECT_EQ(error_of("- 1\n- 2\n"), "radar.yaml:1: <root>: expected a map of options");
  EXPECT_THROW(RadarSimOptions::from_yaml_file("/nonexistent/radar.yaml"), InputError);
  const auto dir = twist::test::temp_dir("sim_radar_bad_yaml");
  std::ofstream(dir / "radar.yaml") << "rate_hz: 5\nrays: [1, 2\n";
  try {
    RadarSimOptions::from_yaml_file((dir / "radar.yaml").string());
    ADD_FAILURE() << "a YAML syntax error was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find((dir / "radar.yaml").string() + ":"), std::string::npos) << e.what();
  }

  auto refused = [](auto change) {
    RadarSimOptions o;
    change(o);
    try {
      RadarSimulator sim(o);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(refused([](auto& o) { o.dims = 4; }).find("dims"), std::string::npos);
  EXPECT_NE(refused([](auto& o) { o.rate_hz = 0; }).find("rate_hz"), std::string::npos);
  EXPECT_NE(refused([](auto& o) { o.azimuth_fov_deg = -1; }).find("azimuth_fov_deg"),
            std::string::npos);
  EXPECT_NE(refused([](auto& o) { o.elevation_fov_deg = std::nan(""); }).find("elevation_fov_deg"),
            std::string::npos);
  EXPECT_NE(refused([](auto& o) { o.rays = 0; }).find("rays"), std::string::npos);
  EXPECT_NE(refused([](auto& o) { o.pd_max = 1.5; }).find("pd_max"), std::string::npos);
  EXPECT_NE(refused([](auto& o) { o.clutter_rate = -1; }).find("clutter_rate"), std::string::npos);
  EXPECT_NE(refused([](auto& o) { o.max_detections = -3; }).find("max_detections"),
            std::string::npos);
  EXPECT_NE(refused([](auto& o) { o.threads = -1; }).find("threads"), std::string::npos);
  EXPECT_NE(refused([](auto& o) { o.spacing_deg = 1e-6; }).find("spacing_deg"), std::string::npos);
  EXPECT_EQ(refused([](auto&) {}), "");
  EXPECT_EQ(refused([](auto& o) { o = RadarSimOptions::realistic(); }), "");
}

TEST(SimRadar, BadScanArgumentsAreRefused) {
  Scene s(kRoom);
  RadarSimulator sim(exact_options(100));
  const int rig = s.body("rig");
  EXPECT_THROW(sim.scan(nullptr, s.d, 0, Pose{}, Vec3::Zero(), Vec3::Zero(), rig), InputError);
  EXPECT_THROW(sim.scan(s.m, nullptr, 0, Pose{}, Vec3::Zero(), Vec3::Zero(), rig), InputError);
  EXPECT_THROW(sim.scan(s.m, s.d, 0, Pose{}, Vec3::Zero(), Vec3::Zero(), s.m->nbody), InputError);
  EXPECT_THROW(sim.scan(s.m, s.d, 0, Pose{}, Vec3::Zero(), Vec3::Zero(), -2), InputError);
  Pose bad_q;
  bad_q.q.coeffs() << 0, 0, 0, 2;
  EXPECT_THROW(sim.scan(s.m, s.d, 0, bad_q, Vec3::Zero(), Vec3::Zero(), rig), InputError);
  EXPECT_THROW(sim.scan(s.m, s.d, 0, Pose{}, Vec3(nan(), 0, 0), Vec3::Zero(), rig), InputError);
  const BodyVelocityFn nan_vel = [](int, const Vec3&, Vec3* v) {
    *v = Vec3(nan(), 0, 0);
    return true;
  };
  try {
    sim.scan(s.m, s.d, 0, Pose{}, Vec3::Zero(), Vec3::Zero(), rig, nan_vel);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("non-finite velocity for body"), std::string::npos);
  }
  // After refusals the simulator still works.
  EXPECT_EQ(sim.scan(s.m, s.d, 0, Pose{}, Vec3::Zero(), Vec3::Zero(), rig).size(), 100u);
}

// ---------------------------------------------------------------------------------------------
// Artefacts (issue 17): Doppler folding, multipath ghosts, RCS, resolution cells

TEST(SimRadar, FoldingKeepsTheDopplerInTheUnambiguousInterval) {
  for (double d : {-7.0, -2.0, -1.999, 0.0, 1.0, 1.9999, 2.0, 3.5, 6.0, 1e3 + 0.25})
    EXPECT_TRUE(radar_fold_doppler(d, 2.0) >= -2.0 && radar_fold_doppler(d, 2.0) < 2.0) << d;
  EXPECT_EQ(radar_fold_doppler(2.0, 2.0), -2.0);
  EXPECT_EQ(radar_fold_doppler(-2.0, 2.0), -2.0);
  EXPECT_EQ(radar_fold_doppler(3.5, 2.0), -0.5);
  EXPECT_EQ(radar_fold_doppler(3.5, 0.0), 3.5);

  Scene s(kRoom);
  RadarSimOptions o = exact_options(6000);
  const double vmax = 1.5;
  o.doppler_max = vmax;
  o.noise.doppler = 0.05;  // noise is added before folding, as the radar measures
  RadarSimulator sim(o);
  const Vec3 v_S(4.0, -1.0, 0.5);
  const SimulatedScan sc = sim.scan_detailed(s.m, s.d, 0, Pose{}, v_S, Vec3::Zero(), s.body("rig"));
  ASSERT_EQ(static_cast<int>(sc.scan.size()), sc.rays);
  int folded = 0;
  double sum2 = 0;
  for (std::size_t i = 0; i < sc.scan.size(); ++i) {
    const double rep = sc.scan.doppler[i], tru = sc.truth[i].doppler;
    // The truth is the unfolded range rate of a static point.
    EXPECT_NEAR(tru, -sc.scan.points[i].normalized().dot(v_S), 1e-9);
    ASSERT_GE(rep, -vmax);
    ASSERT_LT(rep, vmax);
    // rep = tru + noise - 2 k vmax for a whole k: the remainder is the noise, small.
    const double k = std::round((tru - rep) / (2 * vmax));
    const double e = rep + 2 * k * vmax - tru;
    sum2 += e * e;
    EXPECT_LT(std::abs(e), 6 * o.noise.doppler);
    folded += k != 0;
  }
  EXPECT_GT(folded, sc.rays / 2);  // |d| reaches 4.2 m/s: most detections fold
  EXPECT_NEAR(std::sqrt(sum2 / sc.scan.size()), o.noise.doppler, 0.05 * o.noise.doppler);
}

// A floor (group 1: a mirror), a wall ahead (group 0), a box moving up and down.
const char* kMirror = R"(
<mujoco>
  <worldbody>
    <geom name="floor" type="plane" size="100 100 1" group="1"/>
    <geom name="wall" type="box" pos="20.5 0 0" size="0.5 100 100"/>
    <body name="lift" pos="12 -3 1.5">
      <joint name="lift" type="slide" axis="0 0 1"/>
      <geom name="lift" type="box" size="0.5 0.5 0.5"/>
    </body>
    <body name="rig" pos="0 0 1"><freejoint/><geom type="sphere" size="0.1"/></body>
  </worldbody>
</mujoco>)";

TEST(SimRadar, GhostsAreTheMirrorImagesOfWhatTheGroundBounceReaches) {
  Scene s(kMirror);
  const double w_lift = 1.2;
  s.d->qvel[s.m->jnt_dofadr[mj_name2id(s.m, mjOBJ_JOINT, "lift")]] = w_lift;
  mj_forward(s.m, s.d);
  const int floor = s.geom("floor"), wall = s.geom("wall"), lift = s.geom("lift");
  RadarSimOptions o = exact_options(8000);
  o.multipath_groups = 2;  // the floor only
  o.multipath_loss_db = 12;
  RadarSimulator sim(o);
  // 1 m up, pitched 5 deg down, moving forward and sideways.
  const Pose T_W_S = make_pose(Vec3(0, 5 * kDeg, 0.1), Vec3(0, 0, 1));
  const Vec3 v_S(3.0, 0.5, 0.0);
  const Mat3 R_SW = T_W_S.R().transpose();
  const SimulatedScan sc = sim.scan_detailed(s.m, s.d, 0, T_W_S, v_S, Vec3::Zero(), s.body("rig"));
  int on_floor = 0, ghosts = 0, of_lift = 0;
  for (const auto& tr : sc.truth) on_floor += !tr.ghost && tr.geom == floor;
  ASSERT_GT(on_floor, 500);
  for (std::size_t i = 0; i < sc.scan.size(); ++i) {
    const RadarDetectionTruth& tr = sc.truth[i];
    if (!tr.ghost) continue;
    ++ghosts;
    EXPECT_EQ(tr.mirror_geom, floor);
    // The ghost seen along the ray, mirrored across the floor plane z = 0, is on the surface
    // of the geom the bounce reached: below the ground, as the mirror image is.
    const Vec3 p_W = T_W_S * sc.scan.points[i];
    EXPECT_LT(p_W.z(), 0.0);
    const Vec3 image(p_W.x(), p_W.y(), -p_W.z());
    ASSERT_TRUE(tr.geom == wall || tr.geom == lift) << tr.geom;
    EXPECT_NEAR(box_surface_coordinate(s, tr.geom, image), 1.0, 1e-9);
    // Doppler: the range rate of the image point, which moves with the mirrored velocity.
    const Vec3 u_img = tr.geom == lift ? Vec3(0, 0, -w_lift) : Vec3::Zero();
    const Vec3 h = sc.scan.points[i].normalized();
    EXPECT_NEAR(sc.scan.doppler[i], h.dot(R_SW * u_img - v_S), 1e-9);
    // SNR: a direct echo at the ghost's range and incidence, less the reflection loss; the
    // incidence is the mirrored ray's on the target, i.e. the image ray's on the image.
    const Vec3 dir_W = T_W_S.R() * h;
    const Vec3 dir2(dir_W.x(), dir_W.y(), -dir_W.z());
    if (tr.geom == wall) {
      EXPECT_NEAR(tr.cos_incidence, std::abs(dir2.x()), 1e-9);
    }
    EXPECT_NEAR(tr.snr_db, radar_snr_db(o, tr.range, tr.cos_incidence) - 12.0, 1e-9);
    of_lift += tr.geom == lift;
  }
  // Every floor hit bounces towards the wall (or the box before it): one ghost each.
  EXPECT_EQ(ghosts, on_floor);
  EXPECT_EQ(sc.ghosts, ghosts);
  EXPECT_GT(of_lift, 5);

  RadarSimulator off(exact_options(8000));
  const SimulatedScan none = off.scan_detailed(s.m, s.d, 0, T_W_S, v_S, Vec3::Zero(), s.body("rig"));
  EXPECT_EQ(none.ghosts, 0);
  EXPECT_EQ(static_cast<int>(none.scan.size()) + ghosts, static_cast<int>(sc.scan.size()));
}

TEST(SimRadar, RcsShiftsTheSnrAndTheDetectionProbability) {
  RadarSimOptions o = RadarSimOptions::none();
  o.detection_model = true;
  o.pd_max = 0.9;
  o.snr_threshold_db = 10;
  o.snr_slope_db = 2;
  o.azimuth_fov_deg = 0.5;
  o.elevation_fov_deg = 0.5;
  o.rays = 400;
  // A +10 dB panel (by geom name) and a -8 dB one (by material name), each at the range where
  // its SNR is 11 dB, and a plain wall of 0 dB at the range where its SNR is 6 dB.
  o.rcs = {{"panel", 10.0}, {"dull", -8.0}, {"pan", -30.0}};  // first match wins
  const double D1 = std::pow(10.0, (95.0 + 10.0 - 11.0) / 40.0);
  const double D2 = std::pow(10.0, (95.0 - 8.0 - 11.0) / 40.0);
  const double D3 = std::pow(10.0, (95.0 - 6.0) / 40.0);
  char xml[1024];
  std::snprintf(xml, sizeof xml, R"(
<mujoco>
  <asset><material name="dull_paint"/></asset>
  <worldbody>
  <geom name="panel_a" type="box" pos="%.12f 0 0" size="0.5 500 500"/>
  <geom name="b" type="box" pos="%.12f 0 0" size="0.5 500 500" material="dull_paint" group="1"/>
  <geom name="plain" type="box" pos="%.12f 0 0" size="0.5 500 500" group="2"/>
  <body name="rig"><freejoint/><geom type="sphere" size="0.1"/></body>
</worldbody></mujoco>)", D1 + 0.5, D2 + 0.5, D3 + 0.5);
  Scene s(xml);
  EXPECT_EQ(radar_rcs_db(o, s.m, s.geom("panel_a")), 10.0);
  EXPECT_EQ(radar_rcs_db(o, s.m, s.geom("b")), -8.0);
  EXPECT_EQ(radar_rcs_db(o, s.m, s.geom("plain")), 0.0);
  struct Case {
    int groups;
    double D, rcs, snr;
  } cases[3] = {{1, D1, 10, 11}, {2, D2, -8, 11}, {4, D3, 0, 6}};
  for (const Case& c : cases) {
    o.geom_groups = c.groups;
    RadarSimulator sim(o);
    double mean = 0, var = 0;
    int detected = 0, hits = 0;
    for (int k = 0; k < 30; ++k) {
      for (const Vec3& dir : sim.ray_directions(k)) {
        const double pd = radar_detection_probability(o, radar_snr_db(o, c.D / dir.x(), dir.x()) + c.rcs);
        mean += pd;
        var += pd * (1 - pd);
      }
      const SimulatedScan sc = sim.scan_detailed(s.m, s.d, 0, Pose{}, Vec3::Zero(),
                                                 Vec3::Zero(), s.body("rig"));
      detected += static_cast<int>(sc.scan.size());
      hits += sc.hits;
      for (const auto& tr : sc.truth)
        EXPECT_NEAR(tr.snr_db, radar_snr_db(o, tr.range, tr.cos_incidence) + c.rcs, 1e-9);
    }
    ASSERT_EQ(hits, 30 * 400);
    EXPECT_NEAR(mean / hits, 0.9 / (1 + std::exp(-(c.snr - 10) / 2)), 0.02) << c.groups;
    EXPECT_NEAR(detected, mean, 5 * std::sqrt(var)) << "groups " << c.groups;
  }
}

TEST(SimRadar, DetectionsInOneResolutionCellMerge) {
  Scene s(kMoving);
  s.d->qvel[s.m->jnt_dofadr[mj_name2id(s.m, mjOBJ_JOINT, "hinge")]] = 1.5;
  mj_forward(s.m, s.d);
  RadarSimOptions o = exact_options(12000);
  o.snr_noise_db = 0;
  o.doppler_max = 3.0;
  RadarSimulator each(o);
  const double dr = 0.5, da = 2.0 * kDeg, de = 3.0 * kDeg, dd = 0.2;
  o.range_resolution = dr;
  o.azimuth_resolution_deg = 2.0;
  o.elevation_resolution_deg = 3.0;
  o.doppler_resolution = dd;
  RadarSimulator merging(o);
  const Vec3 v_S(2.0, 0.5, -0.2);
  const SimulatedScan a = each.scan_detailed(s.m, s.d, 0, Pose{}, v_S, Vec3::Zero(), s.body("rig"));
  const SimulatedScan b = merging.scan_detailed(s.m, s.d, 0, Pose{}, v_S, Vec3::Zero(), s.body("rig"));
  ASSERT_GT(a.scan.size(), 5000u);
  // The cells of the unmerged detections, counted here: (r, az, el, folded d) bins.
  using Key = std::tuple<long long, long long, long long, long long>;
  auto key = [&](const RadarDetectionTruth& t) {
    const double f = t.doppler - 2 * 3.0 * std::floor((t.doppler + 3.0) / 6.0);
    return Key(std::floor(t.range / dr), std::floor(t.azimuth / da), std::floor(t.elevation / de),
               std::floor(f / dd));
  };
  struct Acc {
    double w = 0, r = 0, az = 0, el = 0, best = -1e300;
    int n = 0, geom = -1;
  };
  std::map<Key, Acc> cells;
  for (const auto& t : a.truth) {
    Acc& c = cells[key(t)];
    const double w = std::pow(10.0, 0.1 * t.snr_db);
    c.w += w, c.r += w * t.range, c.az += w * t.azimuth, c.el += w * t.elevation, ++c.n;
    if (t.snr_db > c.best) c.best = t.snr_db, c.geom = t.geom;
  }
  EXPECT_LT(cells.size(), a.scan.size() / 2);  // the cells are coarser than the rays
  ASSERT_EQ(b.scan.size(), cells.size());
  EXPECT_EQ(b.merged, static_cast<int>(a.scan.size() - b.scan.size()));
  std::set<Key> seen;
  for (std::size_t i = 0; i < b.scan.size(); ++i) {
    const RadarDetectionTruth& t = b.truth[i];
    EXPECT_TRUE(seen.insert(key(t)).second) << "two detections in one cell";
    ASSERT_TRUE(cells.count(key(t)));
    const Acc& c = cells.at(key(t));
    EXPECT_EQ(t.merged, c.n);
    EXPECT_EQ(t.snr_db, c.best);
    EXPECT_EQ(t.geom, c.geom);
    EXPECT_NEAR(t.range, c.r / c.w, 1e-9);
    EXPECT_NEAR(t.azimuth, c.az / c.w, 1e-12);
    EXPECT_NEAR(t.elevation, c.el / c.w, 1e-12);
    // Without noise the reported point is the merged truth; the Doppler stays folded.
    EXPECT_NEAR(b.scan.points[i].norm(), t.range, 1e-9);
    EXPECT_NEAR(b.scan.doppler[i], radar_fold_doppler(t.doppler, 3.0), 1e-9);
  }
}

TEST(SimRadar, RealisticPresetHasTheArtefactsAndNoneHasNone) {
  const RadarSimOptions r = RadarSimOptions::realistic(), n = RadarSimOptions::none();
  EXPECT_GT(r.doppler_max, 0.0);
  EXPECT_GT(r.multipath_groups, 0);
  EXPECT_TRUE(radar_merges(r));
  EXPECT_FALSE(r.rcs.empty());
  EXPECT_EQ(n.doppler_max, 0.0);
  EXPECT_EQ(n.multipath_groups, 0);
  EXPECT_FALSE(radar_merges(n));
  EXPECT_TRUE(n.rcs.empty());
  const RadarSimOptions p = RadarSimOptions::from_yaml(YAML::Load(
      "preset: none\nrcs: [{prefix: car, db: 7}]\ndoppler_max: 30\nmultipath_groups: 3\n"));
  ASSERT_EQ(p.rcs.size(), 1u);
  EXPECT_EQ(p.rcs[0].prefix, "car");
  EXPECT_EQ(p.rcs[0].db, 7.0);
  EXPECT_EQ(p.doppler_max, 30.0);
  EXPECT_EQ(p.multipath_groups, 3);
  EXPECT_EQ(error_of("doppler_max: -1\n"), "radar.yaml:1: doppler_max: must be >= 0, read -1");
}

// ---------------------------------------------------------------------------------------------
// Doppler scale and bias (issue 20)

TEST(SimRadar, DopplerScaleAndBiasApplyToRealEchoesNotToClutterOrTruth) {
  Scene s(kRoom);
  const int rig = s.body("rig");
  const Pose T_W_S = make_pose(Vec3(0.1, -0.05, 0.3), Vec3(1.0, 2.0, 0.5));
  const Vec3 v_S(3.0, -1.0, 0.5), w_S(0.2, -0.4, 1.1);
  RadarSimOptions o = exact_options(3000);
  o.multipath_groups = 1;  // every wall a mirror: ghosts too
  o.clutter_rate = 30;
  RadarSimOptions e = o;
  e.doppler_scale = 0.01;
  e.doppler_bias = 0.02;
  // Same seed: the same rays, ghosts and false alarms, with and without the error.
  RadarSimulator exact(o), scaled(e);
  for (int k = 0; k < 3; ++k) {
    const SimulatedScan a = exact.scan_detailed(s.m, s.d, k, T_W_S, v_S, w_S, rig);
    const SimulatedScan b = scaled.scan_detailed(s.m, s.d, k, T_W_S, v_S, w_S, rig);
    ASSERT_EQ(a.scan.size(), b.scan.size());
    int real = 0, ghosts = 0, clutter = 0;
    for (std::size_t i = 0; i < b.scan.size(); ++i) {
      const RadarDetectionTruth& t = b.truth[i];
      EXPECT_EQ(b.scan.points[i], a.scan.points[i]);
      EXPECT_EQ(t.doppler, a.truth[i].doppler);  // the truth is the true range rate
      if (t.geom < 0) {
        EXPECT_EQ(b.scan.doppler[i], t.doppler) << "a false alarm's Doppler is not scaled";
        EXPECT_EQ(b.scan.doppler[i], a.scan.doppler[i]);
        ++clutter;
        continue;
      }
      EXPECT_NEAR(b.scan.doppler[i], 1.01 * t.doppler + 0.02, 1e-12);
      if (t.ghost) {
        ++ghosts;
      } else {
        EXPECT_NEAR(t.doppler, -b.scan.points[i].normalized().dot(v_S), 1e-9);
        ++real;
      }
    }
    EXPECT_GT(real, 2500);
    EXPECT_GT(ghosts, 1000);
    EXPECT_GT(clutter, 5);
  }

  // With resolution cells and folding: cells of the measured Doppler merge, and the report is
  // the fold of the measured merged Doppler (the truth stays the true mean range rate).
  RadarSimOptions m = e;
  m.clutter_rate = 0;
  m.range_resolution = 0.5;
  m.azimuth_resolution_deg = 2.0;
  m.elevation_resolution_deg = 2.0;
  m.doppler_resolution = 0.2;
  m.doppler_max = 2.0;
  RadarSimulator merging(m);
  const SimulatedScan c = merging.scan_detailed(s.m, s.d, 0, T_W_S, v_S, w_S, rig);
  ASSERT_GT(c.merged, 100);
  int folded = 0;
  for (std::size_t i = 0; i < c.scan.size(); ++i) {
    const double measured = 1.01 * c.truth[i].doppler + 0.02;
    EXPECT_NEAR(c.scan.doppler[i], radar_fold_doppler(measured, 2.0), 1e-9);
    folded += std::abs(measured) >= 2.0;
  }
  EXPECT_GT(folded, 10);
}

TEST(SimRadar, DopplerScaleAndBiasOptions) {
  for (const RadarSimOptions& p : {RadarSimOptions{}, RadarSimOptions::none(), RadarSimOptions::realistic()}) {
    EXPECT_EQ(p.doppler_scale, 0.0);
    EXPECT_EQ(p.doppler_bias, 0.0);
    EXPECT_EQ(radar_measured_doppler(p, -1.25), -1.25);
  }
  const RadarSimOptions r = RadarSimOptions::from_yaml(
      YAML::Load("preset: realistic\ndoppler_scale: 0.01\ndoppler_bias: -0.02\n"));
  EXPECT_EQ(r.doppler_scale, 0.01);
  EXPECT_EQ(r.doppler_bias, -0.02);
  EXPECT_EQ(r.max_detections, 800);  // the rest is the preset's
  EXPECT_NEAR(radar_measured_doppler(r, 2.0), 1.01 * 2.0 - 0.02, 1e-15);
  const RadarSimOptions back = RadarSimOptions::from_yaml(YAML::Load(r.to_yaml()));
  EXPECT_EQ(back.doppler_scale, 0.01);
  EXPECT_EQ(back.doppler_bias, -0.02);
  EXPECT_EQ(back.to_yaml(), r.to_yaml());
  EXPECT_EQ(error_of("doppler_scale: -1\n"), "radar.yaml:1: doppler_scale: must be > -1, read -1");
  EXPECT_EQ(error_of("doppler_bias: .nan\n"), "radar.yaml:1: doppler_bias: must be finite, read .nan");
}
