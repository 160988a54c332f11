// LIBS: twist_backend
// The fixed-lag smoother at the rates: 20 Hz radar velocities, 500 Hz angular velocities,
// 20 ms knots. Time per update (50 ms of data added, then update()) on a warmed-up window, and
// the real-time factor of whole sequences (data duration / wall time), for the linear case and
// the nonlinear ones (clock offset, tight Doppler, tight normal flow), and the estimator's
// default (a Cauchy loss, solved by IRLS) with the camera and with one radar alone (then the
// pipeline adds a weak zero prior on w_B per knot, as here); and that default with a 200 Hz gyro
// (its bias a slow state), with the camera and with the radar alone; and that default with two
// radars, without and with a Doppler scale and bias state per radar (radar 1 reads 1% fast and
// 0.05 m/s high).
#include <benchmark/benchmark.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <random>

#include "twist/est/smoother.h"
#include "twist/frames.h"

using namespace twist;
using namespace twist::est;

namespace {

constexpr TimeNs kMs = 1'000'000;

Vec3 v_true(TimeNs tn) {
  const double t = ns_to_s(tn);
  return Vec3(4.0 + 2.0 * std::sin(2.1 * t), 1.5 * std::cos(1.3 * t + 0.4), 0.8 * std::sin(3.0 * t));
}
Vec3 w_true(TimeNs tn) {
  const double t = ns_to_s(tn);
  return Vec3(1.2 * std::sin(2.7 * t + 1.0), 0.9 * std::sin(1.9 * t), 1.5 * std::cos(2.3 * t));
}

enum Mode {
  kLinear = 0,
  kOffset = 1,
  kTightDoppler = 2,
  kTightFlow = 3,
  kRobust = 4,
  kRobustRadarOnly = 5,
  kRobustGyro = 6,
  kRobustRadarGyro = 7,
  kRobustTwoRadars = 8,
  kRobustDopplerErrors = 9
};

struct Feeder {
  Mode mode;
  std::mt19937 rng{1};
  std::normal_distribution<double> N{0.0, 1.0};
  std::uniform_real_distribution<double> U{-0.5, 0.5};
  std::vector<Pose> radars;
  TimeNs tr = 0, tc = 1'234'567, tf = 3'000'000, tg = 321'000;
  bool gyro() const { return mode == kRobustGyro || mode == kRobustRadarGyro; }
  bool camera() const { return mode != kRobustRadarOnly && mode != kRobustRadarGyro; }

  explicit Feeder(Mode m) : mode(m) {
    radars.push_back(Pose{Quat::Identity(), Vec3(0.4, 0.5, 0.0)});
    if (m == kOffset || m >= kRobustTwoRadars)
      radars.push_back(Pose{Quat(Eigen::AngleAxisd(0.5, Vec3::UnitZ())), Vec3(-0.4, -0.5, 0.3)});
  }

  // Adds every measurement stamped before t_end, in time order.
  void feed(FixedLagSmoother& s, TimeNs t_end) {
    constexpr TimeNs kNone = std::numeric_limits<TimeNs>::max();
    while (tr < t_end || (mode != kRobustRadarGyro && tc < t_end) || (mode == kTightFlow && tf < t_end) ||
           (gyro() && tg < t_end)) {
      const TimeNs next = std::min({tr, mode == kRobustRadarGyro ? kNone : tc, mode == kTightFlow ? tf : kNone,
                                    gyro() ? tg : kNone});
      if (gyro() && next == tg) {
        GyroMeasurement m;
        m.t = tg;
        m.w_S = w_true(tg) + Vec3(0.01, -0.02, 0.015) + 0.005 * Vec3(N(rng), N(rng), N(rng));
        m.cov = Mat3::Identity() * 2.5e-5;
        s.add(m);
        tg += 5 * kMs;
      } else if (next == tr) {
        for (std::size_t k = 0; k < radars.size(); ++k) add_radar(s, static_cast<int>(k));
        tr += 50 * kMs;
      } else if (next == tc && mode == kRobustRadarOnly) {
        // The pipeline's radar-only prior: w ~ N(0, 0.5^2 (1 s / dt)) once per 20 ms knot.
        AngularVelocityMeasurement m;
        m.t = tc;
        m.w_C = Vec3::Zero();
        m.cov = Mat3::Identity() * 0.25 * 50.0;
        s.add(m);
        tc += 20 * kMs;
      } else if (next == tc) {
        AngularVelocityMeasurement m;
        m.t = tc - (mode == kOffset ? 5 * kMs : 0);
        m.w_C = w_true(tc) + 0.01 * Vec3(N(rng), N(rng), N(rng));
        m.cov = Mat3::Identity() * 1e-4;
        s.add(m);
        tc += 2 * kMs;
      } else {
        add_patch(s);
        tf += 10 * kMs;
      }
    }
  }

