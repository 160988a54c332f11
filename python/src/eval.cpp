// twist.evaluate: twist-eval's metrics as a dict (TWIST_BUILD_BENCH). The dict has the keys of
// twist-eval --json (bench/src/metrics.cpp, to_json) at full precision, NaN where the JSON has
// null, plus the members to_json leaves out (samples, mean absolute errors, NEES intervals).
#include <pybind11/pybind11.h>

#include "convert.h"
#include "twist/error.h"
#include "twist/eval/metrics.h"
#include "twist/io/sequence.h"

namespace twist::py {

namespace {

pyb::list list3(const Vec3& v) { return pyb::list(pyb::make_tuple(v.x(), v.y(), v.z())); }

pyb::dict part_dict(const eval::PartReport& p) {
  pyb::dict d;
  auto errors = [&](const char* k, const std::optional<eval::ErrorStats>& e) {
    if (!e) return;
    const std::string s = k;
    d[(s + "_ave").c_str()] = e->ave;
    d[(s + "_rmse").c_str()] = e->rmse;
    d[(s + "_mean_error").c_str()] = list3(e->mean_error);
    d[(s + "_coverage").c_str()] = e->coverage;
    d[(s + "_mean_abs_error").c_str()] = list3(e->mean_abs_error);
    d[(s + "_samples").c_str()] = e->samples;
  };
  errors("lin", p.lin);
  errors("ang", p.ang);
  d["coverage"] = p.coverage;
  auto nees = [&](const char* k, const std::optional<eval::NeesStats>& n) {
    if (!n || !n->samples) return;
    const std::string s = k;
    d[(s + "_nees").c_str()] = n->mean;
    d[(s + "_nees_dof").c_str()] = n->dof;
    d[(s + "_nees_lo95").c_str()] = n->lo95;
    d[(s + "_nees_hi95").c_str()] = n->hi95;
    d[(s + "_nees_samples").c_str()] = n->samples;
  };
  nees("lin", p.lin_nees);
  nees("ang", p.ang_nees);
  if (p.still) {
    d["still_samples"] = p.still->samples;
    d["still_finite"] = p.still->finite;
    d["still_ang_ave"] = p.still->ave;
    d["still_ang_max"] = p.still->max;
  }
  return d;
}

std::vector<VectorEstimate> vector_rows_of(const pyb::dict& d, const char* const names[3], const std::string& what) {
  const auto t = column<std::int64_t>(d["t_ns"], what + "['t_ns']");
  const auto n = static_cast<pyb::ssize_t>(t.size());
  std::vector<double> c[3];
  for (int i = 0; i < 3; ++i) c[i] = column<double>(d[names[i]], what + "['" + names[i] + "']", n);
  const pyb::array cov = pyb::module_::import("numpy").attr("asarray")(d["cov"], "float64");
  if (cov.ndim() != 3 || cov.shape(0) != n || cov.shape(1) != 3 || cov.shape(2) != 3)
    throw pyb::value_error(what + "['cov']: expected shape (" + std::to_string(n) + ", 3, 3)");
  const auto cc = pyb::array_t<double, pyb::array::c_style | pyb::array::forcecast>::ensure(cov);
  std::vector<VectorEstimate> out(t.size());
  for (std::size_t k = 0; k < out.size(); ++k) {
    out[k].t = t[k];
    out[k].value = Vec3(c[0][k], c[1][k], c[2][k]);
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) out[k].cov(i, j) = cc.at(static_cast<pyb::ssize_t>(k), i, j);
  }
  return out;
}

// An estimate from twist.estimate's dict (keys front_linear, front_angular, twist, trajectory;
// None or absent: no such file).
io::Estimate estimate_of(const pyb::dict& d) {
  static constexpr const char* lin[3] = {"vx", "vy", "vz"};
  static constexpr const char* ang[3] = {"wx", "wy", "wz"};
  auto part = [&](const char* k) -> std::optional<pyb::dict> {
    if (!d.contains(k) || d[k].is_none()) return std::nullopt;
    return pyb::reinterpret_borrow<pyb::dict>(d[k]);
  };
  io::Estimate e;
  if (auto p = part("front_linear")) e.front_linear = vector_rows_of(*p, lin, "est['front_linear']");
  if (auto p = part("front_angular")) e.front_angular = vector_rows_of(*p, ang, "est['front_angular']");
  if (auto p = part("twist")) {
    const auto t = column<std::int64_t>((*p)["t_ns"], "est['twist']['t_ns']");
    const auto n = static_cast<pyb::ssize_t>(t.size());
    std::vector<double> c[6];
    const char* names[6] = {"vx", "vy", "vz", "wx", "wy", "wz"};
    for (int i = 0; i < 6; ++i) c[i] = column<double>((*p)[names[i]], std::string("est['twist']['") + names[i] + "']", n);
    e.twist.emplace(t.size());
    for (std::size_t k = 0; k < t.size(); ++k)
      (*e.twist)[k] = TwistSample{t[k], Vec3(c[0][k], c[1][k], c[2][k]), Vec3(c[3][k], c[4][k], c[5][k])};
    // The covariance is optional here, as in an older twist.csv (then no back-end NEES).
    if (p->contains("cov") && !(*p)["cov"].is_none()) {
      const pyb::array cov = pyb::module_::import("numpy").attr("asarray")((*p)["cov"], "float64");
      if (cov.ndim() != 3 || cov.shape(0) != n || cov.shape(1) != 6 || cov.shape(2) != 6)
        throw pyb::value_error("est['twist']['cov']: expected shape (" + std::to_string(n) + ", 6, 6)");
      const auto cc = pyb::array_t<double, pyb::array::c_style | pyb::array::forcecast>::ensure(cov);
      for (std::size_t k = 0; k < t.size(); ++k)
        for (int i = 0; i < 6; ++i)
          for (int j = 0; j < 6; ++j) (*e.twist)[k].cov(i, j) = cc.at(static_cast<pyb::ssize_t>(k), i, j);
    }
  }
  if (auto p = part("trajectory")) {
    const auto t = column<std::int64_t>((*p)["t_ns"], "est['trajectory']['t_ns']");
    const auto n = static_cast<pyb::ssize_t>(t.size());
    std::vector<double> c[7];
    const char* names[7] = {"px", "py", "pz", "qx", "qy", "qz", "qw"};
    for (int i = 0; i < 7; ++i) c[i] = column<double>((*p)[names[i]], std::string("est['trajectory']['") + names[i] + "']", n);
    e.trajectory.emplace(t.size());
    for (std::size_t k = 0; k < t.size(); ++k)
      (*e.trajectory)[k] = StampedPose{t[k], Pose{Quat(c[6][k], c[3][k], c[4][k], c[5][k]), Vec3(c[0][k], c[1][k], c[2][k])}};
  }
  if (!e.front_linear && !e.front_angular && !e.twist && !e.trajectory)
    throw pyb::value_error("est: no front_linear, front_angular, twist or trajectory in the dict");
  return e;
}

std::vector<GroundTruthSample> groundtruth_of(const pyb::dict& g) {
  const auto t = column<std::int64_t>(g["t_ns"], "groundtruth['t_ns']");
  const auto n = static_cast<pyb::ssize_t>(t.size());
  const char* names[13] = {"px", "py", "pz", "qx", "qy", "qz", "qw", "vx", "vy", "vz", "wx", "wy", "wz"};
  std::vector<double> c[13];
  for (int i = 0; i < 13; ++i) c[i] = column<double>(g[names[i]], std::string("groundtruth['") + names[i] + "']", n);
  std::vector<GroundTruthSample> gt(t.size());
  for (std::size_t k = 0; k < gt.size(); ++k) {
    gt[k].t = t[k];
    gt[k].T_W_B = Pose{Quat(c[6][k], c[3][k], c[4][k], c[5][k]), Vec3(c[0][k], c[1][k], c[2][k])};
    gt[k].v_B = Vec3(c[7][k], c[8][k], c[9][k]);
    gt[k].w_B = Vec3(c[10][k], c[11][k], c[12][k]);
  }
  return gt;
}

}  // namespace

