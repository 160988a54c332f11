// LIBS: twist_events
// LABELS: unit
// The streaming event front-end on events rendered from a textured wall seen by a moving,
// distorted camera (exact motion, so every estimate is checked against the truth), with and
// without a radar velocity, chunked streaming, the output rate, the fit budget, bounded
// memory, options and refusals.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <deque>
#include <random>
#include <sstream>

#include "fixtures.h"
#include "twist/error.h"
#include "twist/est/event_frontend.h"

using namespace twist;
using namespace twist::est;

namespace {

Mat3 exp_so3(const Vec3& th) {
  const double a = th.norm();
  if (a < 1e-12) return Mat3::Identity() + skew(th);
  return Eigen::AngleAxisd(a, th / a).toRotationMatrix();
}

// Body motion of constant twist (v_B, w_B) from T_W_B(0): R(t) = R0 exp(t [w]x),
// p(t) = p0 + R0 V(t w) v t with V = I + (1 - cos a) / a^2 [th]x + (a - sin a) / a^3 [th]x^2.
struct Motion {
  Vec3 v_B = Vec3::Zero(), w_B = Vec3::Zero();
  Mat3 R0 = Mat3::Identity();
  Vec3 p0 = Vec3::Zero();
  void at(double t, Mat3& R, Vec3& p) const {
    const Vec3 th = w_B * t;
    const double a = th.norm();
    const Mat3 K = skew(th);
    Mat3 V = Mat3::Identity();
    if (a > 1e-9) V += (1 - std::cos(a)) / (a * a) * K + (a - std::sin(a)) / (a * a * a) * K * K;
    R = R0 * exp_so3(th);
    p = p0 + R0 * V * v_B * t;
  }
};

CameraCalibration test_camera(const Pose& T_B_C) {
  CameraCalibration c;
  c.width = 160;
  c.height = 120;
  c.fx = 140;
  c.fy = 140;
  c.cx = 79.5;
  c.cy = 59.5;
  c.distortion.model = "radtan";
  c.distortion.coeffs = {-0.2, 0.05, 0.0005, -0.0003, 0.0};
  c.T_B_S = T_B_C;
  c.time_offset_ns = 0;
  return c;
}

// A wall texture of sharp-edged discs (random centre, radius and grey level in each 12 cm
// cell; edges blurred over 4 mm, under half a pixel) on a mid-grey background: edges of every
// orientation, as a real scene has. Smooth textures would not do: an SAE stamp is the crossing
// of a pixel's own reference level, and on a gentle slope those levels differ from pixel to
// pixel, so the surface would not be the edge's wavefront.
struct DiscWall {
  double cell = 0.12, edge = 0.004;
  std::uint32_t seed = 1;
  static double hash(std::int64_t i, std::int64_t j, std::uint32_t seed, int k) {
    std::uint64_t h = static_cast<std::uint64_t>(i) * 0x9E3779B97F4A7C15ull ^
                      static_cast<std::uint64_t>(j) * 0xC2B2AE3D27D4EB4Full ^
                      (static_cast<std::uint64_t>(seed) << 32) ^ static_cast<std::uint64_t>(k);
    h ^= h >> 33;
    h *= 0xff51afd7ed558ccdull;
    h ^= h >> 33;
    h *= 0xc4ceb9fe1a85ec53ull;
    h ^= h >> 33;
    return static_cast<double>(h >> 11) * (1.0 / 9007199254740992.0);
  }
  double operator()(const Vec2& q) const {
    const auto ci = static_cast<std::int64_t>(std::floor(q.x() / cell));
    const auto cj = static_cast<std::int64_t>(std::floor(q.y() / cell));
    double I = 0.5;
    for (std::int64_t i = ci - 1; i <= ci + 1; ++i) {
      for (std::int64_t j = cj - 1; j <= cj + 1; ++j) {
        const Vec2 c((i + 0.5 + 0.6 * (hash(i, j, seed, 0) - 0.5)) * cell,
                     (j + 0.5 + 0.6 * (hash(i, j, seed, 1) - 0.5)) * cell);
        const double r = (0.25 + 0.2 * hash(i, j, seed, 2)) * cell;
        const double a = std::clamp((r - (q - c).norm()) / edge + 0.5, 0.0, 1.0);
        const double level = 0.1 + 0.8 * hash(i, j, seed, 3);
        I += a * a * (3 - 2 * a) * (level - I);  // smoothstep blend
      }
    }
    return I;
  }
};

// Events of the disc wall z_W = depth seen by the camera on the body: log intensity sampled
// every dt per pixel, linearly interpolated, one event per crossing of the pixel's reference
// by +-C (the ESIM model).
std::vector<Event> render(const CameraCalibration& calib, const Motion& m, double depth,
                          double duration, std::uint32_t seed, double C = 0.15) {
  const CameraModel cam(calib);
  const UndistortionTable table(cam);
  DiscWall wall;
  wall.seed = seed;
  const Mat3 R_BC = calib.T_B_S.R();
  const Vec3 t_BC = calib.T_B_S.t;
  const int W = calib.width, H = calib.height;
  std::vector<Vec3> ray(static_cast<std::size_t>(W * H));
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const Vec2 xn = table.normalised(x, y);
      ray[static_cast<std::size_t>(y * W + x)] = Vec3(xn.x(), xn.y(), 1.0);
    }
  const double dt = 1e-4;
  const int steps = static_cast<int>(duration / dt);
  return test::crossing_events(W, H, dt, steps, C, [&](double t, std::vector<double>& L) {
    Mat3 R_WB;
    Vec3 p_WB;
    m.at(t, R_WB, p_WB);
    const Mat3 R_WC = R_WB * R_BC;
    const Vec3 c = p_WB + R_WB * t_BC;
    for (std::size_t i = 0; i < ray.size(); ++i) {
      const Vec3 d = R_WC * ray[i];
      L[i] = std::log(0.02 + wall((c + ((depth - c.z()) / d.z()) * d).head<2>()));
    }
  }, 1000000000);
}

