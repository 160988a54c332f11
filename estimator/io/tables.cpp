// The CSV and TUM files of a sequence and an estimate. One loop (read_rows) checks what every
// table shares: the header, the column count, finite numbers, and time stamps that are
// non-negative and sorted; each file adds only its own checks.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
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
const std::vector<std::string> kAngHeader = {"t_ns", "wx", "wy", "wz", "cxx", "cxy", "cxz", "cyy", "cyz", "czz"};
const std::vector<std::string>& vector_header(VectorKind kind) { return kind == VectorKind::kAngular ? kAngHeader : kVecHeader; }
// twist.csv: t_ns, v_B, w_B, then the upper triangle of their 6x6 covariance row by row
// (cvxvx, cvxvy, ..., cwzwz). Files written before the covariance have the first 7 columns only.
const char* const kTwistAxes[6] = {"vx", "vy", "vz", "wx", "wy", "wz"};
std::vector<std::string> twist_header() {
  std::vector<std::string> h = {"t_ns"};
  for (const char* a : kTwistAxes) h.push_back(a);
  for (int i = 0; i < 6; ++i)
    for (int j = i; j < 6; ++j) h.push_back(std::string("c") + kTwistAxes[i] + kTwistAxes[j]);
  return h;
}
const std::vector<std::string> kTwistHeader = twist_header();
const std::vector<std::string> kTwistHeaderValues = {"t_ns", "vx", "vy", "vz", "wx", "wy", "wz"};

// "a,b,c\n"
std::string header_line(const std::vector<std::string>& h) {
  std::string s;
  for (std::size_t i = 0; i < h.size(); ++i) s += (i ? "," : "") + h[i];
  return s + "\n";
}

enum class Order { kNonDecreasing, kIncreasing };

// The data lines after the header, one at a time, with what every table checks: the header, the
// column count, and time stamps that are non-negative and sorted.
// `older`, when given, is a header accepted as well (same columns under older names); errors
// name `header`.
class RowReader {
 public:
  RowReader(const fs::path& file, const std::vector<std::string>& header, Order order,
            const std::vector<std::string>* older = nullptr)
      : r_(file, ','), columns_(header.size()), order_(order) {
    if (!r_.next()) {
      std::string h = header_line(header);
      h.pop_back();
      throw InputError(file.string(), 1, "empty file (expected header " + h + ")");
    }
    if (older && std::equal(r_.fields().begin(), r_.fields().end(), older->begin(), older->end())) {
      columns_ = older->size();
      older_ = true;
      return;
    }
    r_.expect_header(header);
  }
  // Whether the file has the older header.
  bool older() const { return older_; }
  // The next row's time; false at the end of the file.
  bool next(TimeNs& t) {
    if (!r_.next()) return false;
    r_.expect_fields(columns_);
    t = r_.get_int(0);
    if (t < 0) r_.fail("negative timestamp " + std::to_string(t));
    if (last_ >= 0 && (t < last_ || (order_ == Order::kIncreasing && t == last_))) {
      r_.fail("timestamp " + std::to_string(t) + " is not after the previous one (" + std::to_string(last_) +
              "): rows must be sorted by time");
    }
    last_ = t;
    return true;
  }
  const LineReader& line() const { return r_; }

 private:
  LineReader r_;
  std::size_t columns_;
  Order order_;
  TimeNs last_ = -1;
  bool older_ = false;
};

// Calls row(reader, t_ns) for each data line after the header.
template <class Row>
void read_rows(const fs::path& file, const std::vector<std::string>& header, Order order, Row row,
               const std::vector<std::string>* older = nullptr) {
  RowReader rows(file, header, order, older);
  for (TimeNs t = 0; rows.next(t);) row(rows.line(), t);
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

}  // namespace

