// sequence.yaml: the sensors of a sequence. Strict: unknown keys are errors (a typo must not
// silently become a default), except under `generator:`, which tools may fill freely.
#include <yaml-cpp/yaml.h>

#include <cmath>

#include "twist/error.h"
#include "twist/io/options.h"
#include "twist/io/sequence.h"
#include "twist/io/text.h"

namespace twist::io {
namespace {

// The tables of DESIGN section 4 (the options toolkit reads data files too): errors are
// "file:line: key.path: problem" as for every config.
const Fields<Distortion>& distortion_fields() {
  using D = Distortion;
  static const Fields<D> f = Fields<D>()
      .value("model", &D::model, "", "none, radtan (k1 k2 p1 p2 [k3]) or equidistant (k1 k2 k3 k4)")
      .value<std::vector<double>, NumbersCodec>("coeffs", &D::coeffs, "", "the model's coefficients")
      .required({"model"})
      .rule("model", [](const D& d) { return d.model == "none" || d.model == "radtan" || d.model == "equidistant"; },
            "unknown distortion model (none, radtan, equidistant)")
      .rule("coeffs", [](const D& d) {
              const auto n = d.coeffs.size();
              return d.model == "none" ? n == 0 : d.model == "radtan" ? (n == 4 || n == 5) : n == 4;
            }, "wrong number of coefficients (none: 0, radtan: 4 or 5, equidistant: 4)");
  return f;
}

const Fields<CameraCalibration>& camera_fields() {
  using C = CameraCalibration;
  static const Fields<C> f = Fields<C>()
      .value("width", &C::width, "px", "image width", in(1, 65535))
      .value("height", &C::height, "px", "image height", in(1, 65535))
      .value("fx", &C::fx, "px", "focal length in x", gt(0))
      .value("fy", &C::fy, "px", "focal length in y", gt(0))
      .value("cx", &C::cx, "px", "principal point x ((0, 0): centre of the top-left pixel)", finite())
      .value("cy", &C::cy, "px", "principal point y", finite())
      .section("distortion", &C::distortion, distortion_fields(), "lens distortion")
      .section("T_B_S", &C::T_B_S, pose_fields(), "camera (OpenCV axes) in B")
      .time("time_offset_ns", &C::time_offset_ns, "a sample stamped t happened at t + offset on the body clock")
      .required({"width", "height", "fx", "fy", "cx", "cy", "T_B_S"});
  return f;
}

const Fields<RadarNoise>& radar_noise_table() {
  using N = RadarNoise;
  static const Fields<N> f = Fields<N>()
      .value("range", &N::range, "m", "1-sigma range noise", ge(0))
      .value("azimuth", &N::azimuth, "rad", "1-sigma azimuth noise", ge(0))
      .value("elevation", &N::elevation, "rad", "1-sigma elevation noise", ge(0))
      .value("doppler", &N::doppler, "m/s", "1-sigma Doppler noise", ge(0));
  return f;
}

const Fields<RadarCalibration>& radar_fields() {
  using R = RadarCalibration;
  static const Fields<R> f = Fields<R>()
      .value("name", &R::name, "", "radar name")
      .value("dims", &R::dims, "", "3, or 2 (automotive)", in(2, 3))
      .section("T_B_S", &R::T_B_S, pose_fields(), "radar frame in B")
      .time("time_offset_ns", &R::time_offset_ns, "a sample stamped t happened at t + offset on the body clock")
      .section("noise", &R::noise, radar_noise_table(), "1-sigma measurement noise")
      .required({"name", "dims", "T_B_S"});
  return f;
}

const Fields<ImuCalibration>& imu_fields() {
  using I = ImuCalibration;
  static const Fields<I> f = Fields<I>()
      .section("T_B_S", &I::T_B_S, pose_fields(), "IMU frame in B")
      .time("time_offset_ns", &I::time_offset_ns, "a sample stamped t happened at t + offset on the body clock")
      .value("rate_hz", &I::rate_hz, "Hz", "sample rate", gt(0))
      .value("gyro_noise", &I::gyro_noise, "rad/s/sqrt(Hz)", "gyroscope noise density", ge(0))
      .value("acc_noise", &I::acc_noise, "m/s^2/sqrt(Hz)", "accelerometer noise density", ge(0))
      .value("gyro_bias_rw", &I::gyro_bias_rw, "rad/s^2/sqrt(Hz)", "gyroscope bias random walk", ge(0))
      .value("acc_bias_rw", &I::acc_bias_rw, "m/s^3/sqrt(Hz)", "accelerometer bias random walk", ge(0))
      .value("gyro_range", &I::gyro_range, "rad/s", "gyroscope full scale: an axis at it is clipped (0: none stated)", ge(0))
      .value("acc_range", &I::acc_range, "m/s^2", "accelerometer full scale (0: none stated)", ge(0));
  return f;
}

CameraCalibration camera_of(const SequenceInfo& s) { return s.camera.value_or(CameraCalibration{}); }
ImuCalibration imu_of(const SequenceInfo& s) { return s.imu.value_or(ImuCalibration{}); }
// A radar as sequence.yaml leaves it: an absent noise.doppler is unknown (NaN), for the
// estimator to find from the data (DESIGN section 4); absent position noise is negligible (0).
RadarCalibration no_radar() {
  RadarCalibration r;
  r.noise.doppler = nan();
  return r;
}

const Fields<SequenceInfo>& sequence_fields() {
  using S = SequenceInfo;
  static const Fields<S> f = Fields<S>()
      .value("format", &S::format, "", "twist-sequence/1")
      .rule("format", [](const S& s) { return s.format == "twist-sequence/1"; },
            "unsupported format (expected twist-sequence/1)")
      .time("duration_ns", &S::duration_ns, "length of the sequence", ge(0))
      .value("seed", &S::seed, "", "generator seed")
      .value("scene", &S::scene, "", "generator scene")
      .value("profile", &S::profile, "", "generator profile")
      .optional_section("camera", &S::camera, camera_fields(), &camera_of, "the event camera")
      .list<RadarCalibration>("radars", &S::radars, radar_fields(), &no_radar, "the radars")
      .optional_section("imu", &S::imu, imu_fields(), &imu_of, "the IMU")
      .ignored("generator", "free-form notes of the tool that wrote the sequence")
      .required({"format", "duration_ns"});
  return f;
}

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
  const YAML::Node root = load_yaml_file(file);
  if (!root.IsMap()) throw InputError(file.string(), 1, "expected a YAML map");
  return read_sequence_info(root, file.string());
}

SequenceInfo read_sequence_info(const YAML::Node& root, const std::string& name) {
  if (!root.IsMap()) throw InputError(name, "", "expected a map");
  SequenceInfo info;
  info.format.clear();  // required: no default
  sequence_fields().read(root, info, name, "");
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
      if (std::isfinite(r.noise.doppler)) n["noise"]["doppler"] = r.noise.doppler;  // else unknown
      list.push_back(n);
    }
    root["radars"] = list;
  }
  if (info.imu) {
    const auto& i = *info.imu;
    YAML::Node n;
    n["T_B_S"] = pose_node(i.T_B_S);
    n["time_offset_ns"] = i.time_offset_ns;
    n["rate_hz"] = i.rate_hz;
    n["gyro_noise"] = i.gyro_noise;
    n["acc_noise"] = i.acc_noise;
    n["gyro_bias_rw"] = i.gyro_bias_rw;
    n["acc_bias_rw"] = i.acc_bias_rw;
    n["gyro_range"] = i.gyro_range;
    n["acc_range"] = i.acc_range;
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
