// LIBS: twist_io
// LABELS: unit
// Round trips and bad input for sequence.yaml and the CSV / TUM files (DESIGN section 4).
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>

#include "test_util.h"
#include "twist/error.h"
#include "twist/io/sequence.h"

using namespace twist;
namespace fs = std::filesystem;

namespace {

SequenceInfo sample_info() {
  SequenceInfo s;
  s.duration_ns = 2500000000;
  s.seed = 42;
  s.scene = "room";
  s.profile = "flip";
  CameraCalibration k;
  k.width = 346;
  k.height = 260;
  k.fx = k.fy = 250.123456789;
  k.cx = 172.5;
  k.cy = 129.5;
  k.distortion = {"radtan", {-0.1, 0.02, 1e-4, -2e-4, 0.001}};
  k.T_B_S = {Quat(Eigen::AngleAxisd(0.3, Vec3(0.2, -1, 0.5).normalized())), Vec3(-0.05, 0.01, 0.03)};
  k.time_offset_ns = -1234;
  s.camera = k;
  RadarCalibration r0{"front", 3, {}, 0, {0.05, 0.0035, 0.005, 0.03}};
  RadarCalibration r1{"side", 2, {Quat(Eigen::AngleAxisd(1.57, Vec3::UnitZ())), Vec3(0, 0.4, 0)}, 5000000, {0.1, 0.01, 0, 0.1}};
  s.radars = {r0, r1};
  ImuCalibration imu;
  imu.rate_hz = 400;
  imu.gyro_noise = 1.7e-4;
  imu.time_offset_ns = 2500;
  imu.gyro_range = 34.9;
  imu.acc_range = 156.9;
  s.imu = imu;
  return s;
}

void write_text(const fs::path& p, const std::string& text) {
  std::ofstream f(p);
  f << text;
}

// Runs f, expects an InputError whose message names the file and the given location.
template <class F>
void expect_error(F f, const fs::path& file, const std::string& where, const std::string& words) {
  try {
    f();
    FAIL() << "no error for " << file;
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(file.string()), std::string::npos) << msg;
    EXPECT_NE(msg.find(file.string() + ":" + where + ":"), std::string::npos) << msg;
    EXPECT_NE(msg.find(words), std::string::npos) << msg;
  }
}

const std::string kGtHeader = "t_ns,px,py,pz,qx,qy,qz,qw,vx,vy,vz,wx,wy,wz\n";
const std::string kRadarHeader = "t_ns,radar,x,y,z,doppler,snr_db\n";

}  // namespace

TEST(IoSequenceYaml, RoundTrip) {
  const auto dir = test::temp_dir("yaml_rt");
  const SequenceInfo a = sample_info();
  io::write_sequence_info(dir / "sequence.yaml", a);
  const SequenceInfo b = io::read_sequence_info(dir / "sequence.yaml");
  EXPECT_EQ(b.duration_ns, a.duration_ns);
  EXPECT_EQ(b.seed, a.seed);
  EXPECT_EQ(b.scene, a.scene);
  ASSERT_TRUE(b.camera);
  EXPECT_EQ(b.camera->fx, a.camera->fx);
  EXPECT_EQ(b.camera->distortion.coeffs, a.camera->distortion.coeffs);
  EXPECT_LT((b.camera->T_B_S.q.coeffs() - a.camera->T_B_S.q.coeffs()).norm(), 1e-15);
  EXPECT_EQ(b.camera->time_offset_ns, -1234);
  ASSERT_EQ(b.radars.size(), 2u);
  EXPECT_EQ(b.radars[1].name, "side");
  EXPECT_EQ(b.radars[1].dims, 2);
  EXPECT_EQ(b.radars[1].time_offset_ns, 5000000);
  EXPECT_EQ(b.radars[0].noise.elevation, 0.005);
  EXPECT_EQ(b.radars[1].T_B_S.t, a.radars[1].T_B_S.t);
  ASSERT_TRUE(b.imu);
  EXPECT_EQ(b.imu->rate_hz, 400);
  EXPECT_EQ(b.imu->gyro_noise, 1.7e-4);
  EXPECT_EQ(b.imu->time_offset_ns, 2500);
  EXPECT_EQ(b.imu->gyro_range, 34.9);
  EXPECT_EQ(b.imu->acc_range, 156.9);
}

