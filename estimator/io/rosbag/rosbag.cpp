// ROS 1 bags <-> sequence folders: the mapping is documented in twist/io/rosbag.h.
#include "twist/io/rosbag.h"

#include <geometry_msgs/PoseStamped.h>
#include <geometry_msgs/TwistStamped.h>
#include <nav_msgs/Odometry.h>
#include <rosbag/bag.h>
#include <rosbag/exceptions.h>
#include <rosbag/view.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Imu.h>
#include <sensor_msgs/PointCloud2.h>
#include <std_msgs/String.h>
#include <tf2_msgs/TFMessage.h>

#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <deque>
#include <fstream>
#include <limits>
#include <map>
#include <optional>
#include <sstream>

#include "event_msgs.h"
#include "twist/error.h"
#include "twist/io/events.h"
#include "twist/io/options.h"
#include "twist/io/sequence.h"
#include "twist/io/text.h"

namespace twist::io {
namespace fs = std::filesystem;

namespace {

// A list of topic names in YAML: [a, b].
struct StringListCodec {
  static bool read(const YAML::Node& n, std::vector<std::string>& v) {
    if (!n.IsSequence()) return false;
    v.clear();
    for (const auto& e : n) {
      if (!e.IsScalar()) return false;
      v.push_back(e.Scalar());
    }
    return true;
  }
  static std::string text(const std::vector<std::string>& v) {
    std::string s = "[";
    for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + Codec<std::string>::text(v[i]);
    return s + "]";
  }
  static std::string type() { return "a list of topic names"; }
  static double number(const std::vector<std::string>&) { return 0.0; }
};

// --- times ---------------------------------------------------------------------------------------
// ROS time is unsigned seconds + nanoseconds: an int64 ns count maps one to one onto it for
// 0 <= t < 2^32 s. `where_of` makes the error's place, called only on an error (events convert by the million).
template <class Where>
ros::Time to_ros(TimeNs t, const std::string& file, Where where_of) {
  if (t >= 0 && t / kNsPerS <= static_cast<TimeNs>(std::numeric_limits<std::uint32_t>::max()))
    return ros::Time(static_cast<std::uint32_t>(t / kNsPerS), static_cast<std::uint32_t>(t % kNsPerS));
  const std::string where = where_of();
  if (t < 0)
    throw InputError(file, where, "time " + std::to_string(t) + " ns is negative: a ROS time is unsigned (seconds since 1970)");
  throw InputError(file, where, "time " + std::to_string(t) + " ns is beyond a ROS time's 32-bit seconds");
}
// rosbag refuses a record time below ros::TIME_MIN (1 ns): a stamp of 0 is recorded at 1 ns.
ros::Time record_time(const ros::Time& stamp) { return stamp < ros::TIME_MIN ? ros::TIME_MIN : stamp; }

// --- conversions between twist's and ROS's geometry types ---------------------------------------
geometry_msgs::Quaternion to_msg(const Quat& q) {
  geometry_msgs::Quaternion m;
  m.x = q.x();
  m.y = q.y();
  m.z = q.z();
  m.w = q.w();
  return m;
}
geometry_msgs::Vector3 to_vec3(const Vec3& v) {
  geometry_msgs::Vector3 m;
  m.x = v.x();
  m.y = v.y();
  m.z = v.z();
  return m;
}
geometry_msgs::Point to_point(const Vec3& v) {
  geometry_msgs::Point m;
  m.x = v.x();
  m.y = v.y();
  m.z = v.z();
  return m;
}
Vec3 from_msg(const geometry_msgs::Vector3& v) { return {v.x, v.y, v.z}; }
Vec3 from_msg(const geometry_msgs::Point& v) { return {v.x, v.y, v.z}; }

// A recorded quaternion's rounding is kept (the round trip is exact); one visibly off 1 (a
// float32 recording) is normalised.
void normalize_if_off(Quat& q) {
  if (std::abs(q.norm() - 1.0) > 1e-9) q.normalize();
}

std::string strip_slash(const std::string& f) { return !f.empty() && f[0] == '/' ? f.substr(1) : f; }

// ==================================================================================================
// Writing
// ==================================================================================================

class BagOut {
 public:
  BagOut(const fs::path& final_path) : path_(final_path), tmp_(final_path.string() + ".partial") {
    fs::remove(tmp_);
    try {
      bag_.open(tmp_.string(), rosbag::bagmode::Write);
    } catch (const rosbag::BagException& e) {
      throw InputError(path_.string(), "", std::string("cannot write a bag: ") + e.what());
    }
  }
  ~BagOut() {
    if (!done_) {
      try {
        bag_.close();
      } catch (...) {
      }
      std::error_code ec;
      fs::remove(tmp_, ec);
    }
  }
  template <class M>
  void write(const std::string& topic, const ros::Time& stamp, const M& msg, bool latched = false) {
    try {
      if (latched) {
        // rosbag stores a given connection header as it is: it must name the type itself.
        auto header = boost::make_shared<ros::M_string>();
        (*header)["type"] = ros::message_traits::datatype(msg);
        (*header)["md5sum"] = ros::message_traits::md5sum(msg);
        (*header)["message_definition"] = ros::message_traits::definition(msg);
        (*header)["latching"] = "1";
        (*header)["callerid"] = "/twist_convert";
        bag_.write(topic, record_time(stamp), msg, header);
      } else {
        bag_.write(topic, record_time(stamp), msg);
      }
    } catch (const rosbag::BagException& e) {
      throw InputError(path_.string(), topic, std::string("cannot write: ") + e.what());
    }
  }
  void commit() {
    bag_.close();
    fs::rename(tmp_, path_);
    done_ = true;
  }
  const std::string name() const { return path_.string(); }

