#include "smoother_knots.h"

namespace twist::est::detail {

TimeNs floor_div(TimeNs a, TimeNs b) {
  TimeNs q = a / b;
  if ((a % b != 0) && ((a < 0) != (b < 0))) --q;
  return q;
}
TimeNs ceil_div(TimeNs a, TimeNs b) { return -floor_div(-a, b); }

ClockSet::ClockSet(const SmootherOptions& opt)
    : camera_free_(opt.estimate_time_offsets),
      imu_free_(opt.estimate_imu_time_offset),
      radars_free_(opt.estimate_radar_time_offsets),
      reference_radar_(opt.reference_radar) {}

Clock& ClockSet::clock(int id) {
  auto it = clocks_.find(id);
  if (it == clocks_.end()) {
    Clock c;
    // The reference radar's clock is the time base: estimating it too would leave a gauge.
    c.free = id == kImuClock      ? imu_free_
             : id == kCameraClock ? camera_free_
                                  : radars_free_ && id != radar_clock(reference_radar_);
    it = clocks_.emplace(id, c).first;
  }
  return it->second;
}

const Clock* ClockSet::find(int id) const {
  auto it = clocks_.find(id);
  return it == clocks_.end() ? nullptr : &it->second;
}

bool ClockSet::is_clock(const double* p) const {
  for (const auto& [id, c] : clocks_)
    if (p == &c.offset_s) return true;
  return false;
}

bool ClockSet::is_constant(const double* p) const {
  for (const auto& [id, c] : clocks_)
    if (p == &c.offset_s) return !c.active;
  return false;
}

void Knots::push() {
  const Vec3 v0 = v.empty() ? Vec3::Zero() : v.back();
  const Vec3 w0 = w.empty() ? Vec3::Zero() : w.back();
  v.push_back(v0);
  w.push_back(w0);
  obs.push_back({false, false, false, false, false, false});
}

void Knots::clear() {
  v.clear();
  w.clear();
  obs.clear();
}

void Knots::trim(int history) {
  while (first_active - first_stored > history) {
    v.pop_front();
    w.pop_front();
    obs.pop_front();
    ++first_stored;
  }
}

void Knots::value(TimeNs s, const Vec4& B, Vec3* vv, Vec3* ww) const {
  Vec3 a = Vec3::Zero(), b = Vec3::Zero();
  for (int j = 0; j < kOrder; ++j) {
    a += B[j] * v[slot(s + j)];
    b += B[j] * w[slot(s + j)];
  }
  *vv = a;
  *ww = b;
}

}  // namespace twist::est::detail