void bind_eval(pyb::module_& m) {
  m.def(
      "evaluate",
      [](const pyb::handle& seq, const pyb::handle& est, double window_s, double max_gap_factor) {
        eval::EvalOptions opt;
        opt.trajectory_window_s = window_s;
        opt.max_gap_factor = max_gap_factor;
        std::vector<GroundTruthSample> gt;
        if (is_path(seq)) {
          // As twist-eval reads it.
          const auto paths = io::find_sequence(path_text(seq));
          if (paths.groundtruth.empty())
            throw InputError((paths.dir / "groundtruth.csv").string(), "", "file does not exist: nothing to evaluate against");
          gt = io::read_groundtruth_csv(paths.groundtruth);
          if (gt.empty()) throw InputError(paths.groundtruth.string(), 2, "no ground-truth samples");
        } else {
          if (seq.is_none() || !pyb::isinstance<pyb::dict>(seq))
            throw pyb::type_error("evaluate: seq must be a sequence folder or the columns of its groundtruth");
          gt = groundtruth_of(pyb::reinterpret_borrow<pyb::dict>(seq));
          if (gt.empty()) throw pyb::value_error("evaluate: no ground-truth samples");
        }
        const io::Estimate e = is_path(est) ? io::read_estimate(path_text(est))
                               : pyb::isinstance<pyb::dict>(est)
                                   ? estimate_of(pyb::reinterpret_borrow<pyb::dict>(est))
                                   : throw pyb::type_error("evaluate: est must be an estimate folder or twist.estimate's dict");
        eval::Report r;
        {
          pyb::gil_scoped_release release;
          r = eval::evaluate(gt, e, opt);
        }
        pyb::dict d;
        if (r.front) d["front"] = part_dict(*r.front);
        if (r.back) d["back"] = part_dict(*r.back);
        if (r.trajectory && r.trajectory->windows)
          d["trajectory"] = pyb::dict(pyb::arg("window_s") = r.trajectory->window_s, pyb::arg("windows") = r.trajectory->windows,
                                      pyb::arg("mean_rmse") = r.trajectory->mean_rmse, pyb::arg("max_rmse") = r.trajectory->max_rmse);
        return d;
      },
      pyb::arg("seq"), pyb::arg("est"), pyb::arg("window_s") = 5.0, pyb::arg("max_gap_factor") = 3.0,
      "twist-eval's metrics: seq a folder (or groundtruth columns), est a folder (or twist.estimate's dict).");
}

}  // namespace twist::py
