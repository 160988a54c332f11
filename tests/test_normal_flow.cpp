// LIBS: twist_events
// LABELS: unit
// The robust local plane fit on the SAE: exact planes, an edge rendered into events, timestamp
// noise against the reported covariance, stale / outlying neighbours, and refusals.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <deque>
#include <random>

#include "fixtures.h"
#include "twist/est/normal_flow.h"

using namespace twist;
using namespace twist::est;

namespace {

constexpr auto ev = test::make_event;

SaeOptions no_refractory() {
  SaeOptions o;
  o.refractory_ns = 0;
  o.window_ns = 1'000'000'000;
  return o;
}

// Fills an SAE with t = t0 + a x + b y (integer ns per pixel: exact in double).
void fill_plane(Sae& s, TimeNs t0, TimeNs a_ns, TimeNs b_ns, int p) {
  std::vector<Event> e;
  for (int y = 0; y < s.height(); ++y)
    for (int x = 0; x < s.width(); ++x) e.push_back(ev(t0 + a_ns * x + b_ns * y, x, y, p));
  std::sort(e.begin(), e.end(), [](const Event& l, const Event& r) { return l.t < r.t; });
  for (const auto& q : e) s.add(q);
}

}  // namespace

TEST(NormalFlow, ExactPlaneGivesItsNormalFlow) {
  // a = 2 ms/px, b = -0.5 ms/px: normal flow g / |g|^2, speed 1 / |g|.
  for (int radius : {1, 2}) {
    for (auto method : {PlaneFitOptions::Method::kRansac, PlaneFitOptions::Method::kTrim}) {
      Sae s(20, 20, no_refractory());
      fill_plane(s, 1000000000, 2000000, -500000, 1);
      PlaneFitOptions o;
      o.radius = radius;
      o.method = method;
      const Vec2 g(2e-3, -0.5e-3);
      // The latest event of the surface is at (19, 0); fit around an interior pixel whose
      // neighbours are all recorded, at its own time.
      const Event c = ev(1000000000 + 2000000 * 10 - 500000 * 10, 10, 10, 1);
      FitStatus st;
      const auto f = fit_normal_flow(s, c, o, &st);
      ASSERT_TRUE(f) << to_string(st);
      EXPECT_LT((f->g - g).norm(), 1e-9 * g.norm());
      EXPECT_NEAR(f->speed(), 1.0 / g.norm(), 1e-9 / g.norm());
      EXPECT_LT((f->flow() - g / g.squaredNorm()).norm(), 1e-9 / g.norm());
      EXPECT_LT((f->direction() - g.normalized()).norm(), 1e-9);
      EXPECT_EQ(f->support, (2 * radius + 1) * (2 * radius + 1));
      EXPECT_LT(f->residual_rms, 1e-15);
    }
  }
}

TEST(NormalFlow, MovingEdgeRenderedIntoEventsGivesItsNormalSpeed) {
  // A blurred straight edge moves at v along n. Every pixel sees its log intensity fall
  // through several contrast thresholds (a burst of events per pixel, the real sensor's
  // behaviour); per-pixel threshold mismatch jitters them. The SAE keeps each burst's onset
  // (refractory period longer than a burst) and fits wait until the edge has passed (2 px),
  // as the front-end does. The normal speed must come out within 1%.
  const double v = 300.0;  // px/s
  const double th = 0.6;   // direction of motion (rad)
  const Vec2 n(std::cos(th), std::sin(th));
  const int W = 60, H = 60;
  const double C = 0.15, sigma_C = 0.03 * 0.15;  // contrast threshold and its mismatch
  const double lo = 0.1, hi = 0.9, width = 1.2;  // intensity levels, edge blur (px)
  auto logI = [&](double u) { return std::log(lo + (hi - lo) / (1.0 + std::exp(-u / width))); };
  std::mt19937 rng(11);
  std::normal_distribution<double> mis(0.0, sigma_C);
  std::vector<Event> events;
  for (int y = 0; y < H; ++y) {
    for (int x = 0; x < W; ++x) {
      // u = n.p - v t + u0: the pixel starts on the bright side and darkens.
      const double u_start = n.dot(Vec2(x, y)) + 8.0;
      const double Cp = C + mis(rng);
      double level = logI(u_start);
      // Bisection for each crossing of level - k Cp (logI increases with u).
      for (int k = 0; k < 40; ++k) {
        level -= Cp;
        if (level <= logI(-50.0)) break;
        double a = -50.0, b = u_start;
        for (int it = 0; it < 80; ++it) {
          const double m = 0.5 * (a + b);
          (logI(m) > level ? b : a) = m;
        }
        const double t = (u_start - 0.5 * (a + b)) / v;
        events.push_back(ev(s_to_ns(t), x, y, -1));
      }
    }
  }
  std::sort(events.begin(), events.end(), [](const Event& a, const Event& b) { return a.t < b.t; });
  ASSERT_GT(events.size(), static_cast<std::size_t>(4 * W * H));  // bursts, not single events

  SaeOptions so;
  so.window_ns = 1'000'000'000;
  so.refractory_ns = s_to_ns(12.0 / v);  // longer than a burst (the edge's log profile spans < 12 px)
  Sae sae(W, H, so);
  PlaneFitOptions po;
  const TimeNs delay = s_to_ns(2.0 / v);
  std::deque<Event> pending;
  std::vector<double> speeds, angles;
  for (const Event& e : events) {
    if (sae.add(e) && e.x >= 3 && e.y >= 3 && e.x < W - 3 && e.y < H - 3) pending.push_back(e);
    while (!pending.empty() && pending.front().t + delay <= e.t) {
      const auto f = fit_normal_flow(sae, pending.front(), po);
      pending.pop_front();
      if (!f) continue;
      speeds.push_back(f->speed());
      const Vec2 d = f->direction();
      angles.push_back(std::atan2(n.x() * d.y() - n.y() * d.x(), n.dot(d)));  // signed
    }
  }
  ASSERT_GT(speeds.size(), static_cast<std::size_t>(W * H / 2));
  std::nth_element(speeds.begin(), speeds.begin() + speeds.size() / 2, speeds.end());
  EXPECT_NEAR(speeds[speeds.size() / 2], v, 0.01 * v);
  // The direction is unbiased: its mean error is zero within 4 standard errors.
  double mean = 0, var = 0;
  for (double a : angles) mean += a;
  mean /= angles.size();
  for (double a : angles) var += (a - mean) * (a - mean);
  var /= angles.size() - 1;
  EXPECT_LT(std::abs(mean), 4.0 * std::sqrt(var / angles.size()));
}

