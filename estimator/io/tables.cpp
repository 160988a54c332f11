// The CSV and TUM files of a sequence and an estimate. One loop (read_rows) checks what every
// table shares: the header, the column count, finite numbers, and time stamps that are
// non-negative and sorted; each file adds only its own checks.
#include <cmath>
#include <functional>
#include <string>

#include "twist/error.h"
#include "twist/io/sequence.h"
#include "twist/io/text.h"

namespace twist::io {
namespace {

const std::vector<std::string> kRadarHeader = {"t_ns", "radar", "x", "y", "z", "doppler", "snr_db"};
const std::vector<std::string> kImuHeader = {"t_ns", "wx", "wy", "wz", "ax", "ay", "az"};
const std::vector<std::string> kGtHeader = {"t_ns", "px", "py", "pz", "qx", "qy", "qz", "qw",
                                            "vx", "vy", "vz", "wx", "wy", "wz"};
const std::vector<std::string> kVecHeader = {"t_ns", "vx", "vy", "vz", "cxx", "cxy", "cxz", "cyy", "cyz", "czz"};
const std::vector<std::string> kTwistHeader = {"t_ns", "vx", "vy", "vz", "wx", "wy", "wz"};

// "a,b,c\n"
std::string header_line(const std::vector<std::string>& h) {
  std::string s;
  for (std::size_t i = 0; i < h.size(); ++i) s += (i ? "," : "") + h[i];
  return s + "\n";
}

enum class Order { kNonDecreasing, kIncreasing };

// Calls row(reader, t_ns) for each data line after the header.
void read_rows(const fs::path& file, const std::vector<std::string>& header, Order order,
               const std::function<void(const LineReader&, TimeNs)>& row) {
  LineReader r(file, ',');
  if (!r.next()) {
    std::string h = header_line(header);
    h.pop_back();
    throw InputError(file.string(), 1, "empty file (expected header " + h + ")");
  }
  r.expect_header(header);
  TimeNs last = -1;
  while (r.next()) {
    r.expect_fields(header.size());
    const TimeNs t = r.get_int(0);
    if (t < 0) r.fail("negative timestamp " + std::to_string(t));
    if (last >= 0 && (t < last || (order == Order::kIncreasing && t == last))) {
      r.fail("timestamp " + std::to_string(t) + " is not after the previous one (" + std::to_string(last) +
             "): rows must be sorted by time");
    }
    last = t;
    row(r, t);
  }
}

// Columns i..i+3 as (qx, qy, qz, qw); refuses a quaternion that is not unit.
Quat unit_quat(const LineReader& r, std::size_t i) {
  const Quat q(r.get_double(i + 3), r.get_double(i), r.get_double(i + 1), r.get_double(i + 2));
  if (std::abs(q.norm() - 1.0) > 1e-6) r.fail("quaternion (qx,qy,qz,qw) is not unit (norm " + std::to_string(q.norm()) + ")");
  return q.normalized();
}

Vec3 vec3(const LineReader& r, std::size_t i, bool allow_nan = false) {
  return Vec3(r.get_double(i, allow_nan), r.get_double(i + 1, allow_nan), r.get_double(i + 2, allow_nan));
}

void put(std::string& s, double v) {
  s += ',';
  append_double(s, v);
}
void put3(std::string& s, const Vec3& v) {
  put(s, v.x());
  put(s, v.y());
  put(s, v.z());
}

// Writes rows in time order; the writer refuses what the reader would refuse.
template <class T, class F>
void write_rows(const fs::path& file, const std::vector<std::string>& header, const std::vector<T>& rows, F fmt) {
  AtomicWriter w(file);
  std::string s = header_line(header);
  for (const auto& r : rows) {
    fmt(s, r);
    s += '\n';
    if (s.size() > (1 << 20)) {
      w.out() << s;
      s.clear();
    }
  }
  w.out() << s;
  w.commit();
}

}  // namespace

std::vector<RadarScan> read_radar_csv(const fs::path& file, const std::vector<RadarCalibration>& radars) {
  std::vector<RadarScan> scans;
  read_rows(file, kRadarHeader, Order::kNonDecreasing, [&](const LineReader& r, TimeNs t) {
    const std::int64_t idx = r.get_int(1);
    if (idx < 0 || idx >= static_cast<std::int64_t>(radars.size())) {
      r.fail("radar index " + std::to_string(idx) + " is not defined in sequence.yaml (" +
             std::to_string(radars.size()) + " radars)");
    }
    const Vec3 p = vec3(r, 2);
    const double d = r.get_double(5);
    const double snr = r.get_double(6, true);
    if (radars[idx].dims == 2 && p.z() != 0.0) r.fail("z must be 0 for the 2-D radar '" + radars[idx].name + "'");
    // A scan is the run of rows with one (t_ns, radar); radars may interleave at one time.
    RadarScan* scan = nullptr;
    for (auto it = scans.rbegin(); it != scans.rend() && it->t == t; ++it) {
      if (it->radar == idx) {
        scan = &*it;
        break;
      }
    }
    if (!scan) {
      scans.push_back({});
      scan = &scans.back();
      scan->t = t;
      scan->radar = static_cast<int>(idx);
    }
    scan->points.push_back(p);
    scan->doppler.push_back(d);
    scan->snr_db.push_back(snr);
  });
  return scans;
}

void write_radar_csv(const fs::path& file, const std::vector<RadarScan>& scans) {
  AtomicWriter w(file);
  std::string s = header_line(kRadarHeader);
  TimeNs last = -1;
  for (const auto& sc : scans) {
    if (sc.t < last) throw InputError(file.string(), "", "scans to write are not sorted by time");
    if (sc.doppler.size() != sc.size() || (!sc.snr_db.empty() && sc.snr_db.size() != sc.size())) {
      throw InputError(file.string(), "", "scan at t_ns " + std::to_string(sc.t) + " has mismatched field sizes");
    }
    last = sc.t;
    for (std::size_t i = 0; i < sc.size(); ++i) {
      append_int(s, sc.t);
      s += ',';
      append_int(s, sc.radar);
      put3(s, sc.points[i]);
      put(s, sc.doppler[i]);
      put(s, sc.snr_db.empty() ? nan() : sc.snr_db[i]);
      s += '\n';
    }
    if (s.size() > (1 << 20)) {
      w.out() << s;
      s.clear();
    }
  }
  w.out() << s;
  w.commit();
}

// Rows "t, a_x, a_y, a_z, b_x, b_y, b_z" of the records {t, a, b}: IMU samples and twists.
template <class T>
std::vector<T> read_two_vec3(const fs::path& file, const std::vector<std::string>& header, bool allow_nan, Vec3 T::*a, Vec3 T::*b) {
  std::vector<T> out;
  read_rows(file, header, Order::kIncreasing, [&](const LineReader& r, TimeNs t) {
    T m{};
    m.t = t;
    m.*a = vec3(r, 1, allow_nan);
    m.*b = vec3(r, 4, allow_nan);
    out.push_back(m);
  });
  return out;
}

template <class T>
void write_two_vec3(const fs::path& file, const std::vector<std::string>& header, const std::vector<T>& rows, Vec3 T::*a, Vec3 T::*b) {
  write_rows(file, header, rows, [a, b](std::string& s, const T& m) {
    append_int(s, m.t);
    put3(s, m.*a);
    put3(s, m.*b);
  });
}

std::vector<ImuSample> read_imu_csv(const fs::path& file) {
  return read_two_vec3(file, kImuHeader, false, &ImuSample::gyro, &ImuSample::acc);
}

void write_imu_csv(const fs::path& file, const std::vector<ImuSample>& imu) {
  write_two_vec3(file, kImuHeader, imu, &ImuSample::gyro, &ImuSample::acc);
}

std::vector<GroundTruthSample> read_groundtruth_csv(const fs::path& file) {
  std::vector<GroundTruthSample> out;
  read_rows(file, kGtHeader, Order::kIncreasing, [&](const LineReader& r, TimeNs t) {
    GroundTruthSample g;
    g.t = t;
    g.T_W_B.t = vec3(r, 1);
    g.T_W_B.q = unit_quat(r, 4);
    g.v_B = vec3(r, 8);
    g.w_B = vec3(r, 11);
    out.push_back(g);
  });
  return out;
}

void write_groundtruth_csv(const fs::path& file, const std::vector<GroundTruthSample>& gt) {
  write_rows(file, kGtHeader, gt, [](std::string& s, const GroundTruthSample& g) {
    append_int(s, g.t);
    put3(s, g.T_W_B.t);
    put(s, g.T_W_B.q.x());
    put(s, g.T_W_B.q.y());
    put(s, g.T_W_B.q.z());
    put(s, g.T_W_B.q.w());
    put3(s, g.v_B);
    put3(s, g.w_B);
  });
}

std::vector<VectorEstimate> read_vector_estimates(const fs::path& file) {
  std::vector<VectorEstimate> out;
  read_rows(file, kVecHeader, Order::kNonDecreasing, [&](const LineReader& r, TimeNs t) {
    VectorEstimate e;
    e.t = t;
    e.value = vec3(r, 1, true);
    const double cxx = r.get_double(4, true), cxy = r.get_double(5, true), cxz = r.get_double(6, true);
    const double cyy = r.get_double(7, true), cyz = r.get_double(8, true), czz = r.get_double(9, true);
    e.cov << cxx, cxy, cxz, cxy, cyy, cyz, cxz, cyz, czz;
    const int variance_column[3] = {5, 8, 10};  // cxx, cyy, czz (1-based)
    for (int i = 0; i < 3; ++i) {
      if (e.cov(i, i) < 0) r.fail("negative variance in column " + std::to_string(variance_column[i]));
    }
    out.push_back(e);
  });
  return out;
}

void write_vector_estimates(const fs::path& file, const std::vector<VectorEstimate>& est) {
  write_rows(file, kVecHeader, est, [](std::string& s, const VectorEstimate& e) {
    append_int(s, e.t);
    put3(s, e.value);
    put(s, e.cov(0, 0));
    put(s, e.cov(0, 1));
    put(s, e.cov(0, 2));
    put(s, e.cov(1, 1));
    put(s, e.cov(1, 2));
    put(s, e.cov(2, 2));
  });
}

std::vector<TwistSample> read_twist_csv(const fs::path& file) {
  return read_two_vec3(file, kTwistHeader, true, &TwistSample::v, &TwistSample::w);
}

void write_twist_csv(const fs::path& file, const std::vector<TwistSample>& twist) {
  write_two_vec3(file, kTwistHeader, twist, &TwistSample::v, &TwistSample::w);
}

// TUM: "t px py pz qx qy qz qw", t in seconds, whitespace-separated, '#' comments allowed.
std::vector<StampedPose> read_tum(const fs::path& file) {
  std::vector<StampedPose> out;
  LineReader r(file, ' ');
  TimeNs last = -1;
  while (r.next()) {
    r.expect_fields(8);
    const double ts = r.get_double(0);
    if (ts < 0) r.fail("negative timestamp");
    if (ts >= kMaxTimeSeconds) r.fail("timestamp " + std::string(r.fields()[0]) + " s is beyond the int64 nanosecond range");
    const TimeNs t = s_to_ns(ts);
    if (t <= last) r.fail("timestamp is not after the previous one: rows must be sorted by time");
    last = t;
    StampedPose p;
    p.t = t;
    p.T.t = vec3(r, 1);
    p.T.q = unit_quat(r, 4);
    out.push_back(p);
  }
  return out;
}

void write_tum(const fs::path& file, const std::vector<StampedPose>& poses) {
  AtomicWriter w(file);
  std::string s = "# t px py pz qx qy qz qw\n";
  char buf[32];
  for (const auto& p : poses) {
    // Seconds with nanosecond digits: exact for any t_ns below 2^53 ns (104 days).
    std::snprintf(buf, sizeof(buf), "%lld.%09lld", static_cast<long long>(p.t / kNsPerS),
                  static_cast<long long>(p.t % kNsPerS));
    s += buf;
    for (double v : {p.T.t.x(), p.T.t.y(), p.T.t.z(), p.T.q.x(), p.T.q.y(), p.T.q.z(), p.T.q.w()}) {
      s += ' ';
      append_double(s, v);
    }
    s += '\n';
  }
  w.out() << s;
  w.commit();
}

SequencePaths find_sequence(const fs::path& dir) {
  if (!fs::is_directory(dir)) throw InputError(dir.string(), "", "sequence folder does not exist");
  SequencePaths p;
  p.dir = dir;
  p.yaml = dir / "sequence.yaml";
  if (!fs::exists(p.yaml)) throw InputError(p.yaml.string(), "", "file does not exist (every sequence has one)");
  if (fs::exists(dir / "events.h5")) {
    p.events = dir / "events.h5";
  } else if (fs::exists(dir / "events.txt")) {
    p.events = dir / "events.txt";
  }
  if (fs::exists(dir / "radar.csv")) p.radar = dir / "radar.csv";
  if (fs::exists(dir / "imu.csv")) p.imu = dir / "imu.csv";
  if (fs::exists(dir / "groundtruth.csv")) p.groundtruth = dir / "groundtruth.csv";
  return p;
}

Estimate read_estimate(const fs::path& dir) {
  if (!fs::is_directory(dir)) throw InputError(dir.string(), "", "estimate folder does not exist");
  Estimate e;
  if (fs::exists(dir / "front_linear.csv")) e.front_linear = read_vector_estimates(dir / "front_linear.csv");
  if (fs::exists(dir / "front_angular.csv")) e.front_angular = read_vector_estimates(dir / "front_angular.csv");
  if (fs::exists(dir / "twist.csv")) e.twist = read_twist_csv(dir / "twist.csv");
  if (fs::exists(dir / "trajectory_tum.txt")) e.trajectory = read_tum(dir / "trajectory_tum.txt");
  if (!e.front_linear && !e.front_angular && !e.twist && !e.trajectory) {
    throw InputError(dir.string(), "", "no estimate file (front_linear.csv, front_angular.csv, twist.csv, trajectory_tum.txt)");
  }
  return e;
}

}  // namespace twist::io
