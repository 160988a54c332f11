// Frames to events: the ESIM model (DESIGN section 3) with a DVS pixel's non-idealities.
//
// Per pixel, with L = log(eps + I) from linear luminance I:
//   - between two frames at t0 < t1, L(t) = L0 + (L1 - L0) (t - t0) / (t1 - t0);
//   - the pixel memorises a reference r; an ON event fires when L(t) - r(t) reaches +C+, an OFF
//     event when it reaches -C-, at the interpolated crossing time; then r moves by +-C (it is
//     reset to L(t) at the crossing), so a monotone change of D gives floor(|D| / C) events;
//   - C+ and C- are drawn once per pixel from N(C, sigma_C) (threshold mismatch), floored;
//   - after any event the pixel is dead for the refractory period: it is held in reset
//     (r follows L) and fires nothing, so the first crossing after it is counted from
//     r = L(t_event + refractory);
//   - leak: the reference drifts down, dr/dt = -leak_rate C+, so that a static pixel fires ON
//     events at leak_rate (v2e's model); hot pixels are pixels with an extra leak of
//     hot_pixel_rate (regular ON events, as hot pixels fire);
//   - shot noise: a Poisson process of rate shot_noise_rate per pixel (ON and OFF equally
//     likely); a shot event resets the pixel like any event (r = L(t), refractory);
//   - the refractory period R is a non-paralysable dead time: a pixel's leak, hot or shot
//     rate r is seen as r / (1 + r R);
//   - optional microsecond quantisation (floor) of the timestamps, as the DAVIS clock does.
// Output is sorted by time across pixels (ties keep pixel order). Deterministic for a seed.
#pragma once

#include <cstdint>
#include <iosfwd>
#include <random>
#include <string>
#include <vector>

#include "twist/calibration.h"
#include "twist/types.h"
#include "twist/io/options_fwd.h"


namespace twist::sim {

struct EventConverterOptions {
  double contrast_pos = 0.2;        // C+: log-intensity rise that fires an ON event
  double contrast_neg = 0.2;        // C-: log-intensity fall that fires an OFF event
  double contrast_sigma = 0.0;      // sigma_C: per-pixel threshold mismatch (log units), fixed at start
  double contrast_min = 0.01;       // floor of a drawn threshold (ESIM's), so no pixel fires endlessly
  TimeNs refractory_ns = 0;         // dead time of a pixel after each of its events
  double shot_noise_rate_hz = 0.0;  // per pixel, ON + OFF, Poisson
  double leak_rate_hz = 0.0;        // per pixel: ON rate a static pixel gets from reference leakage
  double hot_pixel_fraction = 0.0;  // fraction of pixels that are hot (chosen at start)
  double hot_pixel_rate_hz = 0.0;   // extra ON rate of a hot pixel
  double log_eps = 1e-3;            // eps of L = log(eps + I); I is linear, typically in [0, 1]
  bool quantise_us = false;         // floor timestamps to whole microseconds
  std::uint64_t seed = 0;           // seeds thresholds, hot pixels, leak phases and noise

  // Ideal sensor: C = 0.2 both ways (v2e's default), no mismatch, no noise, ns timestamps.
  static EventConverterOptions none();
  // DAVIS346-like (the numbers and their sources are in event_converter.cpp).
  static EventConverterOptions realistic();
  static const io::Fields<EventConverterOptions>& fields();  // YAML keys, units, comments, checks
  // Keys are the field names; `preset: none | realistic` (anywhere in the map) starts from a
  // preset. InputError "source:line: path.key: problem".
  static EventConverterOptions from_yaml(const YAML::Node& node,
                                         const std::string& source = "event converter options",
                                         const std::string& path = "event_converter");
};

// Throws twist::InputError("options", "", "event_converter.key: problem") on an invalid value.
void validate(const EventConverterOptions& options);
// YAML (`key: value` lines) that from_yaml reads back to the same options.
std::string to_yaml(const EventConverterOptions& options);
std::ostream& operator<<(std::ostream& os, const EventConverterOptions& options);

class EventConverter {
 public:
  // Draws the per-pixel thresholds, hot pixels and leak phases. Throws twist::InputError on
  // a bad size (each side 1 .. 65535) or bad options.
  EventConverter(int width, int height, const EventConverterOptions& options = {});

