// twist._twist: the C++ side of the Python package `twist` (python/twist/__init__.py wraps it).
// Readers, the estimator, the front-ends one at a time, and (when built) the generator and the
// metrics. Arrays cross as numpy columns; the package assembles the structured arrays. Long
// runs release the GIL. twist::InputError becomes twist.InputError (a ValueError) with the
// same message.
#include <array>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <memory>
#include <sstream>

#include "convert.h"
#include "twist/error.h"
#include "twist/est/event_frontend.h"
#include "twist/est/pipeline.h"
#include "twist/est/radar_ego.h"
#include "twist/io/events.h"
#include "twist/io/options.h"
#include "twist/io/sequence.h"
#include "twist/kinematics.h"

namespace twist::py {

void bind_sim(pyb::module_& m);   // sim.cpp (TWIST_BUILD_SIM)
void bind_eval(pyb::module_& m);  // eval.cpp (TWIST_BUILD_BENCH)

namespace {

constexpr const char* kLinearNames[3] = {"vx", "vy", "vz"};
constexpr const char* kAngularNames[3] = {"wx", "wy", "wz"};

// Columns of a table as the file's header names them.
struct Columns {
  std::vector<std::string> names;
  std::vector<std::vector<double>> values;
  std::vector<std::int64_t> t;
  explicit Columns(std::vector<std::string> n) : names(std::move(n)), values(names.size()) {}
  void add(TimeNs time, std::initializer_list<double> row) {
    t.push_back(time);
    std::size_t i = 0;
    for (double v : row) values[i++].push_back(v);
  }
  pyb::dict dict() const {
    pyb::dict d;
    d["t_ns"] = array_of(t);
    for (std::size_t i = 0; i < names.size(); ++i) d[names[i].c_str()] = array_of(values[i]);
    return d;
  }
};

pyb::dict read_sequence_columns(const std::string& dir) {
  io::SequencePaths paths;
  SequenceInfo info;
  std::vector<std::int64_t> et;
  std::vector<std::uint16_t> ex, ey;
  std::vector<std::uint8_t> ep;
  std::vector<RadarScan> scans;
  std::vector<GroundTruthSample> gt;
  std::vector<ImuSample> imu;
  {
    pyb::gil_scoped_release release;
    paths = io::find_sequence(dir);
    info = io::read_sequence_info(paths.yaml);
    if (!paths.events.empty()) {
      io::EventReader r(paths.events, info.camera ? info.camera->width : 0, info.camera ? info.camera->height : 0);
      if (r.size() > 0) {
        const auto n = static_cast<std::size_t>(r.size());
        et.reserve(n), ex.reserve(n), ey.reserve(n), ep.reserve(n);
      }
      std::vector<Event> chunk;
      while (r.read(chunk)) {
        for (const Event& e : chunk) {
          et.push_back(e.t);
          ex.push_back(e.x);
          ey.push_back(e.y);
          ep.push_back(e.p > 0 ? 1 : 0);  // the files' 1 / 0
        }
      }
    }
    if (!paths.radar.empty()) scans = io::read_radar_csv(paths.radar, info.radars);
    if (!paths.groundtruth.empty()) gt = io::read_groundtruth_csv(paths.groundtruth);
    if (!paths.imu.empty()) imu = io::read_imu_csv(paths.imu);
  }
  pyb::dict d;
  d["path"] = paths.dir.string();
  pyb::dict info_dict = dict_of(info);
  // The free-form notes of the tool that wrote the sequence, which SequenceInfo does not hold.
  const YAML::Node yaml = io::load_yaml_file(paths.yaml);
  if (const YAML::Node notes = yaml["generator"]) info_dict["generator"] = python_of(notes);
  d["info"] = info_dict;
  pyb::dict files;
  using Part = std::pair<const char*, const std::filesystem::path*>;
  for (const Part& part : {Part{"yaml", &paths.yaml}, Part{"events", &paths.events}, Part{"radar", &paths.radar},
                           Part{"imu", &paths.imu}, Part{"groundtruth", &paths.groundtruth}})
    files[part.first] = part.second->empty() ? pyb::object(pyb::none()) : pyb::object(pyb::str(part.second->string()));
  d["files"] = files;
  if (!paths.events.empty()) {
    pyb::dict e;
    e["t"] = array_of(et);
    pyb::array_t<std::uint16_t> x(static_cast<pyb::ssize_t>(ex.size())), y(static_cast<pyb::ssize_t>(ey.size()));
    pyb::array_t<std::uint8_t> p(static_cast<pyb::ssize_t>(ep.size()));
    std::copy(ex.begin(), ex.end(), x.mutable_data());
    std::copy(ey.begin(), ey.end(), y.mutable_data());
    std::copy(ep.begin(), ep.end(), p.mutable_data());
    e["x"] = x, e["y"] = y, e["p"] = p;
    d["events"] = e;
  } else {
    d["events"] = pyb::none();
  }
  if (!paths.radar.empty()) {
    std::vector<std::int64_t> t, radar;
    std::vector<double> c[5];
    for (const auto& s : scans)
      for (std::size_t i = 0; i < s.size(); ++i) {
        t.push_back(s.t);
        radar.push_back(s.radar);
        for (int k = 0; k < 3; ++k) c[k].push_back(s.points[i](k));
        c[3].push_back(s.doppler[i]);
        c[4].push_back(s.snr_db.empty() ? nan() : s.snr_db[i]);
      }
    pyb::dict r;
    r["t_ns"] = array_of(t);
    r["radar"] = array_of(radar);
    const char* names[5] = {"x", "y", "z", "doppler", "snr_db"};
    for (int k = 0; k < 5; ++k) r[names[k]] = array_of(c[k]);
    d["radar"] = r;
  } else {
    d["radar"] = pyb::none();
  }
  if (!paths.groundtruth.empty()) {
    Columns g({"px", "py", "pz", "qx", "qy", "qz", "qw", "vx", "vy", "vz", "wx", "wy", "wz"});
    for (const auto& s : gt) {
      const Pose& T = s.T_W_B;
      g.add(s.t, {T.t.x(), T.t.y(), T.t.z(), T.q.x(), T.q.y(), T.q.z(), T.q.w(), s.v_B.x(), s.v_B.y(), s.v_B.z(),
                  s.w_B.x(), s.w_B.y(), s.w_B.z()});
    }
    d["groundtruth"] = g.dict();
  } else {
    d["groundtruth"] = pyb::none();
  }
  if (!paths.imu.empty()) {
    Columns m({"wx", "wy", "wz", "ax", "ay", "az"});
    for (const auto& s : imu)
      m.add(s.t, {s.gyro.x(), s.gyro.y(), s.gyro.z(), s.acc.x(), s.acc.y(), s.acc.z()});
    d["imu"] = m.dict();
  } else {
    d["imu"] = pyb::none();
  }
  return d;
}

// Events from columns t, x, y, p (p 1 / 0 as the files, or +1 / -1): `what` names them.
std::vector<Event> events_of(const pyb::handle& t, const pyb::handle& x, const pyb::handle& y, const pyb::handle& p,
                             const std::string& what) {
  const auto tt = column<std::int64_t>(t, what + "['t']");
  const auto n = static_cast<pyb::ssize_t>(tt.size());
  const auto xx = column<std::uint16_t>(x, what + "['x']", n);
  const auto yy = column<std::uint16_t>(y, what + "['y']", n);
  const auto pp = column<std::int64_t>(p, what + "['p']", n);
  std::vector<Event> ev(tt.size());
  for (std::size_t i = 0; i < ev.size(); ++i) {
    if (pp[i] != 0 && pp[i] != 1 && pp[i] != -1)
      throw pyb::value_error(what + "['p'][" + std::to_string(i) + "]: polarity must be 1 or 0 (or -1), read " +
                             std::to_string(pp[i]));
    ev[i] = Event{tt[i], xx[i], yy[i], static_cast<std::int8_t>(pp[i] == 1 ? 1 : -1)};
  }
  return ev;
}

// Radar rows (radar.csv's columns) grouped into scans as read_radar_csv groups them: rows of
// one scan are consecutive and share t_ns and radar; rows sorted by t_ns.
std::vector<RadarScan> scans_of(const pyb::dict& cols, const std::vector<RadarCalibration>& radars,
                                const std::string& what) {
  const auto t = column<std::int64_t>(cols["t_ns"], what + "['t_ns']");
  const auto n = static_cast<pyb::ssize_t>(t.size());
  const auto r = column<int>(cols["radar"], what + "['radar']", n);
  const auto x = column<double>(cols["x"], what + "['x']", n);
  const auto y = column<double>(cols["y"], what + "['y']", n);
  const auto z = column<double>(cols["z"], what + "['z']", n);
  const auto d = column<double>(cols["doppler"], what + "['doppler']", n);
  const auto s = column<double>(cols["snr_db"], what + "['snr_db']", n);
  std::vector<RadarScan> scans;
  for (std::size_t i = 0; i < t.size(); ++i) {
    const std::string row = what + "[" + std::to_string(i) + "]";
    if (i > 0 && t[i] < t[i - 1]) throw InputError(row, "", "t_ns goes back (" + std::to_string(t[i - 1]) + " before it)");
    if (r[i] < 0 || static_cast<std::size_t>(r[i]) >= radars.size())
      throw InputError(row, "", "radar " + std::to_string(r[i]) + " is not one of the " + std::to_string(radars.size()) +
                                    " radars of the calibration");
    if (radars[static_cast<std::size_t>(r[i])].dims == 2 && z[i] != 0.0)
      throw InputError(row, "", "z must be 0 for a 2-D radar");
    if (scans.empty() || scans.back().t != t[i] || scans.back().radar != r[i]) {
      scans.emplace_back();
      scans.back().t = t[i];
      scans.back().radar = r[i];
    }
    scans.back().points.emplace_back(x[i], y[i], z[i]);
    scans.back().doppler.push_back(d[i]);
    scans.back().snr_db.push_back(s[i]);
  }
  return scans;
}

// IMU rows (imu.csv's columns); their order and values the pipeline checks as it takes them.
std::vector<ImuSample> imu_of(const pyb::dict& cols, const std::string& what) {
  const auto t = column<std::int64_t>(cols["t_ns"], what + "['t_ns']");
  const auto n = static_cast<pyb::ssize_t>(t.size());
  std::array<std::vector<double>, 6> c;
  const char* names[] = {"wx", "wy", "wz", "ax", "ay", "az"};
  for (int i = 0; i < 6; ++i) c[i] = column<double>(cols[names[i]], what + "['" + names[i] + "']", n);
  std::vector<ImuSample> out(t.size());
  for (std::size_t i = 0; i < t.size(); ++i) {
    out[i].t = t[i];
    out[i].gyro = Vec3(c[0][i], c[1][i], c[2][i]);
    out[i].acc = Vec3(c[3][i], c[4][i], c[5][i]);
  }
  return out;
}

// The pipeline's outputs, collected as run_estimator hands them over.
struct Outputs {
  std::vector<VectorEstimate> linear, angular;
  std::vector<est::TwistEstimate> twist;
  std::vector<StampedPose> trajectory;
  TwistIntegrator integrator;
  bool events = false;  // the event front-end ran (twist-estimate writes front_angular.csv)
  void take(est::Pipeline& p) {
    events = p.runs_events();
    for (auto& e : p.take_linear()) linear.push_back(e);
    for (auto& e : p.take_angular()) angular.push_back(e);
    for (auto& e : p.take_twist()) {
      twist.push_back(e);
      trajectory.push_back(integrator.add(e.sample()));
    }
  }
};

pyb::dict summary_dict(const est::EstimatorSummary& s) {
  pyb::dict d;
  d["scans"] = s.scans;
  d["scans_ok"] = s.scans_ok;
  d["last_scan_refusal"] = s.last_scan_refusal;
  d["events"] = s.events;
  d["angular_estimates"] = s.angular_estimates;
  d["fits_attempted"] = s.fits_attempted;
  d["fits_ok"] = s.fits_ok;
  d["warm_starts_kept"] = s.warm_starts_kept;
  d["still_estimates"] = s.still_estimates;
  d["angular_priors"] = s.angular_priors;
  d["imu_samples"] = s.imu_samples;
  d["gyro_fused"] = s.gyro_fused;
  d["gyro_saturated"] = s.gyro_saturated;
  d["accel_fused"] = s.accel_fused;
  d["accel_saturated"] = s.accel_saturated;
  d["accel_bias"] = pyb::make_tuple(s.accel_bias.x(), s.accel_bias.y(), s.accel_bias.z());
  d["gyro_bias"] = pyb::make_tuple(s.gyro_bias.x(), s.gyro_bias.y(), s.gyro_bias.z());
  d["gyro_bias_sigma"] = pyb::make_tuple(s.gyro_bias_sigma.x(), s.gyro_bias_sigma.y(), s.gyro_bias_sigma.z());
  pyb::list noise, offsets, yaws, scales;
  for (const auto& n : s.doppler_noise) noise.append(pyb::dict(pyb::arg("radar") = n.radar, pyb::arg("doppler") = n.doppler, pyb::arg("scans") = n.scans));
  for (const auto& o : s.time_offsets)
    offsets.append(pyb::dict(pyb::arg("sensor") = o.sensor, pyb::arg("offset_ns") = o.offset_ns, pyb::arg("sigma_ns") = o.sigma_ns));
  for (const auto& y : s.mount_yaw)
    yaws.append(pyb::dict(pyb::arg("radar") = y.radar, pyb::arg("yaw") = y.yaw, pyb::arg("sigma") = y.sigma,
                          pyb::arg("applied") = y.applied));
  d["doppler_noise"] = noise;
  d["time_offsets"] = offsets;
  d["mount_yaw"] = yaws;
  for (const auto& c : s.doppler_scales)
    scales.append(pyb::dict(pyb::arg("radar") = c.radar, pyb::arg("scale") = c.scale, pyb::arg("sigma") = c.sigma,
                            pyb::arg("bias") = c.bias, pyb::arg("bias_sigma") = c.bias_sigma));
  d["doppler_scales"] = scales;
  d["twist_samples"] = s.twist_samples;
  const auto& m = s.smoother;
  d["smoother"] = pyb::dict(pyb::arg("updates") = m.updates, pyb::arg("radar_velocities") = m.radar_velocities,
                            pyb::arg("angular_velocities") = m.angular_velocities,
                            pyb::arg("doppler_detections") = m.doppler_detections, pyb::arg("normal_flows") = m.normal_flows,
                            pyb::arg("rejected_old") = m.rejected_old, pyb::arg("rejected_invalid") = m.rejected_invalid,
                            pyb::arg("restarts") = m.restarts, pyb::arg("update_seconds_total") = m.update_seconds_total,
                            pyb::arg("update_seconds_max") = m.update_seconds_max);
  d["wall_seconds"] = s.wall_seconds;
  d["sequence_seconds"] = s.sequence_seconds;
  d["radar_seconds"] = s.radar_seconds;
  d["events_seconds"] = s.events_seconds;
  d["smoother_seconds"] = s.smoother_seconds;
  d["warnings"] = pyb::cast(s.warnings);
  std::ostringstream text;
  s.print(text);
  d["text"] = text.str();
  return d;
}

// What twist-estimate writes, as arrays; None for a file it would not write.
pyb::dict outputs_dict(const Outputs& o, const est::EstimatorSummary& s) {
  pyb::dict d;
  d["front_linear"] = s.scans > 0 ? pyb::object(vector_rows(o.linear, kLinearNames)) : pyb::none();
  d["front_angular"] = o.events ? pyb::object(vector_rows(o.angular, kAngularNames)) : pyb::none();
  if (!o.twist.empty()) {
    std::vector<std::int64_t> t;
    std::vector<double> c[6];
    std::vector<Eigen::Matrix<double, 6, 6>> cov;
    for (const auto& e : o.twist) {
      t.push_back(e.t);
      for (int i = 0; i < 3; ++i) c[i].push_back(e.v(i)), c[3 + i].push_back(e.w(i));
      cov.push_back(e.cov);
    }
    pyb::dict w;
    w["t_ns"] = array_of(t);
    const char* names[6] = {"vx", "vy", "vz", "wx", "wy", "wz"};
    for (int i = 0; i < 6; ++i) w[names[i]] = array_of(c[i]);
    w["cov"] = matrices<6>(cov);
    d["twist"] = w;
    Columns tr({"px", "py", "pz", "qx", "qy", "qz", "qw"});
    for (const auto& p : o.trajectory)
      tr.add(p.t, {p.T.t.x(), p.T.t.y(), p.T.t.z(), p.T.q.x(), p.T.q.y(), p.T.q.z(), p.T.q.w()});
    d["trajectory"] = tr.dict();
  } else {
    d["twist"] = pyb::none();
    d["trajectory"] = pyb::none();
  }
  d["summary"] = summary_dict(s);
  return d;
}

// twist-estimate on a folder, its files read as they are fed (run_estimator's readers).
pyb::dict estimate_folder(const std::string& dir, const pyb::handle& config) {
  const est::EstimatorOptions opt = estimator_options(config);
  Outputs out;
  est::EstimatorSummary sum;
  {
    pyb::gil_scoped_release release;
    sum = est::run_estimator(dir, opt, [&](est::Pipeline& p) { out.take(p); });
  }
  return outputs_dict(out, sum);
}

// The same on a sequence in memory: its calibration dict and its event and radar columns
// (None: the sequence has no such stream).
pyb::dict estimate_arrays(const pyb::handle& info_dict, const pyb::handle& events, const pyb::handle& radar,
                          const pyb::handle& imu_cols, const pyb::handle& config, const std::string& name) {
  const est::EstimatorOptions opt = estimator_options(config);
  const SequenceInfo info = info_of(info_dict, name + ".info");
  std::vector<Event> ev;
  std::vector<RadarScan> scans;
  const bool use_events = opt.use_events && !events.is_none();
  const bool use_radar = opt.use_radar && !radar.is_none();
  if (use_events) {
    const auto e = pyb::reinterpret_borrow<pyb::dict>(events);
    ev = events_of(e["t"], e["x"], e["y"], e["p"], name + ".events");
  }
  if (use_radar) {
    if (info.radars.empty()) throw InputError(name + ".info", "", "radar data but the info defines no radars");
    scans = scans_of(pyb::reinterpret_borrow<pyb::dict>(radar), info.radars, name + ".radar");
  }
  std::vector<ImuSample> imu;
  const bool use_imu = opt.use_imu && !imu_cols.is_none();
  if (use_imu) imu = imu_of(pyb::reinterpret_borrow<pyb::dict>(imu_cols), name + ".imu");
  Outputs out;
  est::EstimatorSummary sum;
  {
    pyb::gil_scoped_release release;
    est::SequenceStreams in;
    in.name = name;
    std::size_t ev_pos = 0, scan_pos = 0, imu_pos = 0;
    if (use_events) {
      in.events_name = name + ".events";
      in.events = [&](std::vector<Event>& o, std::size_t max) {
        const std::size_t n = std::min(max, ev.size() - ev_pos);
        o.assign(ev.begin() + static_cast<std::ptrdiff_t>(ev_pos), ev.begin() + static_cast<std::ptrdiff_t>(ev_pos + n));
        ev_pos += n;
        return n > 0;
      };
    }
    if (use_radar) {
      in.radar_name = name + ".radar";
      in.scans = [&](RadarScan& s) {
        if (scan_pos == scans.size()) return false;
        s = scans[scan_pos++];
        return true;
      };
    }
    if (use_imu) {
      in.imu_name = name + ".imu";
      in.imu = [&](ImuSample& s) {
        if (imu_pos == imu.size()) return false;
        s = imu[imu_pos++];
        return true;
      };
    }
    sum = est::run_estimator(info, in, opt, [&](est::Pipeline& p) { out.take(p); });
  }
  return outputs_dict(out, sum);
}

pyb::dict radar_ego(const pyb::handle& points, const pyb::handle& doppler, const pyb::handle& snr_db, int dims,
                    const pyb::handle& noise, const pyb::handle& config, std::uint64_t seed, bool plain_lsq) {
  const pyb::array p = pyb::module_::import("numpy").attr("asarray")(points, "float64");
  if (p.ndim() != 2 || p.shape(1) != 3) {
    std::string shape;
    for (pyb::ssize_t i = 0; i < p.ndim(); ++i) shape += (i ? ", " : "") + std::to_string(p.shape(i));
    throw pyb::value_error("radar_ego: points must have shape (N, 3), got (" + shape + ")");
  }
  const pyb::ssize_t n = p.shape(0);
  const auto d = column<double>(doppler, "radar_ego: doppler", n);
  if (dims != 2 && dims != 3) throw pyb::value_error("radar_ego: dims must be 2 or 3, got " + std::to_string(dims));
  RadarScan scan;
  scan.radar = 0;
  const auto pc = pyb::array_t<double, pyb::array::c_style | pyb::array::forcecast>::ensure(p);
  for (pyb::ssize_t i = 0; i < n; ++i) {
    const Vec3 q(pc.at(i, 0), pc.at(i, 1), pc.at(i, 2));
    if (!q.allFinite()) throw pyb::value_error("radar_ego: points[" + std::to_string(i) + "] is not finite (NaN or inf)");
    if (!std::isfinite(d[static_cast<std::size_t>(i)]))
      throw pyb::value_error("radar_ego: doppler[" + std::to_string(i) + "] is not finite (NaN or inf)");
    scan.points.push_back(q);
  }
  scan.doppler = d;
  if (!snr_db.is_none()) scan.snr_db = column<double>(snr_db, "radar_ego: snr_db", n);
  RadarCalibration radar;
  radar.name = "radar";
  radar.dims = dims;
  radar.noise.doppler = nan();  // unknown unless given: found from the scan
  if (!noise.is_none()) {
    if (!pyb::isinstance<pyb::dict>(noise)) throw pyb::type_error("radar_ego: noise must be a dict (range, azimuth, elevation, doppler)");
    for (const auto& kv : pyb::reinterpret_borrow<pyb::dict>(noise)) {
      const std::string key = pyb::str(kv.first).cast<std::string>();
      double* field = key == "range" ? &radar.noise.range : key == "azimuth" ? &radar.noise.azimuth
                    : key == "elevation" ? &radar.noise.elevation : key == "doppler" ? &radar.noise.doppler : nullptr;
      if (!field) throw pyb::value_error("radar_ego: noise." + key + ": unknown key (range, azimuth, elevation, doppler)");
      const double v = kv.second.cast<double>();
      if (!(std::isfinite(v) && v >= 0)) throw pyb::value_error("radar_ego: noise." + key + ": must be >= 0 and finite, read " + io::number_text(v));
      *field = v;
    }
  }
  const est::EstimatorOptions opt = estimator_options(config);
  est::RadarEgoResult r;
  {
    pyb::gil_scoped_release release;
    r = plain_lsq ? est::estimate_radar_velocity_lsq(scan, radar, opt.radar)
                  : est::estimate_radar_velocity(scan, radar, opt.radar, seed);
  }
  pyb::dict out;
  out["ok"] = r.ok;
  out["reason"] = r.reason;
  out["v_S"] = rows3({r.v_S}).attr("reshape")(3);
  out["cov"] = matrices<3>({r.cov}).attr("reshape")(3, 3);
  pyb::array_t<bool> inl(n);
  for (pyb::ssize_t i = 0; i < n; ++i)
    inl.mutable_data()[i] = static_cast<std::size_t>(i) < r.inlier.size() && r.inlier[static_cast<std::size_t>(i)] != 0;
  out["inlier"] = inl;
  out["num_inliers"] = r.num_inliers;
  out["iterations"] = r.iterations;
  out["zero_velocity"] = r.zero_velocity;
  out["vz_observable"] = r.vz_observable;
  out["condition"] = r.condition;
  out["chi2"] = r.chi2;
  out["noise_scale"] = r.noise_scale;
  out["doppler_sigma"] = r.doppler_sigma;
  out["residual_scale"] = r.residual_scale;
  return out;
}

pyb::dict frontend_stats(const est::EventFrontEnd& f) {
  const auto& s = f.stats();
  pyb::dict d;
  d["events"] = s.events;
  d["fits_attempted"] = s.fits_attempted;
  d["fits_ok"] = s.fits_ok;
  d["slices"] = s.slices;
  d["estimates"] = s.estimates;
  d["warm_starts_kept"] = s.warm_starts_kept;
  d["still_estimates"] = s.still_estimates;
  d["fits_dropped_at_end"] = s.fits_dropped_at_end;
  d["covariance_scale"] = s.covariance_scale;
  d["last_refusal"] = s.last_refusal;
  return d;
}

}  // namespace

}  // namespace twist::py

