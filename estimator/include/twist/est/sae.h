// Surface of Active Events (DESIGN 2.2): per pixel and polarity, the timestamp of the latest
// event. Entries older than the window are stale. The window is fixed, or adapted to the event
// rate so that it holds about `events_per_pixel` events per pixel (a fast motion fills the
// surface quicker, so its window shrinks and old edges do not linger in plane fits).
//
// The stamps are stored as 32-bit offsets from a base time that follows the stream: half the
// memory of 64-bit stamps, so that a DAVIS346's two surfaces (0.7 MB) stay in a core's L2
// cache. The update of a 1.4 MB surface missed it and was a sixth of the front-end's time at
// 25 M events/s. Every stamp within kHorizonNs of the newest event is exact; older ones read as
// empty, so windows and refractory periods are at most kHorizonNs.
#pragma once

#include <cstdint>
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
                                     // (windows and refractory periods: at most Sae::kHorizonNs)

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
  // Stamps older than the newest event by more than this read as empty (2 s).
  static constexpr TimeNs kHorizonNs = 2'000'000'000;

  // Throws InputError for a non-positive size or invalid options.
  Sae(int width, int height, const SaeOptions& options = {});

  int width() const { return width_; }
  int height() const { return height_; }
  const SaeOptions& options() const { return opt_; }

  // Records e unless it is outside the sensor, within the refractory period of the pixel's
  // latest stamp, or older than it (a pixel never moves back in time), or more than kHorizonNs
  // older than the newest event. Returns whether the SAE took it.
  bool add(const Event& e) {
    if (e.x >= width_ || e.y >= height_) return false;
    if (base_ == kEmpty || e.t - base_ > kMaxOffset) rebase(e.t);
    if (e.t < base_) return false;
    std::uint32_t& c = plane_[e.p > 0 ? 0 : 1][static_cast<std::size_t>(e.y) * width_ + e.x];
    const std::uint32_t now = static_cast<std::uint32_t>(e.t - base_) + 1;
    // Signed: an older event (now < c) is inside any refractory period, as with full stamps.
    if (c != 0 && static_cast<TimeNs>(now) - static_cast<TimeNs>(c) < refractory_ns_) return false;
    if (now > c) c = now;
    if (opt_.adaptive) count_rate(e.t);
    latest_ = e.t > latest_ ? e.t : latest_;
    return true;
  }

  // Latest timestamp at (x, y) for polarity p (+1 / -1), kEmpty when none.
  TimeNs at(int x, int y, int p) const {
    return stamp(plane_[p > 0 ? 0 : 1][static_cast<std::size_t>(y) * width_ + x]);
  }
  // Row-major cells of one polarity: 0 empty, else the stamp base() + cell - 1 (stamp()).
  const std::uint32_t* cells(int p) const { return plane_[p > 0 ? 0 : 1].data(); }
  TimeNs base() const { return base_; }
  TimeNs stamp(std::uint32_t cell) const { return cell == 0 ? kEmpty : base_ + static_cast<TimeNs>(cell) - 1; }

  // The current staleness window (ns) and whether a stamp is fresh at time `now`.
  TimeNs window_ns() const { return window_ns_; }
  bool fresh(TimeNs stamp, TimeNs now) const { return stamp != kEmpty && now - stamp <= window_ns_; }
  TimeNs latest() const { return latest_; }
  // Event rate estimate (events/s) used by the adaptive window; 0 before the first update.
  double rate() const { return rate_; }

  // The refractory period in use (the event front-end adapts it to the edge speed), in
  // [0, kHorizonNs].
  void set_refractory_ns(TimeNs r) { refractory_ns_ = r < 0 ? 0 : (r > kHorizonNs ? kHorizonNs : r); }
  TimeNs refractory_ns() const { return refractory_ns_; }

  void clear();

 private:
  // The largest offset a cell holds (cell = offset + 1 <= 2^32 - 1).
  static constexpr TimeNs kMaxOffset = (TimeNs{1} << 32) - 2;
  // Moves the base to t - kHorizonNs: cells older than it become empty, the others keep their stamps.
  void rebase(TimeNs t);
  void count_rate(TimeNs t);

  int width_;
  int height_;
  SaeOptions opt_;
  std::vector<std::uint32_t> plane_[2];  // [0]: positive, [1]: negative polarity
  TimeNs base_ = kEmpty;                 // the stamp of cell value 1 (kEmpty before the first event)
  TimeNs window_ns_;
  TimeNs refractory_ns_;
  TimeNs latest_ = kEmpty;
  // Adaptive window: events counted since block_start_.
  TimeNs block_start_ = kEmpty;
  long block_count_ = 0;
  double rate_ = 0.0;
};

}  // namespace twist::est
