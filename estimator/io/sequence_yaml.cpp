// sequence.yaml: the sensors of a sequence. Strict: unknown keys are errors (a typo must not
// silently become a default), except under `generator:`, which tools may fill freely.
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <set>

#include "twist/error.h"
#include "twist/io/options.h"
#include "twist/io/sequence.h"
#include "twist/io/text.h"

namespace twist::io {
namespace {

// Errors in the options' form (twist/io/options.h): file:line: key.path: problem.
struct Ctx {
  std::string file;
  [[noreturn]] void fail(const YAML::Node& n, const std::string& problem) const {
    const long line = n.Mark().line >= 0 ? n.Mark().line + 1 : 0;
    throw InputError(file, line > 0 ? std::to_string(line) : std::string(), problem);
  }
  // The key path of `key` under `where` (the root is "sequence.yaml").
  static std::string path(const std::string& where, const std::string& key) {
    return where == "sequence.yaml" ? key : where + "." + key;
  }
  void check_keys(const YAML::Node& n, const std::string& where, const std::set<std::string>& allowed) const {
    if (!n.IsMap()) io::fail(file, n, where, "expected a map");
    for (auto it = n.begin(); it != n.end(); ++it) {
      const std::string k = it->first.Scalar();
      if (!allowed.count(k))
        io::fail(file, it->first, path(where, k), unknown_key_problem(k, {allowed.begin(), allowed.end()}, {}));
    }
  }
  YAML::Node req(const YAML::Node& n, const std::string& key, const std::string& where) const {
    YAML::Node c = n[key];
    if (!c) io::fail(file, n, path(where, key), "missing required key '" + key + "'");
    return c;
  }
  template <class T>
  T as(const YAML::Node& n, const std::string& what) const {
    T v{};
    if (!Codec<T>::read(n, v)) io::fail(file, n, what, "expected " + Codec<T>::type() + ", read '" + node_text(n) + "'");
    return v;
  }
  double num(const YAML::Node& n, const std::string& what) const {
    const double v = as<double>(n, what);
    if (!std::isfinite(v)) io::fail(file, n, what, "is not finite, read " + node_text(n));
    return v;
  }
  double positive(const YAML::Node& n, const std::string& what) const {
    const double v = num(n, what);
    if (v <= 0) io::fail(file, n, what, "must be > 0, read " + node_text(n));
    return v;
  }
  double nonneg(const YAML::Node& n, const std::string& what) const {
    const double v = num(n, what);
    if (v < 0) io::fail(file, n, what, "must be >= 0, read " + node_text(n));
    return v;
  }
  std::vector<double> vec(const YAML::Node& n, std::size_t size, const std::string& what) const {
    if (!n.IsSequence() || (size && n.size() != size))
      io::fail(file, n, what, "expected a list of " + (size ? std::to_string(size) + " " : std::string()) +
                                  "numbers, read '" + node_text(n) + "'");
    std::vector<double> v;
    for (const auto& e : n) v.push_back(num(e, what));
    return v;
  }
  Pose pose(const YAML::Node& n, const std::string& where) const {
    check_keys(n, where, {"q_xyzw", "t"});
    const auto q = vec(req(n, "q_xyzw", where), 4, where + ".q_xyzw");
    const auto t = vec(req(n, "t", where), 3, where + ".t");
    Quat qq(q[3], q[0], q[1], q[2]);
    const double norm = qq.norm();
    if (std::abs(norm - 1.0) > 1e-6)
      io::fail(file, n["q_xyzw"], where + ".q_xyzw", "not a unit quaternion (norm " + number_text(norm) + ")");
    qq.normalize();
    return {qq, Vec3(t[0], t[1], t[2])};
  }
};

YAML::Node pose_node(const Pose& p) {
  YAML::Node n;
  n["q_xyzw"] = std::vector<double>{p.q.x(), p.q.y(), p.q.z(), p.q.w()};
  n["t"] = std::vector<double>{p.t.x(), p.t.y(), p.t.z()};
  n["q_xyzw"].SetStyle(YAML::EmitterStyle::Flow);
  n["t"].SetStyle(YAML::EmitterStyle::Flow);
  return n;
}

}  // namespace

SequenceInfo read_sequence_info(const fs::path& file) {
  Ctx c{file.string()};
  if (!fs::exists(file)) throw InputError(c.file, "", "file does not exist");
  YAML::Node root;
  try {
    root = YAML::LoadFile(file.string());
  } catch (const YAML::ParserException& e) {
    throw InputError(c.file, e.mark.line + 1, "YAML syntax error: " + e.msg);
  } catch (const YAML::Exception& e) {
    throw InputError(c.file, "", e.what());
  }
  if (!root.IsMap()) throw InputError(c.file, 1, "expected a YAML map");
  c.check_keys(root, "sequence.yaml", {"format", "duration_ns", "seed", "scene", "profile", "camera", "radars", "imu", "generator"});

  SequenceInfo info;
  info.format = c.as<std::string>(c.req(root, "format", "sequence.yaml"), "format");
  if (info.format != "twist-sequence/1") c.fail(root["format"], "unsupported format '" + info.format + "' (expected twist-sequence/1)");
  const YAML::Node dur = c.req(root, "duration_ns", "sequence.yaml");
  info.duration_ns = c.as<std::int64_t>(dur, "duration_ns");
  if (info.duration_ns < 0) c.fail(dur, "duration_ns must not be negative");
  if (root["seed"]) info.seed = c.as<std::uint64_t>(root["seed"], "seed");
  if (root["scene"]) info.scene = c.as<std::string>(root["scene"], "scene");
  if (root["profile"]) info.profile = c.as<std::string>(root["profile"], "profile");

  if (const YAML::Node cam = root["camera"]) {
    c.check_keys(cam, "camera", {"width", "height", "fx", "fy", "cx", "cy", "distortion", "T_B_S", "time_offset_ns"});
    CameraCalibration k;
    k.width = c.as<int>(c.req(cam, "width", "camera"), "camera.width");
    k.height = c.as<int>(c.req(cam, "height", "camera"), "camera.height");
    if (k.width <= 0 || k.width > 65535) c.fail(cam["width"], "camera.width must be in 1..65535");
    if (k.height <= 0 || k.height > 65535) c.fail(cam["height"], "camera.height must be in 1..65535");
    k.fx = c.positive(c.req(cam, "fx", "camera"), "camera.fx");
    k.fy = c.positive(c.req(cam, "fy", "camera"), "camera.fy");
    k.cx = c.num(c.req(cam, "cx", "camera"), "camera.cx");
    k.cy = c.num(c.req(cam, "cy", "camera"), "camera.cy");
    if (const YAML::Node d = cam["distortion"]) {
      c.check_keys(d, "camera.distortion", {"model", "coeffs"});
      k.distortion.model = c.as<std::string>(c.req(d, "model", "camera.distortion"), "camera.distortion.model");
      if (d["coeffs"]) k.distortion.coeffs = c.vec(d["coeffs"], 0, "camera.distortion.coeffs");
      const auto n = k.distortion.coeffs.size();
      if (k.distortion.model == "none") {
        if (n != 0) c.fail(d["coeffs"], "distortion model none takes no coefficients");
      } else if (k.distortion.model == "radtan") {
        if (n != 4 && n != 5) c.fail(d, "radtan distortion needs 4 or 5 coefficients (k1 k2 p1 p2 [k3])");
      } else if (k.distortion.model == "equidistant") {
        if (n != 4) c.fail(d, "equidistant distortion needs 4 coefficients (k1 k2 k3 k4)");
      } else {
        c.fail(d["model"], "unknown distortion model '" + k.distortion.model + "' (none, radtan, equidistant)");
      }
    }
    k.T_B_S = c.pose(c.req(cam, "T_B_S", "camera"), "camera.T_B_S");
    if (cam["time_offset_ns"]) k.time_offset_ns = c.as<std::int64_t>(cam["time_offset_ns"], "camera.time_offset_ns");
    info.camera = k;
  }

  if (const YAML::Node radars = root["radars"]) {
    if (!radars.IsSequence()) c.fail(radars, "radars must be a list");
    for (std::size_t i = 0; i < radars.size(); ++i) {
      const YAML::Node r = radars[i];
      const std::string where = "radars[" + std::to_string(i) + "]";
      c.check_keys(r, where, {"name", "dims", "T_B_S", "time_offset_ns", "noise"});
      RadarCalibration rc;
      rc.name = c.as<std::string>(c.req(r, "name", where), where + ".name");
      rc.dims = c.as<int>(c.req(r, "dims", where), where + ".dims");
      if (rc.dims != 2 && rc.dims != 3) c.fail(r["dims"], where + ".dims must be 2 or 3");
      rc.T_B_S = c.pose(c.req(r, "T_B_S", where), where + ".T_B_S");
      if (r["time_offset_ns"]) rc.time_offset_ns = c.as<std::int64_t>(r["time_offset_ns"], where + ".time_offset_ns");
      if (const YAML::Node n = r["noise"]) {
        c.check_keys(n, where + ".noise", {"range", "azimuth", "elevation", "doppler"});
        if (n["range"]) rc.noise.range = c.nonneg(n["range"], where + ".noise.range");
        if (n["azimuth"]) rc.noise.azimuth = c.nonneg(n["azimuth"], where + ".noise.azimuth");
        if (n["elevation"]) rc.noise.elevation = c.nonneg(n["elevation"], where + ".noise.elevation");
        if (n["doppler"]) rc.noise.doppler = c.nonneg(n["doppler"], where + ".noise.doppler");
      }
      info.radars.push_back(rc);
    }
  }

  if (const YAML::Node imu = root["imu"]) {
    c.check_keys(imu, "imu", {"T_B_S", "rate_hz", "gyro_noise", "acc_noise", "gyro_bias_rw", "acc_bias_rw"});
    ImuCalibration ic;
    if (imu["T_B_S"]) ic.T_B_S = c.pose(imu["T_B_S"], "imu.T_B_S");
    if (imu["rate_hz"]) ic.rate_hz = c.positive(imu["rate_hz"], "imu.rate_hz");
    if (imu["gyro_noise"]) ic.gyro_noise = c.nonneg(imu["gyro_noise"], "imu.gyro_noise");
    if (imu["acc_noise"]) ic.acc_noise = c.nonneg(imu["acc_noise"], "imu.acc_noise");
    if (imu["gyro_bias_rw"]) ic.gyro_bias_rw = c.nonneg(imu["gyro_bias_rw"], "imu.gyro_bias_rw");
    if (imu["acc_bias_rw"]) ic.acc_bias_rw = c.nonneg(imu["acc_bias_rw"], "imu.acc_bias_rw");
    info.imu = ic;
  }
  return info;
}

void write_sequence_info(const fs::path& file, const SequenceInfo& info) {
  YAML::Node root;
  root["format"] = info.format;
  root["duration_ns"] = info.duration_ns;
  root["seed"] = info.seed;
  if (!info.scene.empty()) root["scene"] = info.scene;
  if (!info.profile.empty()) root["profile"] = info.profile;
  if (info.camera) {
    const auto& k = *info.camera;
    YAML::Node cam;
    cam["width"] = k.width;
    cam["height"] = k.height;
    cam["fx"] = k.fx;
    cam["fy"] = k.fy;
    cam["cx"] = k.cx;
    cam["cy"] = k.cy;
    cam["distortion"]["model"] = k.distortion.model;
    cam["distortion"]["coeffs"] = k.distortion.coeffs;
    cam["distortion"]["coeffs"].SetStyle(YAML::EmitterStyle::Flow);
    cam["T_B_S"] = pose_node(k.T_B_S);
    cam["time_offset_ns"] = k.time_offset_ns;
    root["camera"] = cam;
  }
  if (!info.radars.empty()) {
    YAML::Node list(YAML::NodeType::Sequence);
    for (const auto& r : info.radars) {
      YAML::Node n;
      n["name"] = r.name;
      n["dims"] = r.dims;
      n["T_B_S"] = pose_node(r.T_B_S);
      n["time_offset_ns"] = r.time_offset_ns;
      n["noise"]["range"] = r.noise.range;
      n["noise"]["azimuth"] = r.noise.azimuth;
      n["noise"]["elevation"] = r.noise.elevation;
      n["noise"]["doppler"] = r.noise.doppler;
      list.push_back(n);
    }
    root["radars"] = list;
  }
  if (info.imu) {
    const auto& i = *info.imu;
    YAML::Node n;
    n["T_B_S"] = pose_node(i.T_B_S);
    n["rate_hz"] = i.rate_hz;
    n["gyro_noise"] = i.gyro_noise;
    n["acc_noise"] = i.acc_noise;
    n["gyro_bias_rw"] = i.gyro_bias_rw;
    n["acc_bias_rw"] = i.acc_bias_rw;
    root["imu"] = n;
  }
  YAML::Emitter em;
  em.SetDoublePrecision(17);
  em << root;
  AtomicWriter w(file);
  w.out() << em.c_str() << "\n";
  w.commit();
}

}  // namespace twist::io
