// LIBS: twist_io
// LABELS: e2e
// End to end through the tools: twist-gen -> twist-estimate -> twist-eval on short sequences of
// room, urban and road, noise-free and with realistic noise.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include "test_util.h"
#include "twist/io/sequence.h"

namespace fs = std::filesystem;

namespace {

using twist::test::run_tool;
using twist::test::slurp;

// The value of `key` inside the object `part` of twist-eval's JSON; NaN when absent.
double json_value(const std::string& json, const std::string& part, const std::string& key) {
  const auto p = json.find("\"" + part + "\": {");
  if (p == std::string::npos) return std::nan("");
  const auto end = json.find('}', p);
  const auto k = json.find("\"" + key + "\": ", p);
  if (k == std::string::npos || k > end) return std::nan("");
  return std::stod(json.substr(k + key.size() + 4));
}

struct Result {
  double front_lin, front_ang, back_lin, back_ang, back_coverage;
  double mean_w;  // mean |w_gt| of the sequence, rad/s
  double still_finite, still_ave;  // the smoother where |w_gt| < 0.05 rad/s
};

// Simulates a sequence into a fresh test folder; returns the folder (the sequence in seq/).
fs::path generate(const std::string& name, const std::string& scene, const std::string& profile,
                  const std::string& noise, double duration, const std::string& gen_args = "", int seed = 1) {
  const fs::path dir = twist::test::temp_dir("e2e_" + name);
  std::ostringstream gen;
  gen << "twist-gen -q --scene " << scene << " --profile " << profile << " --duration " << duration
      << " --seed " << seed << " --noise " << noise << " " << gen_args << " --out " << (dir / "seq").string();
  EXPECT_EQ(run_tool(gen.str(), dir / "gen.log"), 0) << slurp(dir / "gen.log");
  return dir;
}

// twist-estimate with the options `config` (YAML; empty: the defaults) into dir/tag, then
// twist-eval.
Result estimate(const fs::path& dir, const std::string& tag, const std::string& config) {
  std::string args = "--seq " + (dir / "seq").string() + " --out " + (dir / tag).string();
  if (!config.empty()) {
    std::ofstream(dir / (tag + ".yaml")) << config << "\n";
    args += " --config " + (dir / (tag + ".yaml")).string();
  }
  EXPECT_EQ(run_tool("twist-estimate -q " + args, dir / (tag + ".log")), 0) << slurp(dir / (tag + ".log"));
  const fs::path json = dir / (tag + "_eval.json");
  EXPECT_EQ(run_tool("twist-eval --seq " + (dir / "seq").string() + " --est " + (dir / tag).string() + " --json " +
                     json.string(), dir / (tag + "_eval.log")), 0)
      << slurp(dir / (tag + "_eval.log"));
  const std::string j = slurp(json);
  std::cout << dir.filename().string() << " " << tag << ": " << slurp(dir / (tag + "_eval.log"));
  double mean_w = 0;
  const auto gt = twist::io::read_groundtruth_csv(dir / "seq" / "groundtruth.csv");
  for (const auto& g : gt) mean_w += g.w_B.norm() / gt.size();
  std::cout << dir.filename().string() << ": mean |w_gt| " << mean_w << " rad/s\n";
  return {json_value(j, "front", "lin_ave"), json_value(j, "front", "ang_ave"), json_value(j, "back", "lin_ave"),
          json_value(j, "back", "ang_ave"), json_value(j, "back", "coverage"), mean_w,
          json_value(j, "back", "still_finite"), json_value(j, "back", "still_ang_ave")};
}

// Radar and events only: these tests are about them (the simulated IMU has its own below).
constexpr const char* kNoImu = "pipeline: {use_imu: false}";

Result run(const std::string& name, const std::string& scene, const std::string& profile, const std::string& noise,
           double duration, const std::string& gen_args = "") {
  return estimate(generate(name, scene, profile, noise, duration, gen_args), "est", kNoImu);
}

}  // namespace

