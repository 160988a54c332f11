// Fixtures shared by the tests and the micro-benchmarks (bench/micro includes this folder):
// events, cameras and synthetic event streams. Not a unit under test.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "twist/calibration.h"
#include "twist/types.h"

namespace twist::test {

// v_B and w_B of a ground truth linearly interpolated at t; false outside its span.
inline bool gt_at(const std::vector<GroundTruthSample>& gt, TimeNs t, Vec3& v, Vec3& w) {
  auto it = std::lower_bound(gt.begin(), gt.end(), t, [](const GroundTruthSample& g, TimeNs tt) { return g.t < tt; });
  if (it == gt.begin() || it == gt.end()) return false;
  const auto& a = *(it - 1);
  const auto& b = *it;
  const double f = static_cast<double>(t - a.t) / static_cast<double>(b.t - a.t);
  v = a.v_B * (1 - f) + b.v_B * f;
  w = a.w_B * (1 - f) + b.w_B * f;
  return true;
}

inline Event make_event(TimeNs t, int x, int y, int p) {
  Event e;
  e.t = t;
  e.x = static_cast<std::uint16_t>(x);
  e.y = static_cast<std::uint16_t>(y);
  e.p = static_cast<std::int8_t>(p);
  return e;
}

// A distortion-free camera at B's origin.
inline CameraCalibration pinhole(int width, int height, double fx, double fy, double cx, double cy) {
  CameraCalibration c;
  c.width = width, c.height = height;
  c.fx = fx, c.fy = fy;
  c.cx = cx, c.cy = cy;
  return c;
}

// Events by the ESIM model: the log intensity of every pixel, log_image(t, L) filling L (row
// major, width x height) at t = k dt for k = 0..steps, linearly interpolated between samples;
// one event per crossing of the pixel's reference by +-C, stamped t0_ns + the crossing time.
// Sorted by time (stable: pixel order within one stamp).
template <class LogImage>
std::vector<Event> crossing_events(int width, int height, double dt, int steps, double C, LogImage&& log_image,
                                   TimeNs t0_ns = 0) {
  const std::size_t n = static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
  std::vector<double> ref(n), prev(n), L(n);
  std::vector<Event> ev;
  for (int k = 0; k <= steps; ++k) {
    const double t = k * dt;
    log_image(t, L);
    for (int y = 0; y < height; ++y) {
      for (int x = 0; x < width; ++x) {
        const std::size_t i = static_cast<std::size_t>(y) * static_cast<std::size_t>(width) + static_cast<std::size_t>(x);
        if (k == 0) {
          ref[i] = prev[i] = L[i];
          continue;
        }
        while (std::abs(L[i] - ref[i]) >= C) {
          const int p = L[i] > ref[i] ? 1 : -1;
          ref[i] += p * C;
          // Crossing time by linear interpolation between the samples.
          const double f = std::clamp((ref[i] - prev[i]) / (L[i] - prev[i]), 0.0, 1.0);
          ev.push_back(make_event(s_to_ns(t - dt + f * dt) + t0_ns, x, y, p));
        }
        prev[i] = L[i];
      }
    }
  }
  std::stable_sort(ev.begin(), ev.end(), [](const Event& a, const Event& b) { return a.t < b.t; });
  return ev;
}

}  // namespace twist::test