// The camera's mount on the body: turned, and (for the translation tests) offset.
Pose mount(bool offset) {
  Pose T;
  T.q = Quat(Eigen::AngleAxisd(0.3, Vec3(0.2, 1.0, -0.4).normalized()));
  T.t = offset ? Vec3(0.05, -0.12, 0.2) : Vec3::Zero();
  return T;
}

// The body starts so that the camera looks at the wall (R_WC(0) = I) from the origin.
Motion body_motion(const Pose& T_B_C, const Vec3& w_B, const Vec3& v_B) {
  Motion m;
  m.w_B = w_B;
  m.v_B = v_B;
  m.R0 = T_B_C.R().transpose();
  m.p0 = -(m.R0 * T_B_C.t);
  return m;
}

constexpr TimeNs kT0 = 1000000000;  // the renders' first stamp

struct Stats {
  double mean_err = 0, max_err = 0, mean_nees = 0;
  int n = 0;
};

// Estimates after a warm-up of 10 ms (the SAE fills, the speed-adapted times settle).
Stats compare(const std::vector<VectorEstimate>& est, const Vec3& w_B) {
  Stats s;
  for (const auto& e : est) {
    if (e.t < kT0 + 10000000) continue;
    const Vec3 d = e.value - w_B;
    s.mean_err += d.norm();
    s.max_err = std::max(s.max_err, d.norm());
    s.mean_nees += d.dot(e.cov.inverse() * d);
    ++s.n;
  }
  if (s.n) {
    s.mean_err /= s.n;
    s.mean_nees /= s.n;
  }
  return s;
}

// Renders shared by the tests (each takes a second or two).
const Vec3 kRotW(0.8, -1.6, 0.9);
const std::vector<Event>& rotation_events() {
  static const std::vector<Event> ev =
      render(test_camera(mount(false)), body_motion(mount(false), kRotW, Vec3::Zero()), 1.5, 0.06, 1);
  return ev;
}
const Vec3 kTrW(0.3, -0.7, 0.4), kTrV(0.9, -0.4, 0.5);
const std::vector<Event>& translation_events() {
  static const std::vector<Event> ev =
      render(test_camera(mount(true)), body_motion(mount(true), kTrW, kTrV), 1.2, 0.06, 2);
  return ev;
}

}  // namespace

