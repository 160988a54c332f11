// LIBS: twist_events
// Throughput of the event front-end: events/s through SAE update, budgeted plane fits and the
// angular solve, on a DAVIS346-sized stream played at 10 M events/s (the sensor's peak), and
// the cost of each piece alone. Run on one core:
//   build/bin/bench_event_frontend --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "fixtures.h"
#include "twist/est/event_frontend.h"
#include "twist/frames.h"

using namespace twist;
using namespace twist::est;

namespace {

constexpr int kW = 346, kH = 260;

// A texture of sharp-edged discs (one per 14 px cell) on grey.
double texture(double x, double y) {
  auto hash = [](std::int64_t i, std::int64_t j, int k) {
    std::uint64_t h = static_cast<std::uint64_t>(i) * 0x9E3779B97F4A7C15ull ^
                      static_cast<std::uint64_t>(j) * 0xC2B2AE3D27D4EB4Full ^ static_cast<std::uint64_t>(k);
    h ^= h >> 33;
    h *= 0xff51afd7ed558ccdull;
    h ^= h >> 33;
    return static_cast<double>(h >> 11) * (1.0 / 9007199254740992.0);
  };
  const double cell = 14.0;
  const auto ci = static_cast<std::int64_t>(std::floor(x / cell));
  const auto cj = static_cast<std::int64_t>(std::floor(y / cell));
  double I = 0.5;
  for (std::int64_t i = ci - 1; i <= ci + 1; ++i)
    for (std::int64_t j = cj - 1; j <= cj + 1; ++j) {
      const double cx = (i + 0.5 + 0.6 * (hash(i, j, 0) - 0.5)) * cell;
      const double cy = (j + 0.5 + 0.6 * (hash(i, j, 1) - 0.5)) * cell;
      const double r = (0.25 + 0.2 * hash(i, j, 2)) * cell;
      const double a = std::clamp(r - std::hypot(x - cx, y - cy) + 0.5, 0.0, 1.0);
      I += a * a * (3 - 2 * a) * (0.1 + 0.8 * hash(i, j, 3) - I);
    }
  return I;
}

// The texture turning about the image centre and drifting (a fast hand-held motion, about
// 600 px/s at the borders), rendered into events by log-intensity crossings; then the clock
// is scaled so that the stream runs at `rate` events/s. Computed once.
const std::vector<Event>& stream(double rate) {
  static std::vector<Event> base;
  if (base.empty()) {
    const double dt = 2.5e-4, dur = 0.05, C = 0.15, spin = 3.0;
    int steps = 0;
    while ((steps + 1) * dt <= dur) ++steps;
    base = test::crossing_events(kW, kH, dt, steps, C, [&](double t, std::vector<double>& L) {
      const double c = std::cos(spin * t), s = std::sin(spin * t);
      for (int y = 0; y < kH; ++y)
        for (int x = 0; x < kW; ++x) {
          const double u = x - 0.5 * kW, v = y - 0.5 * kH;
          L[static_cast<std::size_t>(y * kW + x)] = std::log(0.02 + texture(c * u - s * v + 200 * t, s * u + c * v - 80 * t));
        }
    });
  }
  static std::vector<Event> scaled;
  static double scaled_rate = 0;
  if (scaled_rate != rate) {
    scaled = base;
    const double span = ns_to_s(base.back().t - base.front().t);
    const double k = static_cast<double>(base.size()) / (span * rate);  // time compression
    for (auto& e : scaled) e.t = static_cast<TimeNs>(static_cast<double>(e.t - base.front().t) * k);
    scaled_rate = rate;
  }
  return scaled;
}

CameraCalibration davis346() {
  CameraCalibration c;
  c.width = kW;
  c.height = kH;
  c.fx = c.fy = 260;
  c.cx = 0.5 * (kW - 1);
  c.cy = 0.5 * (kH - 1);
  c.distortion.model = "radtan";
  c.distortion.coeffs = {-0.3, 0.1, 0.0, 0.0, 0.0};
  return c;
}

// The whole front-end at 10 M events/s: arg 0 = fits per slice, arg 1 = output rate (Hz).
void BM_FrontEnd(benchmark::State& state) {
  const auto& ev = stream(1e7);
  EventFrontEndOptions o;
  o.fits_per_slice = static_cast<int>(state.range(0));
  o.output_rate_hz = static_cast<double>(state.range(1));
  std::size_t estimates = 0;
  for (auto _ : state) {
    state.PauseTiming();
    EventFrontEnd fe(davis346(), o);  // builds the undistortion table: not timed
    state.ResumeTiming();
    fe.add_events(ev);
    fe.flush();
    estimates = fe.take_estimates().size();
    benchmark::DoNotOptimize(estimates);
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * ev.size()));
  state.counters["estimates"] = static_cast<double>(estimates);
  state.counters["events"] = static_cast<double>(ev.size());
}
BENCHMARK(BM_FrontEnd)->Args({1500, 500})->Args({3000, 500})->Args({1500, 1000})->Args({500, 200})
    ->Unit(benchmark::kMillisecond);

