// The check both event targets make: every event the reader hands out is in order, on the
// sensor, with a polarity of +-1.
#pragma once

#include "fuzz_target.h"
#include "twist/io/events.h"

namespace twist::fuzz {

inline void read_events(const std::filesystem::path& f) {
  io::EventReader r(f, 346, 260);
  std::vector<Event> chunk;
  TimeNs last = 0;
  while (r.read(chunk, 7)) {
    for (const auto& e : chunk) {
      if (e.t < last || e.x >= 346 || e.y >= 260 || (e.p != 1 && e.p != -1)) contract("bad event accepted");
      last = e.t;
    }
  }
}

}  // namespace twist::fuzz
