// Wall-clock time for the tools' timing reports (data time is TimeNs, DESIGN 1).
#pragma once

#include <chrono>

namespace twist {

using WallClock = std::chrono::steady_clock;

// Seconds of wall time since t0.
inline double seconds_since(WallClock::time_point t0) {
  return std::chrono::duration<double>(WallClock::now() - t0).count();
}

}  // namespace twist
