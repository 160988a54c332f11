#include "twist/eval/metrics.h"

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <iomanip>
#include <sstream>

namespace twist::eval {
namespace {

bool all_nan(const Vec3& v) { return std::isnan(v.x()) && std::isnan(v.y()) && std::isnan(v.z()); }

TimeNs max_gap(const std::vector<TimeNs>& t, double factor) {
  if (t.size() < 2) return 0;
  std::vector<TimeNs> d(t.size() - 1);
  for (std::size_t i = 1; i < t.size(); ++i) d[i - 1] = t[i] - t[i - 1];
  std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
  return static_cast<TimeNs>(factor * static_cast<double>(std::max<TimeNs>(d[d.size() / 2], 1)));
}

}  // namespace

// x(t) = x_i + (t - t_i) / (t_{i+1} - t_i) (x_{i+1} - x_i) for t_i <= t <= t_{i+1}.
std::vector<std::optional<Vec3>> interpolate(const Series& est, const std::vector<TimeNs>& at, const EvalOptions& opt) {
  std::vector<std::optional<Vec3>> out(at.size());
  if (est.empty()) return out;
  const TimeNs gap = max_gap(est.t, opt.max_gap_factor);
  std::size_t j = 0;
  for (std::size_t i = 0; i < at.size(); ++i) {
    const TimeNs t = at[i];
    if (t < est.t.front() || t > est.t.back()) continue;
    // j: the last sample at or before t (times are sorted, `at` ascending).
    while (j + 1 < est.t.size() && est.t[j + 1] <= t) ++j;
    Vec3 v;
    if (est.t[j] == t) {
      v = est.v[j];
    } else {
      const TimeNs t0 = est.t[j], t1 = est.t[j + 1];
      if (t1 - t0 > gap) continue;
      const double a = static_cast<double>(t - t0) / static_cast<double>(t1 - t0);
      v = (1.0 - a) * est.v[j] + a * est.v[j + 1];
    }
    if (!all_nan(v)) out[i] = v;
  }
  return out;
}

ErrorStats compare(const Series& est, const Series& gt, const EvalOptions& opt) {
  ErrorStats s;
  const auto e = interpolate(est, gt.t, opt);
  double sum = 0, sum2 = 0;
  Vec3 sum_e = Vec3::Zero(), sum_abs = Vec3::Zero();
  Eigen::Vector3i count = Eigen::Vector3i::Zero();
  for (std::size_t i = 0; i < gt.t.size(); ++i) {
    if (!e[i]) continue;
    Vec3 d = *e[i] - gt.v[i];
    for (int k = 0; k < 3; ++k) {
      if (std::isnan(d[k])) {
        d[k] = 0;  // unobservable component: left out of |e|
      } else {
        sum_e[k] += d[k];
        sum_abs[k] += std::abs(d[k]);
        ++count[k];
      }
    }
    const double n = d.norm();
    sum += n;
    sum2 += n * n;
    ++s.samples;
  }
  if (s.samples > 0) {
    s.ave = sum / s.samples;
    s.rmse = std::sqrt(sum2 / s.samples);
  } else {
    s.ave = s.rmse = nan();
  }
  for (int k = 0; k < 3; ++k) {
    s.mean_error[k] = count[k] ? sum_e[k] / count[k] : nan();
    s.mean_abs_error[k] = count[k] ? sum_abs[k] / count[k] : nan();
  }
  s.coverage = gt.t.empty() ? 0.0 : static_cast<double>(s.samples) / gt.t.size();
  return s;
}

StillStats still(const Series& est, const Series& gt, const EvalOptions& opt) {
  StillStats s;
  const auto e = interpolate(est, gt.t, opt);
  double sum = 0;
  std::size_t finite = 0;
  for (std::size_t i = 0; i < gt.t.size(); ++i) {
    if (!(gt.v[i].norm() < opt.still_rate)) continue;
    ++s.samples;
    if (!e[i] || !e[i]->allFinite()) continue;
    const double d = (*e[i] - gt.v[i]).norm();
    sum += d;
    s.max = std::max(s.max, d);
    ++finite;
  }
  s.finite = s.samples ? static_cast<double>(finite) / s.samples : nan();
  s.ave = finite ? sum / finite : nan();
  if (!finite) s.max = nan();
  return s;
}

NeesStats nees(const std::vector<VectorEstimate>& est, const Series& gt, const EvalOptions& opt) {
  NeesStats s;
  std::vector<TimeNs> at;
  for (const auto& e : est) at.push_back(e.t);
  const auto g = interpolate(gt, at, opt);
  double sum = 0, dof = 0;
  for (std::size_t i = 0; i < est.size(); ++i) {
    if (!g[i]) continue;
    int idx[3], n = 0;
    for (int k = 0; k < 3; ++k) {
      if (std::isfinite(est[i].value[k]) && std::isfinite(est[i].cov(k, k)) && est[i].cov(k, k) > 0) idx[n++] = k;
    }
    if (n == 0) continue;
    Eigen::MatrixXd P(n, n);
    Eigen::VectorXd e(n);
    for (int a = 0; a < n; ++a) {
      e[a] = est[i].value[idx[a]] - (*g[i])[idx[a]];
      for (int b = 0; b < n; ++b) P(a, b) = est[i].cov(idx[a], idx[b]);
    }
    Eigen::LDLT<Eigen::MatrixXd> ldlt(P);
    if (ldlt.info() != Eigen::Success) continue;
    sum += e.dot(ldlt.solve(e));
    dof += n;
    ++s.samples;
  }
  if (s.samples == 0) {
    s.mean = s.dof = s.lo95 = s.hi95 = nan();
    return s;
  }
  s.mean = sum / s.samples;
  s.dof = dof / s.samples;
  // The mean of N chi2(k) samples is about N(k, 2k/N).
  const double half = 1.96 * std::sqrt(2.0 * s.dof / s.samples);
  s.lo95 = s.dof - half;
  s.hi95 = s.dof + half;
  return s;
}

// Umeyama: with centred point sets and the SVD U S V^T of Sigma = sum dst_c src_c^T,
// R = U diag(1, 1, det(U V^T)) V^T and t = mu_dst - R mu_src.
Rigid umeyama(const std::vector<Vec3>& src, const std::vector<Vec3>& dst) {
  Rigid r;
  const std::size_t n = std::min(src.size(), dst.size());
  if (n == 0) return r;
  Vec3 ms = Vec3::Zero(), md = Vec3::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    ms += src[i];
    md += dst[i];
  }
  ms /= n;
  md /= n;
  Mat3 sigma = Mat3::Zero();
  for (std::size_t i = 0; i < n; ++i) sigma += (dst[i] - md) * (src[i] - ms).transpose();
  Eigen::JacobiSVD<Mat3> svd(sigma, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Mat3 S = Mat3::Identity();
  if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0) S(2, 2) = -1;
  r.R = svd.matrixU() * S * svd.matrixV().transpose();
  r.t = md - r.R * ms;
  return r;
}

