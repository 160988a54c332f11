// LIBS: twist_events
// LABELS: unit
// The surface of active events: per pixel and polarity latest stamps, staleness, the
// refractory filter, the adaptive window and refusals.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <sstream>

#include "fixtures.h"
#include "twist/error.h"
#include "twist/est/sae.h"

using namespace twist;
using namespace twist::est;

namespace {
constexpr auto ev = test::make_event;
}  // namespace

TEST(Sae, KeepsLatestStampPerPixelAndPolarity) {
  SaeOptions o;
  o.refractory_ns = 0;
  Sae s(8, 6, o);
  EXPECT_EQ(s.at(3, 2, 1), Sae::kEmpty);
  EXPECT_TRUE(s.add(ev(1000, 3, 2, 1)));
  EXPECT_TRUE(s.add(ev(2000, 3, 2, -1)));
  EXPECT_TRUE(s.add(ev(3000, 3, 2, 1)));
  EXPECT_EQ(s.at(3, 2, 1), 3000);
  EXPECT_EQ(s.at(3, 2, -1), 2000);
  EXPECT_EQ(s.at(2, 3, 1), Sae::kEmpty);
  EXPECT_EQ(s.data(1)[2 * 8 + 3], 3000);
  // An older event never moves a pixel back in time (and is not recorded).
  EXPECT_FALSE(s.add(ev(2500, 3, 2, 1)));
  EXPECT_EQ(s.at(3, 2, 1), 3000);
  EXPECT_EQ(s.latest(), 3000);
}

TEST(Sae, FreshnessFollowsTheWindow) {
  SaeOptions o;
  o.window_ns = 10'000'000;
  Sae s(4, 4, o);
  EXPECT_EQ(s.window_ns(), 10000000);
  EXPECT_TRUE(s.fresh(0, 10000000));
  EXPECT_FALSE(s.fresh(0, 10000001));
  EXPECT_FALSE(s.fresh(Sae::kEmpty, 0));
}

TEST(Sae, RefractoryKeepsTheOnsetOfAnEdge) {
  SaeOptions o;
  o.refractory_ns = 2'000'000;
  Sae s(4, 4, o);
  EXPECT_TRUE(s.add(ev(1000000, 1, 1, 1)));
  EXPECT_FALSE(s.add(ev(2000000, 1, 1, 1)));  // 1 ms later: same edge, dropped
  EXPECT_TRUE(s.add(ev(2000000, 1, 1, -1)));  // the other polarity has its own surface
  EXPECT_EQ(s.at(1, 1, 1), 1000000);
  EXPECT_TRUE(s.add(ev(3000000, 1, 1, 1)));   // 2 ms later: a new edge
  EXPECT_EQ(s.at(1, 1, 1), 3000000);
  s.set_refractory_ns(0);
  EXPECT_TRUE(s.add(ev(3000001, 1, 1, 1)));
}

TEST(Sae, AdaptiveWindowHoldsTheRequestedEventsPerPixel) {
  // A constant rate r gives window = k W H / r exactly once the smoothing has settled.
  SaeOptions o;
  o.adaptive = true;
  o.events_per_pixel = 0.5;
  o.min_window_ns = 100'000;
  o.max_window_ns = 1'000'000'000;
  o.refractory_ns = 0;
  const int W = 100, H = 50;
  Sae s(W, H, o);
  const double rate = 1e6;  // events/s: one every microsecond
  for (int i = 0; i < 100000; ++i) s.add(ev(1000 * static_cast<TimeNs>(i), i % W, (i / W) % H, 1));
  EXPECT_NEAR(s.rate(), rate, 1e-3 * rate);
  EXPECT_NEAR(ns_to_s(s.window_ns()), 0.5 * W * H / rate, 1e-3 * 0.5 * W * H / rate);
  // A burst 10 times faster shrinks it by 10, down to the clamp.
  o.min_window_ns = 2'000'000;
  Sae c(W, H, o);
  for (int i = 0; i < 200000; ++i) c.add(ev(100 * static_cast<TimeNs>(i), i % W, (i / W) % H, 1));
  EXPECT_EQ(c.window_ns(), 2000000);
}

TEST(Sae, OutsideEventsAreIgnored) {
  Sae s(4, 3);
  EXPECT_FALSE(s.add(ev(1, 4, 0, 1)));
  EXPECT_FALSE(s.add(ev(1, 0, 3, 1)));
  EXPECT_EQ(s.latest(), Sae::kEmpty);
  s.add(ev(5, 1, 1, 1));
  s.clear();
  EXPECT_EQ(s.at(1, 1, 1), Sae::kEmpty);
}

TEST(Sae, BadSizesAndOptionsAreRefused) {
  EXPECT_THROW(Sae(0, 10), InputError);
  EXPECT_THROW(Sae(10, -1), InputError);
  SaeOptions o;
  o.window_ns = -1;
  EXPECT_THROW(Sae(10, 10, o), InputError);
  o = SaeOptions();
  o.min_window_ns = 100'000'000;
  o.max_window_ns = 10'000'000;
  EXPECT_THROW(o.validate(), InputError);
  try {
    SaeOptions::from_yaml(YAML::Load("{window_ns: 10ms, windw_ns: 3}"));
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("events.sae.windw_ns"), std::string::npos) << e.what();
  }
  try {
    SaeOptions::from_yaml(YAML::Load("{window_ns: fast}"));
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("events.sae.window_ns"), std::string::npos) << e.what();
  }
}

TEST(Sae, OptionsRoundTripThroughYaml) {
  SaeOptions o;
  o.window_ns = 20'000'000;
  o.adaptive = true;
  o.refractory_ns = 3'000'000;
  std::ostringstream a;
  o.print(a);
  const SaeOptions back = SaeOptions::from_yaml(YAML::Load(a.str()));
  std::ostringstream b;
  back.print(b);
  EXPECT_EQ(a.str(), b.str());
  EXPECT_TRUE(back.adaptive);
  EXPECT_EQ(back.refractory_ns, 3'000'000);
}