TEST(IoSequenceYaml, MissingKeyNamesFileAndLine) {
  const auto dir = test::temp_dir("yaml_missing");
  const auto f = dir / "sequence.yaml";
  write_text(f, "format: twist-sequence/1\nduration_ns: 10\ncamera:\n  width: 346\n  height: 260\n  fx: 1\n  fy: 1\n  cx: 0\n");
  expect_error([&] { io::read_sequence_info(f); }, f, "4", "camera.cy: missing required key 'cy'");
}

TEST(IoSequenceYaml, UnknownKeyIsAnError) {
  const auto dir = test::temp_dir("yaml_unknown");
  const auto f = dir / "sequence.yaml";
  write_text(f, "format: twist-sequence/1\nduration_ns: 10\nraddars: []\n");
  expect_error([&] { io::read_sequence_info(f); }, f, "3", "raddars: unknown key (known: format, duration_ns, seed, scene, profile, camera, radars, imu, generator)");
}

TEST(IoSequenceYaml, BadValues) {
  const auto dir = test::temp_dir("yaml_bad");
  const auto f = dir / "sequence.yaml";
  write_text(f, "format: twist-sequence/1\nduration_ns: 10\nradars:\n  - name: a\n    dims: 4\n    T_B_S: {q_xyzw: [0,0,0,1], t: [0,0,0]}\n");
  expect_error([&] { io::read_sequence_info(f); }, f, "5", "radars[0].dims: must be in [2, 3], read 4");
  write_text(f, "format: twist-sequence/1\nduration_ns: 10\nradars:\n  - name: a\n    dims: 3\n    T_B_S: {q_xyzw: [0,0,1,1], t: [0,0,0]}\n");
  expect_error([&] { io::read_sequence_info(f); }, f, "6", "radars[0].T_B_S.q_xyzw: expected a unit quaternion [x, y, z, w]");
  write_text(f, "format: twist-sequence/2\nduration_ns: 10\n");
  expect_error([&] { io::read_sequence_info(f); }, f, "1", "unsupported format");
  write_text(f, "format: twist-sequence/1\nduration_ns: 10\ncamera: {width: 3, height: 2, fx: .nan, fy: 1, cx: 0, cy: 0, T_B_S: {q_xyzw: [0,0,0,1], t: [0,0,0]}}\n");
  expect_error([&] { io::read_sequence_info(f); }, f, "3", "camera.fx: must be > 0, read .nan");
}

TEST(IoSequenceYaml, MissingFile) {
  const auto f = test::temp_dir("yaml_nofile") / "sequence.yaml";
  try {
    io::read_sequence_info(f);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("does not exist"), std::string::npos);
    EXPECT_EQ(e.file(), f.string());
  }
}

TEST(IoTables, GroundTruthRoundTripIsExact) {
  const auto f = test::temp_dir("gt_rt") / "groundtruth.csv";
  std::vector<GroundTruthSample> gt;
  for (int i = 0; i < 100; ++i) {
    GroundTruthSample g;
    g.t = 1000000 * i + 7;
    g.T_W_B = {Quat(Eigen::AngleAxisd(0.01 * i, Vec3(1, 2, 3).normalized())), Vec3(0.1 * i, -1.0 / 3.0, 1e-12 * i)};
    g.v_B = Vec3(std::sin(i), 1.0 / (i + 1), -2.5);
    g.w_B = Vec3(0.3, -0.7 * i, 1e5);
    gt.push_back(g);
  }
  io::write_groundtruth_csv(f, gt);
  const auto back = io::read_groundtruth_csv(f);
  ASSERT_EQ(back.size(), gt.size());
  for (std::size_t i = 0; i < gt.size(); ++i) {
    EXPECT_EQ(back[i].t, gt[i].t);
    EXPECT_EQ(back[i].T_W_B.t, gt[i].T_W_B.t);
    EXPECT_LT((back[i].T_W_B.q.coeffs() - gt[i].T_W_B.q.coeffs()).norm(), 1e-15);
    EXPECT_EQ(back[i].v_B, gt[i].v_B);
    EXPECT_EQ(back[i].w_B, gt[i].w_B);
  }
}

