// The robust loss of every solver (the radar refit, the angular solve, the smoother), on a
// whitened residual, and its names in options files.
#pragma once

#include <utility>
#include <vector>

namespace twist::est {

enum class RobustLoss { kNone, kHuber, kCauchy };

inline const std::vector<std::pair<const char*, RobustLoss>>& loss_names() {
  static const std::vector<std::pair<const char*, RobustLoss>> names = {
      {"none", RobustLoss::kNone}, {"huber", RobustLoss::kHuber}, {"cauchy", RobustLoss::kCauchy}};
  return names;
}

}  // namespace twist::est