TrajectoryError trajectory_error(const std::vector<GroundTruthSample>& gt, const std::vector<StampedPose>& est,
                                 const EvalOptions& opt) {
  TrajectoryError te;
  te.window_s = opt.trajectory_window_s;
  if (gt.empty() || est.empty()) return te;
  Series ep;
  for (const auto& p : est) {
    ep.t.push_back(p.t);
    ep.v.push_back(p.T.t);
  }
  std::vector<TimeNs> at;
  for (const auto& g : gt) at.push_back(g.t);
  const auto pe = interpolate(ep, at, opt);
  const TimeNs win = s_to_ns(opt.trajectory_window_s);
  double sum = 0;
  for (TimeNs start = gt.front().t; start <= gt.back().t; start += win) {
    std::vector<Vec3> src, dst;
    for (std::size_t i = 0; i < gt.size(); ++i) {
      if (gt[i].t < start || gt[i].t >= start + win || !pe[i] || !pe[i]->allFinite()) continue;
      src.push_back(*pe[i]);
      dst.push_back(gt[i].T_W_B.t);
    }
    if (src.size() < 3) continue;
    const Rigid r = umeyama(src, dst);
    double se = 0;
    for (std::size_t i = 0; i < src.size(); ++i) se += (r.R * src[i] + r.t - dst[i]).squaredNorm();
    const double rmse = std::sqrt(se / src.size());
    sum += rmse;
    te.max_rmse = std::max(te.max_rmse, rmse);
    ++te.windows;
  }
  te.mean_rmse = te.windows ? sum / te.windows : nan();
  return te;
}