 private:
  fs::path path_, tmp_;
  rosbag::Bag bag_;
  bool done_ = false;
};

geometry_msgs::TransformStamped transform_msg(const std::string& parent, const std::string& child, const Pose& T) {
  geometry_msgs::TransformStamped m;
  m.header.frame_id = parent;
  m.child_frame_id = child;
  m.transform.translation = to_vec3(T.t);
  m.transform.rotation = to_msg(T.q);
  return m;
}

std::string radar_topic(const BagTopics& topics, std::size_t i) {
  return i < topics.radars.size() ? topics.radars[i] : "/radar" + std::to_string(i) + "/points";
}
std::string radar_frame(const RadarCalibration& r, std::size_t i) {
  return r.name.empty() ? "radar" + std::to_string(i) : r.name;
}

sensor_msgs::CameraInfo camera_info_msg(const CameraCalibration& k, const std::string& frame) {
  sensor_msgs::CameraInfo m;
  m.header.frame_id = frame;
  m.width = static_cast<std::uint32_t>(k.width);
  m.height = static_cast<std::uint32_t>(k.height);
  if (k.distortion.model == "equidistant") {
    m.distortion_model = "equidistant";
    m.D = k.distortion.coeffs;
  } else {
    m.distortion_model = "plumb_bob";  // radtan, or none: D of zeros
    m.D = k.distortion.coeffs;
    m.D.resize(5, 0.0);
  }
  m.K = {k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1};
  m.R = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  m.P = {k.fx, 0, k.cx, 0, 0, k.fy, k.cy, 0, 0, 0, 1, 0};
  return m;
}

sensor_msgs::PointCloud2 cloud_msg(const RadarScan& s, const std::string& frame, std::uint32_t seq, bool f32,
                                   const std::string& file) {
  sensor_msgs::PointCloud2 m;
  m.header.stamp = to_ros(s.t, file, [&] { return "radar scan at t_ns " + std::to_string(s.t); });
  m.header.frame_id = frame;
  m.header.seq = seq;
  const std::uint8_t type = f32 ? sensor_msgs::PointField::FLOAT32 : sensor_msgs::PointField::FLOAT64;
  const std::uint32_t size = f32 ? 4 : 8;
  const char* names[] = {"x", "y", "z", "doppler", "snr_db"};
  for (std::uint32_t i = 0; i < 5; ++i) {
    sensor_msgs::PointField f;
    f.name = names[i];
    f.offset = i * size;
    f.datatype = type;
    f.count = 1;
    m.fields.push_back(f);
  }
  m.height = 1;
  m.width = static_cast<std::uint32_t>(s.size());
  m.is_bigendian = false;  // the host's order (x86, arm64: little endian)
  m.point_step = 5 * size;
  m.row_step = m.point_step * m.width;
  m.data.resize(m.row_step);
  bool dense = true;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const double snr = s.snr_db.empty() ? nan() : s.snr_db[i];
    const double v[5] = {s.points[i].x(), s.points[i].y(), s.points[i].z(), s.doppler[i], snr};
    dense = dense && std::isfinite(snr);
    std::uint8_t* p = m.data.data() + i * m.point_step;
    for (int j = 0; j < 5; ++j) {
      if (f32) {
        const float x = static_cast<float>(v[j]);
        std::memcpy(p + j * 4, &x, 4);
      } else {
        std::memcpy(p + j * 8, &v[j], 8);
      }
    }
  }
  m.is_dense = dense;
  return m;
}

std::string read_text_file(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) throw InputError(p.string(), "", "cannot read");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// ==================================================================================================
// Reading
// ==================================================================================================

struct Connection {
  std::string datatype, md5;
};

// rosbag_storage (Debian 12's 1.15) trusts the lengths and offsets a bag holds: a damaged bag
// (a few flipped bytes in a chunk) makes ros::Header::parse read past its buffer and crash,
// found by mutating small bags (tests/rosbag/bad_bags.py). While a bag is open for reading, a
// SIGSEGV, SIGBUS or SIGFPE therefore ends the process as a refused input does, as libhdf5's
// guard does in io/events.cpp: "<tool>: error: BAG: ..." and exit status 1; the outputs stay
// under their temporary names (*.partial). Installed only inside the guard; the fuzz and
// AddressSanitizer builds leave it out, so that a crash in twist's own code is reported there.
#if defined(TWIST_FUZZING) || defined(__SANITIZE_ADDRESS__)
#define TWIST_NO_CRASH_GUARD 1
#endif
class RosbagCrashGuard {
 public:
  explicit RosbagCrashGuard(const std::string& file) {
#ifndef TWIST_NO_CRASH_GUARD
    if (depth_++ > 0) return;
    const std::string m = std::string(program_invocation_short_name) + ": error: " + file +
                          ": rosbag_storage crashed reading this file (a damaged bag)\n";
    length_ = std::min(m.size(), sizeof(message_));
    std::memcpy(message_, m.data(), length_);
    struct sigaction sa {};
    sa.sa_handler = &RosbagCrashGuard::on_signal;
    sigemptyset(&sa.sa_mask);
    for (int i = 0; i < 3; ++i) sigaction(kSignals[i], &sa, &saved_[i]);
#else
    (void)file;
#endif
  }
  ~RosbagCrashGuard() {
#ifndef TWIST_NO_CRASH_GUARD
    if (--depth_ > 0) return;
    for (int i = 0; i < 3; ++i) sigaction(kSignals[i], &saved_[i], nullptr);
#endif
  }
  RosbagCrashGuard(const RosbagCrashGuard&) = delete;
  RosbagCrashGuard& operator=(const RosbagCrashGuard&) = delete;

