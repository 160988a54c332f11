// LIBS: twist_options
// LABELS: unit
// The options toolkit: reading, checks, the error form "file:line: key.path: problem", time
// units, printing that reads back.
#include <gtest/gtest.h>

#include <sstream>

#include "twist/io/options.h"
#include "twist/error.h"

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

}  // namespace
}  // namespace twist::io