TEST(NormalFlow, TimestampNoiseMatchesTheReportedCovariance) {
  // Gaussian timestamp noise sigma on an exact plane: g - g_true ~ N(0, cov_g) when the
  // prior states that noise (sigma0 = sigma, heavy prior weight), so the normalised error
  // (NEES) is chi-square with 2 dof: mean 2, standard error 2 / sqrt(N).
  const double sigma = 1e-4;
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0.0, sigma);
  const Vec2 g(1.5e-3, 0.8e-3);
  PlaneFitOptions o;
  o.radius = 2;
  o.prior_sigma_ns = s_to_ns(sigma);
  o.prior_dof = 1e6;
  o.threshold_ns = s_to_ns(8 * sigma);  // no inlier is lost to the threshold
  o.threshold_px = 0.0;
  const int N = 3000;
  double nees = 0, worst = 0;
  for (int k = 0; k < N; ++k) {
    double dx[25], dy[25], tau[25];
    int m = 0;
    for (int y = -2; y <= 2; ++y)
      for (int x = -2; x <= 2; ++x) {
        dx[m] = x;
        dy[m] = y;
        tau[m] = g.x() * x + g.y() * y + noise(rng);
        ++m;
      }
    // Point 0 is the event: put the centre first.
    std::swap(dx[0], dx[12]);
    std::swap(dy[0], dy[12]);
    std::swap(tau[0], tau[12]);
    const auto f = fit_plane_points(dx, dy, tau, m, o);
    ASSERT_TRUE(f);
    const Vec2 e = f->g - g;
    const double q = e.dot(f->cov_g.inverse() * e);
    nees += q;
    worst = std::max(worst, q);
  }
  nees /= N;
  EXPECT_NEAR(nees, 2.0, 4.0 * 2.0 / std::sqrt(N));
  EXPECT_LT(worst, 2 * 13.8);  // chi2(2) beyond 13.8 has probability 1e-3 per fit
}

TEST(NormalFlow, StaleAndOutlyingNeighboursAreRejected) {
  // An exact plane with 30% of the neighbours replaced by stale stamps (an older edge) or
  // by ones that fired again later: RANSAC finds the plane exactly and leaves them out of
  // the support. Outlying means beyond the inlier threshold (0.2 ms + 0.5 px |g| = 1.3 ms
  // here); closer ones are indistinguishable from noise by any fit.
  const Vec2 g(-1e-3, 2e-3);
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> stale(-0.02, -0.003), later(0.003, 0.01);
  for (int radius : {1, 2}) {
    PlaneFitOptions o;
    o.radius = radius;
    const int side = 2 * radius + 1, m = side * side;
    const int n_out = radius == 1 ? 2 : 7;  // 22% of 9, 28% of 25 (the event stays an inlier)
    for (int trial = 0; trial < 200; ++trial) {
      double dx[25], dy[25], tau[25];
      int k = 0;
      dx[0] = dy[0] = tau[0] = 0;
      k = 1;
      for (int y = -radius; y <= radius; ++y)
        for (int x = -radius; x <= radius; ++x) {
          if (!x && !y) continue;
          dx[k] = x;
          dy[k] = y;
          tau[k] = g.x() * x + g.y() * y;
          ++k;
        }
      std::vector<int> idx(m - 1);
      for (int i = 0; i < m - 1; ++i) idx[i] = i + 1;
      std::shuffle(idx.begin(), idx.end(), rng);
      for (int i = 0; i < n_out; ++i) tau[idx[i]] += (i % 2 ? stale(rng) : later(rng));
      FitStatus st;
      const auto f = fit_plane_points(dx, dy, tau, m, o, &st);
      ASSERT_TRUE(f) << to_string(st) << " radius " << radius << " trial " << trial;
      EXPECT_LT((f->g - g).norm(), 1e-9 * g.norm()) << "radius " << radius << " trial " << trial;
      EXPECT_EQ(f->support, m - n_out);
    }
  }
}

