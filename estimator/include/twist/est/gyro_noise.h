// The white noise of a gyroscope that states none (a vehicle's CAN IMU), found from its own
// samples. The second difference of consecutive samples
//   e_k = y_{k+1} - 2 y_k + y_{k-1}
// cancels any rate that changes linearly over two periods and leaves, for white noise of sigma
// per sample, var(e) = 6 sigma^2; a Gaussian's |e| has median 0.6745 sqrt(6) sigma. The median
// over the last samples makes manoeuvres (a jerk shows as a few large e) and spikes move it
// little. It over-reads the noise where the rate's second derivative times the period squared
// approaches sigma (an agile drone at 200 Hz): state the noise there.
#pragma once

#include <array>
#include <cstddef>
#include <vector>

#include "twist/types.h"

namespace twist::est {

class GyroNoiseTracker {
 public:
  // memory: the second differences kept per axis (at 100 Hz, 500 are 5 s).
  explicit GyroNoiseTracker(std::size_t memory = 500) : memory_(memory) {}
  // The next sample in time order; a NaN axis (saturated) breaks that axis's chain.
  void add(const Vec3& gyro);
  // Per axis, rad/s per sample: NaN until 20 second differences are in.
  double sigma(int axis) const;
  // Second differences taken on an axis so far.
  std::size_t count(int axis) const { return total_[static_cast<std::size_t>(axis)]; }

 private:
  std::size_t memory_;
  std::array<std::vector<double>, 3> diffs_;  // |e|, a ring of memory_ once full
  std::array<std::size_t, 3> next_{0, 0, 0};  // ring position
  std::array<std::size_t, 3> total_{0, 0, 0};
  std::array<double, 3> prev_{}, prev2_{};
  std::array<int, 3> run_{0, 0, 0};           // consecutive finite samples (up to 2)
  mutable std::array<double, 3> cached_{};
  mutable std::array<std::size_t, 3> cached_at_{0, 0, 0};  // count() when cached_ was taken (0: never)
  mutable std::vector<double> scratch_;
};

}  // namespace twist::est