TEST(EventFrontEnd, PureRotationWithoutRadar) {
  const auto calib = test_camera(mount(false));
  const auto& events = rotation_events();
  ASSERT_GT(events.size(), 50000u);
  EventFrontEnd fe(calib, EventFrontEndOptions());
  fe.add_events(events);
  fe.flush();
  const auto est = fe.take_estimates();
  const Stats s = compare(est, kRotW);
  std::cout << "pure rotation: " << s.n << " estimates, mean error " << s.mean_err << " rad/s, max "
            << s.max_err << ", mean NEES " << s.mean_nees << "; fits " << fe.stats().fits_ok << "/"
            << fe.stats().fits_attempted << " of " << events.size() << " events\n";
  ASSERT_GE(s.n, 18);
  EXPECT_LT(s.mean_err, 0.02 * kRotW.norm());
  EXPECT_LT(s.max_err, 0.05 * kRotW.norm());
}

// The consistency scale multiplies each covariance by max(1, lambda), lambda from the second
// differences of disjoint solves; with constant motion those differences are pure estimation
// error, so the scaled NEES must come near its 3 degrees of freedom from above, and the
// estimates themselves must not change.
TEST(EventFrontEnd, ConsistencyScaleBringsTheNeesToItsDegreesOfFreedom) {
  const auto calib = test_camera(mount(false));
  const auto& events = rotation_events();
  EventFrontEndOptions off_o, on_o;
  off_o.consistency_scale = false;
  on_o.consistency_time_constant_ns = 50'000'000;  // the fixture is short: 40 ms to settle
  EventFrontEnd off(calib, off_o), on(calib, on_o);
  off.add_events(events);
  on.add_events(events);
  off.flush();
  on.flush();
  const auto a = off.take_estimates(), b = on.take_estimates();
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t k = 0; k < a.size(); ++k) {
    EXPECT_EQ(a[k].value, b[k].value);
    const double s = b[k].cov(0, 0) / a[k].cov(0, 0);
    EXPECT_GE(s, 1.0 - 1e-12);
    EXPECT_LT((b[k].cov - s * a[k].cov).norm(), 1e-9 * b[k].cov.norm());
  }
  const Stats sa = compare(a, kRotW), sb = compare(b, kRotW);
  std::cout << "NEES " << sa.mean_nees << " unscaled, " << sb.mean_nees << " scaled (last scale "
            << on.stats().covariance_scale << ")\n";
  EXPECT_LE(sb.mean_nees, sa.mean_nees);
  EXPECT_LT(std::abs(sb.mean_nees - 3.0), std::abs(sa.mean_nees - 3.0) + 1e-9);
}

TEST(EventFrontEnd, TranslationWithRadarVelocityAndLeverArm) {
  const Pose T_B_C = mount(true);
  const auto calib = test_camera(T_B_C);
  const auto& events = translation_events();
  auto run = [&](bool radar) {
    EventFrontEnd fe(calib, EventFrontEndOptions());
    // The radar's v_B at 20 Hz, fed as the stream goes (chunks of 1 ms).
    std::size_t i = 0;
    for (TimeNs t = kT0; i < events.size(); t += 1000000) {
      if (radar && (t - kT0) % 50000000 == 0) fe.set_linear_velocity(t, kTrV);
      std::size_t j = i;
      while (j < events.size() && events[j].t < t + 1000000) ++j;
      fe.add_events(events.data() + i, j - i);
      i = j;
    }
    fe.flush();
    const auto est = fe.take_estimates();
    return compare(est, kTrW);
  };
  const Stats with = run(true), without = run(false);
  std::cout << "translation: with radar mean error " << with.mean_err << " (NEES " << with.mean_nees
            << ", " << with.n << " estimates), without " << without.mean_err << "\n";
  ASSERT_GE(with.n, 15);
  EXPECT_LT(with.mean_err, 0.05 * kTrW.norm());
  EXPECT_GT(without.mean_err, 5.0 * with.mean_err);
}

TEST(EventFrontEnd, EpipolarRouteNeedsTheRadar) {
  const auto calib = test_camera(mount(true));
  const auto& events = translation_events();
  EventFrontEndOptions o = EventFrontEndOptions();
  o.route = EventFrontEndOptions::Route::kEpipolar;
  o.patch_size_px = 10;  // the small test sensor holds too few 30 px patches for 30 full flows
  EventFrontEnd with(calib, o), without(calib, o);
  with.set_linear_velocity(kT0, kTrV);
  with.add_events(events);
  without.add_events(events);
  with.flush();
  without.flush();
  const Stats s = compare(with.take_estimates(), kTrW);
  std::cout << "epipolar route: " << s.n << " estimates, mean error " << s.mean_err << "\n";
  // Patches of 10 px rarely hold two flows with distinct normals in one slice: fewer, noisier
  // estimates than the general route, but they exist and are near the truth.
  EXPECT_GE(s.n, 5);
  EXPECT_LT(s.mean_err, 0.25 * kTrW.norm());
  EXPECT_TRUE(without.take_estimates().empty());
  EXPECT_NE(without.stats().last_refusal.find("min_speed"), std::string::npos)
      << without.stats().last_refusal;
}