TEST(IoTables, RadarRoundTripGroupsScans) {
  const auto f = test::temp_dir("radar_rt") / "radar.csv";
  const auto info = sample_info();
  std::vector<RadarScan> scans;
  for (int k = 0; k < 5; ++k) {
    for (int r = 0; r < 2; ++r) {
      RadarScan s;
      s.t = 50000000LL * k;
      s.radar = r;
      for (int i = 0; i < 3 + k; ++i) {
        s.points.push_back(Vec3(10.0 + i, 0.1 * i - k, r == 1 ? 0.0 : 0.5));
        s.doppler.push_back(-1.0 / (i + 1));
        s.snr_db.push_back(i == 0 ? nan() : 20.0 + i);
      }
      scans.push_back(s);
    }
  }
  io::write_radar_csv(f, scans);
  const auto back = io::read_radar_csv(f, info.radars);
  ASSERT_EQ(back.size(), scans.size());
  for (std::size_t k = 0; k < scans.size(); ++k) {
    EXPECT_EQ(back[k].t, scans[k].t);
    EXPECT_EQ(back[k].radar, scans[k].radar);
    ASSERT_EQ(back[k].size(), scans[k].size());
    for (std::size_t i = 0; i < scans[k].size(); ++i) {
      EXPECT_EQ(back[k].points[i], scans[k].points[i]);
      EXPECT_EQ(back[k].doppler[i], scans[k].doppler[i]);
      EXPECT_EQ(std::isnan(back[k].snr_db[i]), std::isnan(scans[k].snr_db[i]));
    }
  }
}

TEST(IoTables, ImuTwistEstimatesAndTumRoundTrip) {
  const auto dir = test::temp_dir("misc_rt");
  std::vector<ImuSample> imu;
  std::vector<TwistSample> tw;
  std::vector<VectorEstimate> ve;
  std::vector<StampedPose> tum;
  for (int i = 0; i < 50; ++i) {
    imu.push_back({5000000LL * i + 1, Vec3(0.1, -0.2, i), Vec3(0, 0, 9.81)});
    tw.push_back({5000000LL * i, Vec3(1, 2, 3) * i, Vec3(i == 3 ? nan() : 0.5, 0, -1)});
    VectorEstimate e;
    e.t = 50000000LL * i;
    e.value = Vec3(1.0 / 3, 2, nan());
    e.cov << 1e-4, 2e-6, nan(), 2e-6, 3e-4, nan(), nan(), nan(), nan();
    ve.push_back(e);
    tum.push_back({1234567890123LL + 1000000LL * i, {Quat(Eigen::AngleAxisd(0.1 * i, Vec3::UnitY())), Vec3(i, -i, 0.5)}});
  }
  io::write_imu_csv(dir / "imu.csv", imu);
  io::write_twist_csv(dir / "twist.csv", tw);
  io::write_vector_estimates(dir / "front_linear.csv", ve);
  io::write_tum(dir / "trajectory_tum.txt", tum);
  const auto imu2 = io::read_imu_csv(dir / "imu.csv");
  const auto tw2 = io::read_twist_csv(dir / "twist.csv");
  const auto ve2 = io::read_vector_estimates(dir / "front_linear.csv");
  const auto tum2 = io::read_tum(dir / "trajectory_tum.txt");
  ASSERT_EQ(imu2.size(), 50u);
  ASSERT_EQ(tw2.size(), 50u);
  ASSERT_EQ(ve2.size(), 50u);
  ASSERT_EQ(tum2.size(), 50u);
  for (int i = 0; i < 50; ++i) {
    EXPECT_EQ(imu2[i].t, imu[i].t);
    EXPECT_EQ(imu2[i].gyro, imu[i].gyro);
    EXPECT_EQ(tw2[i].v, tw[i].v);
    EXPECT_EQ(std::isnan(tw2[i].w.x()), i == 3);
    EXPECT_EQ(ve2[i].value.x(), 1.0 / 3);
    EXPECT_TRUE(std::isnan(ve2[i].value.z()));
    EXPECT_EQ(ve2[i].cov(0, 1), 2e-6);
    EXPECT_EQ(ve2[i].cov(1, 0), 2e-6);
    EXPECT_EQ(tum2[i].t, tum[i].t);  // nanosecond-exact through seconds text
    EXPECT_EQ(tum2[i].T.t, tum[i].T.t);
  }
  const auto est = io::read_estimate(dir);
  EXPECT_TRUE(est.front_linear && est.twist && est.trajectory);
  EXPECT_FALSE(est.front_angular);
}

