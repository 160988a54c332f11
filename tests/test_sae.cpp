// LIBS: twist_events
// LABELS: unit
// The surface of active events: per pixel and polarity latest stamps, staleness, the
// refractory filter, the adaptive window and refusals.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <random>
#include <sstream>
#include <vector>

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
  EXPECT_EQ(s.stamp(s.cells(1)[2 * 8 + 3]), 3000);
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

// The 32-bit cells against 64-bit stamps kept here: a 12 s stream (five rebases) with random
// pixels, polarities, gaps of up to 3 s and, now and then, an event older than the pixel's own
// must give the same accept/drop verdict and, for every pixel, the same stamp while it is
// within kHorizonNs of the newest event (and empty beyond it).
TEST(Sae, CompactStampsMatchFullStampsAcrossRebases) {
  const int W = 7, H = 5;
  SaeOptions o;
  o.refractory_ns = 1'000'000;
  Sae s(W, H, o);
  std::vector<TimeNs> ref(2 * W * H, Sae::kEmpty);
  std::mt19937_64 rng(7);
  TimeNs t = -1'500'000'000;  // negative times are fine too
  TimeNs newest = Sae::kEmpty;
  int checked = 0;
  for (int i = 0; i < 200000; ++i) {
    const std::uint64_t r = rng();
    if (r % 50000 == 0) t += 3'000'000'000;  // a long gap: everything goes stale
    t += static_cast<TimeNs>(r % 120'000);
    TimeNs te = t;
    if (r % 97 == 0) te -= 5'000'000;  // an event older than its pixel's stamp, most likely
    // Most events on three columns, the rest anywhere: the rarely hit pixels keep their stamps
    // across the rebases.
    const int x = static_cast<int>((r >> 20) % ((r >> 50) % 100 == 0 ? W : 3)), y = static_cast<int>((r >> 30) % H);
    const int p = (r >> 40) & 1 ? 1 : -1;
    TimeNs& f = ref[static_cast<std::size_t>((p > 0 ? 0 : 1) * W * H + y * W + x)];
    bool want = true;
    if (newest != Sae::kEmpty && te < newest - Sae::kHorizonNs) want = false;  // beyond the horizon
    else if (f != Sae::kEmpty && f >= newest - Sae::kHorizonNs && te - f < o.refractory_ns) want = false;
    else if (f == Sae::kEmpty || f < newest - Sae::kHorizonNs || te > f) f = te;
    const bool got = s.add(ev(te, x, y, p));
    ASSERT_EQ(got, want) << "event " << i << " at " << te;
    newest = std::max(newest == Sae::kEmpty ? te : newest, te);
    if (i % 50 == 0) {
      for (int q : {1, -1})
        for (int yy = 0; yy < H; ++yy)
          for (int xx = 0; xx < W; ++xx) {
            const TimeNs fr = ref[static_cast<std::size_t>((q > 0 ? 0 : 1) * W * H + yy * W + xx)];
            const TimeNs at = s.at(xx, yy, q);
            if (fr != Sae::kEmpty && newest - fr <= Sae::kHorizonNs) {
              ASSERT_EQ(at, fr) << "pixel " << xx << "," << yy << " after event " << i;
              ++checked;
            } else if (at != Sae::kEmpty) {
              // Between the horizon and the next rebase a stale stamp may still be there: exact.
              ASSERT_EQ(at, fr);
            }
          }
    }
  }
  EXPECT_GT(checked, 1000);
}

TEST(Sae, WindowsBeyondTheHorizonAreRefused) {
  SaeOptions o;
  o.window_ns = Sae::kHorizonNs;
  EXPECT_NO_THROW(o.validate());
  o.window_ns = Sae::kHorizonNs + 1;
  EXPECT_THROW(o.validate(), InputError);
  o = SaeOptions();
  o.refractory_ns = 3'000'000'000;
  EXPECT_THROW(o.validate(), InputError);
  Sae s(4, 4);
  s.set_refractory_ns(10'000'000'000);
  EXPECT_EQ(s.refractory_ns(), Sae::kHorizonNs);
}