TEST(EventFrontEnd, ChunkingDoesNotChangeTheEstimates) {
  const auto calib = test_camera(mount(false));
  const auto& events = rotation_events();
  EventFrontEnd one(calib), many(calib);
  one.add_events(events);
  one.flush();
  std::mt19937 rng(3);
  std::uniform_int_distribution<std::size_t> len(0, 5000);
  std::vector<VectorEstimate> got;
  for (std::size_t i = 0; i < events.size();) {
    const std::size_t n = std::min(len(rng), events.size() - i);
    many.add_events(events.data() + i, n);
    i += n;
    const auto part = many.take_estimates();  // taking them as they come changes nothing
    got.insert(got.end(), part.begin(), part.end());
  }
  many.flush();
  const auto rest = many.take_estimates();
  got.insert(got.end(), rest.begin(), rest.end());
  const auto a = one.take_estimates();
  const auto& b = got;
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t k = 0; k < a.size(); ++k) {
    EXPECT_EQ(a[k].t, b[k].t);
    EXPECT_EQ(a[k].value, b[k].value);
    EXPECT_EQ(a[k].cov, b[k].cov);
  }
}

// The solve thread only moves the solves: fed the same stream (translation, radar velocities
// set between chunks, estimates taken as they come), it must give the inline estimates and
// counts exactly, whatever the threads' timing.
TEST(EventFrontEnd, SolveThreadGivesTheInlineEstimatesBitForBit) {
  const auto calib = test_camera(mount(true));
  const auto& events = translation_events();
  auto run = [&](bool thread, std::vector<VectorEstimate>& got) {
    EventFrontEndOptions o;
    o.solve_thread = thread;
    EventFrontEnd fe(calib, o);
    std::mt19937 rng(5);
    std::uniform_int_distribution<std::size_t> len(0, 20000);
    TimeNs next_v = kT0;
    for (std::size_t i = 0; i < events.size();) {
      if (events[i].t >= next_v) {
        fe.set_linear_velocity(events[i].t, kTrV);
        next_v += 50'000'000;
      }
      std::size_t n = std::min(len(rng), events.size() - i);
      while (n > 1 && events[i + n - 1].t >= next_v) --n;  // the velocity lands on time
      fe.add_events(events.data() + i, n);
      i += n;
      if (rng() % 3 == 0) {
        const auto part = fe.take_estimates();
        got.insert(got.end(), part.begin(), part.end());
      }
    }
    fe.flush();
    const auto rest = fe.take_estimates();
    got.insert(got.end(), rest.begin(), rest.end());
    return fe.stats();
  };
  std::vector<VectorEstimate> a, b;
  const EventFrontEndStats sa = run(false, a), sb = run(true, b);
  ASSERT_GE(a.size(), 15u);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t k = 0; k < a.size(); ++k) {
    EXPECT_EQ(a[k].t, b[k].t);
    EXPECT_EQ(a[k].value, b[k].value);
    EXPECT_EQ(a[k].cov, b[k].cov);
  }
  EXPECT_EQ(sa.estimates, sb.estimates);
  EXPECT_EQ(sa.slices, sb.slices);
  EXPECT_EQ(sa.warm_starts_kept, sb.warm_starts_kept);
  EXPECT_EQ(sa.still_estimates, sb.still_estimates);
  EXPECT_EQ(sa.fits_ok, sb.fits_ok);
  EXPECT_EQ(sa.last_refusal, sb.last_refusal);
  const Stats s = compare(b, kTrW);  // and they are the estimates of the motion
  EXPECT_LT(s.mean_err, 0.05 * kTrW.norm());
}