 private:
  static void on_signal(int) {
    [[maybe_unused]] const ssize_t n = ::write(2, message_, length_);  // async-signal-safe
    ::_exit(1);
  }
  [[maybe_unused]] static constexpr int kSignals[3] = {SIGSEGV, SIGBUS, SIGFPE};
  [[maybe_unused]] static inline int depth_ = 0;
  static inline char message_[1024] = {};
  static inline std::size_t length_ = 0;
  [[maybe_unused]] static inline struct sigaction saved_[3] = {};
};

class BagIn {
 public:
  explicit BagIn(const fs::path& p) : name_(p.string()), guard_(name_) {
    if (!fs::exists(p)) throw InputError(name_, "", "no such file");
    try {
      bag_.open(name_, rosbag::bagmode::Read);
      rosbag::View all(bag_);
      for (const rosbag::ConnectionInfo* c : all.getConnections()) topics_[c->topic] = {c->datatype, c->md5sum};
    } catch (const rosbag::BagUnindexedException&) {
      throw InputError(name_, "", "the bag has no index (truncated, or its recording was cut): run `rosbag reindex` on a copy");
    } catch (const ros::Exception& e) {
      throw InputError(name_, "", std::string("not a readable ROS bag (truncated or damaged?): ") + e.what());
    }
  }
  const std::string& name() const { return name_; }
  bool has(const std::string& topic) const { return topics_.count(topic) != 0; }
  const Connection& connection(const std::string& topic) const { return topics_.at(topic); }
  std::string topic_list() const {
    std::string s;
    for (const auto& [t, c] : topics_) s += (s.empty() ? "" : ", ") + t + " (" + c.datatype + ")";
    return s.empty() ? "none" : s;
  }
  std::vector<std::string> topics() const {
    std::vector<std::string> v;
    for (const auto& [t, c] : topics_) v.push_back(t);
    return v;
  }
  [[noreturn]] void missing(const std::string& topic, const std::string& what) const {
    throw InputError(name_, topic, "no such topic (" + what + "); the bag has: " + topic_list());
  }
  void expect_type(const std::string& topic, const std::vector<std::string>& types) const {
    const std::string& t = connection(topic).datatype;
    if (std::find(types.begin(), types.end(), t) != types.end()) return;
    std::string want;
    for (const auto& x : types) want += (want.empty() ? "" : " or ") + x;
    throw InputError(name_, topic, "type " + t + ", expected " + want);
  }
  // Calls f(message, index) for every message of `topic` in the bag's order; rosbag's and
  // roscpp's exceptions (a damaged chunk, a message shorter than its type) become InputErrors.
  template <class M, class F>
  void each(const std::string& topic, F f) {
    each_until<M>(topic, [&f](const M& m, std::size_t i) {
      f(m, i);
      return false;
    });
  }
  // The same until f returns true.
  template <class M, class F>
  void each_until(const std::string& topic, F f) {
    std::size_t index = 0;
    try {
      rosbag::View view(bag_, rosbag::TopicQuery(topic));
      for (const rosbag::MessageInstance& mi : view) {
        boost::shared_ptr<M> m = mi.instantiate<M>();
        if (!m)
          throw InputError(name_, where(topic, index),
                           "message of type " + mi.getDataType() + " [" + mi.getMD5Sum() + "], expected " +
                               ros::message_traits::DataType<M>::value() + " [" + ros::message_traits::MD5Sum<M>::value() + "]");
        if (f(*m, index)) return;
        ++index;
      }
    } catch (const InputError&) {
      throw;
    } catch (const std::bad_alloc&) {
      throw InputError(name_, where(topic, index), "message too large to read (damaged bag?)");
    } catch (const ros::Exception& e) {
      throw InputError(name_, where(topic, index), std::string("cannot read (truncated or damaged bag?): ") + e.what());
    }
  }
  static std::string where(const std::string& topic, std::size_t index) {
    return topic + ": message " + std::to_string(index);
  }

 private:
  std::string name_;
  RosbagCrashGuard guard_;  // before bag_: active while the bag is open
  rosbag::Bag bag_;
  std::map<std::string, Connection> topics_;
};

TimeNs from_ros(const ros::Time& t, const std::string& file, const std::string& where) {
  if (t.nsec >= 1000000000u) throw InputError(file, where, "time with nsec " + std::to_string(t.nsec) + " >= 1e9");
  return static_cast<TimeNs>(t.sec) * kNsPerS + static_cast<TimeNs>(t.nsec);
}

// Static transforms: a forest of parent -> child edges, searched both ways.
class TfTree {
 public:
  void add(const geometry_msgs::TransformStamped& m) {
    Pose T;
    T.t = from_msg(m.transform.translation);
    const auto& q = m.transform.rotation;
    T.q = Quat(q.w, q.x, q.y, q.z);
    if (std::abs(T.q.norm() - 1.0) > 1e-3 || !T.t.allFinite())
      throw std::runtime_error("transform " + m.header.frame_id + " -> " + m.child_frame_id + " is not a rigid motion");
    T.q.normalize();
    edges_.push_back({strip_slash(m.header.frame_id), strip_slash(m.child_frame_id), T});
  }
  // T_from_to, or nothing when the frames are not connected.
  std::optional<Pose> lookup(const std::string& from, const std::string& to) const {
    const std::string a = strip_slash(from), b = strip_slash(to);
    std::map<std::string, Pose> seen{{a, Pose{}}};  // T_a_frame
    std::deque<std::string> queue{a};
    while (!queue.empty()) {
      const std::string f = queue.front();
      queue.pop_front();
      if (f == b) return seen[f];
      for (const auto& e : edges_) {
        if (e.parent == f && !seen.count(e.child)) {
          seen[e.child] = seen[f] * e.T;
          queue.push_back(e.child);
        } else if (e.child == f && !seen.count(e.parent)) {
          seen[e.parent] = seen[f] * e.T.inverse();
          queue.push_back(e.parent);
        }
      }
    }
    return std::nullopt;
  }
  std::string list() const {
    std::string s;
    for (const auto& e : edges_) s += (s.empty() ? "" : ", ") + e.parent + " -> " + e.child;
    return s.empty() ? "none" : s;
  }

