// LIBS: twist_pipeline
// LABELS: unit
// GyroNoiseTracker: the white noise of a gyro that states none, from its second differences.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "twist/est/gyro_noise.h"

using namespace twist;
using namespace twist::est;

TEST(GyroNoise, ExactRampHasNoNoise) {
  // A rate that changes linearly: every second difference is 0 (to rounding).
  GyroNoiseTracker t;
  for (int k = 0; k < 100; ++k) t.add(Vec3(0.1 + 0.01 * k, -2.0 + 0.003 * k, 5.0));
  for (int a = 0; a < 3; ++a) EXPECT_LT(t.sigma(a), 1e-12) << a;
}

TEST(GyroNoise, WhiteNoiseOnAManoeuvreIsFoundWithinItsSamplingError) {
  // Per-axis sigmas 0.001 / 0.0025 / 0.004 on a slow sine (a car's yaw at 100 Hz). The median of
  // 500 correlated |e| has a relative standard error of about 1.25 / sqrt(500 / 3) ~ 10%: 30% bounds.
  std::mt19937 rng(3);
  std::normal_distribution<double> N(0.0, 1.0);
  const Vec3 sd(0.001, 0.0025, 0.004);
  GyroNoiseTracker t;
  EXPECT_TRUE(std::isnan(t.sigma(0)));
  for (int k = 0; k < 2000; ++k) {
    const double s = 0.01 * k;
    t.add(Vec3(0.2 * std::sin(0.5 * s), 0.1 * std::cos(0.7 * s), 0.3 * std::sin(0.3 * s)) +
          sd.cwiseProduct(Vec3(N(rng), N(rng), N(rng))));
    if (k == 10) EXPECT_TRUE(std::isnan(t.sigma(1)));  // too few to say
  }
  for (int a = 0; a < 3; ++a) EXPECT_NEAR(t.sigma(a), sd[a], 0.3 * sd[a]) << a;
}

TEST(GyroNoise, SpikesBarelyMoveItAndSaturatedAxesBreakTheChain) {
  // 3% of the samples spiked by 1 rad/s: the median ignores them (each spike spoils three
  // second differences, 9% of them, which moves the median by about 0.12 sigma).
  std::mt19937 rng(4);
  std::normal_distribution<double> N(0.0, 1.0);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  GyroNoiseTracker t;
  for (int k = 0; k < 3000; ++k) {
    Vec3 y = 0.002 * Vec3(N(rng), N(rng), N(rng));
    if (U(rng) < 0.03) y.x() += 1.0;
    if (k % 50 == 0) y.z() = nan();  // saturated: no difference across it
    t.add(y);
  }
  EXPECT_NEAR(t.sigma(0), 0.002, 0.0006);
  EXPECT_NEAR(t.sigma(2), 0.002, 0.0006);
  EXPECT_TRUE(std::isfinite(t.sigma(2)));
  EXPECT_LT(t.count(2), t.count(1));  // the NaN samples broke chains of two
}
