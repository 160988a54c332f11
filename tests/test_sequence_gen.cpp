// LIBS: twist_gen
// LABELS: sim
// twist-gen's engine: ground-truth statistics of the paper twins, peak rates of the agile
// profiles, byte-identical reruns, sharded batch generation, and several radars with a Doppler
// scale error.
#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "test_util.h"
#include "twist/error.h"
#include "twist/gen/sequence_gen.h"
#include "twist/gen/trajectories.h"
#include "twist/io/events.h"
#include "twist/io/sequence.h"

using namespace twist;
using namespace twist::gen;
namespace fs = std::filesystem;

namespace {

std::string slurp(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

GenOptions radar_only(const std::string& scene, const std::string& profile, double duration, std::uint64_t seed) {
  GenOptions o;
  o.scene = scene;
  o.profile = profile;
  o.duration_ns = s_to_ns(duration);
  o.seed = seed;
  o.events = false;  // the ground truth is what these tests check; rendering would only cost time
  return o;
}

}  // namespace

// The flown ground truth (MuJoCo's state, not the reference) has the paper's statistics.
TEST(SequenceGen, PaperTwinGroundTruthStatistics) {
  const std::pair<const char*, const char*> cases[] = {{"urban", "dji"}, {"indoor", "hand"}, {"road", "road"}};
  for (const auto& [scene, profile] : cases) {
    const auto dir = test::temp_dir(std::string("gen_stats_") + profile);
    generate_sequence(radar_only(scene, profile, 3.0, 1), dir / "seq");
    const auto gt = io::read_groundtruth_csv(dir / "seq" / "groundtruth.csv");
    const MotionStats s = motion_stats(gt);
    EXPECT_TRUE(paper_range(profile).contains(s))
        << profile << ": lin max " << s.lin_max << " mean " << s.lin_mean << ", ang max " << s.ang_max << " mean "
        << s.ang_mean;
    const auto scans = io::read_radar_csv(dir / "seq" / "radar.csv", io::read_sequence_info(dir / "seq" / "sequence.yaml").radars);
    EXPECT_EQ(scans.size(), 61u) << profile;  // 20 Hz over [0, 3] s, both ends included
  }
}

TEST(SequenceGen, PeakRateOfFlipAndSpin) {
  for (const char* profile : {"flip", "spin"}) {
    const auto dir = test::temp_dir(std::string("gen_peak_") + profile);
    GenOptions o = radar_only("room", profile, 2.0, 3);
    o.peak_rate_rad_s = 20.0;
    const GenSummary s = generate_sequence(o, dir / "seq");
    EXPECT_NEAR(s.peak_rate, 20.0, 2.0) << profile;
    const auto gt = io::read_groundtruth_csv(dir / "seq" / "groundtruth.csv");
    EXPECT_NEAR(motion_stats(gt).ang_max, 20.0, 2.0) << profile;
  }
}

TEST(SequenceGen, SameArgumentsSameBytesOtherSeedOtherTrajectory) {
  const auto dir = test::temp_dir("gen_det");
  GenOptions o;
  o.scene = "room";
  o.profile = "lissajous";
  o.duration_ns = 100'000'000;
  o.seed = 5;
  o.noise = "realistic";
  generate_sequence(o, dir / "a");
  generate_sequence(o, dir / "b");
  for (const char* f : {"sequence.yaml", "events.h5", "radar.csv", "imu.csv", "groundtruth.csv", "groundtruth_tum.txt"}) {
    ASSERT_TRUE(fs::exists(dir / "a" / f)) << f;
    EXPECT_EQ(slurp(dir / "a" / f), slurp(dir / "b" / f)) << f << " differs between two identical runs";
  }
  EXPECT_GT(io::EventReader(dir / "a" / "events.h5").size(), 1000);
  o.seed = 6;
  generate_sequence(o, dir / "c");
  EXPECT_NE(slurp(dir / "a" / "groundtruth.csv"), slurp(dir / "c" / "groundtruth.csv"));
}

TEST(SequenceGen, ShardsCoverTheManifestOnce) {
  const auto dir = test::temp_dir("gen_shards");
  std::ofstream(dir / "manifest.yaml") << "out: seqs\nsequences:\n"
                                          "  - {name: s0, scene: room, profile: spin, duration_ns: 0.2s, seed: 1, events: false}\n"
                                          "  - {name: s1, scene: room, profile: flip, duration_ns: 0.2s, seed: 2, events: false}\n"
                                          "  - {name: s2, scene: room, profile: random, duration_ns: 0.2s, seed: 3, events: false}\n"
                                          "  - {name: s3, scene: room, profile: lissajous, duration_ns: 0.2s, seed: 4, events: false}\n";
  std::set<std::string> seen;
  for (int i = 0; i < 2; ++i) {
    const std::string cmd = std::string(TWIST_BIN_DIR) + "/twist-gen -q --manifest " + (dir / "manifest.yaml").string() +
                            " --shard " + std::to_string(i) + "/2 > " + (dir / ("log" + std::to_string(i))).string() + " 2>&1";
    ASSERT_EQ(std::system(cmd.c_str()), 0) << slurp(dir / ("log" + std::to_string(i)));
    const Manifest m = read_manifest(dir / "manifest.yaml");
    for (const auto& e : shard_entries(m, i, 2)) EXPECT_TRUE(seen.insert(e.name).second) << e.name << " in two shards";
  }
  EXPECT_EQ(seen.size(), 4u);
  for (const char* n : {"s0", "s1", "s2", "s3"}) EXPECT_TRUE(fs::exists(dir / "seqs" / n / "sequence.yaml")) << n;
  // A re-run skips what is done.
  const std::string again = std::string(TWIST_BIN_DIR) + "/twist-gen -q --manifest " + (dir / "manifest.yaml").string() +
                            " --shard 1/2 > " + (dir / "log_again").string() + " 2>&1";
  ASSERT_EQ(std::system(again.c_str()), 0);
  const std::string log = slurp(dir / "log_again");
  EXPECT_NE(log.find("s1: done already, skipped"), std::string::npos) << log;
  EXPECT_NE(log.find("s3: done already, skipped"), std::string::npos) << log;
}

TEST(SequenceGen, BadOptionsAreRefusedWithoutOutput) {
  const auto dir = test::temp_dir("gen_bad");
  GenOptions o = radar_only("room", "tumble", 0.1, 1);
  EXPECT_THROW(generate_sequence(o, dir / "x"), std::invalid_argument);
  o.profile = "flip";
  o.noise = "loud";
  EXPECT_THROW(generate_sequence(o, dir / "x"), std::invalid_argument);
  o.noise = "none";
  o.scene = "atlantis";
  EXPECT_THROW(generate_sequence(o, dir / "x"), InputError);
  EXPECT_FALSE(fs::exists(dir / "x"));
  o.scene = "room";
  o.radars = {{"front", Pose{}, 0.0, 0.0}, {"front", Pose{}, 0.01, 0.0}};
  try {
    generate_sequence(o, dir / "x");
    ADD_FAILURE() << "two radars of one name were accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()), "radars[1].name: duplicate radar name 'front'");
  }
  EXPECT_FALSE(fs::exists(dir / "x"));
  std::ofstream(dir / "bad.yaml") << "sequences:\n  - {name: a, scene: room, colour: red}\n";
  try {
    read_manifest(dir / "bad.yaml");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.yaml:2: sequences[0].colour: unknown key (known: name, scene,"), std::string::npos) << e.what();
  }
}

// Two radars, the second off-centre, yawed and with a 1 % Doppler scale error (issue 20): both
// radars' scans and mounts are in the sequence, the error is not; each scan's noise-free
// least-squares velocity is (1 + scale) times the true sensor velocity, lever arm included.
TEST(SequenceGen, TwoRadarsOneWithADopplerScaleError) {
  const auto dir = test::temp_dir("gen_two_radars");
  const double c30 = std::sqrt(3.0) / 2.0;  // yaw +60 deg: q = (0, 0, sin 30, cos 30)
  std::ostringstream q;
  q.precision(17);
  q << "[0, 0, 0.5, " << c30 << "]";
  std::ofstream(dir / "gen.yaml") << "scene: room\nprofile: flip\nduration_ns: 1s\nseed: 3\nnoise: none\nevents: false\n"
                                     "radar_sim: {preset: none, rays: 2000}\n"
                                     "radars:\n"
                                     "  - {name: front, T_B_S: {q_xyzw: [0, 0, 0, 1], t: [0, 0, 0]}}\n"
                                     "  - {name: side, T_B_S: {q_xyzw: " << q.str() << ", t: [0.0, 0.3, 0.1]}, doppler_scale: 0.01}\n";
  const GenOptions o = GenOptions::from_yaml_file(dir / "gen.yaml", GenOptions());
  ASSERT_EQ(o.radars.size(), 2u);
  const double scale[2] = {o.radars[0].doppler_scale, o.radars[1].doppler_scale};  // the truth, from the options
  EXPECT_EQ(scale[1], 0.01);
  const GenSummary sum = generate_sequence(o, dir / "seq");
  ASSERT_EQ(sum.radars.size(), 2u);
  EXPECT_EQ(sum.radars[1].name, "side");
  EXPECT_EQ(sum.radars[1].doppler_scale, 0.01);
  EXPECT_EQ(sum.radars[0].doppler_scale, 0.0);
  std::ostringstream printed;
  sum.print(printed);
  EXPECT_NE(printed.str().find("radar 1 'side': 21 scans"), std::string::npos) << printed.str();
  EXPECT_NE(printed.str().find("Doppler scale 0.01, bias 0 m/s"), std::string::npos) << printed.str();

  // sequence.yaml: both mounts as given, in index order, and no word of the Doppler error.
  const SequenceInfo info = io::read_sequence_info(dir / "seq" / "sequence.yaml");
  ASSERT_EQ(info.radars.size(), 2u);
  const Pose T_B_S[2] = {Pose{}, Pose{Quat(Eigen::AngleAxisd(M_PI / 3, Vec3::UnitZ())), Vec3(0.0, 0.3, 0.1)}};
  for (int r = 0; r < 2; ++r) {
    EXPECT_EQ(info.radars[r].name, o.radars[r].name);
    EXPECT_EQ(info.radars[r].dims, 3);
    EXPECT_LT((info.radars[r].T_B_S.t - T_B_S[r].t).norm(), 1e-15) << r;
    EXPECT_LT(info.radars[r].T_B_S.q.angularDistance(T_B_S[r].q), 1e-12) << r;
  }
  const std::string yaml = slurp(dir / "seq" / "sequence.yaml");
  EXPECT_EQ(yaml.find("doppler_scale"), std::string::npos) << yaml;
  EXPECT_EQ(yaml.find("scale"), std::string::npos) << yaml;

  // radar.csv: rows ordered by (t_ns, radar).
  {
    std::ifstream f(dir / "seq" / "radar.csv");
    std::string line;
    std::getline(f, line);
    std::pair<long long, int> last{-1, -1};
    std::size_t rows = 0;
    while (std::getline(f, line)) {
      std::istringstream ls(line);
      std::pair<long long, int> key;
      char comma;
      ls >> key.first >> comma >> key.second;
      ASSERT_FALSE(key < last) << "row " << rows << ": " << line;
      last = key;
      ++rows;
    }
    EXPECT_EQ(rows, sum.detections);
  }

  const auto scans = io::read_radar_csv(dir / "seq" / "radar.csv", info.radars);
  const auto gt = io::read_groundtruth_csv(dir / "seq" / "groundtruth.csv");
  std::map<TimeNs, const GroundTruthSample*> at;
  for (const auto& g : gt) at[g.t] = &g;
  int per_radar[2] = {0, 0};
  double worst[2] = {0, 0}, apart = 1e9;
  for (const RadarScan& s : scans) {
    ASSERT_TRUE(s.radar == 0 || s.radar == 1);
    ++per_radar[s.radar];
    ASSERT_GT(s.size(), 500u);
    ASSERT_TRUE(at.count(s.t)) << "no ground truth at scan time " << s.t;
    const GroundTruthSample& g = *at[s.t];
    // v_S = R_BS^T (v_B + w_B x t_BS) (DESIGN 1).
    const Pose& M = T_B_S[s.radar];
    const Vec3 v_S = M.R().transpose() * (g.v_B + g.w_B.cross(M.t));
    // Plain least squares of d_i = -h_i^T v over the scan (noise-free, static room).
    Eigen::MatrixXd H(s.size(), 3);
    Eigen::VectorXd d(s.size());
    for (std::size_t i = 0; i < s.size(); ++i) {
      H.row(static_cast<Eigen::Index>(i)) = -s.points[i].normalized().transpose();
      d[static_cast<Eigen::Index>(i)] = s.doppler[i];
    }
    const Vec3 v = H.colPivHouseholderQr().solve(d);
    ASSERT_GT(v_S.norm(), 0.05) << "t " << s.t;
    const double k = 1.0 + scale[s.radar];
    worst[s.radar] = std::max(worst[s.radar], (v - k * v_S).norm() / v_S.norm());
    if (s.radar == 1) apart = std::min(apart, (v - v_S).norm() / v_S.norm());
  }
  EXPECT_EQ(per_radar[0], 21);  // 20 Hz over [0, 1] s, both ends
  EXPECT_EQ(per_radar[1], 21);
  EXPECT_LT(worst[0], 1e-6);
  EXPECT_LT(worst[1], 1e-6);
  EXPECT_GT(apart, 0.009);  // without the scale radar 1 is 1 % off: the test sees the error
}