Report evaluate(const std::vector<GroundTruthSample>& gt, const io::Estimate& est, const EvalOptions& opt) {
  Report r;
  const Series gl = linear_of(gt), ga = angular_of(gt);
  // Coverage of a part: gt samples at which every vector the part has is covered.
  auto joint_coverage = [&](const std::vector<const Series*>& parts) {
    if (gt.empty()) return 0.0;
    std::vector<bool> ok(gt.size(), true);
    for (const Series* s : parts) {
      const auto e = interpolate(*s, gl.t, opt);
      for (std::size_t i = 0; i < gt.size(); ++i) ok[i] = ok[i] && e[i].has_value();
    }
    return static_cast<double>(std::count(ok.begin(), ok.end(), true)) / gt.size();
  };
  if (est.front_linear || est.front_angular) {
    PartReport p;
    std::vector<Series> parts;
    if (est.front_linear) {
      parts.push_back(series_of(*est.front_linear));
      p.lin = compare(parts.back(), gl, opt);
      p.lin_nees = nees(*est.front_linear, gl, opt);
    }
    if (est.front_angular) {
      parts.push_back(series_of(*est.front_angular));
      p.ang = compare(parts.back(), ga, opt);
      p.ang_nees = nees(*est.front_angular, ga, opt);
      if (const StillStats st = still(parts.back(), ga, opt); st.samples) p.still = st;
    }
    std::vector<const Series*> ptrs;
    for (const auto& s : parts) ptrs.push_back(&s);
    p.coverage = joint_coverage(ptrs);
    r.front = p;
  }
  if (est.twist) {
    PartReport p;
    const Series v = series_of(*est.twist, &TwistSample::v), w = series_of(*est.twist, &TwistSample::w);
    std::vector<const Series*> ptrs;
    auto has_values = [](const Series& s) {
      return std::any_of(s.v.begin(), s.v.end(), [](const Vec3& x) { return !all_nan(x); });
    };
    // The smoother's marginal covariance of v (block 0) or w (block 3), when twist.csv has it.
    auto block = [&](int o) {
      std::vector<VectorEstimate> b;
      bool any = false;
      for (const auto& x : *est.twist) {
        b.push_back({x.t, o == 0 ? x.v : x.w, x.cov.block<3, 3>(o, o)});
        any = any || b.back().cov.diagonal().array().isFinite().any();
      }
      return any ? std::optional<std::vector<VectorEstimate>>(std::move(b)) : std::nullopt;
    };
    if (has_values(v)) {
      p.lin = compare(v, gl, opt);
      ptrs.push_back(&v);
      if (const auto b = block(0)) p.lin_nees = nees(*b, gl, opt);
    }
    if (has_values(w)) {
      p.ang = compare(w, ga, opt);
      ptrs.push_back(&w);
      if (const StillStats st = still(w, ga, opt); st.samples) p.still = st;
      if (const auto b = block(3)) p.ang_nees = nees(*b, ga, opt);
    }
    p.coverage = joint_coverage(ptrs);
    r.back = p;
  }
  if (est.trajectory) r.trajectory = trajectory_error(gt, *est.trajectory, opt);
  return r;
}

namespace {

std::string num(double v, int prec = 4) {
  if (std::isnan(v)) return "n/a";
  std::ostringstream s;
  s << std::fixed << std::setprecision(prec) << v;
  return s.str();
}

std::string json_num(double v) {
  if (!std::isfinite(v)) return "null";
  std::ostringstream s;
  s << std::setprecision(10) << v;
  return s.str();
}

void json_part(std::ostringstream& o, const PartReport& p) {
  o << "{";
  bool first = true;
  auto key = [&](const std::string& k, double v) {
    o << (first ? "" : ", ") << "\"" << k << "\": " << json_num(v);
    first = false;
  };
  auto vec = [&](const std::string& k, const Vec3& v) {
    o << (first ? "" : ", ") << "\"" << k << "\": [" << json_num(v.x()) << ", " << json_num(v.y()) << ", "
      << json_num(v.z()) << "]";
    first = false;
  };
  if (p.lin) {
    key("lin_ave", p.lin->ave);
    key("lin_rmse", p.lin->rmse);
    vec("lin_mean_error", p.lin->mean_error);
    key("lin_coverage", p.lin->coverage);
  }
  if (p.ang) {
    key("ang_ave", p.ang->ave);
    key("ang_rmse", p.ang->rmse);
    vec("ang_mean_error", p.ang->mean_error);
    key("ang_coverage", p.ang->coverage);
  }
  key("coverage", p.coverage);
  if (p.lin_nees && p.lin_nees->samples) {
    key("lin_nees", p.lin_nees->mean);
    key("lin_nees_dof", p.lin_nees->dof);
  }
  if (p.ang_nees && p.ang_nees->samples) {
    key("ang_nees", p.ang_nees->mean);
    key("ang_nees_dof", p.ang_nees->dof);
  }
  if (p.still) {
    key("still_samples", static_cast<double>(p.still->samples));
    key("still_finite", p.still->finite);
    key("still_ang_ave", p.still->ave);
    key("still_ang_max", p.still->max);
  }
  o << "}";
}

}  // namespace