 private:
  struct Edge {
    std::string parent, child;
    Pose T;
  };
  std::vector<Edge> edges_;
};

// A PointCloud2 field's value at `p` as a double (any numeric type).
double field_value(const std::uint8_t* p, std::uint8_t type) {
  using F = sensor_msgs::PointField;
  auto get = [p](auto v) {
    std::memcpy(&v, p, sizeof(v));
    return static_cast<double>(v);
  };
  switch (type) {
    case F::INT8: return get(std::int8_t{});
    case F::UINT8: return get(std::uint8_t{});
    case F::INT16: return get(std::int16_t{});
    case F::UINT16: return get(std::uint16_t{});
    case F::INT32: return get(std::int32_t{});
    case F::UINT32: return get(std::uint32_t{});
    case F::FLOAT32: return get(float{});
    case F::FLOAT64: return get(double{});
  }
  return nan();
}
std::uint32_t field_size(std::uint8_t type) {
  using F = sensor_msgs::PointField;
  switch (type) {
    case F::INT8: case F::UINT8: return 1;
    case F::INT16: case F::UINT16: return 2;
    case F::INT32: case F::UINT32: case F::FLOAT32: return 4;
    case F::FLOAT64: return 8;
  }
  return 0;
}

const std::vector<std::string>& doppler_names() {
  static const std::vector<std::string> n = {"doppler", "v_doppler_mps", "radial_velocity", "velocity", "vr"};
  return n;
}
const std::vector<std::string>& snr_names() {
  static const std::vector<std::string> n = {"snr_db", "snr", "rcs"};
  return n;
}

struct CloudFields {
  const sensor_msgs::PointField *x = nullptr, *y = nullptr, *z = nullptr, *doppler = nullptr, *snr = nullptr;
};

// A radar scan from one cloud; the fields are looked up by name (the Doppler one among the known
// names or the one configured). Points with a non-finite coordinate or Doppler are dropped and
// counted in `dropped`.
RadarScan scan_of(const sensor_msgs::PointCloud2& m, const BagTopics& topics, const std::string& file,
                  const std::string& where, std::string& doppler_used, std::size_t& dropped) {
  auto find = [&](const std::string& name) -> const sensor_msgs::PointField* {
    for (const auto& f : m.fields)
      if (f.name == name) return &f;
    return nullptr;
  };
  auto field_list = [&]() {
    std::string s;
    for (const auto& f : m.fields) s += (s.empty() ? "" : ", ") + f.name;
    return s.empty() ? std::string("none") : s;
  };
  CloudFields c;
  c.x = find("x");
  c.y = find("y");
  c.z = find("z");
  if (!c.x || !c.y || !c.z) throw InputError(file, where, "PointCloud2 without x, y, z fields; it has: " + field_list());
  if (!topics.doppler_field.empty()) {
    c.doppler = find(topics.doppler_field);
    if (!c.doppler)
      throw InputError(file, where, "no Doppler field '" + topics.doppler_field + "' (doppler_field of the topics map); the cloud has: " + field_list());
  } else {
    for (const auto& n : doppler_names())
      if ((c.doppler = find(n))) break;
    if (!c.doppler)
      throw InputError(file, where,
                       "no Doppler field (looked for doppler, v_doppler_mps, radial_velocity, velocity, vr; name yours "
                       "with doppler_field in a --topics map); the cloud has: " + field_list());
  }
  doppler_used = c.doppler->name;
  if (!topics.snr_field.empty()) {
    c.snr = find(topics.snr_field);
    if (!c.snr) throw InputError(file, where, "no SNR field '" + topics.snr_field + "'; the cloud has: " + field_list());
  } else {
    for (const auto& n : snr_names())
      if ((c.snr = find(n))) break;
  }
  if (m.is_bigendian) throw InputError(file, where, "big-endian PointCloud2 is not supported");
  for (const sensor_msgs::PointField* f : {c.x, c.y, c.z, c.doppler, c.snr}) {
    if (!f) continue;
    const std::uint32_t s = field_size(f->datatype);
    if (s == 0) throw InputError(file, where, "field " + f->name + " has unknown datatype " + std::to_string(f->datatype));
    if (f->offset + s > m.point_step)
      throw InputError(file, where, "field " + f->name + " lies beyond point_step " + std::to_string(m.point_step));
  }
  const std::uint64_t rows = m.height, cols = m.width;
  if (cols > 0 && (static_cast<std::uint64_t>(m.point_step) * cols > m.row_step ||
                   static_cast<std::uint64_t>(m.row_step) * rows > m.data.size()))
    throw InputError(file, where, "PointCloud2 data shorter than height x row_step (" + std::to_string(m.data.size()) + " bytes)");
  RadarScan s;
  for (std::uint64_t r = 0; r < rows; ++r) {
    for (std::uint64_t k = 0; k < cols; ++k) {
      const std::uint8_t* p = m.data.data() + r * m.row_step + k * m.point_step;
      const Vec3 q(field_value(p + c.x->offset, c.x->datatype), field_value(p + c.y->offset, c.y->datatype),
                   field_value(p + c.z->offset, c.z->datatype));
      const double d = field_value(p + c.doppler->offset, c.doppler->datatype);
      if (!q.allFinite() || !std::isfinite(d)) {
        ++dropped;
        continue;
      }
      s.points.push_back(q);
      s.doppler.push_back(d);
      s.snr_db.push_back(c.snr ? field_value(p + c.snr->offset, c.snr->datatype) : nan());
    }
  }
  return s;
}

Pose pose_of(const geometry_msgs::Pose& m, const std::string& file, const std::string& where) {
  Pose T;
  T.q = Quat(m.orientation.w, m.orientation.x, m.orientation.y, m.orientation.z);
  if (std::abs(T.q.norm() - 1.0) > 1e-3) throw InputError(file, where, "orientation is not a unit quaternion");
  normalize_if_off(T.q);
  T.t = from_msg(m.position);
  return T;
}

// Ground truth from poses alone: v_W = dp/dt and w_B = log(R_a^T R_b) / (t_b - t_a) over the
// neighbours a, b of each sample (central; one-sided at the ends), v_B = R_WB^T v_W.
std::vector<GroundTruthSample> twist_from_poses(const std::map<TimeNs, Pose>& poses) {
  std::vector<std::pair<TimeNs, Pose>> p(poses.begin(), poses.end());
  std::vector<GroundTruthSample> gt;
  if (p.size() < 2) return gt;
  for (std::size_t k = 0; k < p.size(); ++k) {
    const std::size_t a = k == 0 ? 0 : k - 1, b = k + 1 == p.size() ? k : k + 1;
    const double dt = ns_to_s(p[b].first - p[a].first);
    GroundTruthSample g;
    g.t = p[k].first;
    g.T_W_B = p[k].second;
    const Vec3 v_W = (p[b].second.t - p[a].second.t) / dt;
    g.v_B = g.T_W_B.q.conjugate() * v_W;
    const Eigen::AngleAxisd d(p[a].second.q.conjugate() * p[b].second.q);
    g.w_B = d.axis() * d.angle() / dt;  // in the frame of a, which is B's to first order
    gt.push_back(g);
  }
  return gt;
}

Distortion distortion_of(const sensor_msgs::CameraInfo& m, const std::string& file, const std::string& where) {
  Distortion d;
  const bool zero = std::all_of(m.D.begin(), m.D.end(), [](double v) { return v == 0.0; });
  if (zero) return d;  // none
  if (m.distortion_model == "plumb_bob" || m.distortion_model == "radtan") {
    if (m.D.size() != 4 && m.D.size() != 5)
      throw InputError(file, where, "plumb_bob distortion with " + std::to_string(m.D.size()) + " coefficients (4 or 5 expected)");
    d.model = "radtan";
  } else if (m.distortion_model == "equidistant" || m.distortion_model == "fisheye") {
    if (m.D.size() != 4)
      throw InputError(file, where, "equidistant distortion with " + std::to_string(m.D.size()) + " coefficients (4 expected)");
    d.model = "equidistant";
  } else {
    throw InputError(file, where, "distortion model '" + m.distortion_model + "' (twist knows plumb_bob and equidistant)");
  }
  d.coeffs = m.D;
  return d;
}

}  // namespace

// ==================================================================================================

