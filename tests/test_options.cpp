// LIBS: twist_options twist_pipeline
// LABELS: unit
// The options toolkit: reading, checks, the error form "file:line: key.path: problem", time
// units, printing that reads back.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "twist/io/options.h"
#include "twist/error.h"
#include "twist/est/pipeline.h"
#include "twist/est/radar_multi.h"
#include "test_util.h"

namespace twist::io {
namespace {

enum class Mode { kFast, kSlow };

struct Inner {
  double gain = 0.5;      // unitless
  TimeNs window_ns = 30'000'000;
};

struct Outer {
  int count = 3;
  bool on = true;
  std::uint64_t seed = 7;
  Mode mode = Mode::kSlow;
  std::string name = "a b";
  double lo = 1.0, hi = 2.0;
  Inner inner;

  static const Fields<Outer>& fields();
};

const Fields<Inner>& inner_fields() {
  static const Fields<Inner> f = Fields<Inner>()
      .value("gain", &Inner::gain, "", "a gain", in(0, 1, "(]"))
      .time("window_ns", &Inner::window_ns, "a window", gt(0));
  return f;
}

const Fields<Outer>& Outer::fields() {
  static const Fields<Outer> f = Fields<Outer>()
      .value("count", &Outer::count, "", "how many", ge(1))
      .value("on", &Outer::on, "", "switch")
      .value("seed", &Outer::seed, "", "seed")
      .choice("mode", &Outer::mode, {{"fast", Mode::kFast}, {"slow", Mode::kSlow}}, "speed")
      .value("name", &Outer::name, "", "a name")
      .value("lo", &Outer::lo, "m", "lower")
      .value("hi", &Outer::hi, "m", "upper")
      .section("inner", &Outer::inner, inner_fields(), "nested")
      .rule("lo", [](const Outer& o) { return o.lo <= o.hi; }, "must not exceed hi")
      .renamed("old_count", "use count");
  return f;
}

std::string error_of(const std::string& yaml) {
  Outer o;
  try {
    Outer::fields().read(YAML::Load(yaml), o, "c.yaml", "root");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(Options, ReadsOverDefaults) {
  Outer o;
  Outer::fields().read(YAML::Load("count: 5\ninner: {window_ns: 20ms}\nmode: fast\n"), o, "c.yaml", "");
  EXPECT_EQ(o.count, 5);
  EXPECT_EQ(o.inner.window_ns, 20'000'000);
  EXPECT_EQ(o.inner.gain, 0.5);
  EXPECT_EQ(o.mode, Mode::kFast);
  EXPECT_TRUE(o.on);
}

TEST(Options, ErrorsNameFileLineAndKeyPath) {
  EXPECT_EQ(error_of("count: 2\nbogus: 3\n"),
            "c.yaml:2: root.bogus: unknown key (known: count, on, seed, mode, name, lo, hi, inner)");
  EXPECT_EQ(error_of("inner:\n  bogus: 3\n"), "c.yaml:2: root.inner.bogus: unknown key (known: gain, window_ns)");
  EXPECT_EQ(error_of("count: many\n"), "c.yaml:1: root.count: expected an integer, read 'many'");
  EXPECT_EQ(error_of("count: 0\n"), "c.yaml:1: root.count: must be >= 1, read 0");
  EXPECT_EQ(error_of("\ninner: {gain: 0}\n"), "c.yaml:2: root.inner.gain: must be in (0, 1], read 0");
  EXPECT_EQ(error_of("mode: medium\n"), "c.yaml:1: root.mode: must be one of fast, slow, read 'medium'");
  EXPECT_EQ(error_of("lo: 3\n"), "c.yaml:1: root.lo: must not exceed hi");
  EXPECT_EQ(error_of("seed: -1\n"), "c.yaml:1: root.seed: expected a non-negative integer, read '-1'");
  EXPECT_EQ(error_of("on: maybe\n"), "c.yaml:1: root.on: expected true or false, read 'maybe'");
  EXPECT_EQ(error_of("inner: 3\n"), "c.yaml:1: root.inner: expected a map of options");
  EXPECT_EQ(error_of("old_count: 3\n"), "c.yaml:1: root.old_count: renamed: use count");
  EXPECT_EQ(error_of("inner: {window_s: 0.03}\n"),
            "c.yaml:1: root.inner.window_s: renamed: use window_ns (nanoseconds, or e.g. 30ms)");
  EXPECT_EQ(error_of("inner: {window_ns: 1.5}\n"),
            "c.yaml:1: root.inner.window_ns: expected a time in ns (an integer, or with a unit: 30ms, 0.5s), read '1.5'");
}

TEST(Options, TimeUnits) {
  TimeNs t = 0;
  ASSERT_TRUE(parse_time_ns("30ms", t));
  EXPECT_EQ(t, 30'000'000);
  ASSERT_TRUE(parse_time_ns("0.5s", t));
  EXPECT_EQ(t, 500'000'000);
  ASSERT_TRUE(parse_time_ns("250us", t));
  EXPECT_EQ(t, 250'000);
  ASSERT_TRUE(parse_time_ns("40ns", t));
  EXPECT_EQ(t, 40);
  ASSERT_TRUE(parse_time_ns("-12", t));
  EXPECT_EQ(t, -12);
  ASSERT_TRUE(parse_time_ns("2.0e7", t));
  EXPECT_EQ(t, 20'000'000);
  ASSERT_TRUE(parse_time_ns("0.03 s", t));
  EXPECT_EQ(t, 30'000'000);
  EXPECT_FALSE(parse_time_ns("1.5ns", t));
  EXPECT_FALSE(parse_time_ns("fast", t));
  EXPECT_FALSE(parse_time_ns("10h", t));
  EXPECT_FALSE(parse_time_ns("1e30", t));
  EXPECT_FALSE(parse_time_ns("", t));
  // Seconds for the maths: the correctly rounded quotient, the same double as the literal.
  EXPECT_EQ(30'000'000 / 1e9, 0.03);
}

TEST(Options, PrintReadsBackToTheSameText) {
  Outer o;
  o.count = 9;
  o.lo = 0.1;
  o.hi = 1.0 / 3.0;
  o.seed = 18446744073709551615ull;
  o.name = "x: y";
  o.inner.window_ns = 1;
  o.inner.gain = 1e-300;
  std::ostringstream a;
  Outer::fields().print(a, o);
  Outer back;
  Outer::fields().read(YAML::Load(a.str()), back, "p.yaml", "");
  std::ostringstream b;
  Outer::fields().print(b, back);
  EXPECT_EQ(a.str(), b.str());
  EXPECT_EQ(back.hi, 1.0 / 3.0);
  EXPECT_EQ(back.name, "x: y");
  EXPECT_EQ(back.seed, o.seed);
  EXPECT_NE(a.str().find("window_ns: 1  # a window [ns]"), std::string::npos) << a.str();
  EXPECT_NE(a.str().find("mode: slow  # speed (fast, slow)"), std::string::npos) << a.str();
}

TEST(Options, ProblemOfOptionsMadeInCode) {
  Outer o;
  EXPECT_EQ(Outer::fields().problem(o, "root"), "");
  o.inner.window_ns = 0;
  EXPECT_EQ(Outer::fields().problem(o, "root"), "root.inner.window_ns: must be > 0, is 0");
  EXPECT_THROW(check_options(Outer::fields(), o, "root"), InputError);
}

TEST(Options, NumberText) {
  EXPECT_EQ(number_text(0.1), "0.1");
  EXPECT_EQ(number_text(1e-12), "1e-12");
  EXPECT_EQ(number_text(2.0), "2");
  EXPECT_EQ(number_text(std::int64_t{-5}), "-5");
  for (double v : {0.1, 1.0 / 3.0, 2e-4, 1e308}) EXPECT_EQ(std::stod(number_text(v)), v);
}

// Each section of the estimator's config: a bad key, a bad value and a wrong type, each reported
// as file:line: key.path: problem.
std::string estimator_error(const std::string& yaml) {
  return twist::test::config_error(yaml, [](const auto& file) { est::EstimatorOptions::from_yaml_file(file); });
}

TEST(Options, EstimatorSectionsReportFileLineAndKeyPath) {
  struct Case {
    const char* yaml;
    const char* error;
  };
  const Case cases[] = {
      {"pipeline:\n  bogus: 3\n", ":2: pipeline.bogus: unknown key (known: use_radar, "},
      {"pipeline:\n  event_chunk: 0\n", ":2: pipeline.event_chunk: must be >= 1, read 0"},
      {"pipeline:\n  use_radar: yes please\n", ":2: pipeline.use_radar: expected true or false, read 'yes please'"},
      {"radar: {bogus: 3}\n", ":1: radar.bogus: unknown key (known: inlier_sigma, "},
      {"radar: {inlier_sigma: -3}\n", ":1: radar.inlier_sigma: must be > 0, read -3"},
      {"radar:\n  loss: l1\n", ":2: radar.loss: must be one of none, huber, cauchy, read 'l1'"},
      {"radar:\n  max_iterations: many\n", ":2: radar.max_iterations: expected an integer, read 'many'"},
      {"radar:\n  min_iterations: 50\n  max_iterations: 10\n", ":3: radar.max_iterations: must be >= min_iterations"},
      {"events:\n  bogus: 3\n", ":2: events.bogus: unknown key (known: route, "},
      {"events:\n  output_rate_hz: -5\n", ":2: events.output_rate_hz: must be in (0, 100000], read -5"},
      {"events:\n  fits_per_slice: many\n", ":2: events.fits_per_slice: expected an integer, read 'many'"},
      {"events:\n  fit_delay_s: 0.004\n", ":2: events.fit_delay_s: renamed: use fit_delay_ns (nanoseconds, or e.g. 30ms)"},
      {"events:\n  sae:\n    bogus: 3\n", ":3: events.sae.bogus: unknown key (known: window_ns, "},
      {"events:\n  sae:\n    window_ns: 0\n", ":3: events.sae.window_ns: must be in (0, 2000000000], read 0"},
      {"events:\n  sae:\n    window_ns: fast\n", ":3: events.sae.window_ns: expected a time in ns"},
      {"events:\n  sae:\n    window_s: 0.03\n", ":3: events.sae.window_s: renamed: use window_ns (nanoseconds, or e.g. 30ms)"},
      {"events:\n  plane: {bogus: 1}\n", ":2: events.plane.bogus: unknown key (known: radius, "},
      {"events:\n  plane: {radius: 3}\n", ":2: events.plane.radius: must be in [1, 2], read 3"},
      {"events:\n  plane: {threshold_px: [1]}\n", ":2: events.plane.threshold_px: expected a number, read '[1]'"},
      {"events:\n  solver: {bogus: 1}\n", ":2: events.solver.bogus: unknown key (known: loss, "},
      {"events:\n  solver: {min_flows: 2}\n", ":2: events.solver.min_flows: must be >= 3, read 2"},
      {"events:\n  solver: {robust_scale: 7}\n", ":2: events.solver.robust_scale: expected true or false, read '7'"},
      {"smoother: {bogus: 3}\n", ":1: smoother.bogus: unknown key (known: knot_spacing_ns, "},
      {"smoother:\n  knot_spacing_ns: 5\n", ":2: smoother.knot_spacing_ns: must be in [1000000, 10000000000], read 5"},
      {"smoother:\n  window_knots: 2.5\n", ":2: smoother.window_knots: expected an integer, read '2.5'"},
      {"smoother:\n  knot_spacing_ns: 0.5s\n", ":2: smoother.max_gap_ns: must exceed two knot spacings"},
      {"radr: {x: 1}\n", ":1: radr: unknown key (known: preset, pipeline, radar, events, smoother, mount_yaw)"},
      {"events: [1, 2]\n", ":1: events: expected a map of options"},
      {"preset: car\n", ":1: preset: must be one of agile, vehicle, read 'car'"},
  };
  for (const auto& c : cases) {
    const std::string e = estimator_error(c.yaml);
    EXPECT_EQ(e.rfind(c.error, 0), 0u) << c.yaml << " gave " << e;
  }
}

// `preset: vehicle` starts from EstimatorOptions::vehicle(); keys written beside it override it.
TEST(Options, EstimatorPresets) {
  const auto file = twist::test::temp_dir("preset") / "c.yaml";
  std::ofstream(file) << "smoother: {jerk_noise_linear: 5}\npreset: vehicle\n";
  const auto o = est::EstimatorOptions::from_yaml_file(file);
  const auto v = est::EstimatorOptions::vehicle();
  EXPECT_EQ(o.smoother.jerk_noise_angular, v.smoother.jerk_noise_angular);
  EXPECT_EQ(o.smoother.jerk_noise_angular, 10.0);
  EXPECT_EQ(o.radar_velocity_error, 0.02);
  EXPECT_EQ(o.smoother.jerk_noise_linear, 5.0);
  EXPECT_EQ(o.smoother.loss, est::EstimatorOptions{}.smoother.loss);
  std::ofstream(file) << "preset: agile\n";
  const auto a = est::EstimatorOptions::from_yaml_file(file);
  EXPECT_EQ(a.smoother.jerk_noise_angular, est::EstimatorOptions{}.smoother.jerk_noise_angular);
  EXPECT_EQ(a.radar_velocity_error, 0.0);
}

TEST(Options, BodyVelocitySection) {
  auto err = [](const char* yaml) {
    try {
      est::BodyVelocityOptions::from_yaml(YAML::Load(yaml), "m.yaml");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(err("rank_tol: 1"), "m.yaml:1: body_velocity.rank_tol: unknown key (known: rank_tolerance, observable_tolerance)");
  EXPECT_EQ(err("rank_tolerance: 2"), "m.yaml:1: body_velocity.rank_tolerance: must be in (0, 1), read 2");
  EXPECT_EQ(err("rank_tolerance: x"), "m.yaml:1: body_velocity.rank_tolerance: expected a number, read 'x'");
}

TEST(Options, EstimatorPrintReadPrintIsIdentical) {
  est::EstimatorOptions o;
  o.use_events = false;
  o.events.sae.window_ns = 30'000'000;
  o.events.plane.method = est::PlaneFitOptions::Method::kTrim;
  o.smoother.loss = est::SmootherLoss::kHuber;
  o.smoother.function_tolerance = 1.0 / 3.0;
  o.radar.min_sample_det = 0.1;
  std::ostringstream a;
  o.print(a);
  const auto file = twist::test::temp_dir("twist_test_options_print") / "config.yaml";
  std::ofstream(file) << a.str();
  const auto back = est::EstimatorOptions::from_yaml_file(file);
  std::ostringstream b;
  back.print(b);
  EXPECT_EQ(a.str(), b.str());
  EXPECT_EQ(back.smoother.function_tolerance, 1.0 / 3.0);
  EXPECT_EQ(back.events.sae.window_ns, 30'000'000);
  EXPECT_FALSE(back.use_events);
  // Options made in code are checked by the same table.
  o.radar.inlier_sigma = -1;
  EXPECT_EQ(o.radar.validate(), "radar.inlier_sigma: must be > 0, is -1");
}

}  // namespace
}  // namespace twist::io
