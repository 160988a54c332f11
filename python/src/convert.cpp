#include "convert.h"

#include <cmath>
#include <limits>
#include <type_traits>

#include "twist/error.h"
#include "twist/io/options.h"
#include "twist/io/sequence.h"

namespace twist::py {

namespace {

std::string type_name(const pyb::handle& o) { return pyb::str(pyb::type::handle_of(o).attr("__name__")).cast<std::string>(); }

pyb::list list_of(const Vec3& v) { return pyb::list(pyb::make_tuple(v.x(), v.y(), v.z())); }

pyb::dict pose_dict(const Pose& p) {
  pyb::dict d;
  d["q_xyzw"] = pyb::list(pyb::make_tuple(p.q.x(), p.q.y(), p.q.z(), p.q.w()));
  d["t"] = list_of(p.t);
  return d;
}

std::string shape_text(const pyb::array& a) {
  std::string s = "(";
  for (pyb::ssize_t i = 0; i < a.ndim(); ++i) s += (i ? ", " : "") + std::to_string(a.shape(i));
  return s + (a.ndim() == 1 ? ",)" : ")");
}

}  // namespace

YAML::Node yaml_of(const pyb::handle& o, const std::string& path) {
  if (o.is_none()) return YAML::Node(YAML::NodeType::Null);
  // bool before int: Python's bool is an int.
  if (pyb::isinstance<pyb::bool_>(o)) return YAML::Node(o.cast<bool>() ? "true" : "false");
  if (pyb::isinstance<pyb::int_>(o)) return YAML::Node(pyb::str(o).cast<std::string>());
  if (pyb::isinstance<pyb::float_>(o)) return YAML::Node(io::number_text(o.cast<double>()));
  if (pyb::isinstance<pyb::str>(o)) return YAML::Node(o.cast<std::string>());
  if (pyb::isinstance<pyb::dict>(o)) {
    YAML::Node n(YAML::NodeType::Map);
    for (const auto& kv : pyb::reinterpret_borrow<pyb::dict>(o)) {
      if (!pyb::isinstance<pyb::str>(kv.first))
        throw pyb::type_error(path + ": keys must be strings, got " + type_name(kv.first) + " " +
                              pyb::repr(kv.first).cast<std::string>());
      const std::string key = kv.first.cast<std::string>();
      n[key] = yaml_of(kv.second, path + "." + key);
    }
    return n;
  }
  if (pyb::isinstance<pyb::list>(o) || pyb::isinstance<pyb::tuple>(o)) {
    YAML::Node n(YAML::NodeType::Sequence);
    std::size_t i = 0;
    for (const auto& x : o) n.push_back(yaml_of(x, path + "[" + std::to_string(i++) + "]"));
    return n;
  }
  // numpy arrays and scalars (numpy.float32, numpy.int64, ...): as the Python values they hold.
  if (pyb::hasattr(o, "tolist") && pyb::hasattr(o, "dtype")) return yaml_of(o.attr("tolist")(), path);
  throw pyb::type_error(path + ": a " + type_name(o) + " cannot be written as YAML (use dict, list, str, int, float, bool)");
}

pyb::object python_of(const YAML::Node& n) {
  if (!n || n.IsNull()) return pyb::none();
  if (n.IsMap()) {
    pyb::dict d;
    for (const auto& kv : n) d[pyb::str(kv.first.Scalar())] = python_of(kv.second);
    return std::move(d);
  }
  if (n.IsSequence()) {
    pyb::list l;
    for (const auto& x : n) l.append(python_of(x));
    return std::move(l);
  }
  if (n.Tag() != "!") {  // a quoted scalar is a string
    bool b;
    std::int64_t i;
    double v;
    if (YAML::convert<bool>::decode(n, b)) return pyb::bool_(b);
    if (YAML::convert<std::int64_t>::decode(n, i)) return pyb::int_(i);
    if (YAML::convert<double>::decode(n, v)) return pyb::float_(v);
  }
  return pyb::str(n.Scalar());
}

pyb::dict dict_of(const CameraCalibration& k) {
  pyb::dict cam;
  cam["width"] = k.width;
  cam["height"] = k.height;
  cam["fx"] = k.fx;
  cam["fy"] = k.fy;
  cam["cx"] = k.cx;
  cam["cy"] = k.cy;
  pyb::dict dist;
  dist["model"] = k.distortion.model;
  dist["coeffs"] = pyb::cast(k.distortion.coeffs);
  cam["distortion"] = dist;
  cam["T_B_S"] = pose_dict(k.T_B_S);
  cam["time_offset_ns"] = k.time_offset_ns;
  return cam;
}

pyb::dict dict_of(const RadarCalibration& r) {
  pyb::dict d;
  d["name"] = r.name;
  d["dims"] = r.dims;
  d["T_B_S"] = pose_dict(r.T_B_S);
  d["time_offset_ns"] = r.time_offset_ns;
  pyb::dict noise;
  noise["range"] = r.noise.range;
  noise["azimuth"] = r.noise.azimuth;
  noise["elevation"] = r.noise.elevation;
  if (std::isfinite(r.noise.doppler)) noise["doppler"] = r.noise.doppler;  // else unknown, as the file says
  d["noise"] = noise;
  return d;
}

pyb::dict dict_of(const SequenceInfo& info) {
  pyb::dict d;
  d["format"] = info.format;
  d["duration_ns"] = info.duration_ns;
  d["seed"] = info.seed;
  d["scene"] = info.scene;
  d["profile"] = info.profile;
  d["camera"] = info.camera ? pyb::object(dict_of(*info.camera)) : pyb::none();
  pyb::list radars;
  for (const auto& r : info.radars) radars.append(dict_of(r));
  d["radars"] = radars;
  if (info.imu) {
    const auto& i = *info.imu;
    pyb::dict imu;
    imu["T_B_S"] = pose_dict(i.T_B_S);
    imu["time_offset_ns"] = i.time_offset_ns;
    imu["rate_hz"] = i.rate_hz;
    imu["gyro_noise"] = i.gyro_noise;
    imu["acc_noise"] = i.acc_noise;
    imu["gyro_bias_rw"] = i.gyro_bias_rw;
    imu["acc_bias_rw"] = i.acc_bias_rw;
    imu["gyro_range"] = i.gyro_range;
    imu["acc_range"] = i.acc_range;
    d["imu"] = imu;
  } else {
    d["imu"] = pyb::none();
  }
  return d;
}

SequenceInfo info_of(const pyb::handle& dict, const std::string& name) {
  if (!pyb::isinstance<pyb::dict>(dict)) throw pyb::type_error(name + ": expected a dict, got " + type_name(dict));
  YAML::Node root(YAML::NodeType::Map);
  // None stands for "absent" (read_sequence gives camera / imu None when the file has none).
  for (const auto& kv : pyb::reinterpret_borrow<pyb::dict>(dict)) {
    if (kv.second.is_none()) continue;
    if (!pyb::isinstance<pyb::str>(kv.first)) throw pyb::type_error(name + ": keys must be strings");
    const std::string key = kv.first.cast<std::string>();
    if (key == "radars" && pyb::len(kv.second) == 0) continue;  // an empty list: no radar
    root[key] = yaml_of(kv.second, key);
  }
  return io::read_sequence_info(root, name);
}

CameraCalibration camera_of(const pyb::handle& dict, const std::string& name) {
  pyb::dict info;
  info["format"] = "twist-sequence/1";
  info["duration_ns"] = 0;
  info["camera"] = dict;
  if (dict.is_none()) throw pyb::type_error(name + ": expected a camera dict (the sequence has no camera)");
  return *info_of(info, name).camera;
}

bool is_path(const pyb::handle& o) {
  return pyb::isinstance<pyb::str>(o) || pyb::hasattr(o, "__fspath__");
}

std::string path_text(const pyb::handle& o) {
  return pyb::str(pyb::module_::import("os").attr("fspath")(o)).cast<std::string>();
}

est::EstimatorOptions estimator_options(const pyb::handle& config) {
  est::EstimatorOptions opt;
  if (config.is_none()) return opt;
  if (is_path(config)) return est::EstimatorOptions::from_yaml_file(path_text(config));
  if (!pyb::isinstance<pyb::dict>(config))
    throw pyb::type_error("config: expected None, a YAML file path or a dict, got " + type_name(config));
  est::EstimatorOptions::fields().read(yaml_of(config, "config"), opt, "config", "");
  return opt;
}

pyb::array_t<std::int64_t> array_of(const std::vector<std::int64_t>& v) {
  pyb::array_t<std::int64_t> a(static_cast<pyb::ssize_t>(v.size()));
  std::copy(v.begin(), v.end(), a.mutable_data());
  return a;
}

pyb::array_t<double> array_of(const std::vector<double>& v) {
  pyb::array_t<double> a(static_cast<pyb::ssize_t>(v.size()));
  std::copy(v.begin(), v.end(), a.mutable_data());
  return a;
}

pyb::array_t<double> rows3(const std::vector<Vec3>& v) {
  pyb::array_t<double> a({static_cast<pyb::ssize_t>(v.size()), pyb::ssize_t{3}});
  auto r = a.mutable_unchecked<2>();
  for (std::size_t k = 0; k < v.size(); ++k)
    for (int i = 0; i < 3; ++i) r(static_cast<pyb::ssize_t>(k), i) = v[k](i);
  return a;
}

template <class T>
std::vector<T> column(const pyb::handle& a, const std::string& what, pyb::ssize_t n) {
  const pyb::array arr = pyb::module_::import("numpy").attr("asarray")(a);
  if (arr.ndim() != 1) throw pyb::value_error(what + ": expected a 1-D array, got shape " + shape_text(arr));
  if (n >= 0 && arr.size() != n)
    throw pyb::value_error(what + ": expected " + std::to_string(n) + " values, got " + std::to_string(arr.size()));
  const char kind = arr.dtype().kind();
  const std::string dtype = pyb::str(arr.dtype()).cast<std::string>();
  std::vector<T> out(static_cast<std::size_t>(arr.size()));
  if constexpr (std::is_floating_point_v<T>) {
    if (kind != 'b' && kind != 'i' && kind != 'u' && kind != 'f')
      throw pyb::type_error(what + ": expected numbers, got dtype " + dtype);
    const auto c = pyb::array_t<double, pyb::array::c_style | pyb::array::forcecast>::ensure(arr);
    std::copy(c.data(), c.data() + c.size(), out.begin());
  } else {
    if (kind != 'b' && kind != 'i' && kind != 'u')
      throw pyb::type_error(what + ": expected integers, got dtype " + dtype);
    auto check = [&](auto v, std::size_t i) {
      using V = decltype(v);
      const bool below = std::is_signed_v<V> && std::is_unsigned_v<T> ? v < 0
                         : std::is_signed_v<V>                       ? static_cast<std::int64_t>(v) < static_cast<std::int64_t>(std::numeric_limits<T>::min())
                                                                     : false;
      const bool above = v > 0 && static_cast<std::uint64_t>(v) > static_cast<std::uint64_t>(std::numeric_limits<T>::max());
      if (below || above)
        throw pyb::value_error(what + "[" + std::to_string(i) + "]: " + std::to_string(v) + " is out of the range of the field");
      out[i] = static_cast<T>(v);
    };
    if (kind == 'u') {
      const auto c = pyb::array_t<std::uint64_t, pyb::array::c_style | pyb::array::forcecast>::ensure(arr);
      for (std::size_t i = 0; i < out.size(); ++i) check(c.data()[i], i);
    } else {
      const auto c = pyb::array_t<std::int64_t, pyb::array::c_style | pyb::array::forcecast>::ensure(arr);
      for (std::size_t i = 0; i < out.size(); ++i) check(c.data()[i], i);
    }
  }
  return out;
}

template std::vector<double> column<double>(const pyb::handle&, const std::string&, pyb::ssize_t);
template std::vector<std::int64_t> column<std::int64_t>(const pyb::handle&, const std::string&, pyb::ssize_t);
template std::vector<int> column<int>(const pyb::handle&, const std::string&, pyb::ssize_t);
template std::vector<std::uint16_t> column<std::uint16_t>(const pyb::handle&, const std::string&, pyb::ssize_t);
template std::vector<std::uint8_t> column<std::uint8_t>(const pyb::handle&, const std::string&, pyb::ssize_t);

pyb::dict vector_rows(const std::vector<VectorEstimate>& rows, const char* const names[3]) {
  std::vector<std::int64_t> t;
  std::vector<double> c[3];
  std::vector<Mat3> cov;
  for (const auto& r : rows) {
    t.push_back(r.t);
    for (int i = 0; i < 3; ++i) c[i].push_back(r.value(i));
    cov.push_back(r.cov);
  }
  pyb::dict d;
  d["t_ns"] = array_of(t);
  for (int i = 0; i < 3; ++i) d[names[i]] = array_of(c[i]);
  d["cov"] = matrices<3>(cov);
  return d;
}

}  // namespace twist::py