  // Feeds the frame at t: luminance is linear, width * height, row-major, top row first.
  // The first frame only sets the references. Appends the events of (t_prev, t] to *out,
  // sorted by time (they all follow the previous call's events). Throws twist::InputError
  // (and leaves the state untouched) when t does not increase, the pointer is null or a
  // luminance is negative or not finite.
  void add_frame(TimeNs t, const float* luminance, std::vector<Event>* out);

  int width() const { return width_; }
  int height() const { return height_; }
  const EventConverterOptions& options() const { return options_; }
  // Frames seen so far, and the time of the last one (meaningless before the first).
  std::size_t frames() const { return frames_; }
  TimeNs last_time() const { return t_prev_; }
  // This pixel's thresholds and whether it is hot (fixed at construction).
  double threshold_pos(int x, int y) const { return c_pos_[index(x, y)]; }
  double threshold_neg(int x, int y) const { return c_neg_[index(x, y)]; }
  bool hot(int x, int y) const { return hot_[index(x, y)] != 0; }

 private:
  std::size_t index(int x, int y) const {
    return static_cast<std::size_t>(y) * static_cast<std::size_t>(width_) +
           static_cast<std::size_t>(x);
  }
  struct NoiseEvent {
    std::uint32_t pixel;
    std::int8_t p;
    double t;  // s after t_prev
  };
  void draw_noise(double dt_s);
  void sort_by_time(TimeNs t0, TimeNs t1);
  // log_new_ = log(eps + I), refusing a negative or non-finite I before any state changes.
  void log_luminance(const float* luminance);
  // The events of pixel i between the frames at t0 and t1 (dt seconds apart), the pixel's
  // shot-noise events at noise_[j..] included (j moves past them).
  void fire_pixel(std::size_t i, TimeNs t0, TimeNs t1, double dt, std::size_t& j);

  int width_ = 0;
  int height_ = 0;
  EventConverterOptions options_;
  std::mt19937_64 rng_;
  std::size_t frames_ = 0;
  TimeNs t_prev_ = 0;
  std::vector<float> log_prev_;    // L at the previous frame
  std::vector<double> ref_;        // reference at the previous frame's time
  std::vector<float> c_pos_, c_neg_;
  std::vector<std::uint8_t> hot_;  // 1: hot pixel
  std::vector<float> leak_;        // reference drift (log units / s), empty when no pixel leaks
  std::vector<TimeNs> hold_until_; // end of the refractory period, empty when it is 0
  // Scratch reused across frames (no allocation in the steady state).
  std::vector<float> log_new_;
  std::vector<NoiseEvent> noise_;
  std::vector<Event> frame_events_;
  std::vector<Event> sorted_;
  std::vector<std::uint32_t> bucket_start_;
};

// Optional lens distortion for the events: the renderer draws a pinhole image; this resamples
// it onto the pixel grid of a distorted camera, so that the converter then produces the events
// that camera sees. For each target pixel u_d: x_n = undistort(K_d^-1 u_d) (the target's
// model), u_s = K_s x_n (the pinhole source), bilinear sample of the source at u_s. Target
// pixels whose ray leaves the source image (or where the model cannot be inverted) get
// `outside` forever, so they never fire signal events.
class DistortionResampler {
 public:
  // source: the rendered pinhole camera (its distortion must be "none"); target: the camera
  // the events are for. Throws twist::InputError on an invalid calibration.
  DistortionResampler(const CameraCalibration& source, const CameraCalibration& target,
                      float outside = 0.0f);
  // dst gets target.width * target.height values.
  void apply(const float* src, float* dst) const;
  // Fraction of target pixels that see the source image.
  double coverage() const;
  int width() const { return width_; }
  int height() const { return height_; }

 private:
  struct Tap {
    std::int32_t i00 = -1;  // source index of the top-left neighbour, -1 outside
    float wx = 0, wy = 0;   // bilinear weights towards x+1 and y+1
  };
  int width_ = 0, height_ = 0, src_width_ = 0, src_height_ = 0;
  float outside_ = 0.0f;
  std::vector<Tap> taps_;
};

}  // namespace twist::sim
