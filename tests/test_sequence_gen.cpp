// LIBS: twist_gen
// LABELS: sim
// twist-gen's engine: ground-truth statistics of the paper twins, peak rates of the agile
// profiles, byte-identical reruns, and sharded batch generation.
#include <gtest/gtest.h>

#include <fstream>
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
  std::ofstream(dir / "bad.yaml") << "sequences:\n  - {name: a, scene: room, colour: red}\n";
  try {
    read_manifest(dir / "bad.yaml");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.yaml:2: sequences[0].colour: unknown key (known: name, scene,"), std::string::npos) << e.what();
  }
}