// twist.csv carries the smoother's 6x6 covariance as 21 upper-triangle columns: read back
// exact and symmetric (NaN where unknown); a file under the older 7-column header reads with a
// NaN covariance; a negative variance or a short row is refused at its line.
TEST(IoTables, TwistCovarianceRoundTripAndTheOlderHeader) {
  const auto dir = test::temp_dir("twist_cov");
  std::vector<TwistSample> tw;
  for (int i = 0; i < 20; ++i) {
    TwistSample s{1000LL * i, Vec3(1, 2, 3) * i, Vec3(0.5, i == 2 ? nan() : 0.0, -1)};
    for (int a = 0; a < 6; ++a)
      for (int b = a; b < 6; ++b) s.cov(a, b) = s.cov(b, a) = (a == b ? 1.0 : 0.1) / (1 + a + b + i) + 1.0 / 3;
    if (i == 2) s.cov.row(4).setConstant(nan()), s.cov.col(4).setConstant(nan());
    tw.push_back(s);
  }
  io::write_twist_csv(dir / "twist.csv", tw);
  {
    std::ifstream in(dir / "twist.csv");
    std::string header;
    std::getline(in, header);
    EXPECT_EQ(header.rfind("t_ns,vx,vy,vz,wx,wy,wz,cvxvx,cvxvy,cvxvz,cvxwx,", 0), 0u) << header;
    EXPECT_EQ(header.substr(header.size() - 12), ",cwywz,cwzwz") << header;
    EXPECT_EQ(std::count(header.begin(), header.end(), ','), 27);
  }
  const auto back = io::read_twist_csv(dir / "twist.csv");
  ASSERT_EQ(back.size(), tw.size());
  for (std::size_t i = 0; i < tw.size(); ++i) {
    EXPECT_EQ(back[i].t, tw[i].t);
    for (int a = 0; a < 6; ++a)
      for (int b = 0; b < 6; ++b) {
        if (std::isnan(tw[i].cov(a, b))) {
          EXPECT_TRUE(std::isnan(back[i].cov(a, b)));
        } else {
          EXPECT_EQ(back[i].cov(a, b), tw[i].cov(a, b)) << i << " " << a << " " << b;
        }
      }
  }

  write_text(dir / "old.csv", "t_ns,vx,vy,vz,wx,wy,wz\n0,1,2,3,4,5,6\n10,1,2,3,4,5,nan\n");
  const auto old = io::read_twist_csv(dir / "old.csv");
  ASSERT_EQ(old.size(), 2u);
  EXPECT_EQ(old[1].v, Vec3(1, 2, 3));
  EXPECT_TRUE(std::isnan(old[1].w.z()));
  EXPECT_TRUE(old[0].cov.array().isNaN().all());

  std::ifstream in(dir / "twist.csv");
  std::string header, row;
  std::getline(in, header);
  std::getline(in, row);
  // Row 1 with cvxvx (column 8) negative.
  std::vector<std::string> cells;
  for (std::size_t p = 0, q; p <= row.size(); p = q + 1) {
    q = row.find(',', p);
    if (q == std::string::npos) q = row.size();
    cells.push_back(row.substr(p, q - p));
  }
  ASSERT_EQ(cells.size(), 28u);
  cells[7] = "-1";
  std::string bad;
  for (std::size_t k = 0; k < cells.size(); ++k) bad += (k ? "," : "") + cells[k];
  write_text(dir / "neg.csv", header + "\n" + bad + "\n");
  expect_error([&] { io::read_twist_csv(dir / "neg.csv"); }, dir / "neg.csv", "2", "negative variance cvxvx");
  write_text(dir / "short.csv", header + "\n0,1,2,3,4,5,6\n");
  expect_error([&] { io::read_twist_csv(dir / "short.csv"); }, dir / "short.csv", "2", "28");
}

