#include "twist/est/angular_velocity.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <numeric>
#include <sstream>

#include "angular_rows.h"
#include "twist/frames.h"

namespace twist::est {

FlowMeasurement to_measurement(const NormalFlow& f, const Event& e, const UndistortionTable& table,
                               int patch) {
  FlowMeasurement m;
  m.t = e.t;
  m.x = table.normalised(e.x, e.y);
  const Mat2& Jt = table.jacobian_transpose(e.x, e.y);
  m.g = Jt * f.g;
  m.cov_g = Jt * f.cov_g * Jt.transpose();
  m.patch = patch;
  return m;
}

namespace detail {

PatchGroups group_by_patch(const FlowMeasurement* f, std::size_t n) {
  PatchGroups g;
  g.order.resize(n);
  if (n == 0) {
    g.start.push_back(0);
    return g;
  }
  // A counting sort over the patch ids (stable, the order of a stable sort by patch) when they
  // span a small range, as the image's patches do; a comparison sort otherwise.
  int lo = f[0].patch, hi = f[0].patch;
  for (std::size_t i = 1; i < n; ++i) {
    lo = std::min(lo, f[i].patch);
    hi = std::max(hi, f[i].patch);
  }
  const std::size_t range = static_cast<std::size_t>(static_cast<long long>(hi) - lo) + 1;
  if (range <= 4 * n + 64) {
    std::vector<int> count(range + 1, 0);
    for (std::size_t i = 0; i < n; ++i) ++count[static_cast<std::size_t>(f[i].patch - lo) + 1];
    for (std::size_t p = 0; p < range; ++p) {
      if (count[p + 1] > 0) g.start.push_back(count[p]);
      count[p + 1] += count[p];
    }
    for (std::size_t i = 0; i < n; ++i) g.order[static_cast<std::size_t>(count[static_cast<std::size_t>(f[i].patch - lo)]++)] = static_cast<int>(i);
  } else {
    std::iota(g.order.begin(), g.order.end(), 0);
    std::stable_sort(g.order.begin(), g.order.end(), [&](int a, int b) { return f[a].patch < f[b].patch; });
    for (std::size_t i = 0; i < n; ++i) {
      if (i == 0 || f[g.order[i]].patch != f[g.order[i - 1]].patch) g.start.push_back(static_cast<int>(i));
    }
  }
  g.start.push_back(static_cast<int>(n));
  return g;
}

PatchGroups singletons(std::size_t n) {
  PatchGroups g;
  g.order.resize(n);
  std::iota(g.order.begin(), g.order.end(), 0);
  g.start.resize(n + 1);
  std::iota(g.start.begin(), g.start.end(), 0);
  return g;
}

bool finite_measurement(const FlowMeasurement& m) {
  return m.x.allFinite() && m.g.allFinite() && m.cov_g.allFinite() && std::isfinite(m.weight) &&
         m.weight >= 0.0;
}

AngularSolveResult refuse(std::string why) {
  AngularSolveResult r;
  r.ok = false;
  r.reason = std::move(why);
  return r;
}

}  // namespace detail

using namespace detail;

AngularSolveResult solve_rotation_normal_flow(const FlowMeasurement* f, std::size_t n,
                                              const Vec3& v_C, const AngularSolveOptions& o,
                                              const Vec3* w_init, double w_init_score) {
  if (!v_C.allFinite()) return refuse("linear velocity is not finite");
  if (n < static_cast<std::size_t>(std::max(o.min_flows, 3))) {
    std::ostringstream s;
    s << "too few normal flows (" << n << " < " << std::max(o.min_flows, 3) << ")";
    return refuse(s.str());
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (!finite_measurement(f[i])) return refuse("normal flow " + std::to_string(i) + " is not finite");
  }
  // g^T (B w + rho A v) = 1: b = B^T g, a = g^T A v, y = 1, var = x_dot^T cov_g x_dot.
  Rows R;
  R.groups = group_by_patch(f, n);
  // With v != 0 (and no depth prior) a patch of one flow fits any w through its rho: drop it.
  if (v_C.squaredNorm() > 0 && !(o.inverse_depth_prior_sigma > 0)) {
    std::vector<int> keep;
    for (std::size_t k = 0; k + 1 < R.groups.start.size(); ++k)
      if (R.groups.start[k + 1] - R.groups.start[k] >= 2)
        for (int j = R.groups.start[k]; j < R.groups.start[k + 1]; ++j) keep.push_back(R.groups.order[j]);
    if (keep.size() < n) {
      std::sort(keep.begin(), keep.end());
      std::vector<FlowMeasurement> sub;
      sub.reserve(keep.size());
      for (int i : keep) sub.push_back(f[i]);
      AngularSolveResult res = solve_rotation_normal_flow(sub.data(), sub.size(), v_C, o, w_init, w_init_score);
      if (res.ok) {
        std::vector<std::uint8_t> full(n, 0);
        for (std::size_t j = 0; j < keep.size(); ++j) full[keep[j]] = res.inlier[j];
        res.inlier.swap(full);
      } else {
        res.reason += " (patches of one flow dropped: with v != 0 their depth absorbs them)";
      }
      return res;
    }
  }
  R.reset(n);
  for (std::size_t i = 0; i < n; ++i) {
    R.Bm[i] = motion_B(f[i].x);
    R.Av[i] = motion_A(f[i].x) * v_C;
    R.b[i] = R.Bm[i].transpose() * f[i].g;
    R.a[i] = f[i].g.dot(R.Av[i]);
    R.q[i] = f[i].weight;
    R.S[i] = f[i].cov_g;
    R.x[i] = f[i].x;
    // Before an estimate the normal flow g / |g|^2 stands in for x_dot.
    const double g2 = std::max(f[i].g.squaredNorm(), 1e-300);
    R.var0[i] = std::max(f[i].g.dot(f[i].cov_g * f[i].g) / (g2 * g2), kVarFloor);
  }
  if (o.inverse_depth_prior_sigma > 0)
    R.prior_h = 1.0 / (o.inverse_depth_prior_sigma * o.inverse_depth_prior_sigma);
  return irls(R, o, w_init, w_init_score);
}

AngularSolveResult solve_rotation_epipolar(const FlowMeasurement* f, std::size_t n,
                                           const Vec3& v_C, const AngularSolveOptions& o) {
  if (!v_C.allFinite()) return refuse("linear velocity is not finite");
  const double speed = v_C.norm();
  if (speed < o.min_speed) {
    std::ostringstream s;
    s << "linear speed " << speed << " m/s below min_speed " << o.min_speed
      << ": the epipolar constraint vanishes as v -> 0 (use the normal-flow route)";
    return refuse(s.str());
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (!finite_measurement(f[i])) return refuse("normal flow " + std::to_string(i) + " is not finite");
  }
  // The constraint is homogeneous in v: its direction is enough and keeps rows O(1).
  const Vec3 vh = v_C / speed;
  const PatchGroups groups = group_by_patch(f, n);
  const int K = static_cast<int>(groups.start.size()) - 1;

  // Full flow per patch: g_i^T u = 1 for its flows, weights from the normal-flow noise model
  // then once more from the fitted u (var_i = u^T cov_i u).
  struct PatchFlow {
    Vec2 x, u;
    Mat2 cov;
    int k;
  };
  std::vector<PatchFlow> pf;
  pf.reserve(static_cast<std::size_t>(K));
  for (int k = 0; k < K; ++k) {
    const int m = groups.start[k + 1] - groups.start[k];
    if (m < std::max(2, o.min_patch_flows)) continue;
    Vec2 u = Vec2::Zero();
    Mat2 M = Mat2::Zero();
    Vec2 x = Vec2::Zero();
    bool good = true;
    for (int pass = 0; pass < 2 && good; ++pass) {
      M.setZero();
      Vec2 rhs = Vec2::Zero();
      double wsum = 0;
      x.setZero();
      for (int j = groups.start[k]; j < groups.start[k + 1]; ++j) {
        const FlowMeasurement& fm = f[groups.order[j]];
        const Vec2 xdot = pass == 0 ? Vec2(fm.g / std::max(fm.g.squaredNorm(), 1e-300)) : u;
        const double wi = fm.weight / std::max(xdot.dot(fm.cov_g * xdot), kVarFloor);
        M.noalias() += wi * fm.g * fm.g.transpose();
        rhs += wi * fm.g;
        x += wi * fm.x;
        wsum += wi;
      }
      Eigen::SelfAdjointEigenSolver<Mat2> es(M, Eigen::EigenvaluesOnly);
      if (!(es.eigenvalues()[0] > 0.0) ||
          es.eigenvalues()[1] > o.max_patch_condition * es.eigenvalues()[0]) {
        good = false;
        break;
      }
      u = M.ldlt().solve(rhs);
      x /= wsum;
    }
    if (!good) continue;
    pf.push_back({x, u, M.inverse(), k});
  }
  const int P = static_cast<int>(pf.size());
  if (P < std::max(o.min_flows, 3)) {
    std::ostringstream s;
    s << "too few patches with a full flow (" << P << " < " << std::max(o.min_flows, 3)
      << "): each needs " << std::max(2, o.min_patch_flows) << " flows with non-parallel normals";
    return refuse(s.str());
  }

  // Rows: e_k = h_k^T w + c_k^T u_k with c = X x v, h = X x c, variance c^T cov_u c.
  Rows R;
  R.groups = singletons(static_cast<std::size_t>(P));
  const std::size_t np = static_cast<std::size_t>(P);
  R.reset(np);
  for (int k = 0; k < P; ++k) {
    const Vec3 X(pf[k].x.x(), pf[k].x.y(), 1.0);
    const Vec3 c = X.cross(vh);
    R.b[k] = X.cross(c);
    R.y[k] = -c.head<2>().dot(pf[k].u);
    R.c[k] = std::max(c.head<2>().dot(pf[k].cov * c.head<2>()), kVarFloor);
    R.var0[k] = R.c[k];
    R.x[k] = pf[k].x;
  }
  AngularSolveResult res = irls(R, o, nullptr);
  if (!res.ok) {
    res.reason = "epipolar route: " + res.reason;
    return res;
  }
  // Report inliers per flow of the patches used.
  std::vector<std::uint8_t> per_flow(n, 0);
  for (int k = 0; k < P; ++k)
    for (int j = groups.start[pf[k].k]; j < groups.start[pf[k].k + 1]; ++j)
      per_flow[groups.order[j]] = res.inlier[k];
  res.inlier.swap(per_flow);
  return res;
}

}  // namespace twist::est