TEST(EventFrontEnd, OutputRateBudgetAndTimeOffset) {
  auto calib = test_camera(mount(false));
  calib.time_offset_ns = 2500;  // camera stamps + 2.5 us = body clock
  const auto& events = rotation_events();
  for (double rate : {250.0, 1000.0}) {
    EventFrontEndOptions o;
    o.output_rate_hz = rate;
    o.fits_per_slice = 200;
    o.solve_slices = 1;  // stamps at slice centres (a window's centre is its middle slice's)
    EventFrontEnd fe(calib, o);
    fe.add_events(events);
    fe.flush();
    const auto est = fe.take_estimates();
    ASSERT_GE(est.size(), 5u) << rate;
    const TimeNs period = s_to_ns(1.0 / rate);
    for (std::size_t k = 0; k < est.size(); ++k) {
      // Slice centres on the grid of the period, shifted by the offset.
      EXPECT_EQ((est[k].t - 2500 - period / 2) % period, 0) << rate;
      if (k) {
        EXPECT_EQ((est[k].t - est[k - 1].t) % period, 0) << rate;
      }
    }
    // The budget bounds the fits: 200 per slice at most.
    EXPECT_LE(fe.stats().fits_attempted + fe.stats().fits_dropped_at_end,
              200u * (fe.stats().slices + 1));
    EXPECT_EQ(fe.stats().events, events.size());
  }
}

TEST(EventFrontEnd, MemoryStaysBoundedOnALongStream) {
  // 2 s of the rotation render played back 33 times end to end (the SAE sees a jump at each
  // seam, which costs a few slices): the buffered flows and events stay bounded throughout.
  const auto calib = test_camera(mount(false));
  const auto& base = rotation_events();
  EventFrontEndOptions o;
  o.fits_per_slice = 300;
  EventFrontEnd fe(calib, o);
  std::size_t worst = 0, estimates = 0;
  std::vector<Event> chunk;
  for (int rep = 0; rep < 33; ++rep) {
    chunk = base;
    for (auto& e : chunk) e.t += rep * 60000000LL;
    for (std::size_t i = 0; i < chunk.size(); i += 4096) {
      fe.add_events(chunk.data() + i, std::min<std::size_t>(4096, chunk.size() - i));
      worst = std::max(worst, fe.buffered());
      estimates += fe.take_estimates().size();
    }
  }
  fe.flush();
  std::cout << "long stream: " << estimates << " estimates, at most " << worst << " buffered\n";
  EXPECT_GT(estimates, 600u);
  // Flows of the slices still waiting for the delay (10 ms at most: 5 slices) and the window,
  // plus the events chosen for fits in that time: a few budgets.
  EXPECT_LT(worst, static_cast<std::size_t>(10 * o.fits_per_slice));
}

// Background activity: Poisson events at `rate` (events/s) over the sensor in [t0, t1), any
// pixel and polarity, merged into `ev` in time order.
void add_noise(std::vector<Event>& ev, TimeNs t0, TimeNs t1, double rate, int W, int H, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::exponential_distribution<double> gap(rate);
  std::uniform_int_distribution<int> ux(0, W - 1), uy(0, H - 1), up(0, 1);
  for (double t = ns_to_s(t0) + gap(rng); t < ns_to_s(t1); t += gap(rng))
    ev.push_back(test::make_event(s_to_ns(t), ux(rng), uy(rng), up(rng) ? 1 : -1));
  std::stable_sort(ev.begin(), ev.end(), [](const Event& a, const Event& b) { return a.t < b.t; });
}

// A rotation of `rate` for 60 ms (the 0.5 rad/s case slows to rest, the 5 rad/s one turns to a
// blank view), then 60 ms with no motion: background activity only, as throughout.
std::vector<Event> then_quiet(double rate, TimeNs lead_in, std::uint32_t seed) {
  const auto calib = test_camera(mount(false));
  const Vec3 w = kRotW.normalized() * rate;
  std::vector<Event> ev = render(calib, body_motion(mount(false), w, Vec3::Zero()), 1.5, 0.06, seed);
  for (Event& e : ev) e.t += lead_in;
  add_noise(ev, kT0, kT0 + lead_in + 120'000'000, 20000.0, calib.width, calib.height, seed + 7);
  return ev;
}