// front_angular.csv names its value columns wx,wy,wz (DESIGN section 4); a file under the older
// vx,vy,vz header reads as the same numbers, and any other header is still refused.
TEST(IoTables, AngularEstimatesUseWHeaderAndReadTheOlderOne) {
  const auto dir = test::temp_dir("angular_header");
  std::vector<VectorEstimate> w;
  for (int i = 0; i < 7; ++i) {
    VectorEstimate e;
    e.t = 1000LL * i * i;
    e.value = Vec3(0.1 * i, -1.0 / (i + 3), i == 2 ? nan() : 3e-7 * i);
    e.cov << 1e-4 * (i + 1), 2e-6, -3e-7, 2e-6, 3e-4, 1e-9, -3e-7, 1e-9, 5e-5;
    w.push_back(e);
  }
  const fs::path ang = dir / "front_angular.csv";
  io::write_vector_estimates(ang, w, io::VectorKind::kAngular);
  const std::string text = test::slurp(ang);
  EXPECT_EQ(text.substr(0, text.find('\n') + 1), "t_ns,wx,wy,wz,cxx,cxy,cxz,cyy,cyz,czz\n");
  // The streaming writer the pipeline uses gives the same bytes.
  {
    io::TableWriter<VectorEstimate> tw(dir / "streamed.csv", io::VectorKind::kAngular);
    for (const auto& e : w) tw.write(e);
    tw.close();
  }
  EXPECT_EQ(test::slurp(dir / "streamed.csv"), text);
  // The linear table keeps v.
  io::write_vector_estimates(dir / "front_linear.csv", w);
  EXPECT_EQ(test::slurp(dir / "front_linear.csv").rfind("t_ns,vx,vy,vz,cxx,", 0), 0u);

  // The same rows under the older header, as files written before the rename hold them.
  const fs::path old = dir / "old" / "front_angular.csv";
  fs::create_directories(old.parent_path());
  write_text(old, "t_ns,vx,vy,vz,cxx,cxy,cxz,cyy,cyz,czz" + text.substr(text.find('\n')));
  for (const fs::path& f : {ang, old}) {
    const auto r = io::read_vector_estimates(f, io::VectorKind::kAngular);
    ASSERT_EQ(r.size(), w.size()) << f;
    for (std::size_t i = 0; i < w.size(); ++i) {
      EXPECT_EQ(r[i].t, w[i].t);
      for (int k = 0; k < 3; ++k) {
        EXPECT_EQ(std::isnan(r[i].value[k]), std::isnan(w[i].value[k]));
        if (!std::isnan(w[i].value[k])) {
          EXPECT_EQ(r[i].value[k], w[i].value[k]) << f << " row " << i;
        }
      }
      EXPECT_EQ(r[i].cov, w[i].cov) << f << " row " << i;
    }
  }
  // read_estimate reads both, as the angular table.
  EXPECT_EQ(io::read_estimate(dir).front_angular->size(), w.size());
  EXPECT_EQ(io::read_estimate(old.parent_path()).front_angular->size(), w.size());

  // A header that is neither is refused at line 1, naming the expected (w) header.
  write_text(old, "t_ns,ax,ay,az,cxx,cxy,cxz,cyy,cyz,czz\n1,0,0,0,1,0,0,1,0,1\n");
  expect_error([&] { io::read_vector_estimates(old, io::VectorKind::kAngular); }, old, "1",
               "column 2 is 'ax', expected 'wx' (expected header t_ns,wx,wy,wz,");
  // A linear table is not read under the angular names.
  expect_error([&] { io::read_vector_estimates(ang); }, ang, "1", "column 2 is 'wx', expected 'vx'");
}

