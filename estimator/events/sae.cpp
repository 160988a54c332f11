#include "twist/est/sae.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "twist/error.h"

namespace twist::est {

Sae::Sae(int width, int height, const SaeOptions& options)
    : width_(width), height_(height), opt_(options) {
  if (width <= 0 || height <= 0 || width > 65536 || height > 65536) {
    throw InputError("sae", "", "sensor size must be in 1..65536 (got " + std::to_string(width) +
                                    " x " + std::to_string(height) + ")");
  }
  opt_.validate();
  const std::size_t n = static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
  plane_[0].assign(n, 0);
  plane_[1].assign(n, 0);
  window_ns_ = opt_.adaptive ? opt_.max_window_ns : opt_.window_ns;
  refractory_ns_ = opt_.refractory_ns;
}

void Sae::clear() {
  std::fill(plane_[0].begin(), plane_[0].end(), 0);
  std::fill(plane_[1].begin(), plane_[1].end(), 0);
  base_ = kEmpty;
  latest_ = kEmpty;
  block_start_ = kEmpty;
  block_count_ = 0;
  rate_ = 0.0;
  window_ns_ = opt_.adaptive ? opt_.max_window_ns : opt_.window_ns;
}

// Cell c holds the stamp base + c - 1; with the base moved by d = new - old, c' = c - d, and the
// cells with c <= d (older than the new base) become empty. Runs once per ~2.3 s of stream.
void Sae::rebase(TimeNs t) {
  const TimeNs next = t - kHorizonNs;
  if (base_ == kEmpty) {
    base_ = next;
    return;
  }
  const TimeNs d = next - base_;
  for (auto& plane : plane_) {
    if (d > kMaxOffset) {
      std::fill(plane.begin(), plane.end(), 0);
      continue;
    }
    const std::uint32_t du = static_cast<std::uint32_t>(d);
    for (std::uint32_t& c : plane) c = c > du ? c - du : 0;
  }
  base_ = next;
}

// The rate is measured over blocks of a quarter time constant and smoothed exponentially:
//   r <- r + (1 - exp(-dt / tau)) (n / dt - r),   window = clamp(k W H / r, min, max).
void Sae::count_rate(TimeNs t) {
  if (block_start_ == kEmpty) {
    block_start_ = t;
    block_count_ = 0;
  }
  const TimeNs dt = t - block_start_;
  const TimeNs block = std::max<TimeNs>(1000, s_to_ns(0.25 * (opt_.rate_time_constant_ns / 1e9)));
  if (dt >= block) {
    // block_count_ events in [block_start_, t).
    const double dts = ns_to_s(dt);
    const double r = static_cast<double>(block_count_) / dts;
    if (rate_ <= 0.0) {
      rate_ = r;
    } else {
      rate_ += (1.0 - std::exp(-dts / (opt_.rate_time_constant_ns / 1e9))) * (r - rate_);
    }
    const double w = opt_.events_per_pixel * static_cast<double>(width_) *
                     static_cast<double>(height_) / rate_;
    window_ns_ = s_to_ns(std::clamp(w, opt_.min_window_ns / 1e9, opt_.max_window_ns / 1e9));
    block_start_ = t;
    block_count_ = 0;
  }
  ++block_count_;
}

}  // namespace twist::est