const Fields<BagTopics>& bag_topics_fields() {
  using T = BagTopics;
  static const Fields<T> f = Fields<T>()
      .value("sequence_yaml", &T::sequence_yaml, "", "std_msgs/String: the sequence.yaml twist writes into its bags")
      .value("events", &T::events, "", "dvs_msgs/EventArray or prophesee_event_msgs/EventArray")
      .value("camera_info", &T::camera_info, "", "sensor_msgs/CameraInfo of the event camera")
      .value<std::vector<std::string>, StringListCodec>("radars", &T::radars, "",
                                                       "sensor_msgs/PointCloud2, one topic per radar (empty: /radar<i>/points)")
      .value("imu", &T::imu, "", "sensor_msgs/Imu")
      .value("odometry", &T::odometry, "", "nav_msgs/Odometry ground truth (twist in child_frame_id = body)")
      .value("pose", &T::pose, "", "geometry_msgs/PoseStamped ground truth (with twist)")
      .value("twist", &T::twist, "", "geometry_msgs/TwistStamped ground truth (with pose)")
      .value("tf_static", &T::tf_static, "", "tf2_msgs/TFMessage: the sensors' extrinsics")
      .value("doppler_field", &T::doppler_field, "", "PointCloud2 field of the Doppler (empty: doppler, v_doppler_mps, radial_velocity, velocity, vr)")
      .value("snr_field", &T::snr_field, "", "PointCloud2 field of the SNR (empty: snr_db, snr, rcs)")
      .value("body_frame", &T::body_frame, "", "tf frame of the body B")
      .value("world_frame", &T::world_frame, "", "tf frame of the world W (written)")
      .value("camera_frame", &T::camera_frame, "", "tf frame of the camera (written)");
  return f;
}

BagTopics read_bag_topics(const fs::path& file) {
  BagTopics t;
  const YAML::Node root = load_yaml_file(file);
  bag_topics_fields().read(root, t, file.string(), "");
  if (root.IsMap())
    for (const auto& kv : root) t.given.push_back(kv.first.Scalar());
  return t;
}

bool is_bag_path(const fs::path& p) { return p.extension() == ".bag"; }

// ---- sequence -> bag ----------------------------------------------------------------------------
BagSummary write_sequence_to_bag(const fs::path& seq_dir, const fs::path& bag_path, const BagTopics& topics,
                                 const BagWriteOptions& opt) {
  const SequencePaths paths = find_sequence(seq_dir);
  const SequenceInfo info = read_sequence_info(paths.yaml);
  if (opt.max_events_per_message == 0 || opt.max_message_span_ns <= 0)
    throw InputError("options", "", "events per message and message span must be > 0");
  BagSummary sum;
  BagOut bag(bag_path);

  // sequence.yaml's own text: what no standard message holds (noise, offsets, the generator's notes).
  std_msgs::String yaml;
  yaml.data = read_text_file(paths.yaml);
  bag.write(topics.sequence_yaml, ros::TIME_MIN, yaml, true);
  sum.sequence_yaml = true;

  tf2_msgs::TFMessage tf;
  if (info.camera) tf.transforms.push_back(transform_msg(topics.body_frame, topics.camera_frame, info.camera->T_B_S));
  for (std::size_t i = 0; i < info.radars.size(); ++i)
    tf.transforms.push_back(transform_msg(topics.body_frame, radar_frame(info.radars[i], i), info.radars[i].T_B_S));
  if (info.imu) tf.transforms.push_back(transform_msg(topics.body_frame, "imu", info.imu->T_B_S));
  if (!tf.transforms.empty()) bag.write(topics.tf_static, ros::TIME_MIN, tf, true);

  if (info.camera) {
    bag.write(topics.camera_info, ros::TIME_MIN, camera_info_msg(*info.camera, topics.camera_frame), true);
    sum.camera = true;
  }

  if (!paths.events.empty()) {
    const int w = info.camera ? info.camera->width : 0, h = info.camera ? info.camera->height : 0;
    EventReader reader(paths.events, w, h);
    std::vector<Event> chunk;
    rosmsg::dvs_msgs::EventArray msg;
    msg.header.frame_id = topics.camera_frame;
    msg.width = static_cast<std::uint32_t>(w);
    msg.height = static_cast<std::uint32_t>(h);
    std::uint32_t seq = 0;
    TimeNs first = 0;
    auto flush = [&]() {
      if (msg.events.empty()) return;
      msg.header.seq = seq++;
      msg.header.stamp = msg.events.front().ts;  // the first event's time
      bag.write(topics.events, msg.header.stamp, msg);
      ++sum.event_messages;
      msg.events.clear();
    };
    while (reader.read(chunk)) {
      for (const Event& e : chunk) {
        if (!msg.events.empty() &&
            (msg.events.size() >= opt.max_events_per_message || e.t - first >= opt.max_message_span_ns))
          flush();
        if (msg.events.empty()) first = e.t;
        rosmsg::dvs_msgs::Event m;
        m.x = e.x;
        m.y = e.y;
        m.ts = to_ros(e.t, paths.events.string(), [&] { return "event " + std::to_string(sum.events); });
        m.polarity = e.p > 0 ? 1 : 0;
        msg.events.push_back(m);
        ++sum.events;
      }
    }
    flush();
  }

  if (!paths.radar.empty()) {
    RadarReader reader(paths.radar, info.radars);
    RadarScan s;
    std::uint32_t row = 0;  // scan order in radar.csv: orders scans of equal time on the way back
    while (reader.read(s)) {
      const auto i = static_cast<std::size_t>(s.radar);
      sensor_msgs::PointCloud2 m = cloud_msg(s, radar_frame(info.radars[i], i), row++, opt.radar_float32, paths.radar.string());
      bag.write(radar_topic(topics, i), m.header.stamp, m);
      ++sum.scans;
      sum.detections += s.size();
    }
  }
  sum.radars = info.radars.size();

  if (!paths.imu.empty()) {
    std::uint32_t seq = 0;
    for (const ImuSample& s : read_imu_csv(paths.imu)) {
      sensor_msgs::Imu m;
      m.header.seq = seq++;
      m.header.stamp = to_ros(s.t, paths.imu.string(), [&] { return "t_ns " + std::to_string(s.t); });
      m.header.frame_id = topics.body_frame;  // imu.csv is in B
      m.orientation_covariance[0] = -1;       // no orientation (REP 145)
      m.angular_velocity = to_vec3(s.gyro);
      m.linear_acceleration = to_vec3(s.acc);
      bag.write(topics.imu, m.header.stamp, m);
      ++sum.imu;
    }
  }

  if (!paths.groundtruth.empty()) {
    std::uint32_t seq = 0;
    for (const GroundTruthSample& g : read_groundtruth_csv(paths.groundtruth)) {
      nav_msgs::Odometry m;
      m.header.seq = seq++;
      m.header.stamp = to_ros(g.t, paths.groundtruth.string(), [&] { return "t_ns " + std::to_string(g.t); });
      m.header.frame_id = topics.world_frame;
      m.child_frame_id = topics.body_frame;
      m.pose.pose.position = to_point(g.T_W_B.t);
      m.pose.pose.orientation = to_msg(g.T_W_B.q);
      m.twist.twist.linear = to_vec3(g.v_B);  // in child_frame_id = B (REP 105): DESIGN's v_B
      m.twist.twist.angular = to_vec3(g.w_B);
      bag.write(topics.odometry, m.header.stamp, m);
      ++sum.groundtruth;
    }
  }
  bag.commit();
  return sum;
}