// The streaming forms give what the whole-file forms give: RadarReader the scans of
// read_radar_csv (radars interleaved at one instant, rows of one scan not adjacent), and
// TableWriter, row by row, the bytes of write_twist_csv.
TEST(IoTables, StreamingReaderAndWriterMatchTheWholeFileForms) {
  const auto dir = test::temp_dir("radar_stream");
  const auto info = sample_info();
  write_text(dir / "radar.csv",
             "t_ns,radar,x,y,z,doppler,snr_db\n"
             "0,0,1,2,3,0.5,nan\n0,1,4,5,0,0.25,10\n0,0,6,7,8,-1,11\n"
             "50,1,1,1,0,0,nan\n"
             "90,0,2,2,2,1,12\n90,0,3,3,3,2,13\n");
  const auto whole = io::read_radar_csv(dir / "radar.csv", info.radars);
  io::RadarReader r(dir / "radar.csv", info.radars);
  std::vector<RadarScan> streamed;
  for (RadarScan s; r.read(s);) streamed.push_back(s);
  ASSERT_EQ(whole.size(), 4u);
  ASSERT_EQ(streamed.size(), whole.size());
  for (std::size_t k = 0; k < whole.size(); ++k) {
    EXPECT_EQ(streamed[k].t, whole[k].t);
    EXPECT_EQ(streamed[k].radar, whole[k].radar);
    EXPECT_EQ(streamed[k].points, whole[k].points);
    EXPECT_EQ(streamed[k].doppler, whole[k].doppler);
  }
  EXPECT_EQ(whole[0].size(), 2u);  // rows 1 and 3: one scan of radar 0 at t = 0
  EXPECT_EQ(whole[1].radar, 1);
  EXPECT_EQ(whole[3].size(), 2u);

  std::vector<TwistSample> tw;
  for (int k = 0; k < 5; ++k) tw.push_back({k * 1000, Vec3(k, 0.5, -1), Vec3(0, 1e-3 * k, nan())});
  io::write_twist_csv(dir / "whole.csv", tw);
  {
    io::TableWriter<TwistSample> w(dir / "rows.csv");
    for (const auto& x : tw) w.write(x);
    EXPECT_FALSE(fs::exists(dir / "rows.csv"));  // FILE.partial until close()
    w.close();
  }
  EXPECT_EQ(test::slurp(dir / "rows.csv"), test::slurp(dir / "whole.csv"));
  // Unclosed (an error on the way), nothing stays under the final name nor the partial one.
  {
    io::TableWriter<TwistSample> w(dir / "dropped.csv");
    w.write(tw[1]);
    EXPECT_THROW(w.write(tw[0]), InputError);  // out of time order
  }
  EXPECT_FALSE(fs::exists(dir / "dropped.csv"));
  EXPECT_FALSE(fs::exists(dir / "dropped.csv.partial"));
}