// Scans are complete when a row of a later t_ns comes (radars may interleave at one time), so
// the reader holds the scans of one instant: memory for one instant, not for the file.
struct RadarReader::Impl {
  Impl(const fs::path& file, std::vector<RadarCalibration> r)
      : rows(file, kRadarHeader, Order::kNonDecreasing), radars(std::move(r)) {}
  RowReader rows;
  std::vector<RadarCalibration> radars;
  std::vector<RadarScan> ready;  // complete scans of one instant, handed out from the front
  std::size_t next_ready = 0;
  std::vector<RadarScan> open;   // scans of the newest instant
  bool done = false;

  // Adds the current row to its scan (of the instant `t`).
  void add(TimeNs t) {
    const LineReader& r = rows.line();
    const std::int64_t idx = r.get_int(1);
    if (idx < 0 || idx >= static_cast<std::int64_t>(radars.size())) {
      r.fail("radar index " + std::to_string(idx) + " is not defined in sequence.yaml (" +
             std::to_string(radars.size()) + " radars)");
    }
    const Vec3 p = vec3(r, 2);
    const double d = r.get_double(5);
    const double snr = r.get_double(6, true);
    if (radars[idx].dims == 2 && p.z() != 0.0) r.fail("z must be 0 for the 2-D radar '" + radars[idx].name + "'");
    RadarScan* scan = nullptr;
    for (auto& sc : open)
      if (sc.radar == idx) scan = &sc;
    if (!scan) {
      open.push_back({});
      scan = &open.back();
      scan->t = t;
      scan->radar = static_cast<int>(idx);
    }
    scan->points.push_back(p);
    scan->doppler.push_back(d);
    scan->snr_db.push_back(snr);
  }
  // Reads rows until the open instant is complete; false when no scan is left.
  bool fill() {
    ready.clear();
    next_ready = 0;
    for (TimeNs t = 0; !done;) {
      if (!rows.next(t)) {
        done = true;
        break;
      }
      if (!open.empty() && t != open.front().t) {
        ready.swap(open);
        open.clear();
        add(t);
        return true;
      }
      add(t);
    }
    ready.swap(open);
    open.clear();
    return !ready.empty();
  }
};

RadarReader::RadarReader(const fs::path& file, std::vector<RadarCalibration> radars)
    : impl_(std::make_unique<Impl>(file, std::move(radars))) {}
RadarReader::~RadarReader() = default;
RadarReader::RadarReader(RadarReader&&) noexcept = default;
RadarReader& RadarReader::operator=(RadarReader&&) noexcept = default;

bool RadarReader::read(RadarScan& out) {
  Impl& m = *impl_;
  if (m.next_ready == m.ready.size() && !m.fill()) return false;
  out = std::move(m.ready[m.next_ready++]);
  return true;
}

std::vector<RadarScan> read_radar_csv(const fs::path& file, const std::vector<RadarCalibration>& radars) {
  std::vector<RadarScan> scans;
  RadarReader r(file, radars);
  for (RadarScan s; r.read(s);) scans.push_back(std::move(s));
  return scans;
}

struct ImuReader::Impl {
  explicit Impl(const fs::path& file) : rows(file, kImuHeader, Order::kIncreasing) {}
  RowReader rows;
};

ImuReader::ImuReader(const fs::path& file) : impl_(std::make_unique<Impl>(file)) {}
ImuReader::~ImuReader() = default;
ImuReader::ImuReader(ImuReader&&) noexcept = default;
ImuReader& ImuReader::operator=(ImuReader&&) noexcept = default;

bool ImuReader::read(ImuSample& out) {
  TimeNs t = 0;
  if (!impl_->rows.next(t)) return false;
  const LineReader& r = impl_->rows.line();
  out.t = t;
  out.gyro = vec3(r, 1);
  out.acc = vec3(r, 4);
  return true;
}

