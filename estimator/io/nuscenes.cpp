// nuScenes radar layout -> the parts of a twist sequence (see nuscenes.h).
#include "twist/io/nuscenes.h"

#include <algorithm>
#include <cmath>
#include <map>

#include "twist/error.h"
#include "twist/io/text.h"

namespace twist::io {
namespace {

// A CSV whose columns are found by name in its header, so that a reordered export still reads
// and a missing column is named.
class NamedCsv {
 public:
  explicit NamedCsv(const fs::path& file) : r_(file, ',') {
    if (!r_.next()) throw InputError(file.string(), 1, "empty file (expected a header line)");
    const auto& f = r_.fields();
    for (std::size_t i = 0; i < f.size(); ++i) col_[std::string(f[i])] = i;
    header_size_ = f.size();
  }
  std::size_t column(const std::string& name) const {
    const auto it = col_.find(name);
    if (it == col_.end()) throw InputError(r_.file(), 1, "no column '" + name + "' in the header");
    return it->second;
  }
  bool next() {
    if (!r_.next()) return false;
    r_.expect_fields(header_size_);
    return true;
  }
  double get(std::size_t c) const { return r_.get_double(c); }
  const LineReader& line() const { return r_; }

 private:
  LineReader r_;
  std::map<std::string, std::size_t> col_;
  std::size_t header_size_ = 0;
};

TimeNs seconds_to_ns(const NamedCsv& csv, double t) {
  if (!(t >= 0.0) || t > 1e10) csv.line().fail("timestamp " + std::to_string(t) + " s is negative or absurd");
  return static_cast<TimeNs>(std::llround(t * 1e9));
}

// (w, x, y, z) at columns c..c+3, unit.
Quat wxyz(const NamedCsv& csv, std::size_t c) {
  const Quat q(csv.get(c), csv.get(c + 1), csv.get(c + 2), csv.get(c + 3));
  if (std::abs(q.norm() - 1.0) > 1e-6)
    csv.line().fail("quaternion (q1..q4 = w, x, y, z) is not unit (norm " + std::to_string(q.norm()) + ")");
  return q.normalized();
}

bool kept(const std::vector<int>& allowed, double v) {
  return allowed.empty() || std::find(allowed.begin(), allowed.end(), static_cast<int>(std::lround(v))) != allowed.end();
}

std::vector<std::string> radar_names(const fs::path& dir) {
  std::vector<std::string> names;
  const fs::path rd = dir / "radar";
  if (!fs::is_directory(rd)) return names;
  for (const auto& e : fs::directory_iterator(rd)) {
    if (!e.is_directory()) continue;
    const std::string n = e.path().filename().string();
    if (fs::exists(rd / (n + "_calib_extrinsic.csv"))) names.push_back(n);
  }
  // front first: the reference radar (index 0) of estimated clock offsets.
  std::sort(names.begin(), names.end(), [](const std::string& a, const std::string& b) {
    return std::make_pair(a != "front", a) < std::make_pair(b != "front", b);
  });
  return names;
}

RadarCalibration read_extrinsic(const fs::path& file, const std::string& name) {
  NamedCsv csv(file);
  const std::size_t tx = csv.column("Tx"), q1 = csv.column("q1");
  if (!csv.next()) throw InputError(file.string(), 2, "no extrinsic row");
  RadarCalibration r;
  r.name = name;
  r.dims = 2;  // the ARS408 measures no elevation: z = 0 in its own frame
  r.T_B_S.t = Vec3(csv.get(tx), csv.get(tx + 1), csv.get(tx + 2));
  r.T_B_S.q = wxyz(csv, q1);
  r.noise.doppler = nan();  // unknown: the data sheet states none
  return r;
}

std::vector<TimeNs> read_stamps(const fs::path& file) {
  NamedCsv csv(file);
  const std::size_t c = csv.column("timestamp_sec");
  std::vector<TimeNs> t;
  while (csv.next()) {
    t.push_back(seconds_to_ns(csv, csv.get(c)));
    if (t.size() > 1 && t.back() <= t[t.size() - 2]) csv.line().fail("time does not increase");
  }
  return t;
}

}  // namespace

bool is_nuscenes_layout(const fs::path& dir) { return !radar_names(dir).empty(); }

NuscenesRecording read_nuscenes(const fs::path& dir, const NuscenesOptions& opt) {
  NuscenesRecording rec;
  std::vector<std::string> names = opt.radars.empty() ? radar_names(dir) : opt.radars;
  if (names.empty())
    throw InputError((dir / "radar").string(), "", "no radar/<name>/ folder with a radar/<name>_calib_extrinsic.csv");
  TimeNs t_end = 0;
  for (std::size_t k = 0; k < names.size(); ++k) {
    const fs::path rd = dir / "radar" / names[k];
    rec.info.radars.push_back(read_extrinsic(dir / "radar" / (names[k] + "_calib_extrinsic.csv"), names[k]));
    const std::vector<TimeNs> stamps = read_stamps(rd / "time_stamps_sec.csv");
    for (std::size_t s = 0; s < stamps.size(); ++s) {
      const fs::path f = rd / (std::to_string(s + 1) + ".csv");
      NamedCsv csv(f);
      const std::size_t cx = csv.column("x"), cy = csv.column("y"), cvx = csv.column("vx"), cvy = csv.column("vy"),
                        crcs = csv.column("rcs"), cam = csv.column("ambig_state"), cva = csv.column("valid_state");
      RadarScan scan;
      scan.t = stamps[s];
      scan.radar = static_cast<int>(k);
      while (csv.next()) {
        ++rec.detections_read;
        const double x = csv.get(cx), y = csv.get(cy), vx = csv.get(cvx), vy = csv.get(cvy);
        const double r = std::hypot(x, y);
        if (!(r > 0.0)) csv.line().fail("detection at range 0");
        if (!kept(opt.ambig_states, csv.get(cam)) || !kept(opt.valid_states, csv.get(cva))) continue;
        const double d = (vx * x + vy * y) / r;
        if (!std::isfinite(d)) csv.line().fail("range rate (vx x + vy y) / r is not finite");
        scan.points.emplace_back(x, y, 0.0);
        scan.doppler.push_back(d);
        scan.snr_db.push_back(csv.get(crcs));  // RCS (dBsm): the ARS408 reports no SNR
      }
      rec.detections_kept += scan.size();
      t_end = std::max(t_end, scan.t);
      if (!scan.points.empty()) rec.scans.push_back(std::move(scan));  // radar.csv cannot hold an empty scan
    }
  }
  std::stable_sort(rec.scans.begin(), rec.scans.end(),
                   [](const RadarScan& a, const RadarScan& b) { return a.t < b.t; });

  if (const fs::path f = dir / "can" / "gt_pose.csv"; fs::exists(f)) {
    NamedCsv csv(f);
    const std::size_t ct = csv.column("timestamp_sec"), cp = csv.column("px"), cq = csv.column("q1"),
                      cv = csv.column("vx"), cw = csv.column("rot_rate_x");
    while (csv.next()) {
      GroundTruthSample g;
      g.t = seconds_to_ns(csv, csv.get(ct));
      if (!rec.gt.empty() && g.t <= rec.gt.back().t) csv.line().fail("time does not increase");
      g.T_W_B.t = Vec3(csv.get(cp), csv.get(cp + 1), csv.get(cp + 2));
      g.T_W_B.q = wxyz(csv, cq);
      g.v_B = Vec3(csv.get(cv), csv.get(cv + 1), csv.get(cv + 2));
      g.w_B = Vec3(csv.get(cw), csv.get(cw + 1), csv.get(cw + 2));
      rec.gt.push_back(g);
      t_end = std::max(t_end, g.t);
    }
  }
  if (const fs::path f = dir / "can" / "imu_signal.csv"; fs::exists(f)) {
    NamedCsv csv(f);
    const std::size_t ct = csv.column("timestamp_sec"), ca = csv.column("ax"), cw = csv.column("rot_rate_x");
    while (csv.next()) {
      ImuSample s;
      s.t = seconds_to_ns(csv, csv.get(ct));
      if (!rec.imu.empty() && s.t <= rec.imu.back().t) csv.line().fail("time does not increase");
      s.acc = Vec3(csv.get(ca), csv.get(ca + 1), csv.get(ca + 2));
      s.gyro = Vec3(csv.get(cw), csv.get(cw + 1), csv.get(cw + 2));
      rec.imu.push_back(s);
    }
    ImuCalibration imu;  // in the vehicle frame as recorded; nuScenes states no noise densities
    imu.rate_hz = 100.0;
    rec.info.imu = imu;
  }
  rec.info.duration_ns = t_end;
  rec.info.scene = dir.filename().string();
  rec.info.profile = "nuscenes";
  return rec;
}

}  // namespace twist::io