TEST(IoTables, WriteIsAtomic) {
  const auto dir = test::temp_dir("atomic");
  io::write_twist_csv(dir / "twist.csv", {{1, Vec3::Zero(), Vec3::Zero()}});
  EXPECT_TRUE(fs::exists(dir / "twist.csv"));
  EXPECT_FALSE(fs::exists(dir / "twist.csv.partial"));
  // A failing writer leaves the old file untouched and no partial file behind.
  std::vector<RadarScan> bad(2);
  bad[0].t = 10;
  bad[1].t = 5;
  EXPECT_THROW(io::write_radar_csv(dir / "radar.csv", bad), InputError);
  EXPECT_FALSE(fs::exists(dir / "radar.csv"));
  EXPECT_FALSE(fs::exists(dir / "radar.csv.partial"));
}

// --- bad input: every case names the file and the 1-based line --------------------------------
class IoBadCsv : public ::testing::Test {
 protected:
  fs::path dir = test::temp_dir("bad_csv");
  std::vector<RadarCalibration> radars{{"front", 3, {}, 0, {}}, {"car", 2, {}, 0, {}}};
};

TEST_F(IoBadCsv, UnsortedTimestamps) {
  const auto f = dir / "groundtruth.csv";
  write_text(f, kGtHeader + "10,0,0,0,0,0,0,1,0,0,0,0,0,0\n5,0,0,0,0,0,0,1,0,0,0,0,0,0\n");
  expect_error([&] { io::read_groundtruth_csv(f); }, f, "3", "sorted");
}

TEST_F(IoBadCsv, NegativeTimestamp) {
  const auto f = dir / "groundtruth.csv";
  write_text(f, kGtHeader + "-10,0,0,0,0,0,0,1,0,0,0,0,0,0\n");
  expect_error([&] { io::read_groundtruth_csv(f); }, f, "2", "negative timestamp");
}

TEST_F(IoBadCsv, NaNValue) {
  const auto f = dir / "groundtruth.csv";
  write_text(f, kGtHeader + "10,0,0,0,0,0,0,1,0,0,0,0,0,0\n20,0,nan,0,0,0,0,1,0,0,0,0,0,0\n");
  expect_error([&] { io::read_groundtruth_csv(f); }, f, "3", "column 3 is NaN");
}

TEST_F(IoBadCsv, InfiniteValue) {
  const auto f = dir / "imu.csv";
  write_text(f, "t_ns,wx,wy,wz,ax,ay,az\n1,0,0,0,0,0,inf\n");
  expect_error([&] { io::read_imu_csv(f); }, f, "2", "column 7 is infinite");
}

TEST_F(IoBadCsv, WrongColumnCount) {
  const auto f = dir / "imu.csv";
  write_text(f, "t_ns,wx,wy,wz,ax,ay,az\n1,0,0,0,0,0,0\n2,0,0,0,0,0\n");
  expect_error([&] { io::read_imu_csv(f); }, f, "3", "expected 7 columns, found 6");
}

TEST_F(IoBadCsv, ImuReaderStreamsTheGoodRowsThenNamesTheBadLine) {
  // Streamed, the rows before the bad one come out as read_imu_csv would give them, then the
  // error names the line; nothing after it is invented.
  const auto f = dir / "imu.csv";
  write_text(f, "t_ns,wx,wy,wz,ax,ay,az\n10,0.1,0.2,0.3,1,2,9.8\n20,0,0,0,0,0,0\n15,0,0,0,0,0,0\n");
  io::ImuReader r(f);
  ImuSample m;
  ASSERT_TRUE(r.read(m));
  EXPECT_EQ(m.t, 10);
  EXPECT_EQ(m.gyro, Vec3(0.1, 0.2, 0.3));
  EXPECT_EQ(m.acc, Vec3(1, 2, 9.8));
  ASSERT_TRUE(r.read(m));
  EXPECT_EQ(m.t, 20);
  expect_error([&] { r.read(m); }, f, "4", "rows must be sorted by time");
  write_text(f, "t_ns,wx,wy,wz,ax,ay,az\n");
  io::ImuReader empty(f);
  EXPECT_FALSE(empty.read(m));
}