// Quiet after slow motion: every slice of the still phase is written as exactly w = 0, its sigma
// the event-count bound safety (n + 3 sqrt(n) + 3) / (K T) of the header (recomputed here from the
// events and the front-end's own solves); nothing is written after fast motion (the quiet of a
// view that turned blank says nothing) nor with the option off. Output stays in time order.
TEST(EventFrontEnd, QuietViewAfterSlowMotionIsStillWithTheEventBound) {
  const auto calib = test_camera(mount(false));
  const auto slow = then_quiet(0.5, 0, 11);
  EventFrontEnd fe(calib);
  fe.add_events(slow);
  fe.flush();
  const auto est = fe.take_estimates();
  const EventStillOptions so;
  const double T = 3 * 0.002;  // solve_slices slices of 1 / 500 Hz
  // K as the front-end measures it: events per second per rad/s of its last 64 textured solves
  // (those straddling the end of the motion count fewer events per radian: conservative).
  std::deque<double> k;
  int still = 0, moving_ok = 0;
  for (std::size_t i = 0; i < est.size(); ++i) {
    if (i) {
      EXPECT_GT(est[i].t, est[i - 1].t);
    }
    const double rate = est[i].value.norm();
    const TimeNs a = est[i].t - 3000000, b = est[i].t + 3000000;  // the solve's window
    const auto n = static_cast<double>(std::count_if(slow.begin(), slow.end(), [&](const Event& e) { return e.t >= a && e.t < b; }));
    if (rate != 0.0) {
      EXPECT_LT(est[i].t, kT0 + 70'000'000);  // solves only while motion is in the window
      if (est[i].t > kT0 + 10'000'000 && est[i].t < kT0 + 57'000'000 && std::abs(rate - 0.5) < 0.1) ++moving_ok;
      if (rate >= so.texture_rate) k.push_back(n / T / rate);
      if (k.size() > static_cast<std::size_t>(so.texture_solves)) k.pop_front();
      continue;
    }
    EXPECT_GE(est[i].t, kT0 + 57'000'000) << "still while the view moves";
    ++still;
    const double sigma = std::sqrt(est[i].cov(0, 0));
    EXPECT_EQ(est[i].cov, Mat3::Identity() * sigma * sigma);
    const double k_min = *std::min_element(k.begin(), k.end());
    const double bound = std::max(so.min_sigma, so.safety * (n + 3 * std::sqrt(n) + 3) / (k_min * T));
    EXPECT_NEAR(sigma, bound, 1e-9 * bound) << "n = " << n;
    EXPECT_LT(sigma, so.entry_rate);
  }
  std::cout << "slow then quiet: " << moving_ok << " moving estimates within 0.1 rad/s, " << still
            << " still estimates, sigma " << (still ? std::sqrt(est.back().cov(0, 0)) : nan()) << " rad/s\n";
  EXPECT_GE(moving_ok, 20);  // of the 23 slices from 10 to 57 ms
  EXPECT_GE(still, 20);     // of the 25 slices from 70 to 120 ms
  EXPECT_EQ(fe.stats().still_estimates,
            static_cast<std::uint64_t>(std::count_if(est.begin(), est.end(), [](const VectorEstimate& e) { return e.value.norm() == 0.0; })));

  // Fast motion, then quiet: no still estimate.
  EventFrontEnd fast(calib);
  fast.add_events(then_quiet(5.0, 0, 12));
  fast.flush();
  for (const auto& e : fast.take_estimates()) {
    EXPECT_NE(e.value.norm(), 0.0) << "at " << e.t;
  }
  EXPECT_EQ(fast.stats().still_estimates, 0u);

  // Off: nothing but solves.
  EventFrontEndOptions off;
  off.still.enabled = false;
  EventFrontEnd none(calib, off);
  none.add_events(slow);
  none.flush();
  EXPECT_EQ(none.stats().still_estimates, 0u);
  for (const auto& e : none.take_estimates()) {
    EXPECT_LT(e.t, kT0 + 70'000'000);
  }
}

