// LIBS: twist_gen
// LABELS: unit
// The simulator's and the generator's option sections through the one toolkit: errors as
// file:line: key.path: problem, and a printed configuration that reads back the same.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "twist/error.h"
#include "twist/gen/sequence_gen.h"
#include "twist/sim/controller.h"
#include "twist/sim/renderer.h"
#include "test_util.h"

namespace twist {
namespace {

namespace fs = std::filesystem;

std::string gen_error(const std::string& yaml) {
  return twist::test::config_error(yaml, [](const auto& file) { gen::GenOptions::from_yaml_file(file, gen::GenOptions()); });
}

TEST(OptionsSim, GeneratorSectionsReportFileLineAndKeyPath) {
  struct Case {
    const char* yaml;
    const char* error;
  };
  const Case cases[] = {
      {"colour: red\n", ":1: colour: unknown key (known: scene, "},
      {"profile: spin\nduration_ns: -1\n", ":2: duration_ns: must be > 0, read -1"},
      {"duration: 2\n", ":1: duration: renamed: use duration_ns (nanoseconds, or e.g. 2s)"},
      {"seed: many\n", ":1: seed: expected a non-negative integer, read 'many'"},
      {"noise: loud\n", ":1: noise: must be none or realistic"},
      {"sampling:\n  bogus: 1\n", ":2: sampling.bogus: unknown key (known: lambda_px, dt_min_ns, dt_max_ns)"},
      {"sampling:\n  lambda_px: 0\n", ":2: sampling.lambda_px: must be > 0, read 0"},
      {"sampling:\n  dt_min_ns: 1.5\n", ":2: sampling.dt_min_ns: expected a time in ns"},
  };
  for (const auto& c : cases) {
    const std::string e = gen_error(c.yaml);
    EXPECT_EQ(e.rfind(c.error, 0), 0u) << c.yaml << " gave " << e;
  }
  EXPECT_EQ(gen_error("duration_ns: 0.5s\nevent_converter: {contrast_pos: 0.3}\n"), "no error");
}

TEST(OptionsSim, ControllerAndRendererSections) {
  auto err = [](auto read, const char* yaml) {
    try {
      read(YAML::Load(yaml));
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  auto controller = [](const YAML::Node& n) { sim::ControllerOptions::from_yaml(n, "w.yaml"); };
  auto renderer = [](const YAML::Node& n) { sim::RendererOptions::from_yaml(n, "r.yaml"); };
  EXPECT_EQ(err(controller, "gain: 3"),
            "w.yaml:1: world.controller.gain: unknown key (known: position_wn, position_zeta, attitude_wn, attitude_zeta)");
  EXPECT_EQ(err(controller, "attitude_wn: -1"), "w.yaml:1: world.controller.attitude_wn: must be >= 0, read -1");
  EXPECT_EQ(err(controller, "attitude_wn: fast"), "w.yaml:1: world.controller.attitude_wn: expected a number, read 'fast'");
  EXPECT_EQ(err(renderer, "shadow: true"),
            "r.yaml:1: renderer.shadow: unknown key (known: shadows, reflections, skybox, keep_rgb, trilinear)");
  EXPECT_EQ(err(renderer, "shadows: 3"), "r.yaml:1: renderer.shadows: expected true or false, read '3'");
}

TEST(OptionsSim, GeneratorPrintReadPrintIsIdentical) {
  gen::GenOptions o;
  o.noise = "realistic";
  o.duration_ns = 200'000'000;
  o.profile = "spin";
  o.sampling.lambda_px = 0.25;
  std::ostringstream a;
  o.print(a);
  const auto file = twist::test::temp_dir("twist_test_options_gen_print") / "config.yaml";
  std::ofstream(file) << a.str();
  const auto back = gen::GenOptions::from_yaml_file(file, gen::GenOptions());
  std::ostringstream b;
  back.print(b);
  EXPECT_EQ(a.str(), b.str());
  ASSERT_TRUE(back.event_converter.has_value());
  EXPECT_EQ(sim::to_yaml(gen::event_options(back)), sim::to_yaml(gen::event_options(o)));
  EXPECT_EQ(gen::radar_options(back).to_yaml(), gen::radar_options(o).to_yaml());
  EXPECT_EQ(gen::imu_options(back).to_yaml(), gen::imu_options(o).to_yaml());
}

}  // namespace
}  // namespace twist