  void add_radar(FixedLagSmoother& s, int k) {
    const Pose& T = radars[k];
    const Vec3 vS = sensor_velocity(T.R(), T.t, v_true(tr), w_true(tr));
    if (mode == kTightDoppler) {
      DopplerScanMeasurement d;
      d.t = tr;
      d.radar = k;
      d.T_B_S = T;
      d.sigma = {0.05};
      for (int i = 0; i < 60; ++i) {
        const Vec3 p(5.0 + 40.0 * (U(rng) + 0.5), 15.0 * N(rng), 3.0 * N(rng));
        d.points.push_back(p);
        d.doppler.push_back(-p.normalized().dot(vS) + 0.05 * N(rng));
      }
      s.add(d);
      return;
    }
    RadarVelocityMeasurement m;
    m.t = tr;
    m.radar = k;
    m.T_B_S = T;
    m.v_S = vS + 0.01 * Vec3(N(rng), N(rng), N(rng));
    m.bias_gain = Vec3(1.05, 0.03, -0.02);
    if (k == 1 && mode >= kRobustTwoRadars) m.v_S = 1.01 * vS - 0.05 * m.bias_gain + 0.01 * Vec3(N(rng), N(rng), N(rng));
    m.cov = Mat3::Identity() * 1e-4;
    s.add(m);
  }

  void add_patch(FixedLagSmoother& s) {
    NormalFlowPatchMeasurement m;
    m.t = tf;
    const Vec3 wc = w_true(tf), vc = v_true(tf);
    const double rho = 0.1 + 0.4 * (U(rng) + 0.5);
    const Vec2 c(U(rng), U(rng));
    for (int i = 0; i < 8; ++i) {
      NormalFlowObservation f;
      f.x = c + 0.02 * Vec2(U(rng), U(rng));
      const double x = f.x.x(), y = f.x.y();
      Eigen::Matrix<double, 2, 3> A, B;
      A << -1, 0, x, 0, -1, y;
      B << x * y, -(1 + x * x), y, 1 + y * y, -x * y, -x;
      const double a = 3.0 * N(rng);
      f.n = Vec2(std::cos(a), std::sin(a));
      f.sigma = 0.01;
      f.s = f.n.dot(rho * A * vc + B * wc) + 0.01 * N(rng);
      m.flows.push_back(f);
    }
    s.add(m);
  }
};

SmootherOptions options_for(Mode m, int window) {
  SmootherOptions o;
  o.window_knots = window;
  o.estimate_time_offsets = m == kOffset;
  o.tightly_coupled = m == kTightDoppler || m == kTightFlow;
  if (m == kTightDoppler || m >= kRobust) o.loss = SmootherLoss::kCauchy;
  o.estimate_doppler_scales = o.estimate_doppler_biases = m == kRobustDopplerErrors;
  return o;
}

// One update: 50 ms of new data (1 radar scan per radar, 25 angular velocities), update(),
// take_output(), on a window warmed up with 2 s of data.
void BM_SmootherUpdate(benchmark::State& state) {
  const Mode mode = static_cast<Mode>(state.range(0));
  FixedLagSmoother s(options_for(mode, static_cast<int>(state.range(1))));
  Feeder f(mode);
  TimeNs t = 2 * kNsPerS;
  f.feed(s, t);
  s.update();
  s.take_output();
  for (auto _ : state) {
    t += 50 * kMs;
    f.feed(s, t);
    s.update();
    benchmark::DoNotOptimize(s.take_output());
  }
  // kIsIterationInvariantRate: 0.05 s of data per iteration / seconds per iteration.
  state.counters["rt_factor"] = benchmark::Counter(0.05, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["solver_it"] = static_cast<double>(s.stats().solver_iterations) / static_cast<double>(s.stats().updates);
}
BENCHMARK(BM_SmootherUpdate)
    ->ArgNames({"mode", "window"})
    ->Args({kLinear, 10})
    ->Args({kLinear, 20})
    ->Args({kLinear, 40})
    ->Args({kOffset, 20})
    ->Args({kTightDoppler, 20})
    ->Args({kTightFlow, 20})
    ->Args({kRobust, 20})
    ->Args({kRobustRadarOnly, 20})
    ->Args({kRobustGyro, 20})
    ->Args({kRobustRadarGyro, 20})
    ->Args({kRobustTwoRadars, 20})
    ->Args({kRobustDopplerErrors, 20})
    ->Unit(benchmark::kMillisecond);

// A whole 10 s sequence end to end (adds, updates when due, outputs at 200 Hz, final flush):
// rt_factor = 10 s of data / wall time.
void BM_SmootherSequence(benchmark::State& state) {
  const Mode mode = static_cast<Mode>(state.range(0));
  for (auto _ : state) {
    FixedLagSmoother s(options_for(mode, 20));
    Feeder f(mode);
    std::size_t n = 0;
    for (TimeNs t = 0; t < 10 * kNsPerS; t += 10 * kMs) {
      f.feed(s, t);
      if (s.update_due()) s.update();
      n += s.take_output().size();
    }
    s.flush();
    n += s.take_output().size();
    benchmark::DoNotOptimize(n);
  }
  state.counters["rt_factor"] = benchmark::Counter(10.0, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_SmootherSequence)
    ->ArgName("mode")
    ->Arg(kLinear)
    ->Arg(kOffset)
    ->Arg(kTightDoppler)
    ->Arg(kTightFlow)
    ->Arg(kRobust)
    ->Arg(kRobustRadarOnly)
    ->Arg(kRobustGyro)
    ->Arg(kRobustRadarGyro)
    ->Arg(kRobustTwoRadars)
    ->Arg(kRobustDopplerErrors)
    ->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