// ---- bag -> sequence ----------------------------------------------------------------------------
BagSummary read_bag_to_sequence(const fs::path& bag_path, const fs::path& out_dir, const BagTopics& topics) {
  BagIn bag(bag_path);
  const std::string file = bag.name();
  BagSummary sum;
  auto given = [&](const std::string& key) {
    return std::find(topics.given.begin(), topics.given.end(), key) != topics.given.end();
  };
  // A topic the map names must be there; a default one may be absent (that part is then missing).
  auto present = [&](const std::string& key, const std::string& topic, const std::string& what) {
    if (bag.has(topic)) return true;
    if (given(key)) bag.missing(topic, what + ", named by '" + key + "' of the topics map");
    return false;
  };

  // --- sequence.yaml, when twist wrote the bag -----------------------------------------------
  SequenceInfo info;
  std::optional<std::string> yaml_text;
  if (present("sequence_yaml", topics.sequence_yaml, "std_msgs/String")) {
    bag.expect_type(topics.sequence_yaml, {"std_msgs/String"});
    bag.each<std_msgs::String>(topics.sequence_yaml, [&](const std_msgs::String& m, std::size_t) { yaml_text = m.data; });
  }
  if (yaml_text) {
    write_file_atomic(out_dir / "sequence.yaml", *yaml_text);
    try {
      info = read_sequence_info(out_dir / "sequence.yaml");
    } catch (const InputError& e) {
      throw InputError(file, topics.sequence_yaml, std::string("the sequence.yaml it holds is not valid: ") + e.what());
    }
    sum.sequence_yaml = true;
  }

  // --- static transforms -------------------------------------------------------------------------
  TfTree tf;
  if (present("tf_static", topics.tf_static, "tf2_msgs/TFMessage")) {
    bag.expect_type(topics.tf_static, {"tf2_msgs/TFMessage"});
    bag.each<tf2_msgs::TFMessage>(topics.tf_static, [&](const tf2_msgs::TFMessage& m, std::size_t i) {
      for (const auto& t : m.transforms) {
        try {
          tf.add(t);
        } catch (const std::runtime_error& e) {
          throw InputError(file, BagIn::where(topics.tf_static, i), e.what());
        }
      }
    });
  }
  auto extrinsic = [&](const std::string& frame, const std::string& who) -> Pose {
    const std::string f = strip_slash(frame);
    if (f.empty() || f == strip_slash(topics.body_frame)) return Pose{};
    if (auto T = tf.lookup(topics.body_frame, f)) return *T;
    throw InputError(file, topics.tf_static,
                     "no transform from the body frame '" + strip_slash(topics.body_frame) + "' to '" + f + "' (" + who +
                         "); its transforms: " + tf.list() + (bag.has(topics.tf_static) ? "" : " (no such topic)") +
                         ". Name the body frame with body_frame in a --topics map");
  };

  // --- radars: topics, scans in memory (small), then sorted by stamp and seq --------------------
  std::vector<std::string> radar_topics = topics.radars;
  if (radar_topics.empty()) {
    if (yaml_text) {
      for (std::size_t i = 0; i < info.radars.size(); ++i) radar_topics.push_back(radar_topic(topics, i));
    } else {
      // every /radar<N>/points, in the order of N
      std::vector<std::pair<long, std::string>> found;
      for (const auto& t : bag.topics()) {
        if (t.rfind("/radar", 0) != 0 || t.size() < 14 || t.compare(t.size() - 7, 7, "/points") != 0) continue;
        const std::string n = t.substr(6, t.size() - 13);
        if (!n.empty() && std::all_of(n.begin(), n.end(), ::isdigit)) found.emplace_back(std::stol(n), t);
      }
      std::sort(found.begin(), found.end());
      for (const auto& [n, t] : found) radar_topics.push_back(t);
    }
  }
  if (yaml_text && radar_topics.size() != info.radars.size())
    throw InputError(file, topics.sequence_yaml,
                     "its sequence.yaml has " + std::to_string(info.radars.size()) + " radars, the topics map names " +
                         std::to_string(radar_topics.size()));
  struct Stamped {
    TimeNs t;
    std::uint32_t seq;
    std::size_t radar;
    RadarScan scan;
  };
  std::vector<Stamped> scans;
  std::vector<RadarCalibration> radars;
  for (std::size_t i = 0; i < radar_topics.size(); ++i) {
    const std::string& topic = radar_topics[i];
    if (!bag.has(topic)) bag.missing(topic, "radar " + std::to_string(i) + ", sensor_msgs/PointCloud2");
    bag.expect_type(topic, {"sensor_msgs/PointCloud2"});
    std::string frame, doppler;
    std::size_t dropped = 0;
    bool all_z0 = true;
    bag.each<sensor_msgs::PointCloud2>(topic, [&](const sensor_msgs::PointCloud2& m, std::size_t k) {
      const std::string where = BagIn::where(topic, k);
      RadarScan s = scan_of(m, topics, file, where, doppler, dropped);
      s.t = from_ros(m.header.stamp, file, where);
      s.radar = static_cast<int>(i);
      for (const auto& p : s.points) all_z0 = all_z0 && p.z() == 0.0;
      if (frame.empty()) frame = m.header.frame_id;
      scans.push_back({s.t, m.header.seq, i, std::move(s)});
    });
    RadarCalibration r;
    if (yaml_text) {
      r = info.radars[i];
    } else {
      r.name = strip_slash(frame).empty() ? "radar" + std::to_string(i) : strip_slash(frame);
      r.dims = all_z0 ? 2 : 3;
      r.T_B_S = extrinsic(frame, "radar topic " + topic);
      r.noise.doppler = nan();  // unknown: the estimator finds it from the data
      sum.notes.push_back(topic + ": radar '" + r.name + "', Doppler field '" + doppler + "'" +
                          (all_z0 ? ", every z = 0: a 2-D radar" : ""));
    }
    if (dropped) sum.notes.push_back(topic + ": " + std::to_string(dropped) + " points with a non-finite coordinate or Doppler dropped");
    radars.push_back(r);
  }
  std::stable_sort(scans.begin(), scans.end(), [](const Stamped& a, const Stamped& b) {
    return a.t != b.t ? a.t < b.t : a.seq != b.seq ? a.seq < b.seq : a.radar < b.radar;
  });

  // --- IMU -----------------------------------------------------------------------------------------
  std::vector<ImuSample> imu;
  std::string imu_frame;
  if (present("imu", topics.imu, "sensor_msgs/Imu")) {
    bag.expect_type(topics.imu, {"sensor_msgs/Imu"});
    bag.each<sensor_msgs::Imu>(topics.imu, [&](const sensor_msgs::Imu& m, std::size_t k) {
      ImuSample s;
      s.t = from_ros(m.header.stamp, file, BagIn::where(topics.imu, k));
      s.gyro = from_msg(m.angular_velocity);
      s.acc = from_msg(m.linear_acceleration);
      if (imu_frame.empty()) imu_frame = m.header.frame_id;
      imu.push_back(s);
    });
    if (!yaml_text) {
      const Pose T_B_I = extrinsic(imu_frame, "IMU topic " + topics.imu);
      if (!T_B_I.q.isApprox(Quat::Identity(), 0.0)) {
        const Mat3 R = T_B_I.R();
        for (auto& s : imu) {
          s.gyro = R * s.gyro;
          s.acc = R * s.acc;  // the lever arm's terms (w x w x r, dw/dt x r) are neglected
        }
        sum.notes.push_back(topics.imu + ": rotated from frame '" + strip_slash(imu_frame) + "' into the body frame");
      }
    }
    std::stable_sort(imu.begin(), imu.end(), [](const ImuSample& a, const ImuSample& b) { return a.t < b.t; });
  }

  // --- ground truth --------------------------------------------------------------------------------
  std::vector<GroundTruthSample> gt;
  if (present("odometry", topics.odometry, "nav_msgs/Odometry")) {
    bag.expect_type(topics.odometry, {"nav_msgs/Odometry"});
    bag.each<nav_msgs::Odometry>(topics.odometry, [&](const nav_msgs::Odometry& m, std::size_t k) {
      const std::string where = BagIn::where(topics.odometry, k);
      GroundTruthSample g;
      g.t = from_ros(m.header.stamp, file, where);
      const auto& q = m.pose.pose.orientation;
      g.T_W_B.q = Quat(q.w, q.x, q.y, q.z);
      g.T_W_B.t = from_msg(m.pose.pose.position);
      g.v_B = from_msg(m.twist.twist.linear);
      g.w_B = from_msg(m.twist.twist.angular);
      const std::string child = strip_slash(m.child_frame_id);
      if (!child.empty() && child != strip_slash(topics.body_frame)) {
        // The pose and twist of frame X = child: T_W_B = T_W_X T_X_B; the twist moves from X's
        // origin to B's: w_B = R_BX w_X, v_B = R_BX (v_X + w_X x t_XB).
        const Pose T_B_X = extrinsic(child, "odometry child_frame_id");
        const Pose T_X_B = T_B_X.inverse();
        const Vec3 vX = g.v_B, wX = g.w_B;
        g.T_W_B = g.T_W_B * T_X_B;
        g.w_B = T_B_X.q * wX;
        g.v_B = T_B_X.q * (vX + wX.cross(T_X_B.t));
      }
      if (std::abs(g.T_W_B.q.norm() - 1.0) > 1e-3) throw InputError(file, where, "orientation is not a unit quaternion");
      normalize_if_off(g.T_W_B.q);
      gt.push_back(g);
    });
  } else if (present("pose", topics.pose, "geometry_msgs/PoseStamped")) {
    bag.expect_type(topics.pose, {"geometry_msgs/PoseStamped"});
    std::map<TimeNs, Pose> poses;
    std::string world;
    bag.each<geometry_msgs::PoseStamped>(topics.pose, [&](const geometry_msgs::PoseStamped& m, std::size_t k) {
      const std::string where = BagIn::where(topics.pose, k);
      poses[from_ros(m.header.stamp, file, where)] = pose_of(m.pose, file, where);
      world = strip_slash(m.header.frame_id);
    });
    if (present("twist", topics.twist, "geometry_msgs/TwistStamped")) {
      bag.expect_type(topics.twist, {"geometry_msgs/TwistStamped"});
      bag.each<geometry_msgs::TwistStamped>(topics.twist, [&](const geometry_msgs::TwistStamped& m, std::size_t k) {
        const std::string where = BagIn::where(topics.twist, k);
        GroundTruthSample g;
        g.t = from_ros(m.header.stamp, file, where);
        auto p = poses.find(g.t);
        if (p == poses.end()) throw InputError(file, where, "no pose on " + topics.pose + " with the same stamp");
        g.T_W_B = p->second;
        g.v_B = from_msg(m.twist.linear);
        g.w_B = from_msg(m.twist.angular);
        const std::string f = strip_slash(m.header.frame_id);
        if (!world.empty() && f == world) {  // in W: rotate into B
          g.v_B = g.T_W_B.q.conjugate() * g.v_B;
          g.w_B = g.T_W_B.q.conjugate() * g.w_B;
        } else if (!f.empty() && f != strip_slash(topics.body_frame)) {
          throw InputError(file, where, "twist in frame '" + f + "': twist expects the body frame '" +
                                            strip_slash(topics.body_frame) + "' or the pose's frame '" + world + "'");
        }
        gt.push_back(g);
      });
    } else {
      // Poses alone (motion capture, as in the Event Camera Dataset): v_B and w_B by differences.
      gt = twist_from_poses(poses);
      sum.notes.push_back(topics.pose + " without " + topics.twist + ": v_B, w_B by central differences of the poses");
    }
  }
  std::stable_sort(gt.begin(), gt.end(), [](const GroundTruthSample& a, const GroundTruthSample& b) { return a.t < b.t; });

  // --- camera ----------------------------------------------------------------------------------------
  const bool have_events = present("events", topics.events, "dvs_msgs/EventArray");
  std::string events_type;
  if (have_events) {
    bag.expect_type(topics.events, {"dvs_msgs/EventArray", "prophesee_event_msgs/EventArray"});
    events_type = bag.connection(topics.events).datatype;
  }
  if (!yaml_text) {
    if (present("camera_info", topics.camera_info, "sensor_msgs/CameraInfo")) {
      bag.expect_type(topics.camera_info, {"sensor_msgs/CameraInfo"});
      std::optional<sensor_msgs::CameraInfo> ci;
      bag.each<sensor_msgs::CameraInfo>(topics.camera_info, [&](const sensor_msgs::CameraInfo& m, std::size_t) {
        if (!ci) ci = m;
      });
      if (ci) {
        const std::string where = BagIn::where(topics.camera_info, 0);
        CameraCalibration k;
        k.width = static_cast<int>(ci->width);
        k.height = static_cast<int>(ci->height);
        k.fx = ci->K[0];
        k.fy = ci->K[4];
        k.cx = ci->K[2];
        k.cy = ci->K[5];
        if (k.width <= 0 || k.height <= 0 || k.width > 65535 || k.height > 65535 || !(k.fx > 0) || !(k.fy > 0))
          throw InputError(file, where, "camera_info without a usable size and K (width, height, fx, fy > 0)");
        k.distortion = distortion_of(*ci, file, where);
        k.T_B_S = extrinsic(ci->header.frame_id, "camera_info frame_id");
        info.camera = k;
      }
    }
    if (have_events && !info.camera)
      bag.missing(topics.camera_info, "sensor_msgs/CameraInfo: the events need the camera's size and intrinsics");
  }

  // --- the time origin: 0 for twist's bags, else the earliest stamp read ------------------------
  std::optional<TimeNs> first_event;
  if (have_events) {
    // the first message's first event (later ones must not be earlier: checked as they are read)
    auto peek = [&](const auto& m, std::size_t) {
      if (!m.events.empty()) first_event = from_ros(m.events.front().ts, file, topics.events);
      return first_event.has_value();
    };
    if (events_type == "dvs_msgs/EventArray")
      bag.each_until<rosmsg::dvs_msgs::EventArray>(topics.events, peek);
    else
      bag.each_until<rosmsg::prophesee_event_msgs::EventArray>(topics.events, peek);
  }
  TimeNs origin = 0, last = 0;
  if (!yaml_text) {
    std::optional<TimeNs> t0 = first_event;
    auto take = [&](TimeNs t) { t0 = t0 ? std::min(*t0, t) : t; };
    if (!scans.empty()) take(scans.front().t);
    if (!imu.empty()) take(imu.front().t);
    if (!gt.empty()) take(gt.front().t);
    if (!t0)
      throw InputError(file, "", "nothing to convert: no events on " + topics.events + " and no radar scan (" +
                                     std::to_string(radar_topics.size()) + " radar topics); the bag has: " + bag.topic_list());
    origin = *t0;
  }
  sum.time_origin_ns = origin;

  // --- write the parts -------------------------------------------------------------------------------
  if (have_events) {
    const int w = info.camera ? info.camera->width : 0, h = info.camera ? info.camera->height : 0;
    EventWriter out(out_dir / "events.h5");
    std::vector<Event> chunk;
    TimeNs prev = std::numeric_limits<TimeNs>::min();
    auto convert = [&](const auto& m, std::size_t k) {
      const std::string where = BagIn::where(topics.events, k);
      chunk.clear();
      for (std::size_t j = 0; j < m.events.size(); ++j) {
        const auto& e = m.events[j];
        Event ev;
        ev.t = from_ros(e.ts, file, where) - origin;
        ev.x = e.x;
        ev.y = e.y;
        ev.p = e.polarity ? 1 : -1;
        if (ev.t < prev)
          throw InputError(file, where, "event " + std::to_string(j) + " at " + std::to_string(ev.t + origin) +
                                            " ns is earlier than the one before (" + std::to_string(prev + origin) +
                                            " ns): events must come in time order");
        if (ev.t < 0)
          throw InputError(file, where, "event " + std::to_string(j) + " is earlier than the time origin");
        if ((w > 0 && e.x >= w) || (h > 0 && e.y >= h))
          throw InputError(file, where, "event " + std::to_string(j) + " at pixel (" + std::to_string(e.x) + ", " +
                                            std::to_string(e.y) + ") outside the " + std::to_string(w) + "x" +
                                            std::to_string(h) + " sensor");
        prev = ev.t;
        last = std::max(last, ev.t);
        chunk.push_back(ev);
      }
      out.write(chunk);
      sum.events += chunk.size();
      ++sum.event_messages;
    };
    if (events_type == "dvs_msgs/EventArray")
      bag.each<rosmsg::dvs_msgs::EventArray>(topics.events, convert);
    else
      bag.each<rosmsg::prophesee_event_msgs::EventArray>(topics.events, convert);
    out.close();
  }
  if (!scans.empty()) {
    std::vector<RadarScan> rs;
    rs.reserve(scans.size());
    for (auto& s : scans) {
      s.scan.t -= origin;
      last = std::max(last, s.scan.t);
      sum.detections += s.scan.size();
      rs.push_back(std::move(s.scan));
    }
    write_radar_csv(out_dir / "radar.csv", rs);
    sum.scans = rs.size();
  }
  sum.radars = radar_topics.size();
  if (!imu.empty()) {
    for (auto& s : imu) {
      s.t -= origin;
      last = std::max(last, s.t);
    }
    write_imu_csv(out_dir / "imu.csv", imu);
    sum.imu = imu.size();
  }
  if (!gt.empty()) {
    for (auto& g : gt) {
      g.t -= origin;
      last = std::max(last, g.t);
    }
    write_groundtruth_csv(out_dir / "groundtruth.csv", gt);
    sum.groundtruth = gt.size();
  }
  sum.camera = info.camera.has_value();
  if (!yaml_text) {
    info.radars = radars;
    info.duration_ns = last;
    if (!imu.empty()) {
      ImuCalibration ic;  // the samples are in B now; the rate from the median spacing
      std::vector<TimeNs> dt;
      for (std::size_t i = 1; i < imu.size(); ++i) dt.push_back(imu[i].t - imu[i - 1].t);
      if (!dt.empty()) {
        std::nth_element(dt.begin(), dt.begin() + static_cast<long>(dt.size() / 2), dt.end());
        if (dt[dt.size() / 2] > 0) ic.rate_hz = 1e9 / static_cast<double>(dt[dt.size() / 2]);
      }
      info.imu = ic;
    }
    write_sequence_info(out_dir / "sequence.yaml", info);
  }
  return sum;
}

}  // namespace twist::io
