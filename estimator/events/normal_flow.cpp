#include "twist/est/normal_flow.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>

#include "twist/select.h"

namespace twist::est {

const char* to_string(FitStatus s) {
  switch (s) {
    case FitStatus::kOk: return "ok";
    case FitStatus::kOutside: return "outside the sensor";
    case FitStatus::kTooFewPoints: return "too few fresh neighbours";
    case FitStatus::kDegenerate: return "degenerate neighbourhood (collinear points)";
    case FitStatus::kTooFewInliers: return "too few inliers";
    case FitStatus::kTooFast: return "faster than max_speed_px_s (flat surface)";
    case FitStatus::kTooSlow: return "slower than min_speed_px_s (stale surface)";
  }
  return "?";
}

namespace {

constexpr int kMaxPoints = 25;
constexpr int kMaxHypotheses = 276;  // all pairs of a 5x5 neighbourhood

// Running sums of the normal equations of tau = a x + b y + c.
struct Sums {
  double n = 0, sx = 0, sy = 0, sxx = 0, sxy = 0, syy = 0, st = 0, sxt = 0, syt = 0;
  void add(double x, double y, double t, double s) {
    n += s;
    sx += s * x;
    sy += s * y;
    sxx += s * x * x;
    sxy += s * x * y;
    syy += s * y * y;
    st += s * t;
    sxt += s * x * t;
    syt += s * y * t;
  }
};

// Solves the 3x3 normal equations; false when the points are (nearly) collinear.
bool solve(const Sums& S, Eigen::Vector3d& abc, Eigen::Matrix3d& Minv) {
  Eigen::Matrix3d M;
  M << S.sxx, S.sxy, S.sx, S.sxy, S.syy, S.sy, S.sx, S.sy, S.n;
  const double det = M.determinant();
  // det scales like n^3 r^4; relative test against the diagonal product.
  const double scale = S.sxx * S.syy * S.n;
  if (!(scale > 0.0) || !(det > 1e-9 * scale)) return false;
  Minv = M.inverse();
  abc = Minv * Eigen::Vector3d(S.sxt, S.syt, S.st);
  return true;
}

double threshold(const PlaneFitOptions& o, double a, double b) {
  return o.threshold_ns / 1e9 + o.threshold_px * std::sqrt(a * a + b * b);
}

}  // namespace

std::optional<NormalFlow> fit_plane_points(const double* dx, const double* dy, const double* tau,
                                           int n, const PlaneFitOptions& o, FitStatus* status) {
  auto fail = [&](FitStatus s) -> std::optional<NormalFlow> {
    if (status) *status = s;
    return std::nullopt;
  };
  if (n > kMaxPoints) n = kMaxPoints;
  const int need = o.support_needed();
  if (n < 3 || n < need) return fail(FitStatus::kTooFewPoints);

  bool active[kMaxPoints];
  int count = 0;
  Sums S;

  if (o.method == PlaneFitOptions::Method::kRansac) {
    // Planes through point 0 (the event) and two neighbours. Their median slope (Theil-Sen
    // style, robust to < 29% outliers) fixes one inlier threshold for all of them, so that the
    // MSAC cost sum min(r^2, thr^2) compares fits, not thresholds (a per-hypothesis threshold
    // growing with the slope would favour steep planes, a capped cost flat ones).
    const int pairs = (n - 1) * (n - 2) / 2;
    const int stride = pairs > o.max_hypotheses ? (pairs + o.max_hypotheses - 1) / o.max_hypotheses : 1;
    double ha[kMaxHypotheses], hb[kMaxHypotheses], hc[kMaxHypotheses];
    int nh = 0, skip = 0;  // every stride-th pair (a countdown: a division per pair cost more than the pair)
    for (int i = 1; i < n && nh < kMaxHypotheses; ++i) {
      for (int j = i + 1; j < n && nh < kMaxHypotheses; ++j) {
        if (skip > 0) {
          --skip;
          continue;
        }
        skip = stride - 1;
        const double x1 = dx[i] - dx[0], y1 = dy[i] - dy[0], t1 = tau[i] - tau[0];
        const double x2 = dx[j] - dx[0], y2 = dy[j] - dy[0], t2 = tau[j] - tau[0];
        const double det = x1 * y2 - x2 * y1;
        if (std::abs(det) < 1e-9) continue;
        ha[nh] = (t1 * y2 - t2 * y1) / det;
        hb[nh] = (x1 * t2 - x2 * t1) / det;
        hc[nh] = tau[0] - ha[nh] * dx[0] - hb[nh] * dy[0];
        ++nh;
      }
    }
    if (nh == 0) return fail(FitStatus::kDegenerate);
    double sa[kMaxHypotheses], sb[kMaxHypotheses];
    std::copy(ha, ha + nh, sa);
    std::copy(hb, hb + nh, sb);
    const double ma = kth_smallest(sa, nh, nh / 2), mb = kth_smallest(sb, nh, nh / 2);
    const double thr = threshold(o, ma, mb), thr2 = thr * thr;
    // Costs of all hypotheses at once, point by point: the inner loop over hypotheses has no
    // branch and vectorises (an early exit per hypothesis did half the work at twice the cost).
    // The sums run over the points in the same order, so the same hypothesis wins.
    double cost[kMaxHypotheses];
    std::fill(cost, cost + nh, 0.0);
    for (int m = 0; m < n; ++m) {
      const double x = dx[m], y = dy[m], t = tau[m];
      for (int h = 0; h < nh; ++h) {
        const double r = t - (ha[h] * x + hb[h] * y + hc[h]);
        cost[h] += std::min(r * r, thr2);
      }
    }
    int best = 0;
    for (int h = 1; h < nh; ++h)
      if (cost[h] < cost[best]) best = h;
    const double best_a = ha[best], best_b = hb[best], best_c = hc[best];
    for (int m = 0; m < n; ++m) {
      const double r = tau[m] - (best_a * dx[m] + best_b * dy[m] + best_c);
      active[m] = std::abs(r) <= thr;
      if (active[m]) {
        ++count;
        S.add(dx[m], dy[m], tau[m], 1.0);
      }
    }
  } else {
    for (int m = 0; m < n; ++m) {
      active[m] = true;
      S.add(dx[m], dy[m], tau[m], 1.0);
    }
    count = n;
  }
  if (count < need || count < 3) return fail(FitStatus::kTooFewInliers);

  // Least squares on the active set, dropping the worst point while it is an outlier.
  Eigen::Vector3d abc;
  Eigen::Matrix3d Minv;
  for (;;) {
    if (!solve(S, abc, Minv)) return fail(FitStatus::kDegenerate);
    const double thr = threshold(o, abc[0], abc[1]);
    int worst = -1;
    double worst_r = thr;
    for (int m = 0; m < n; ++m) {
      if (!active[m]) continue;
      const double r = std::abs(tau[m] - (abc[0] * dx[m] + abc[1] * dy[m] + abc[2]));
      if (r > worst_r) {
        worst_r = r;
        worst = m;
      }
    }
    if (worst < 0) break;
    if (count - 1 < need || count - 1 < 3) return fail(FitStatus::kTooFewInliers);
    active[worst] = false;
    --count;
    S.add(dx[worst], dy[worst], tau[worst], -1.0);
  }

  NormalFlow f;
  f.g = Vec2(abc[0], abc[1]);
  const double gn = f.g.norm();
  if (!(gn * o.max_speed_px_s >= 1.0)) return fail(FitStatus::kTooFast);
  if (gn * o.min_speed_px_s > 1.0) return fail(FitStatus::kTooSlow);
  double ssr = 0;
  for (int m = 0; m < n; ++m) {
    if (!active[m]) continue;
    const double r = tau[m] - (abc[0] * dx[m] + abc[1] * dy[m] + abc[2]);
    ssr += r * r;
  }
  const double dof = count - 3 + o.prior_dof;
  const double var = dof > 0 ? (ssr + o.prior_dof * (o.prior_sigma_ns / 1e9) * (o.prior_sigma_ns / 1e9)) / dof
                             : (o.prior_sigma_ns / 1e9) * (o.prior_sigma_ns / 1e9);
  f.cov_g = var * Minv.topLeftCorner<2, 2>();
  f.cov_g.diagonal().array() += o.relative_sigma * o.relative_sigma * f.g.squaredNorm();
  f.residual_rms = std::sqrt(ssr / count);
  f.sigma = std::sqrt(var);
  f.support = count;
  f.candidates = n;
  if (status) *status = FitStatus::kOk;
  return f;
}

std::optional<NormalFlow> fit_normal_flow(const Sae& sae, const Event& e, const PlaneFitOptions& o,
                                          FitStatus* status) {
  if (e.x >= sae.width() || e.y >= sae.height()) {
    if (status) *status = FitStatus::kOutside;
    return std::nullopt;
  }
  const int r = o.radius;
  const int x0 = e.x, y0 = e.y;
  const std::uint32_t* s = sae.cells(e.p);
  const int w = sae.width(), h = sae.height();
  const TimeNs win = sae.window_ns();
  double dx[kMaxPoints], dy[kMaxPoints], tau[kMaxPoints];
  // The event first, at its own time (a later event of the same pixel, possible when the fit
  // is delayed, is not this event): RANSAC hypotheses pass through it.
  dx[0] = 0;
  dy[0] = 0;
  tau[0] = 0.0;
  int n = 1;
  for (int y = std::max(0, y0 - r); y <= std::min(h - 1, y0 + r); ++y) {
    const std::uint32_t* row = s + static_cast<std::size_t>(y) * w;
    for (int x = std::max(0, x0 - r); x <= std::min(w - 1, x0 + r); ++x) {
      if (x == x0 && y == y0) continue;
      if (row[x] == 0) continue;
      const TimeNs t = sae.stamp(row[x]);
      if (e.t - t > win) continue;
      dx[n] = x - x0;
      dy[n] = y - y0;
      tau[n] = ns_to_s(t - e.t);
      ++n;
    }
  }
  return fit_plane_points(dx, dy, tau, n, o, status);
}

}  // namespace twist::est