// A start at rest: 40 ms of background activity before slow motion. The quiet run before the
// first textured solve is written once that solve gives K, before it and in time order.
TEST(EventFrontEnd, StartAtRestIsBackfilledOnceTheTextureIsSeen) {
  const auto calib = test_camera(mount(false));
  const TimeNs lead = 40'000'000;
  const auto ev = then_quiet(0.5, lead, 13);
  EventFrontEnd fe(calib);
  fe.add_events(ev);
  fe.flush();
  const auto est = fe.take_estimates();
  int early = 0;
  for (std::size_t i = 0; i < est.size(); ++i) {
    if (i) {
      EXPECT_GT(est[i].t, est[i - 1].t);
    }
    if (est[i].t < kT0 + lead - 5'000'000) {
      EXPECT_EQ(est[i].value.norm(), 0.0) << "at " << est[i].t;
      ++early;
    }
  }
  EXPECT_GE(early, 15);  // of the 17 slices before the motion's first 5 ms
}

TEST(EventFrontEnd, BadInputIsRefusedWithTheReason) {
  const auto calib = test_camera(mount(false));
  auto expect_error = [](auto&& fn, const std::string& what) {
    try {
      fn();
      FAIL() << "accepted: " << what;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  Event a, b;
  a.t = 2000;
  a.x = 10;
  a.y = 10;
  b = a;
  b.t = 1000;
  expect_error([&] {
    EventFrontEnd fe(calib);
    fe.add_events(&a, 1);
    fe.add_events(&b, 1);
  }, "time goes back");
  expect_error([&] {
    EventFrontEnd fe(calib);
    Event c = a;
    c.x = 160;
    fe.add_events(&c, 1);
  }, "outside the 160 x 120 sensor");
  expect_error([&] {
    EventFrontEnd fe(calib);
    fe.add_events(&a, 1);
    fe.flush();
    fe.add_events(&a, 1);
  }, "after flush");
  expect_error([&] {
    EventFrontEnd fe(calib);
    fe.set_linear_velocity(0, Vec3(nan(), 0, 0));
  }, "not finite");
  expect_error([&] {
    auto c = calib;
    c.fx = 0;
    EventFrontEnd fe(c);
  }, "focal");
  expect_error([&] {
    auto c = calib;
    c.T_B_S.q.coeffs() << 0.5, 0.5, 0.5, 0.9;
    EventFrontEnd fe(c);
  }, "unit quaternion");
  expect_error([&] { EventFrontEndOptions::from_yaml(YAML::Load("{output_rate_hz: 500, plan: {}}")); },
               "plan");
  expect_error([&] { EventFrontEndOptions::from_yaml(YAML::Load("{plane: {radius: 3}}")); },
               "plane.radius");
  expect_error([&] { EventFrontEndOptions::from_yaml(YAML::Load("{route: fast}")); }, "route");
  expect_error([&] { EventFrontEndOptions::from_yaml(YAML::Load("{solver: {loss: l1}}")); },
               "solver.loss");
  expect_error([&] { EventFrontEndOptions::from_yaml(YAML::Load("{output_rate_hz: -5}")); },
               "output_rate_hz");
  expect_error([&] { EventFrontEndOptions::from_yaml(YAML::Load("{fits_per_slice: many}")); },
               "fits_per_slice");
  // An empty stream gives nothing and no error.
  EventFrontEnd fe(calib);
  fe.add_events(nullptr, 0);
  fe.flush();
  EXPECT_TRUE(fe.take_estimates().empty());
}

TEST(EventFrontEnd, OptionsPrintAndLoadBack) {
  EventFrontEndOptions o;
  o.route = EventFrontEndOptions::Route::kEpipolar;
  o.output_rate_hz = 800;
  o.plane.radius = 2;
  o.plane.method = PlaneFitOptions::Method::kTrim;
  o.solver.loss = AngularSolveOptions::Loss::kHuber;
  o.sae.adaptive = true;
  std::ostringstream a;
  o.print(a);
  const auto back = EventFrontEndOptions::from_yaml(YAML::Load(a.str()));
  std::ostringstream b;
  back.print(b);
  EXPECT_EQ(a.str(), b.str());
  EXPECT_EQ(back.route, EventFrontEndOptions::Route::kEpipolar);
  EXPECT_EQ(back.plane.radius, 2);
  EXPECT_EQ(back.solver.loss, AngularSolveOptions::Loss::kHuber);
  // Missing keys keep their defaults.
  const auto d = EventFrontEndOptions::from_yaml(YAML::Load("{plane: {radius: 2}}"));
  EXPECT_EQ(d.output_rate_hz, EventFrontEndOptions().output_rate_hz);
  EXPECT_EQ(d.plane.support_needed(), 10);
}