TEST(NormalFlow, OutOfWindowNeighboursAreNotUsed) {
  // The same plane, with the left column much older than the window: it is not offered.
  SaeOptions so = no_refractory();
  so.window_ns = 5'000'000;
  Sae s(10, 10, so);
  std::vector<Event> e;
  for (int y = 0; y < 10; ++y) e.push_back(ev(1000000, 4, y, 1));  // 1 ms: stale at 10 ms
  for (int y = 0; y < 10; ++y)
    for (int x = 5; x < 10; ++x) e.push_back(ev(10000000 + 1000000 * (x - 5) + 200000 * y, x, y, 1));
  std::sort(e.begin(), e.end(), [](const Event& a, const Event& b) { return a.t < b.t; });
  for (const auto& q : e) s.add(q);
  const Event c = ev(10000000 + 200000 * 5, 5, 5, 1);
  const auto f = fit_normal_flow(s, c, PlaneFitOptions());
  ASSERT_TRUE(f);
  EXPECT_EQ(f->candidates, 6);
  EXPECT_LT((f->g - Vec2(1e-3, 2e-4)).norm(), 1e-12);
}

TEST(NormalFlow, BadNeighbourhoodsAreRefusedWithTheReason) {
  PlaneFitOptions o;
  FitStatus st;
  // Outside the sensor.
  Sae s(10, 10, no_refractory());
  EXPECT_FALSE(fit_normal_flow(s, ev(0, 10, 3, 1), o, &st));
  EXPECT_EQ(st, FitStatus::kOutside);
  // A lone event.
  s.add(ev(100, 5, 5, 1));
  EXPECT_FALSE(fit_normal_flow(s, ev(100, 5, 5, 1), o, &st));
  EXPECT_EQ(st, FitStatus::kTooFewPoints);
  // The other polarity's surface is not used.
  for (int x = 0; x < 10; ++x)
    for (int y = 0; y < 10; ++y) s.add(ev(200 + 1000 * x, x, y, -1));
  EXPECT_FALSE(fit_normal_flow(s, ev(100, 5, 5, 1), o, &st));
  EXPECT_EQ(st, FitStatus::kTooFewPoints);
  // Collinear points (one row).
  {
    double dx[] = {0, 1, 2, -1, -2, 3}, dy[] = {0, 0, 0, 0, 0, 0}, tau[] = {0, 1e-3, 2e-3, -1e-3, -2e-3, 3e-3};
    for (auto m : {PlaneFitOptions::Method::kRansac, PlaneFitOptions::Method::kTrim}) {
      o.method = m;
      EXPECT_FALSE(fit_plane_points(dx, dy, tau, 6, o, &st));
      EXPECT_EQ(st, FitStatus::kDegenerate);
    }
    o.method = PlaneFitOptions::Method::kRansac;
  }
  // Flicker: the whole neighbourhood at once (a flat surface, infinitely fast).
  Sae f(10, 10, no_refractory());
  for (int x = 0; x < 10; ++x)
    for (int y = 0; y < 10; ++y) f.add(ev(5000, x, y, 1));
  EXPECT_FALSE(fit_normal_flow(f, ev(5000, 5, 5, 1), o, &st));
  EXPECT_EQ(st, FitStatus::kTooFast);
  // A surface far too slow (0.7 s per pixel, 1.4 px/s) is stale, not motion: 5 px wide, so
  // that its stamps span less than the SAE's 2 s horizon.
  Sae w(5, 10, no_refractory());
  {
    SaeOptions so = no_refractory();
    so.window_ns = Sae::kHorizonNs;
    w = Sae(5, 10, so);
  }
  fill_plane(w, 0, 700000000, 0, 1);
  EXPECT_FALSE(fit_normal_flow(w, ev(2100000000, 3, 5, 1), o, &st));
  EXPECT_EQ(st, FitStatus::kTooSlow);
  // Random stamps: no plane has the support.
  double dx[9], dy[9], tau[9];
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(-0.02, 0.0);
  int k = 0;
  for (int y = -1; y <= 1; ++y)
    for (int x = -1; x <= 1; ++x) {
      dx[k] = x;
      dy[k] = y;
      tau[k] = k ? u(rng) : 0.0;
      ++k;
    }
  std::swap(dx[0], dx[4]);
  std::swap(dy[0], dy[4]);
  std::swap(tau[0], tau[4]);
  tau[0] = 0;
  EXPECT_FALSE(fit_plane_points(dx, dy, tau, 9, o, &st));
  EXPECT_EQ(st, FitStatus::kTooFewInliers);
}
