// Surface of Active Events (DESIGN 2.2): per pixel and polarity, the timestamp of the latest
// event. Entries older than the window are stale. The window is fixed, or adapted to the event
// rate so that it holds about `events_per_pixel` events per pixel (a fast motion fills the
// surface quicker, so its window shrinks and old edges do not linger in plane fits).
#pragma once

#include <iosfwd>
#include <limits>
#include <vector>

#include "twist/types.h"
#include "twist/io/options_fwd.h"


namespace twist::est {

struct SaeOptions {
  TimeNs window_ns = 100'000'000;  // fixed window: entries older than this are stale (an edge
                                   // at 40 px/s takes 75 ms across a 3 x 3 neighbourhood)
  bool adaptive = false;           // adapt the window to the event rate instead
  double events_per_pixel = 0.5;   // adaptive: events per pixel the window should hold
  TimeNs min_window_ns = 2'000'000;  // adaptive: lower clamp
  TimeNs max_window_ns = 50'000'000;  // adaptive: upper clamp
  TimeNs rate_time_constant_ns = 5'000'000;  // adaptive: smoothing of the event-rate estimate
  TimeNs refractory_ns = 5'000'000;  // a pixel's events this soon after its recorded one are dropped

  static const io::Fields<SaeOptions>& fields();  // YAML keys, units, comments, checks
  // Reads the keys present over the defaults; InputError "file:line: events.sae.key: problem".
  static SaeOptions from_yaml(const YAML::Node& node, const std::string& file = "options",
                          const std::string& path = "events.sae");
  void print(std::ostream& os, int indent = 0) const;  // YAML with comments, read back the same
  void validate() const;                                // throws InputError naming the field
};

class Sae {
 public:
  static constexpr TimeNs kEmpty = std::numeric_limits<TimeNs>::min() / 4;

  // Throws InputError for a non-positive size or invalid options.
  Sae(int width, int height, const SaeOptions& options = {});

  int width() const { return width_; }
  int height() const { return height_; }
  const SaeOptions& options() const { return opt_; }

  // Records the event; returns false (and ignores it) when it lies outside the sensor, is
  // older than the pixel's entry, or falls within the refractory period of that entry (the
  // surface then keeps the onset of an edge, not its trailing events).
  bool add(const Event& e) {
    if (e.x >= width_ || e.y >= height_) return false;
    TimeNs& s = plane_[e.p > 0 ? 0 : 1][static_cast<std::size_t>(e.y) * width_ + e.x];
    if (s != kEmpty && e.t - s < refractory_ns_) return false;
    if (e.t > s) s = e.t;
    if (opt_.adaptive) count_rate(e.t);
    latest_ = e.t > latest_ ? e.t : latest_;
    return true;
  }

  // Latest timestamp at (x, y) for polarity p (+1 / -1), kEmpty when none.
  TimeNs at(int x, int y, int p) const {
    return plane_[p > 0 ? 0 : 1][static_cast<std::size_t>(y) * width_ + x];
  }
  // Row-major timestamps of one polarity.
  const TimeNs* data(int p) const { return plane_[p > 0 ? 0 : 1].data(); }

  // The current staleness window (ns) and whether a stamp is fresh at time `now`.
  TimeNs window_ns() const { return window_ns_; }
  bool fresh(TimeNs stamp, TimeNs now) const { return stamp != kEmpty && now - stamp <= window_ns_; }
  TimeNs latest() const { return latest_; }
  // Event rate estimate (events/s) used by the adaptive window; 0 before the first update.
  double rate() const { return rate_; }

  // Changes the refractory period (the front-end adapts it to the edge speed).
  void set_refractory_ns(TimeNs r) { refractory_ns_ = r < 0 ? 0 : r; }
  TimeNs refractory_ns() const { return refractory_ns_; }

  void clear();

 private:
  void count_rate(TimeNs t);

  int width_;
  int height_;
  SaeOptions opt_;
  std::vector<TimeNs> plane_[2];  // [0]: positive, [1]: negative polarity
  TimeNs window_ns_;
  TimeNs refractory_ns_;
  TimeNs latest_ = kEmpty;
  // Adaptive window: events counted since block_start_.
  TimeNs block_start_ = kEmpty;
  long block_count_ = 0;
  double rate_ = 0.0;
};

}  // namespace twist::est