void BM_SaeUpdate(benchmark::State& state) {
  const auto& ev = stream(1e7);
  Sae sae(kW, kH);
  for (auto _ : state) {
    sae.clear();
    for (const auto& e : ev) benchmark::DoNotOptimize(sae.add(e));
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * ev.size()));
}
BENCHMARK(BM_SaeUpdate)->Unit(benchmark::kMillisecond);

// One plane fit (arg: radius) around events of a warm SAE.
void BM_PlaneFit(benchmark::State& state) {
  const auto& ev = stream(1e7);
  Sae sae(kW, kH);
  const std::size_t half = ev.size() / 2;
  for (std::size_t i = 0; i < half; ++i) sae.add(ev[i]);
  PlaneFitOptions o;
  o.radius = static_cast<int>(state.range(0));
  std::size_t i = half / 2, ok = 0;
  for (auto _ : state) {
    ok += fit_normal_flow(sae, ev[i], o).has_value();
    if (++i == half) i = half / 2;
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["success"] = static_cast<double>(ok) / static_cast<double>(state.iterations());
}
BENCHMARK(BM_PlaneFit)->Arg(1)->Arg(2);

// The angular solve of one slice (arg 0: flows, arg 1: 1 with translation).
void BM_Solve(benchmark::State& state) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> ux(-0.6, 0.6), uy(-0.45, 0.45), ua(0, 2 * M_PI), u01(0, 1);
  std::normal_distribution<double> n01;
  const Vec3 w(0.5, -2.0, 0.7), v = state.range(1) ? Vec3(1.0, 0.2, -0.5) : Vec3::Zero();
  std::vector<FlowMeasurement> f;
  for (int i = 0; i < state.range(0); ++i) {
    FlowMeasurement m;
    m.patch = i / 6;
    m.x = Vec2(ux(rng), uy(rng));
    const Vec2 xdot = 0.7 * motion_A(m.x) * v + motion_B(m.x) * w;
    const double a = ua(rng);
    const Vec2 n(std::cos(a), std::sin(a));
    m.g = n / (n.dot(xdot) + (std::abs(n.dot(xdot)) < 0.3 ? 1.0 : 0.0));
    const double s = 0.03 * m.g.norm();
    m.cov_g = s * s * Mat2::Identity();
    m.g += s * Vec2(n01(rng), n01(rng));
    if (u01(rng) < 0.2) m.g = Vec2(n01(rng), n01(rng));
    f.push_back(m);
  }
  const AngularSolveOptions o;
  for (auto _ : state) benchmark::DoNotOptimize(solve_rotation_normal_flow(f, v, o));
  state.SetItemsProcessed(state.iterations() * state.range(0));
}
BENCHMARK(BM_Solve)->Args({500, 0})->Args({1500, 0})->Args({1500, 1})->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