std::vector<ImuSample> read_imu_csv(const fs::path& file) {
  std::vector<ImuSample> out;
  ImuReader r(file);
  for (ImuSample m; r.read(m);) out.push_back(m);
  return out;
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

std::vector<VectorEstimate> read_vector_estimates(const fs::path& file, VectorKind kind) {
  std::vector<VectorEstimate> out;
  // front_angular.csv was written under the v-named header until the columns were named w.
  const std::vector<std::string>* older = kind == VectorKind::kAngular ? &kVecHeader : nullptr;
  read_rows(file, vector_header(kind), Order::kNonDecreasing, [&](const LineReader& r, TimeNs t) {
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
  }, older);
  return out;
}

std::vector<TwistSample> read_twist_csv(const fs::path& file) {
  std::vector<TwistSample> out;
  RowReader rows(file, kTwistHeader, Order::kIncreasing, &kTwistHeaderValues);
  for (TimeNs t = 0; rows.next(t);) {
    const LineReader& r = rows.line();
    TwistSample m;
    m.t = t;
    m.v = vec3(r, 1, true);
    m.w = vec3(r, 4, true);
    if (!rows.older()) {
      std::size_t c = 7;
      for (int i = 0; i < 6; ++i)
        for (int j = i; j < 6; ++j) m.cov(i, j) = m.cov(j, i) = r.get_double(c++, true);
      for (int i = 0; i < 6; ++i) {
        if (m.cov(i, i) < 0) r.fail(std::string("negative variance c") + kTwistAxes[i] + kTwistAxes[i]);
      }
    }
    out.push_back(m);
  }
  return out;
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

// --- writers ---------------------------------------------------------------------------------
// One row format per table; TableWriter<Row> buffers rows and writes them to FILE.partial.
namespace {

template <class Row>
struct Format;


template <>
struct Format<RadarScan> {
  static std::string header(VectorKind) { return header_line(kRadarHeader); }
  static void rows(std::string& s, const RadarScan& sc, const std::string& file) {
    if (sc.doppler.size() != sc.size() || (!sc.snr_db.empty() && sc.snr_db.size() != sc.size()))
      throw InputError(file, "", "scan at t_ns " + std::to_string(sc.t) + " has mismatched field sizes");
    for (std::size_t i = 0; i < sc.size(); ++i) {
      append_int(s, sc.t);
      s += ',';
      append_int(s, sc.radar);
      put3(s, sc.points[i]);
      put(s, sc.doppler[i]);
      put(s, sc.snr_db.empty() ? nan() : sc.snr_db[i]);
      s += '\n';
    }
  }
};

template <>
struct Format<ImuSample> {
  static std::string header(VectorKind) { return header_line(kImuHeader); }
  static void rows(std::string& s, const ImuSample& m, const std::string&) {
    append_int(s, m.t);
    put3(s, m.gyro);
    put3(s, m.acc);
    s += '\n';
  }
};

template <>
struct Format<TwistSample> {
  static std::string header(VectorKind) { return header_line(kTwistHeader); }
  static void rows(std::string& s, const TwistSample& w, const std::string&) {
    append_int(s, w.t);
    put3(s, w.v);
    put3(s, w.w);
    for (int i = 0; i < 6; ++i)
      for (int j = i; j < 6; ++j) put(s, w.cov(i, j));
    s += '\n';
  }
};

template <>
struct Format<GroundTruthSample> {
  static std::string header(VectorKind) { return header_line(kGtHeader); }
  static void rows(std::string& s, const GroundTruthSample& g, const std::string&) {
    append_int(s, g.t);
    put3(s, g.T_W_B.t);
    for (double v : {g.T_W_B.q.x(), g.T_W_B.q.y(), g.T_W_B.q.z(), g.T_W_B.q.w()}) put(s, v);
    put3(s, g.v_B);
    put3(s, g.w_B);
    s += '\n';
  }
};

template <>
struct Format<VectorEstimate> {
  static std::string header(VectorKind kind) { return header_line(vector_header(kind)); }
  static void rows(std::string& s, const VectorEstimate& e, const std::string&) {
    append_int(s, e.t);
    put3(s, e.value);
    for (double v : {e.cov(0, 0), e.cov(0, 1), e.cov(0, 2), e.cov(1, 1), e.cov(1, 2), e.cov(2, 2)}) put(s, v);
    s += '\n';
  }
};

// TUM: seconds with nanosecond digits (exact for any t_ns below 2^53 ns, 104 days).
template <>
struct Format<StampedPose> {
  static std::string header(VectorKind) { return "# t px py pz qx qy qz qw\n"; }
  static void rows(std::string& s, const StampedPose& p, const std::string&) {
    char buf[32];
    std::snprintf(buf, sizeof(buf), "%lld.%09lld", static_cast<long long>(p.t / kNsPerS),
                  static_cast<long long>(p.t % kNsPerS));
    s += buf;
    for (double v : {p.T.t.x(), p.T.t.y(), p.T.t.z(), p.T.q.x(), p.T.q.y(), p.T.q.z(), p.T.q.w()}) {
      s += ' ';
      append_double(s, v);
    }
    s += '\n';
  }
};

template <class Row>
void write_all(const fs::path& file, const std::vector<Row>& rows, VectorKind kind = VectorKind::kLinear) {
  TableWriter<Row> w(file, kind);
  for (const auto& r : rows) w.write(r);
  w.close();
}

}  // namespace

template <class Row>
struct TableWriter<Row>::Impl {
  Impl(const fs::path& file, VectorKind kind) : out(file), name(file.string()), buf(Format<Row>::header(kind)) {}
  AtomicWriter out;
  std::string name;
  std::string buf;
  TimeNs last = std::numeric_limits<TimeNs>::min();
};

template <class Row>
TableWriter<Row>::TableWriter(const fs::path& file, VectorKind kind) : impl_(std::make_unique<Impl>(file, kind)) {}
template <class Row>
TableWriter<Row>::~TableWriter() = default;

template <class Row>
void TableWriter<Row>::write(const Row& row) {
  Impl& w = *impl_;
  if (row.t < w.last) throw InputError(w.name, "", "rows to write are not sorted by time (t_ns " + std::to_string(row.t) + ")");
  w.last = row.t;
  Format<Row>::rows(w.buf, row, w.name);
  if (w.buf.size() > (1 << 20)) {
    w.out.out() << w.buf;
    w.buf.clear();
  }
}

template <class Row>
void TableWriter<Row>::close() {
  impl_->out.out() << impl_->buf;
  impl_->buf.clear();
  impl_->out.commit();
}

template class TableWriter<RadarScan>;
template class TableWriter<ImuSample>;
template class TableWriter<GroundTruthSample>;
template class TableWriter<VectorEstimate>;
template class TableWriter<TwistSample>;
template class TableWriter<StampedPose>;

void write_radar_csv(const fs::path& file, const std::vector<RadarScan>& scans) { write_all(file, scans); }
void write_imu_csv(const fs::path& file, const std::vector<ImuSample>& imu) { write_all(file, imu); }
void write_groundtruth_csv(const fs::path& file, const std::vector<GroundTruthSample>& gt) { write_all(file, gt); }
void write_vector_estimates(const fs::path& file, const std::vector<VectorEstimate>& est, VectorKind kind) {
  write_all(file, est, kind);
}
void write_twist_csv(const fs::path& file, const std::vector<TwistSample>& twist) { write_all(file, twist); }
void write_tum(const fs::path& file, const std::vector<StampedPose>& poses) { write_all(file, poses); }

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
  if (fs::exists(dir / "front_angular.csv")) e.front_angular = read_vector_estimates(dir / "front_angular.csv", VectorKind::kAngular);
  if (fs::exists(dir / "twist.csv")) e.twist = read_twist_csv(dir / "twist.csv");
  if (fs::exists(dir / "trajectory_tum.txt")) e.trajectory = read_tum(dir / "trajectory_tum.txt");
  if (!e.front_linear && !e.front_angular && !e.twist && !e.trajectory) {
    throw InputError(dir.string(), "", "no estimate file (front_linear.csv, front_angular.csv, twist.csv, trajectory_tum.txt)");
  }
  return e;
}

}  // namespace twist::io