// Linear bounds: the radar front-end on ~800 detections per scan is at the centimetre-per-second
// level (e2e runs measured 0.008-0.012 m/s front, 0.0005-0.008 m/s back). Angular bounds are
// regression guards, 1.5 times what the estimator reaches on these 1 s sequences (measured back:
// room lissajous 0.070 rad/s noise-free and 0.185 realistic, urban 0.035, road 0.048; before the
// scenes lost their z-fighting and the front-end its 10 px patches: 0.40, 0.70, 0.46, 0.21). Issue
// 9's 0.04 rad/s target is for the 10 s twins of twist-bench accuracy, not for these.

TEST(EndToEnd, RoomNoiseFree) {
  const Result r = run("room_none", "room", "lissajous", "none", 1.0);
  EXPECT_LT(r.front_lin, 0.02);
  EXPECT_LT(r.back_lin, 0.005);
  EXPECT_LT(r.back_ang, 0.11);
  EXPECT_LT(r.back_ang, 0.05 * r.mean_w);
  EXPECT_GT(r.back_coverage, 0.9);
}

TEST(EndToEnd, RoomRealisticBackBeatsFront) {
  const Result r = run("room_real", "room", "lissajous", "realistic", 1.0);
  EXPECT_LT(r.back_lin, 0.02);
  EXPECT_LT(r.back_ang, 0.28);
  EXPECT_LT(r.back_lin, r.front_lin);
  EXPECT_LT(r.back_ang, r.front_ang);
}

TEST(EndToEnd, UrbanRealistic) {
  const Result r = run("urban_real", "urban", "dji", "realistic", 1.0);
  EXPECT_LT(r.back_lin, 0.02);
  EXPECT_LT(r.back_lin, r.front_lin);
  EXPECT_LT(r.back_ang, r.front_ang);
  EXPECT_LT(r.back_ang, 0.053);
}

TEST(EndToEnd, RoadRealistic) {
  const Result r = run("road_real", "road", "road", "realistic", 1.0);
  EXPECT_LT(r.back_lin, 0.02);
  EXPECT_LT(r.back_lin, r.front_lin);
  EXPECT_LT(r.back_ang, r.front_ang);
  EXPECT_LT(r.back_ang, 0.072);
}

// The open world at 10 rad/s, still for 0.3 s at both ends (issue 14). The bounds are the issue's
// targets: TE back relative angular AVE <= 10%; in the still phases at least 90% of the samples
// finite with a mean error <= 0.1 rad/s; whole-sequence coverage >= 90%. These two cases of the
// sweep (twist-bench stress --rates 10, seed 1) meet them, as 6 others of its 16 do; the other 8
// miss one target or more (the note has the tables).
void expect_open_world_targets(const Result& r) {
  EXPECT_LE(r.back_ang, 0.10 * r.mean_w);
  EXPECT_GE(r.still_finite, 0.90);
  EXPECT_LE(r.still_ave, 0.1);
  EXPECT_GE(r.back_coverage, 0.90);
  EXPECT_LT(r.back_lin, 0.02);
}

TEST(EndToEnd, UrbanSpinAtTenRadPerSecondWithStillPhases) {
  expect_open_world_targets(run("urban_spin10", "urban", "spin", "realistic", 2.0, "--peak-rate 10 --rest 0.3"));
}

TEST(EndToEnd, RoadRandomAtTenRadPerSecondWithStillPhases) {
  expect_open_world_targets(run("road_random10", "road", "random", "realistic", 2.0, "--peak-rate 10 --rest 0.3"));
}

