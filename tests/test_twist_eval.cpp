// LIBS: twist_io twist_eval
// LABELS: unit
// The twist-eval tool: table, JSON keys, absent parts, and bad input with a non-zero exit.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "test_util.h"
#include "twist/io/sequence.h"

using namespace twist;
namespace fs = std::filesystem;

namespace {

int run(const std::string& args, std::string* output) {
  // One log per test: ctest runs the cases of this file in parallel.
  const fs::path log = fs::temp_directory_path() /
                       (std::string("twist_eval_cli_") + ::testing::UnitTest::GetInstance()->current_test_info()->name() + ".log");
  const std::string cmd = std::string(TWIST_BIN_DIR) + "/twist-eval " + args + " > " + log.string() + " 2>&1";
  const int rc = std::system(cmd.c_str());
  std::ifstream f(log);
  std::stringstream s;
  s << f.rdbuf();
  *output = s.str();
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

std::string slurp(const fs::path& p) {
  std::ifstream f(p);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

fs::path make_sequence(const std::string& name) {
  const auto dir = test::temp_dir(name);
  SequenceInfo info;
  info.duration_ns = 1000000000;
  io::write_sequence_info(dir / "seq" / "sequence.yaml", info);
  std::vector<GroundTruthSample> gt(201);
  for (int i = 0; i < 201; ++i) {
    gt[i].t = static_cast<TimeNs>(i) * 5000000;
    gt[i].v_B = Vec3(1, 0, 0);
    gt[i].w_B = Vec3(0, 0, 0.5);
  }
  io::write_groundtruth_csv(dir / "seq" / "groundtruth.csv", gt);
  std::vector<VectorEstimate> lin;
  for (int k = 0; k <= 20; ++k) lin.push_back({static_cast<TimeNs>(k) * 50000000, Vec3(1.3, 0.4, 0), Mat3::Identity() * 0.01});
  io::write_vector_estimates(dir / "est" / "front_linear.csv", lin);
  return dir;
}

}  // namespace

TEST(TwistEvalCli, TableAndJson) {
  const auto dir = make_sequence("cli_ok");
  std::string out;
  const auto json = dir / "m.json";
  ASSERT_EQ(run("--seq " + (dir / "seq").string() + " --est " + (dir / "est").string() + " --json " + json.string() +
                    " --plots " + (dir / "plots").string(), &out), 0) << out;
  EXPECT_NE(out.find("front"), std::string::npos) << out;
  const std::string j = slurp(json);
  EXPECT_NE(j.find("\"front\": {\"lin_ave\": 0.5"), std::string::npos) << j;
  EXPECT_NE(j.find("\"coverage\": 1"), std::string::npos) << j;
  EXPECT_EQ(j.find("\"back\""), std::string::npos) << j;      // no twist.csv: absent, not zero
  EXPECT_EQ(j.find("ang_ave"), std::string::npos) << j;       // no front_angular.csv
  // The plots come from twist-plot (matplotlib) when the build configured it, else a warning.
  if (fs::exists(fs::path(TWIST_BIN_DIR) / "twist-plot")) {
    for (const char* f : {"linear", "angular", "error", "nees"}) {
      EXPECT_TRUE(fs::exists(dir / "plots" / (std::string(f) + ".png"))) << f << "\n" << out;
      EXPECT_TRUE(fs::exists(dir / "plots" / (std::string(f) + ".svg"))) << f;
    }
    EXPECT_NE(out.find("plot: " + (dir / "plots" / "linear.svg").string()), std::string::npos) << out;
  } else {
    EXPECT_NE(out.find("twist-eval: warning: no plots written"), std::string::npos) << out;
  }
}

// Without the plot script (TWIST_PLOT naming none): a warning, the metrics still written, exit 0.
TEST(TwistEvalCli, MissingPlotScriptWarnsAndKeepsTheMetrics) {
  const auto dir = make_sequence("cli_noplot");
  std::string out;
  const auto json = dir / "m.json";
  ASSERT_EQ(run("--seq " + (dir / "seq").string() + " --est " + (dir / "est").string() + " --json " + json.string(), &out), 0)
      << out;
  setenv("TWIST_PLOT", (dir / "none").c_str(), 1);  // each test case runs in its own process
  ASSERT_EQ(run("--seq " + (dir / "seq").string() + " --est " + (dir / "est").string() + " --json " +
                    (dir / "m2.json").string() + " --plots " + (dir / "plots2").string(),
                &out),
            0)
      << out;
  unsetenv("TWIST_PLOT");
  EXPECT_NE(out.find("twist-eval: warning: no plots written: " + (dir / "none").string()), std::string::npos) << out;
  EXPECT_EQ(slurp(dir / "m2.json"), slurp(json));
  EXPECT_FALSE(fs::exists(dir / "plots2" / "linear.png"));
}

TEST(TwistEvalCli, BadInputExitsNonZeroNamingTheFile) {
  const auto dir = make_sequence("cli_bad");
  std::string out;
  fs::remove(dir / "seq" / "groundtruth.csv");
  EXPECT_EQ(run("--seq " + (dir / "seq").string() + " --est " + (dir / "est").string(), &out), 1);
  EXPECT_NE(out.find((dir / "seq" / "groundtruth.csv").string()), std::string::npos) << out;

  const auto dir2 = make_sequence("cli_bad2");
  std::ofstream(dir2 / "est" / "front_linear.csv", std::ios::app) << "10,1,2\n";
  EXPECT_EQ(run("--seq " + (dir2 / "seq").string() + " --est " + (dir2 / "est").string(), &out), 1);
  EXPECT_NE(out.find((dir2 / "est" / "front_linear.csv").string() + ":23:"), std::string::npos) << out;

  EXPECT_EQ(run("--seq " + (dir2 / "seq").string() + " --est " + (dir2 / "nothing").string(), &out), 1);
  EXPECT_NE(out.find("does not exist"), std::string::npos) << out;
}
