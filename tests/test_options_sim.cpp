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
#include "twist/sim/world.h"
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
      {"event_converter:\n  contrast: 1\n", ":2: event_converter.contrast: unknown key (known: preset, contrast_pos, "},
      {"event_converter:\n  preset: loud\n", ":2: event_converter.preset: must be one of none, realistic, davis346, read 'loud'"},
      {"event_converter:\n  refractory_s: 0.001\n", ":2: event_converter.refractory_s: renamed: use refractory_ns"},
      {"radar_sim:\n  noise: {speed: 1}\n", ":2: radar_sim.noise.speed: unknown key (known: range, azimuth, elevation, doppler)"},
      {"radar_sim:\n  rays: 0\n", ":2: radar_sim.rays: must be in [1, 1e7] (or set spacing_deg)"},
      {"radar_sim:\n  pd_max: 2\n", ":2: radar_sim.pd_max: must be in [0, 1], read 2"},
      {"imu_model:\n  gyro: 1\n", ":2: imu_model.gyro: unknown key (known: preset, enabled, "},
      {"imu_model:\n  T_B_S: {q_xyzw: [0, 0, 0, 2]}\n", ":2: imu_model.T_B_S.q_xyzw: expected a unit quaternion [x, y, z, w]"},
      {"imu_model:\n  rate_hz: 333\n", ":2: imu_model.rate_hz: period 1/rate must be a whole number of nanoseconds"},
      {"radars:\n  - {name: a}\n  - {name: b}\n  - {name: a}\n", ":2: radars: radar names must be unique"},
      {"radars:\n  - {name: a, T_B_S: {q_xyzw: [0, 0, 0, 2]}}\n", ":2: radars[0].T_B_S.q_xyzw: expected a unit quaternion [x, y, z, w]"},
      {"radars:\n  - {name: a, T_B_S: {t: [0, 1]}}\n", ":2: radars[0].T_B_S.t: expected a list of 3 numbers, read '[0, 1]'"},
      {"radars:\n  - {T_B_S: {t: [0, 1, 0]}}\n", ":2: radars[0].name: a radar needs a name"},
      {"radars:\n  - {name: a, doppler_scale: -1}\n", ":2: radars[0].doppler_scale: must be > -1, read -1"},
      {"radars:\n  - {name: a, colour: red}\n", ":2: radars[0].colour: unknown key (known: name, T_B_S, doppler_scale, doppler_bias)"},
      {"radars: {name: a}\n", ":1: radars: expected a list, read '{name: a}'"},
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
            "r.yaml:1: renderer.shadow: unknown key (known: shadows, reflections, skybox, keep_rgb, trilinear, hdr, exposure)");
  EXPECT_EQ(err(renderer, "shadows: 3"), "r.yaml:1: renderer.shadows: expected true or false, read '3'");
  EXPECT_EQ(err(renderer, "exposure: -0.5"), "r.yaml:1: renderer.exposure: must be >= 0, read -0.5");
}

TEST(OptionsSim, WorldSectionsReportFileLineAndKeyPath) {
  auto err = [](const char* yaml) {
    try {
      sim::WorldOptions::from_yaml(YAML::Load(yaml), "world.yaml");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(err("camera: {fovy_deg: 200}"), "world.yaml:1: camera.fovy_deg: must be in (0, 180), read 200");
  EXPECT_EQ(err("radars: [{name: a, dims: 4}]"), "world.yaml:1: radars[0].dims: must be in [2, 3], read 4");
  EXPECT_EQ(err("radars: [{name: a}, {nam: b}]").rfind("world.yaml:1: radars[1].nam: unknown key (known: name, dims,", 0), 0u);
  EXPECT_EQ(err("rig: {inertia: [1, 1, 5]}"), "world.yaml:1: rig.inertia: violates the triangle inequality (no rigid body has it)");
  EXPECT_EQ(err("render:\n  zfar_m: 0.01\n"), "world.yaml:2: render.zfar_m: must be > znear_m");
  EXPECT_EQ(err("imu: {preset: cheap}"), "world.yaml:1: imu.preset: must be one of none, realistic, read 'cheap'");
  EXPECT_EQ(err("timestep_ns: 1ms\ninitial_T_W_B: {t: [0, 0]}\n"),
            "world.yaml:2: initial_T_W_B.t: expected a list of 3 numbers, read '[0, 0]'");
  // A world's printed options read back the same.
  sim::WorldOptions w;
  w.radars.push_back(sim::WorldOptions::default_radar());
  w.radars[1].name = "rear";
  const sim::WorldOptions back = sim::WorldOptions::from_yaml(YAML::Load(w.to_yaml()));
  EXPECT_EQ(back.to_yaml(), w.to_yaml());
  EXPECT_EQ(back.radars.size(), 2u);
}

TEST(OptionsSim, ManifestAndStartsReportFileLineAndKeyPath) {
  const auto dir = twist::test::temp_dir("options_manifest");
  auto manifest_error = [&](const std::string& text) {
    return twist::test::config_error(text, [](const auto& file) { gen::read_manifest(file); });
  };
  EXPECT_EQ(manifest_error("sequences:\n  - {name: a, duration: 2}\n").rfind(":2: sequences[0].duration: renamed: use duration_ns", 0), 0u)
      << manifest_error("sequences:\n  - {name: a, duration: 2}\n");
  EXPECT_EQ(manifest_error("sequences:\n  - {name: a}\n  - {name: a}\n"), ":3: sequences[1].name: duplicate name 'a'");
  EXPECT_EQ(manifest_error("sequences:\n  - {scene: room}\n"), ":2: sequences[0].name: a sequence needs a name");
  EXPECT_EQ(manifest_error("out: x\n"), ":1: sequences: a manifest needs a list 'sequences'");
  std::ofstream(dir / "starts.yaml") << "room:\n  default: {pos: [0, 0], yaw_deg: 0}\n";
  try {
    gen::scene_start(dir.string(), "room", "flip");
    ADD_FAILURE() << "a 2-D start was accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), (dir / "starts.yaml").string() + ":2: room.default.pos: expected a list of 3 numbers, read '[0, 0]'");
  }
}

TEST(OptionsSim, GeneratorPrintReadPrintIsIdentical) {
  gen::GenOptions o;
  o.noise = "realistic";
  o.duration_ns = 200'000'000;
  o.profile = "spin";
  o.sampling.lambda_px = 0.25;
  o.radars = {{"front", Pose{}, 0.0, 0.0},
              {"side", Pose{Quat(Eigen::AngleAxisd(1.0, Vec3::UnitZ())), Vec3(0.1, -0.3, 0.05)}, 0.013, -0.04}};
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
  ASSERT_EQ(back.radars.size(), 2u);
  EXPECT_EQ(back.radars[1].name, "side");
  EXPECT_EQ(back.radars[1].T_B_S.t, o.radars[1].T_B_S.t);
  EXPECT_EQ(back.radars[1].T_B_S.q.coeffs(), o.radars[1].T_B_S.q.coeffs());
  EXPECT_EQ(back.radars[1].doppler_scale, 0.013);
  EXPECT_EQ(back.radars[1].doppler_bias, -0.04);
  EXPECT_EQ(gen::radar_options(back, 1).to_yaml(), gen::radar_options(o, 1).to_yaml());
}

}  // namespace
}  // namespace twist