PYBIND11_MODULE(_twist, m) {
  namespace py = twist::py;
  namespace pyb = pybind11;
  m.doc() = "C++ core of the twist package (use `import twist`).";
  auto& input_error = pyb::register_exception<twist::InputError>(m, "InputError", PyExc_ValueError);
  input_error.attr("__doc__") =
      "Bad input (a file, a row, a config key, an array's value): the message names the file or the argument, "
      "the place (line, HDF5 dataset and index, key path) and the problem, as the tools print it. A ValueError.";

  m.def("read_sequence_columns", &py::read_sequence_columns, pyb::arg("path"),
        "Reads a sequence folder with the C++ readers (which validate every row); returns a dict "
        "with path, info, files and the columns of events, radar, groundtruth, imu (None when absent).");
  m.def("estimate_folder", &py::estimate_folder, pyb::arg("path"), pyb::arg("config") = pyb::none(),
        "Runs twist-estimate's pipeline on a sequence folder, streaming its files; returns the outputs as columns.");
  m.def("estimate_arrays", &py::estimate_arrays, pyb::arg("info"), pyb::arg("events"), pyb::arg("radar"),
        pyb::arg("imu") = pyb::none(), pyb::arg("config") = pyb::none(), pyb::arg("name") = "Sequence",
        "Runs the pipeline on a sequence in memory: the info dict and the event, radar and IMU columns (None: absent).");
  m.def("radar_ego", &py::radar_ego, pyb::arg("points"), pyb::arg("doppler"), pyb::arg("snr_db") = pyb::none(),
        pyb::arg("dims") = 3, pyb::arg("noise") = pyb::none(), pyb::arg("config") = pyb::none(), pyb::arg("seed") = 1,
        pyb::arg("plain_lsq") = false, "The radar front-end on one scan (see twist.radar_ego).");
  m.def("estimator_config", [](const pyb::handle& config) {
          std::ostringstream s;
          py::estimator_options(config).print(s);
          return s.str();
        }, pyb::arg("config") = pyb::none(),
        "The full estimator configuration (defaults with the config read over them) as YAML with comments, "
        "as `twist-estimate --print-config` prints it.");

  pyb::class_<twist::est::EventFrontEnd>(m, "EventFrontEnd",
                                         "The event front-end alone: events in time order -> w_B estimates (see twist/est/event_frontend.h).")
      .def(pyb::init([](const pyb::handle& camera, const pyb::handle& config) {
             const auto opt = py::estimator_options(config);
             return std::make_unique<twist::est::EventFrontEnd>(py::camera_of(camera, "camera"), opt.events);
           }),
           pyb::arg("camera"), pyb::arg("config") = pyb::none(),
           "camera: a camera dict as Sequence.camera (sequence.yaml's keys); config: None, a YAML path or a dict "
           "of the estimator's options (its `events` section is used).")
      .def("feed_columns", [](twist::est::EventFrontEnd& f, const pyb::handle& t, const pyb::handle& x, const pyb::handle& y,
                              const pyb::handle& p) {
             const auto ev = py::events_of(t, x, y, p, "events");
             pyb::gil_scoped_release release;
             f.add_events(ev);
           }, pyb::arg("t"), pyb::arg("x"), pyb::arg("y"), pyb::arg("p"),
           "Adds events given as columns t (int64 ns), x, y (pixels), p (1 / 0); time order across calls.")
      .def("set_linear_velocity", [](twist::est::EventFrontEnd& f, std::int64_t t, const std::vector<double>& v) {
             if (v.size() != 3) throw pyb::value_error("set_linear_velocity: v_B must have 3 values");
             f.set_linear_velocity(t, twist::Vec3(v[0], v[1], v[2]));
           }, pyb::arg("t_ns"), pyb::arg("v_B"),
           "The body's linear velocity v_B (in B, body clock) at t_ns, for the camera's own translation.")
      .def("flush", [](twist::est::EventFrontEnd& f) {
             pyb::gil_scoped_release release;
             f.flush();
           }, "Ends the stream: fits the waiting events and solves the slices left; later events are refused.")
      .def("take", [](twist::est::EventFrontEnd& f) {
             const auto rows = f.take_estimates();
             std::vector<std::int64_t> t;
             std::vector<twist::Vec3> w;
             std::vector<twist::Mat3> cov;
             for (const auto& r : rows) t.push_back(r.t), w.push_back(r.value), cov.push_back(r.cov);
             pyb::dict d;
             d["t_ns"] = py::array_of(t);
             d["w"] = py::rows3(w);
             d["cov"] = py::matrices<3>(cov);
             return d;
           }, "The estimates of w_B since the last call, oldest first: dict t_ns (N,), w (N, 3), cov (N, 3, 3).")
      .def_property_readonly("stats", &py::frontend_stats, "Counts so far (events, fits, slices, estimates, ...).");

#ifdef TWIST_PY_SIM
  py::bind_sim(m);
#endif
#ifdef TWIST_PY_EVAL
  py::bind_eval(m);
#endif
}