// Issue 20's target: the urban flip at 25 rad/s (2 s, realistic, the simulated ADIS16448-class
// IMU): with the gyro, TE back's relative angular AVE <= 2% and at most half of the same run
// without it; the linear AVE no worse.
TEST(EndToEnd, UrbanFlipAt25RadPerSecondTheGyroHalvesTheAngularError) {
  const fs::path dir = generate("urban_flip25", "urban", "flip", "realistic", 2.0, "--peak-rate 25", 3);
  const Result without = estimate(dir, "noimu", kNoImu);
  const Result with = estimate(dir, "imu", "");
  EXPECT_LE(with.back_ang, 0.02 * with.mean_w);
  EXPECT_LE(with.back_ang, 0.5 * without.back_ang);
  EXPECT_LE(with.back_lin, without.back_lin);
  EXPECT_GE(with.back_coverage, 0.99);
}

// Issue 20: a 1% Doppler scale error on one of two radars, found within 0.1%. A car on the road
// scene, realistic radar noise (no camera: the ratio of both radars' speeds is what tells the
// scale, and the front radar is the speed standard). Radar 1 is the side radar yawed 60 deg. Its
// sigma falls as 1 / sqrt(T): 0.04-0.07% after 4 s (5 of 15 runs of road, urban dji and room
// flip then missed 0.1%, the worst by 0.17%), 0.013-0.044% after 12 s, where 10 of 10 runs were
// within 0.06%. This is the worst of those (seed 2). The side radar also reads 0.05 m/s too
// receding (a Doppler bias), estimated with the scale and found within 4 of its sigmas.
TEST(EndToEnd, TwoRadarsTheOnePercentDopplerScaleErrorIsFoundWithinATenthOfAPercent) {
  const fs::path dir = twist::test::temp_dir("e2e_two_radars");
  std::ofstream(dir / "gen.yaml")
      << "events: false\n"
         "radars:\n"
         "  - {name: front, T_B_S: {q_xyzw: [0, 0, 0, 1], t: [0, 0, 0]}}\n"
         "  - {name: side, T_B_S: {q_xyzw: [0, 0, 0.5, 0.8660254037844386], t: [0, 0.3, 0.1]}, doppler_scale: 0.01, "
         "doppler_bias: 0.05}\n";
  ASSERT_EQ(run_tool("twist-gen -q --scene road --profile road --duration 12 --seed 2 --noise realistic --config " +
                         (dir / "gen.yaml").string() + " --out " + (dir / "seq").string(),
                     dir / "gen.log"),
            0)
      << slurp(dir / "gen.log");
  std::ofstream(dir / "est.yaml") << "smoother: {estimate_doppler_scales: true, estimate_doppler_biases: true}\n";
  ASSERT_EQ(run_tool("twist-estimate --seq " + (dir / "seq").string() + " --out " + (dir / "est").string() +
                         " --config " + (dir / "est.yaml").string(),
                     dir / "est.log"),
            0)
      << slurp(dir / "est.log");
  const std::string log = slurp(dir / "est.log");
  EXPECT_NE(log.find("radar front: Doppler scale error 0 (the reference)"), std::string::npos) << log;
  const std::string key = "radar side: Doppler scale error found ";
  const auto p = log.find(key);
  ASSERT_NE(p, std::string::npos) << log;
  std::istringstream in(log.substr(p + key.size()));
  double pct = 0, sigma_pct = 0, bias = 0, sigma_bias = 0;
  std::string unit, pm, w1, w2, w3;
  in >> pct >> unit >> pm >> sigma_pct >> unit >> w1 >> w2 >> w3 >> bias >> pm >> sigma_bias;
  ASSERT_EQ(w1 + " " + w2 + " " + w3, "Doppler bias found") << log;
  std::cout << "side radar: Doppler scale " << pct << " % +- " << sigma_pct << " % (true 1 %), bias " << bias
            << " +- " << sigma_bias << " m/s (true 0.05)\n";
  EXPECT_LT(std::abs(pct - 1.0), 0.1);
  EXPECT_LT(std::abs(pct - 1.0), 4.0 * sigma_pct);
  EXPECT_LT(std::abs(bias - 0.05), 4.0 * sigma_bias);
}
