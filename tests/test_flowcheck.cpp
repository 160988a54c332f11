// LIBS: twist_io
// LABELS: sim
// twist-bench flowcheck on freshly simulated sequences: the event front-end's normal flows must
// match the true motion field of the scene (depth by ray cast from the true pose). It guards the
// whole chain renderer -> event converter -> SAE -> plane fit: with the scenes' old coplanar
// faces the urban median error was 1.0 (flicker, not motion); now it is about 0.05.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include "test_util.h"

namespace fs = std::filesystem;

namespace {

using twist::test::run_tool;
using twist::test::slurp;

double json_number(const std::string& json, const std::string& key) {
  const auto k = json.find("\"" + key + "\": ");
  return k == std::string::npos ? std::nan("") : std::stod(json.substr(k + key.size() + 4));
}

void check(const std::string& name, const std::string& scene, const std::string& profile, double duration) {
  const fs::path dir = twist::test::temp_dir("flowcheck_" + name);
  std::ostringstream gen;
  gen << "twist-gen -q --scene " << scene << " --profile " << profile << " --duration " << duration
      << " --seed 1 --noise none --out " << (dir / "seq").string();
  ASSERT_EQ(run_tool(gen.str(), dir / "gen.log"), 0) << slurp(dir / "gen.log");
  ASSERT_EQ(run_tool("twist-bench flowcheck --seq " + (dir / "seq").string() + " --seconds " + std::to_string(duration) +
                     " --json " + (dir / "fc.json").string(), dir / "fc.log"), 0)
      << slurp(dir / "fc.log");
  std::cout << slurp(dir / "fc.log");
  const std::string j = slurp(dir / "fc.json");
  EXPECT_GT(json_number(j, "flows"), 10000) << name;
  // Plane fits on a 3 x 3 SAE neighbourhood: most are within 10% of the true normal speed (measured:
  // median 0.05-0.06, 66% within 10%); flicker or a wrong camera model would put the median near 1.
  EXPECT_LT(json_number(j, "median"), 0.1) << name;
  EXPECT_GT(json_number(j, "within_10"), 0.5) << name;
}

}  // namespace

TEST(FlowCheck, UrbanFlowsFollowTheMotionField) { check("urban", "urban", "dji", 0.5); }

TEST(FlowCheck, RoomFlowsFollowTheMotionField) { check("room", "room", "lissajous", 0.3); }

TEST(FlowCheck, BadInputNamesTheProblem) {
  const fs::path dir = twist::test::temp_dir("flowcheck_bad");
  EXPECT_EQ(run_tool("twist-bench flowcheck --seq " + (dir / "none").string(), dir / "a.log"), 1);
  EXPECT_NE(slurp(dir / "a.log").find("sequence.yaml"), std::string::npos) << slurp(dir / "a.log");
  // A sequence whose scene file is not in the scene folder.
  fs::create_directories(dir / "seq");
  EXPECT_EQ(run_tool("twist-gen -q --scene room --profile flip --duration 0.05 --seed 1 --out " + (dir / "seq2").string(),
                 dir / "g.log"), 0) << slurp(dir / "g.log");
  EXPECT_EQ(run_tool("twist-bench flowcheck --seq " + (dir / "seq2").string() + " --scene-dir " + (dir / "seq").string(),
                 dir / "b.log"), 1);
  EXPECT_NE(slurp(dir / "b.log").find("room.xml"), std::string::npos) << slurp(dir / "b.log");
}
