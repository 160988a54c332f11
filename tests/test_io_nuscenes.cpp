// LIBS: twist_io
// LABELS: unit
// io::read_nuscenes: the nuScenes radar layout into a twist sequence's parts. A small folder
// written here gives exact answers (range rate, flags, times, mounts); bad folders give errors
// that name the file, the line and the problem; the shared scene-0061 slice reads whole.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>

#include "test_util.h"
#include "twist/io/nuscenes.h"
#include "twist/io/sequence.h"

using namespace twist;
namespace fs = std::filesystem;

namespace {

const char* kHeader = "x,y,vx,vy,vx_comp,vy_comp,x_rms,y_rms,vx_rms,vy_rms,rcs,pdh0,dyn_prop,ambig_state,valid_state\n";

// Two radars: `front` (3 scans) and `left` (2 scans), a gt and an IMU.
fs::path make_folder(const std::string& name) {
  const fs::path d = twist::test::temp_dir(name);
  fs::create_directories(d / "radar" / "front");
  fs::create_directories(d / "radar" / "left");
  fs::create_directories(d / "can");
  std::ofstream(d / "radar" / "front_calib_extrinsic.csv") << "Tx,Ty,Tz,q1,q2,q3,q4\n3.4,0.0,0.5,1,0,0,0\n";
  // left looks along +y of the vehicle: yaw +90 deg, q = (cos 45, 0, 0, sin 45).
  std::ofstream(d / "radar" / "left_calib_extrinsic.csv")
      << "Tx,Ty,Tz,q1,q2,q3,q4\n2.4,0.8,0.78,0.7071067811865476,0,0,0.7071067811865476\n";
  std::ofstream(d / "radar" / "front" / "time_stamps_sec.csv") << "timestamp_sec\n0.1\n0.175\n0.25\n";
  std::ofstream(d / "radar" / "left" / "time_stamps_sec.csv") << "timestamp_sec\n0.12\n0.2\n";
  for (int k = 1; k <= 3; ++k) {
    std::ofstream f(d / "radar" / "front" / (std::to_string(k) + ".csv"));
    f << kHeader;
    // (x, y) = (3, 4): r = 5; (vx, vy) = (-6, -8) gives range rate (-18 - 32) / 5 = -10.
    f << "3,4,-6,-8,9,9,0,0,0,0,5.5,1,0,3,0\n";
    f << "3,4,-6,-8,9,9,0,0,0,0,1.0,1,0,1,0\n";   // ambiguous Doppler: dropped
    f << "3,4,-6,-8,9,9,0,0,0,0,2.0,1,0,3,6\n";   // mirror: dropped
    f << "10,0,2,0,9,9,0,0,0,0,-3.5,1,0,3,16\n";  // multi-target, still valid: kept, d = 2
  }
  for (int k = 1; k <= 2; ++k) {
    std::ofstream f(d / "radar" / "left" / (std::to_string(k) + ".csv"));
    f << kHeader << "0,5,0,1,9,9,0,0,0,0,0,1,0,3,0\n";
  }
  std::ofstream(d / "can" / "gt_pose.csv")
      << "timestamp_sec,px,py,pz,q1,q2,q3,q4,vx,vy,vz,ax,ay,az,rot_rate_x,rot_rate_y,rot_rate_z\n"
      << "0.05,1,2,0,1,0,0,0,8.5,0,0,0,0,0,0.01,0.02,0.1\n"
      << "0.3,3,2,0,1,0,0,0,8.0,0,0,0,0,0,0.01,0.02,0.2\n";
  std::ofstream(d / "can" / "imu_signal.csv")
      << "timestamp_sec,ax,ay,az,rot_rate_x,rot_rate_y,rot_rate_z,q1,q2,q3,q4\n"
      << "0.01,0.1,0.2,9.8,0.01,0.02,0.1,1,0,0,0\n0.02,0.1,0.2,9.8,0.01,0.02,0.1,1,0,0,0\n";
  return d;
}

std::string error_of(const fs::path& dir, const io::NuscenesOptions& opt = {}) {
  try {
    io::read_nuscenes(dir, opt);
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

}  // namespace

TEST(IoNuscenes, ExactFolderReadsToTheSequenceParts) {
  const fs::path d = make_folder("ns_exact");
  ASSERT_TRUE(io::is_nuscenes_layout(d));
  const auto rec = io::read_nuscenes(d);
  ASSERT_EQ(rec.info.radars.size(), 2u);
  EXPECT_EQ(rec.info.radars[0].name, "front");  // front first: the reference radar
  EXPECT_EQ(rec.info.radars[1].name, "left");
  for (const auto& r : rec.info.radars) {
    EXPECT_EQ(r.dims, 2);
    EXPECT_TRUE(std::isnan(r.noise.doppler)) << "the ARS408 states no Doppler noise";
  }
  EXPECT_NEAR((rec.info.radars[1].T_B_S.R() * Vec3::UnitX() - Vec3::UnitY()).norm(), 0.0, 1e-12);
  EXPECT_EQ(rec.info.radars[1].T_B_S.t, Vec3(2.4, 0.8, 0.78));
  // Scans merged in time order: front 0.1, left 0.12, front 0.175, left 0.2, front 0.25.
  ASSERT_EQ(rec.scans.size(), 5u);
  const std::vector<TimeNs> t = {100'000'000, 120'000'000, 175'000'000, 200'000'000, 250'000'000};
  const std::vector<int> radar = {0, 1, 0, 1, 0};
  for (std::size_t i = 0; i < 5; ++i) {
    EXPECT_EQ(rec.scans[i].t, t[i]);
    EXPECT_EQ(rec.scans[i].radar, radar[i]);
  }
  const RadarScan& f = rec.scans[0];
  ASSERT_EQ(f.size(), 2u);  // the ambiguous and the mirrored detection are dropped
  EXPECT_EQ(f.points[0], Vec3(3, 4, 0));
  EXPECT_DOUBLE_EQ(f.doppler[0], -10.0);
  EXPECT_DOUBLE_EQ(f.doppler[1], 2.0);
  EXPECT_DOUBLE_EQ(f.snr_db[0], 5.5);
  EXPECT_DOUBLE_EQ(rec.scans[1].doppler[0], 1.0);
  EXPECT_EQ(rec.detections_read, 14u);
  EXPECT_EQ(rec.detections_kept, 8u);
  ASSERT_EQ(rec.gt.size(), 2u);
  EXPECT_EQ(rec.gt[1].t, 300'000'000);
  EXPECT_EQ(rec.gt[1].v_B, Vec3(8.0, 0, 0));
  EXPECT_EQ(rec.gt[1].w_B, Vec3(0.01, 0.02, 0.2));
  ASSERT_EQ(rec.imu.size(), 2u);
  EXPECT_EQ(rec.imu[0].acc, Vec3(0.1, 0.2, 9.8));
  EXPECT_TRUE(rec.info.imu.has_value());
  EXPECT_EQ(rec.info.duration_ns, 300'000'000);

  // Every flag kept: all 4 front detections; a radar chosen by name.
  io::NuscenesOptions all;
  all.ambig_states.clear();
  all.valid_states.clear();
  all.radars = {"left"};
  const auto l = io::read_nuscenes(d, all);
  ASSERT_EQ(l.info.radars.size(), 1u);
  EXPECT_EQ(l.scans.size(), 2u);
  EXPECT_EQ(io::read_nuscenes(d, [] { io::NuscenesOptions o; o.ambig_states.clear(); o.valid_states.clear(); return o; }())
                .scans[0].size(), 4u);

  // Written as a sequence, read back the same; the unknown noise stays unknown (absent).
  const fs::path seq = d / "seq.yaml";
  io::write_sequence_info(seq, rec.info);
  EXPECT_EQ(twist::test::slurp(seq).find("doppler"), std::string::npos);
  const auto back = io::read_sequence_info(seq);
  ASSERT_EQ(back.radars.size(), 2u);
  EXPECT_TRUE(std::isnan(back.radars[1].noise.doppler));
  EXPECT_EQ(back.radars[1].T_B_S.t, rec.info.radars[1].T_B_S.t);
}

TEST(IoNuscenes, BadFoldersNameFileLineAndProblem) {
  auto expect_error = [](const fs::path& d, const std::string& file, const std::string& what) {
    const std::string e = error_of(d);
    std::printf("[ error ] %s\n", e.c_str());
    EXPECT_NE(e.find(file), std::string::npos) << e;
    EXPECT_NE(e.find(what), std::string::npos) << e;
  };
  {
    const fs::path d = twist::test::temp_dir("ns_empty");
    EXPECT_FALSE(io::is_nuscenes_layout(d));
    expect_error(d, "radar", "no radar/<name>/ folder");
  }
  {
    const fs::path d = make_folder("ns_column");
    std::ofstream(d / "radar" / "left" / "2.csv") << "x,y,vx,rcs,ambig_state,valid_state\n0,5,0,0,3,0\n";
    expect_error(d, "left/2.csv:1", "no column 'vy'");
  }
  {
    const fs::path d = make_folder("ns_nan");
    std::ofstream(d / "radar" / "front" / "3.csv") << kHeader << "3,4,-6,-8,9,9,0,0,0,0,5.5,1,0,3,0\n"
                                                   << "3,nan,-6,-8,9,9,0,0,0,0,5.5,1,0,3,0\n";
    expect_error(d, "front/3.csv:3", "column 2 is NaN");
  }
  {
    const fs::path d = make_folder("ns_time");
    std::ofstream(d / "radar" / "front" / "time_stamps_sec.csv") << "timestamp_sec\n0.1\n0.3\n0.25\n";
    expect_error(d, "front/time_stamps_sec.csv:4", "time does not increase");
  }
  {
    const fs::path d = make_folder("ns_quat");
    std::ofstream(d / "radar" / "left_calib_extrinsic.csv") << "Tx,Ty,Tz,q1,q2,q3,q4\n2.4,0.8,0.78,0.7,0,0,0.1\n";
    expect_error(d, "left_calib_extrinsic.csv:2", "not unit");
  }
  {
    const fs::path d = make_folder("ns_missing_scan");
    fs::remove(d / "radar" / "front" / "2.csv");
    expect_error(d, "front/2.csv", "does not exist");
  }
  {
    const fs::path d = make_folder("ns_ragged");
    std::ofstream(d / "radar" / "left" / "1.csv") << kHeader << "0,5,0,1\n";
    expect_error(d, "left/1.csv:2", "expected 15 columns, found 4");
  }
  {
    const fs::path d = make_folder("ns_range0");
    std::ofstream(d / "radar" / "left" / "1.csv") << kHeader << "0,0,0,1,9,9,0,0,0,0,0,1,0,3,0\n";
    expect_error(d, "left/1.csv:2", "range 0");
  }
  {
    const fs::path d = make_folder("ns_gt");
    std::ofstream(d / "can" / "gt_pose.csv", std::ios::app) << "0.2,3,2,0,1,0,0,0,8.0,0,0,0,0,0,0.01,0.02,0.2\n";
    expect_error(d, "gt_pose.csv:4", "time does not increase");
  }
}

TEST(IoNuscenes, SharedSceneReadsWhole) {
  const auto dir = twist::test::shared_data("nuscenes-scene0061-5radars");
  if (dir.empty())
    GTEST_SKIP() << "shared/data/nuscenes-scene0061-5radars is absent (set TWIST_SHARED_DATA_DIR to the folder holding it)";
  const auto rec = io::read_nuscenes(dir);
  ASSERT_EQ(rec.info.radars.size(), 5u);
  // README: 244-263 scans per radar, about 20 s, gt at about 50 Hz, IMU at about 100 Hz.
  std::vector<int> per(5, 0);
  for (std::size_t i = 0; i < rec.scans.size(); ++i) {
    ++per[static_cast<std::size_t>(rec.scans[i].radar)];
    if (i > 0) {
      EXPECT_LE(rec.scans[i - 1].t, rec.scans[i].t);
    }
  }
  for (int n : per) {
    EXPECT_GE(n, 240);
    EXPECT_LE(n, 263);
  }
  EXPECT_NEAR(ns_to_s(rec.info.duration_ns), 19.2, 0.5);
  EXPECT_GT(rec.gt.size(), 900u);
  EXPECT_GT(rec.imu.size(), 1800u);
  EXPECT_GT(rec.detections_kept, rec.detections_read / 2);
}