void print_report(std::ostream& os, const Report& r) {
  os << "part    | lin AVE m/s | lin RMSE m/s | ang AVE rad/s | ang RMSE rad/s | coverage\n";
  os << "--------+-------------+--------------+---------------+----------------+---------\n";
  auto row = [&](const char* name, const std::optional<PartReport>& p) {
    if (!p) {
      os << std::left << std::setw(8) << name << "| (absent)\n";
      return;
    }
    os << std::left << std::setw(8) << name << "| " << std::setw(12) << (p->lin ? num(p->lin->ave) : "-") << "| "
       << std::setw(13) << (p->lin ? num(p->lin->rmse) : "-") << "| " << std::setw(14)
       << (p->ang ? num(p->ang->ave) : "-") << "| " << std::setw(15) << (p->ang ? num(p->ang->rmse) : "-") << "| "
       << num(100 * p->coverage, 1) << "%\n";
  };
  row("front", r.front);
  row("back", r.back);
  os << "\nper-axis mean error (est - gt):\n";
  auto axes = [&](const char* name, const std::optional<ErrorStats>& e, const char* unit) {
    if (!e) return;
    os << "  " << std::left << std::setw(12) << name << " x " << num(e->mean_error.x()) << "  y "
       << num(e->mean_error.y()) << "  z " << num(e->mean_error.z()) << " " << unit << "\n";
  };
  if (r.front) {
    axes("front lin", r.front->lin, "m/s");
    axes("front ang", r.front->ang, "rad/s");
  }
  if (r.back) {
    axes("back lin", r.back->lin, "m/s");
    axes("back ang", r.back->ang, "rad/s");
  }
  auto n = [&](const char* name, const std::optional<NeesStats>& s) {
    if (!s || !s->samples) return;
    os << "  NEES " << name << ": " << num(s->mean, 3) << " (consistent: " << num(s->lo95, 2) << " .. "
       << num(s->hi95, 2) << " for " << num(s->dof, 2) << " dof, " << s->samples << " samples)\n";
  };
  if (r.front) {
    n("front lin", r.front->lin_nees);
    n("front ang", r.front->ang_nees);
  }
  if (r.back) {
    n("back lin", r.back->lin_nees);
    n("back ang", r.back->ang_nees);
  }
  auto st = [&](const char* name, const std::optional<PartReport>& p) {
    if (!p || !p->still) return;
    const StillStats& s = *p->still;
    os << "  still (" << s.samples << " samples with |w_gt| < still rate), " << name << " ang: " << num(100 * s.finite, 1)
       << "% finite, AVE " << num(s.ave) << " rad/s, max " << num(s.max) << " rad/s\n";
  };
  st("front", r.front);
  st("back", r.back);
  if (r.trajectory && r.trajectory->windows) {
    os << "  trajectory: " << r.trajectory->windows << " windows of " << num(r.trajectory->window_s, 1)
       << " s, aligned position RMSE mean " << num(r.trajectory->mean_rmse) << " m, max "
       << num(r.trajectory->max_rmse) << " m\n";
  }
}

std::string to_json(const Report& r) {
  std::ostringstream o;
  o << "{";
  bool first = true;
  if (r.front) {
    o << "\"front\": ";
    json_part(o, *r.front);
    first = false;
  }
  if (r.back) {
    o << (first ? "" : ", ") << "\"back\": ";
    json_part(o, *r.back);
    first = false;
  }
  if (r.trajectory && r.trajectory->windows) {
    o << (first ? "" : ", ") << "\"trajectory\": {\"window_s\": " << json_num(r.trajectory->window_s)
      << ", \"windows\": " << r.trajectory->windows << ", \"mean_rmse\": " << json_num(r.trajectory->mean_rmse)
      << ", \"max_rmse\": " << json_num(r.trajectory->max_rmse) << "}";
  }
  o << "}\n";
  return o.str();
}

}  // namespace twist::eval
