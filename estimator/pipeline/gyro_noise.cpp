#include "twist/est/gyro_noise.h"

#include <algorithm>
#include <cmath>

namespace twist::est {

void GyroNoiseTracker::add(const Vec3& gyro) {
  for (std::size_t a = 0; a < 3; ++a) {
    const double y = gyro[static_cast<int>(a)];
    if (!std::isfinite(y)) {
      run_[a] = 0;
      continue;
    }
    if (run_[a] >= 2) {
      const double e = std::abs(y - 2.0 * prev_[a] + prev2_[a]);
      ++total_[a];
      std::vector<double>& d = diffs_[a];
      if (d.size() < memory_) {
        d.push_back(e);
      } else {
        d[next_[a]] = e;
        next_[a] = (next_[a] + 1) % memory_;
      }
    }
    prev2_[a] = prev_[a];
    prev_[a] = y;
    run_[a] = std::min(run_[a] + 1, 2);
  }
}

// Recomputed every 16 new differences (or while fewer than 64 are in): a median of 500 values
// per sample would cost more than the sample's residual.
double GyroNoiseTracker::sigma(int axis) const {
  const auto a = static_cast<std::size_t>(axis);
  const std::vector<double>& d = diffs_[a];
  if (d.size() < 20) return nan();
  if (cached_at_[a] != 0 && d.size() >= 64 && total_[a] < cached_at_[a] + 16) return cached_[a];
  scratch_ = d;
  auto mid = scratch_.begin() + static_cast<std::ptrdiff_t>(scratch_.size() / 2);
  std::nth_element(scratch_.begin(), mid, scratch_.end());
  cached_[a] = *mid / (0.6744897501960817 * std::sqrt(6.0));
  cached_at_[a] = total_[a];
  return cached_[a];
}

}  // namespace twist::est