TEST_F(IoBadCsv, UnknownColumn) {
  const auto f = dir / "imu.csv";
  write_text(f, "t_ns,wx,wy,wz,ax,ay,az,temp\n");
  expect_error([&] { io::read_imu_csv(f); }, f, "1", "unknown column 'temp'");
}

TEST_F(IoBadCsv, MisnamedColumn) {
  const auto f = dir / "radar.csv";
  write_text(f, "t_ns,radar,x,y,z,range_rate,snr_db\n");
  expect_error([&] { io::read_radar_csv(f, radars); }, f, "1", "column 6 is 'range_rate', expected 'doppler'");
}

TEST_F(IoBadCsv, NotANumber) {
  const auto f = dir / "radar.csv";
  write_text(f, kRadarHeader + "0,0,1,2,3,0.5,10\n0,0,1,2,x3,0.5,10\n");
  expect_error([&] { io::read_radar_csv(f, radars); }, f, "3", "'x3' is not a number");
}

TEST_F(IoBadCsv, UndefinedRadarIndex) {
  const auto f = dir / "radar.csv";
  write_text(f, kRadarHeader + "0,0,1,2,3,0.5,10\n0,2,1,2,3,0.5,10\n");
  expect_error([&] { io::read_radar_csv(f, radars); }, f, "3", "radar index 2 is not defined");
}

TEST_F(IoBadCsv, ElevationOnA2dRadar) {
  const auto f = dir / "radar.csv";
  write_text(f, kRadarHeader + "0,1,1,2,0.3,0.5,10\n");
  expect_error([&] { io::read_radar_csv(f, radars); }, f, "2", "z must be 0");
}

TEST_F(IoBadCsv, EmptyFile) {
  const auto f = dir / "twist.csv";
  write_text(f, "");
  expect_error([&] { io::read_twist_csv(f); }, f, "1", "empty file");
}

TEST_F(IoBadCsv, NonUnitQuaternion) {
  const auto f = dir / "groundtruth.csv";
  write_text(f, kGtHeader + "10,0,0,0,0,0,0.5,1,0,0,0,0,0,0\n");
  expect_error([&] { io::read_groundtruth_csv(f); }, f, "2", "not unit");
}

TEST_F(IoBadCsv, NegativeVariance) {
  const auto f = dir / "front_angular.csv";
  write_text(f, "t_ns,vx,vy,vz,cxx,cxy,cxz,cyy,cyz,czz\n1,0,0,0,1,0,0,-1,0,1\n");
  expect_error([&] { io::read_vector_estimates(f); }, f, "2", "negative variance in column 8");
}

TEST_F(IoBadCsv, TumUnsortedAndShort) {
  const auto f = dir / "groundtruth_tum.txt";
  write_text(f, "# t px py pz qx qy qz qw\n1.0 0 0 0 0 0 0 1\n0.5 0 0 0 0 0 0 1\n");
  expect_error([&] { io::read_tum(f); }, f, "3", "sorted");
  write_text(f, "1.0 0 0 0 0 0 0 1\n2.0 0 0 0 0 0 1\n");
  expect_error([&] { io::read_tum(f); }, f, "2", "expected 8 columns, found 7");
}

TEST_F(IoBadCsv, DuplicateGroundTruthTime) {
  const auto f = dir / "groundtruth.csv";
  write_text(f, kGtHeader + "10,0,0,0,0,0,0,1,0,0,0,0,0,0\n10,0,0,0,0,0,0,1,0,0,0,0,0,0\n");
  expect_error([&] { io::read_groundtruth_csv(f); }, f, "3", "not after the previous one");
}

TEST_F(IoBadCsv, MissingSequenceYaml) {
  try {
    io::find_sequence(dir);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find((dir / "sequence.yaml").string()), std::string::npos);
  }
}
