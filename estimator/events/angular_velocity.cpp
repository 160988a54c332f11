#include "twist/est/angular_velocity.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <sstream>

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

namespace {

using Loss = AngularSolveOptions::Loss;
using M23 = Eigen::Matrix<double, 2, 3>;

// IRLS weight psi(e) / e of a normalised residual e for loss width c.
double robust_weight(Loss loss, double e, double c) {
  const double a = std::abs(e);
  switch (loss) {
    case Loss::kNone: return 1.0;
    case Loss::kHuber: return a <= c ? 1.0 : c / a;
    case Loss::kCauchy: return 1.0 / (1.0 + (e / c) * (e / c));
  }
  return 1.0;
}

// 1.4826 * median |e|: the standard deviation of Gaussian residuals, unmoved by < 50% outliers.
double mad_scale(std::vector<double>& abs_e) {
  if (abs_e.empty()) return 1.0;
  auto mid = abs_e.begin() + static_cast<std::ptrdiff_t>(abs_e.size() / 2);
  std::nth_element(abs_e.begin(), mid, abs_e.end());
  return std::max(1.4826 * *mid, 1e-12);
}

// Variances below this are treated as this (an exact input with cov_g = 0 gets equal weights).
constexpr double kVarFloor = 1e-30;

// Condition number of a symmetric positive semi-definite 3x3 matrix (inf when singular).
double condition(const Mat3& H) {
  Eigen::SelfAdjointEigenSolver<Mat3> es(H, Eigen::EigenvaluesOnly);
  const Vec3 ev = es.eigenvalues();
  if (!(ev[0] > 0.0)) return std::numeric_limits<double>::infinity();
  return ev[2] / ev[0];
}

// Dense patch indices 0..K-1, rows ordered by patch.
struct PatchGroups {
  std::vector<int> order;   // row indices sorted by patch
  std::vector<int> start;   // K + 1 offsets into order
};

PatchGroups group_by_patch(const FlowMeasurement* f, std::size_t n) {
  PatchGroups g;
  g.order.resize(n);
  std::iota(g.order.begin(), g.order.end(), 0);
  std::stable_sort(g.order.begin(), g.order.end(),
                   [&](int a, int b) { return f[a].patch < f[b].patch; });
  for (std::size_t i = 0; i < n; ++i) {
    if (i == 0 || f[g.order[i]].patch != f[g.order[i - 1]].patch)
      g.start.push_back(static_cast<int>(i));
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

// The linear problem both routes reduce to. Row i of patch k:
//   r_i = b_i^T w + rho_k a_i - y_i,   var_i = d_i^T S_i d_i + c_i,  d_i = Bm_i w + rho_k Av_i,
// where (general route) d_i is the motion field and S_i = cov_g, or (epipolar route) a = 0,
// Bm = 0 and c_i the row's fixed variance. var0_i: the variance before any estimate.
struct Rows {
  std::vector<Vec3> b;
  std::vector<double> a, y, q, c, var0;
  std::vector<M23> Bm;
  std::vector<Vec2> Av;
  std::vector<Mat2> S;
  std::vector<Vec2> x;  // image position (for the spatial blocks of the jackknife)
  PatchGroups groups;
  double prior_h = 0;  // 1 / sigma_rho^2 of the inverse-depth prior N(0, sigma_rho^2) (0: none)
  double prior_m = 0;  // its mean
  std::size_t size() const { return b.size(); }
  int patches() const { return static_cast<int>(groups.start.size()) - 1; }
};

struct State {
  Vec3 w = Vec3::Zero();
  std::vector<double> rho;
  std::vector<std::uint8_t> elim;
};

// One patch's share of the normal equations in (w, rho_k), over its rows with W > 0:
//   Hbb = sum W b b^T, rb = sum W b y, h = sum W a^2 + prior_h, u = sum W a b,
//   q = sum W a y + prior_h prior_m, hb = sum W |b|^2,
// and with rho_k eliminated (Schur complement): H_k = Hbb - u u^T / h, y_k = rb - u q / h.
struct PatchSums {
  Mat3 Hbb = Mat3::Zero();
  Vec3 rb = Vec3::Zero(), u = Vec3::Zero();
  double h = 0, q = 0, hb = 0;
  int first = -1;  // the patch's first row with W > 0 (-1: none)
  // v = 0 (or a patch seen along v) leaves rho_k unobservable and irrelevant: not eliminated.
  bool eliminates() const { return h > 1e-20 * hb && h > 0; }
  Mat3 H() const { return eliminates() ? Mat3(Hbb - u * u.transpose() / h) : Hbb; }
  Vec3 y() const { return eliminates() ? Vec3(rb - u * (q / h)) : rb; }
};

PatchSums patch_sums(const Rows& R, int k, const std::vector<double>& W) {
  PatchSums s;
  s.h = R.prior_h;
  s.q = R.prior_h * R.prior_m;
  for (int j = R.groups.start[k]; j < R.groups.start[k + 1]; ++j) {
    const int i = R.groups.order[j];
    if (W[i] <= 0) continue;
    if (s.first < 0) s.first = i;
    s.Hbb.noalias() += W[i] * R.b[i] * R.b[i].transpose();
    s.rb += (W[i] * R.y[i]) * R.b[i];
    s.h += W[i] * R.a[i] * R.a[i];
    s.u += (W[i] * R.a[i]) * R.b[i];
    s.q += W[i] * R.a[i] * R.y[i];
    s.hb += W[i] * R.b[i].squaredNorm();
  }
  return s;
}

// rho_k minimising sum_k W (b^T w + rho a - y)^2 (+ prior_h (rho - prior_m)^2); elim_k when
// the patch constrains rho (h_k > 0 relative to its rows).
void solve_rho(const Rows& R, const std::vector<double>& W, State& st,
               const std::vector<std::uint8_t>* use = nullptr) {
  const int K = R.patches();
  st.rho.assign(static_cast<std::size_t>(K), 0.0);
  st.elim.assign(static_cast<std::size_t>(K), 0);
  for (int k = 0; k < K; ++k) {
    double h = R.prior_h, q = R.prior_h * R.prior_m, hb = 0;
    for (int j = R.groups.start[k]; j < R.groups.start[k + 1]; ++j) {
      const int i = R.groups.order[j];
      if (use && !(*use)[i]) continue;
      h += W[i] * R.a[i] * R.a[i];
      q += W[i] * R.a[i] * (R.y[i] - R.b[i].dot(st.w));
      hb += W[i] * R.b[i].squaredNorm();
    }
    if (h > 1e-20 * hb && h > 0) {  // PatchSums::eliminates, on the rows in `use`
      st.elim[k] = 1;
      st.rho[k] = q / h;
    }
  }
}

// rho_k robustly for a given w (before any weights exist): each row alone gives
// rho_i = (y_i - b_i^T w) / a_i; take their median. Unweighted on purpose: an outlying flow
// is a leverage point (large |a_i| / sigma_i), which would own a weighted median.
void robust_rho(const Rows& R, State& st, const std::vector<std::uint8_t>* use = nullptr) {
  const int K = R.patches();
  st.rho.assign(static_cast<std::size_t>(K), 0.0);
  st.elim.assign(static_cast<std::size_t>(K), 0);
  std::vector<double> cand;
  for (int k = 0; k < K; ++k) {
    cand.clear();
    double hb = 0, h = 0;
    for (int j = R.groups.start[k]; j < R.groups.start[k + 1]; ++j) {
      const int i = R.groups.order[j];
      if (use && !(*use)[i]) continue;
      const double wi = 1.0 / R.var0[i];
      h += wi * R.a[i] * R.a[i];
      hb += wi * R.b[i].squaredNorm();
      if (R.a[i] != 0.0) cand.push_back((R.y[i] - R.b[i].dot(st.w)) / R.a[i]);
    }
    if (!(h > 1e-20 * hb && h > 0) || cand.empty()) continue;
    auto mid = cand.begin() + static_cast<std::ptrdiff_t>(cand.size() / 2);
    std::nth_element(cand.begin(), mid, cand.end());
    st.rho[k] = *mid;
    st.elim[k] = 1;
  }
}

double row_var(const Rows& R, int i, const Vec3& w, double rho) {
  const Vec2 d = R.Bm[i] * w + rho * R.Av[i];
  return std::max(d.dot(R.S[i] * d) + R.c[i], kVarFloor);
}

// Weighted solve for w with rho eliminated per patch (Schur complement):
//   H = sum W b b^T - sum_k u_k u_k^T / h_k,  rhs = sum W b y - sum_k u_k q_k / h_k,
//   h_k = sum W a^2 + prior_h, u_k = sum W a b, q_k = sum W a y + prior_h prior_m.
bool solve_w(const Rows& R, const std::vector<double>& W, Vec3& w, Mat3& H, double max_cond) {
  H.setZero();
  Vec3 rhs = Vec3::Zero();
  const int K = R.patches();
  for (int k = 0; k < K; ++k) {
    const PatchSums s = patch_sums(R, k, W);
    H += s.H();
    rhs += s.y();
  }
  if (!(condition(H) <= max_cond)) return false;
  w = H.ldlt().solve(rhs);
  return w.allFinite();
}

// Least median of |e| over a strided subset of rows (whole patches kept together).
double lmeds_score(const Rows& R, const Vec3& w, const std::vector<std::uint8_t>& subset,
                   std::vector<double>& scratch) {
  State st;
  st.w = w;
  robust_rho(R, st, &subset);
  scratch.clear();
  const int K = R.patches();
  for (int k = 0; k < K; ++k) {
    for (int j = R.groups.start[k]; j < R.groups.start[k + 1]; ++j) {
      const int i = R.groups.order[j];
      if (!subset[i]) continue;
      const double r = R.b[i].dot(w) + st.rho[k] * R.a[i] - R.y[i];
      scratch.push_back(std::abs(r) / std::sqrt(R.var0[i]));
    }
  }
  if (scratch.empty()) return std::numeric_limits<double>::infinity();
  auto mid = scratch.begin() + static_cast<std::ptrdiff_t>(scratch.size() / 2);
  std::nth_element(scratch.begin(), mid, scratch.end());
  return *mid;
}

// Random minimal sets: 3 rows, or (when rho is eliminated) 3 patches of 2 rows each, whose
// pair (i, j) gives (a_j b_i - a_i b_j)^T w = a_j y_i - a_i y_j free of rho.
bool ransac_start(const Rows& R, const AngularSolveOptions& o, const Vec3* w_prev, Vec3& w_out) {
  const std::size_t n = R.size();
  const int K = R.patches();
  bool any_a = false;
  for (std::size_t i = 0; i < n && !any_a; ++i) any_a = R.a[i] != 0.0;
  std::vector<int> multi;  // patches with >= 2 rows
  for (int k = 0; k < K; ++k)
    if (R.groups.start[k + 1] - R.groups.start[k] >= 2) multi.push_back(k);
  if (any_a && multi.size() < 3) return false;

  std::vector<std::uint8_t> subset(n, 0);
  const std::size_t stride =
      n > static_cast<std::size_t>(o.ransac_score_flows) ? (n + o.ransac_score_flows - 1) / o.ransac_score_flows : 1;
  for (std::size_t j = 0; j < n; j += stride) subset[R.groups.order[j]] = 1;

  std::mt19937 rng(o.seed);
  std::vector<double> scratch;
  double best = std::numeric_limits<double>::infinity();
  if (w_prev && w_prev->allFinite()) {
    best = lmeds_score(R, *w_prev, subset, scratch);
    w_out = *w_prev;
  }
  for (int h = 0; h < o.ransac_hypotheses; ++h) {
    Mat3 M;
    Vec3 rhs;
    bool good = true;
    if (any_a) {
      std::uniform_int_distribution<std::size_t> up(0, multi.size() - 1);
      int picked[3] = {-1, -1, -1};
      for (int r = 0; r < 3 && good; ++r) {
        int k;
        int tries = 0;
        do {
          k = multi[up(rng)];
        } while ((k == picked[0] || k == picked[1]) && ++tries < 20);
        if (k == picked[0] || k == picked[1]) good = false;
        picked[r] = k;
        const int m = R.groups.start[k + 1] - R.groups.start[k];
        std::uniform_int_distribution<int> uj(0, m - 1);
        const int j1 = uj(rng);
        int j2 = uj(rng);
        if (j2 == j1) j2 = (j1 + 1) % m;
        const int i = R.groups.order[R.groups.start[k] + j1];
        const int l = R.groups.order[R.groups.start[k] + j2];
        M.row(r) = (R.a[l] * R.b[i] - R.a[i] * R.b[l]).transpose();
        rhs[r] = R.a[l] * R.y[i] - R.a[i] * R.y[l];
      }
    } else {
      std::uniform_int_distribution<std::size_t> ui(0, n - 1);
      std::size_t idx[3];
      for (int r = 0; r < 3; ++r) {
        idx[r] = ui(rng);
        M.row(r) = R.b[idx[r]].transpose();
        rhs[r] = R.y[idx[r]];
      }
      good = idx[0] != idx[1] && idx[1] != idx[2] && idx[0] != idx[2];
    }
    if (!good) continue;
    const Eigen::FullPivLU<Mat3> lu(M);
    if (lu.rank() < 3 || !(std::abs(lu.determinant()) > 1e-12 * M.rowwise().norm().prod())) continue;
    const Vec3 w = lu.solve(rhs);
    if (!w.allFinite()) continue;
    const double score = lmeds_score(R, w, subset, scratch);
    if (score < best) {
      best = score;
      w_out = w;
    }
  }
  return std::isfinite(best);
}

// Delete-a-block jackknife of the final weighted least squares, blocks a B x B grid over the
// image. Flows of one block share edges and SAE pixels, so their errors correlate and the
// model covariance (independent rows) is too small. With each patch's rho-eliminated share
// (H_k, y_k) of the normal equations, leaving block g out is a 3x3 solve:
//   w_(g) = (H - H_g)^-1 (y - y_g),  C_J = (G - 1) / G sum_g (w_(g) - mean)(w_(g) - mean)^T,
// and the returned design effect is D = max(1, tr(C^-1 C_J) / 3) for the model covariance C.
double block_jackknife(const Rows& R, const std::vector<double>& W, int B, const Mat3& C) {
  const int K = R.patches();
  Vec2 lo = Vec2::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (std::size_t i = 0; i < R.size(); ++i) {
    if (W[i] <= 0) continue;
    lo = lo.cwiseMin(R.x[i]);
    hi = hi.cwiseMax(R.x[i]);
  }
  if (!(hi.x() > lo.x() && hi.y() > lo.y())) return 1.0;
  const std::size_t G = static_cast<std::size_t>(B) * static_cast<std::size_t>(B);
  std::vector<Mat3> Hg(G, Mat3::Zero());
  std::vector<Vec3> yg(G, Vec3::Zero());
  Mat3 H = Mat3::Zero();
  Vec3 y = Vec3::Zero();
  for (int k = 0; k < K; ++k) {
    const PatchSums s = patch_sums(R, k, W);
    if (s.first < 0) continue;
    const Mat3 Hk = s.H();
    const Vec3 rk = s.y();
    const Vec2 f = (R.x[s.first] - lo).cwiseQuotient(hi - lo);
    const int bx = std::min(B - 1, static_cast<int>(f.x() * B));
    const int by = std::min(B - 1, static_cast<int>(f.y() * B));
    const std::size_t g = static_cast<std::size_t>(by * B + bx);
    Hg[g] += Hk;
    yg[g] += rk;
    H += Hk;
    y += rk;
  }
  std::vector<Vec3> wg;
  for (std::size_t g = 0; g < G; ++g) {
    if (Hg[g].isZero(0)) continue;
    const Mat3 Hm = H - Hg[g];
    if (!(condition(Hm) < 1e12)) continue;
    wg.push_back(Hm.ldlt().solve(y - yg[g]));
  }
  const double n = static_cast<double>(wg.size());
  if (wg.size() < 4) return 1.0;
  Vec3 mean = Vec3::Zero();
  for (const auto& w : wg) mean += w / n;
  Mat3 CJ = Mat3::Zero();
  for (const auto& w : wg) CJ += (w - mean) * (w - mean).transpose();
  CJ *= (n - 1) / n;
  const double D = (C.inverse() * CJ).trace() / 3.0;
  return std::isfinite(D) ? std::max(1.0, D) : 1.0;
}

// E[e^2 | |e| <= c] for e ~ N(0, 1): the variance left after cutting at c.
double truncated_variance(double c) {
  const double phi = std::exp(-0.5 * c * c) / std::sqrt(2.0 * M_PI);
  const double mass = std::erf(c / std::sqrt(2.0));
  return mass > 0 ? 1.0 - 2.0 * c * phi / mass : 1.0;
}

AngularSolveResult irls(const Rows& R, const AngularSolveOptions& o, const Vec3* w_prev) {
  const std::size_t n = R.size();
  const int K = R.patches();
  const double c = o.loss_scale;
  State st;
  bool have = false;
  bool robust_start = false;
  if (o.ransac_hypotheses > 0 || w_prev) {
    Vec3 w0;
    if (ransac_start(R, o, w_prev, w0)) {
      st.w = w0;
      robust_rho(R, st);
      have = robust_start = true;
    }
  }
  if (!have) st.rho.assign(static_cast<std::size_t>(K), 0.0);
  std::vector<double> var(n), r(n), e(n), W(n), tmp;
  std::vector<std::uint8_t> in(n, 1);
  // Rows that a fit reproduces exactly (leverage 1: the last flow of a patch whose depth is
  // free) say nothing about the noise; they stay out of the scale and of sigma0.
  std::vector<std::uint8_t> info(n, 1);
  // Residuals at the current state, normalised by their noise model.
  auto compute_e = [&]() {
    for (int k = 0; k < K; ++k) {
      for (int j = R.groups.start[k]; j < R.groups.start[k + 1]; ++j) {
        const int i = R.groups.order[j];
        var[i] = have ? row_var(R, i, st.w, st.rho[k]) : R.var0[i];
        r[i] = R.b[i].dot(st.w) + st.rho[k] * R.a[i] - R.y[i];
        e[i] = r[i] / std::sqrt(var[i]);
      }
    }
  };
  // Their scale: MAD first, then (as the outliers inflate the median) the spread of the rows
  // inside c MADs, corrected for the cut.
  auto scale_of = [&]() {
    double sc = 1.0;
    if (!(o.robust_scale && have)) return sc;
    tmp.clear();
    for (std::size_t i = 0; i < n; ++i)
      if (info[i]) tmp.push_back(std::abs(e[i]));
    sc = mad_scale(tmp);
    double sum = 0;
    int m = 0;
    for (std::size_t i = 0; i < n; ++i) {
      if (info[i] && std::abs(e[i]) <= c * sc) {
        sum += e[i] * e[i];
        ++m;
      }
    }
    if (m > 3) sc = std::max(std::sqrt(sum / (m * truncated_variance(c))), 1e-12);
    return sc;
  };
  auto residuals = [&](double& sc) {
    compute_e();
    sc = scale_of();
  };
  // Studentises e after a fit with weights W: a fitted row's residual has variance
  // (1 - h_i) sigma^2, a left-out row's prediction error (1 + h_i) sigma^2, with the leverage
  //   h_i = W_i (a_i^2 / h_k + bt_i^T H^-1 bt_i),  bt_i = b_i - a_i u_k / h_k
  // (rho_k profiled out). Without it the cut would prefer flows the fit already bent to.
  auto studentise = [&](const Mat3& Hs) {
    const Mat3 Hi = Hs.inverse();
    for (int k = 0; k < K; ++k) {
      const PatchSums s = patch_sums(R, k, W);
      const double h = s.h;
      const Vec3& u = s.u;
      const bool el = s.eliminates();
      for (int j = R.groups.start[k]; j < R.groups.start[k + 1]; ++j) {
        const int i = R.groups.order[j];
        const bool fitted = W[i] > 0;
        const double wi = fitted ? W[i] : R.q[i] / var[i];
        const Vec3 bt = el ? Vec3(R.b[i] - (R.a[i] / h) * u) : R.b[i];
        const double lev = wi * ((el ? R.a[i] * R.a[i] / h : 0.0) + bt.dot(Hi * bt));
        info[i] = !fitted || lev < 1.0 - 1e-6;
        e[i] = info[i] ? e[i] / std::sqrt(fitted ? 1.0 - lev : 1.0 + lev) : 0.0;
      }
    }
  };
  auto fail_conditioning = [&](const Mat3& Hs) {
    std::ostringstream m;
    m << "ill-conditioned normal equations (condition " << condition(Hs) << " > " << o.max_condition
      << "): flows too few, too alike or all outliers";
    return refuse(m.str());
  };

  Mat3 H;
  double s = 1.0;
  int it = 0;
  for (; it < std::max(1, o.max_iterations); ++it) {
    residuals(s);
    const Loss loss =
        !robust_start && it < o.huber_iterations && o.loss == Loss::kCauchy ? Loss::kHuber : o.loss;
    for (std::size_t i = 0; i < n; ++i)
      W[i] = R.q[i] * (have ? robust_weight(loss, e[i] / s, c) : 1.0) / var[i];
    Vec3 w_new;
    if (!solve_w(R, W, w_new, H, o.max_condition)) return fail_conditioning(H);
    const double step = (w_new - st.w).norm();
    const bool was = have;
    st.w = w_new;
    solve_rho(R, W, st);
    have = true;
    if (was && it >= (robust_start ? 1 : o.huber_iterations) && step < o.tolerance) {
      ++it;
      break;
    }
  }

  // A robust loss still lends outliers some weight (Cauchy: 14% at 4 c): refit on the rows
  // inside c scales with their noise-model weights only, until the inlier set settles.
  if (o.loss != Loss::kNone) {
    for (int round = 0; round < 4; ++round) {
      if (round == 0) {
        // First classify with each patch's median depth: a least-squares rho_k can be dragged
        // by one outlying flow of large |a_i| until it fits and the patch's inliers do not.
        robust_rho(R, st);
        compute_e();
      } else {
        compute_e();
        studentise(H);
      }
      s = scale_of();
      bool changed = false;
      for (std::size_t i = 0; i < n; ++i) {
        const std::uint8_t now = std::abs(e[i]) <= c * s;
        changed = changed || now != in[i];
        in[i] = now;
      }
      if (round > 1 && !changed) break;
      for (std::size_t i = 0; i < n; ++i) W[i] = in[i] ? R.q[i] / var[i] : 0.0;
      Vec3 w_new;
      if (!solve_w(R, W, w_new, H, o.max_condition)) return fail_conditioning(H);
      st.w = w_new;
      solve_rho(R, W, st);
    }
  } else {
    for (std::size_t i = 0; i < n; ++i) W[i] = R.q[i] / var[i];
  }
  compute_e();
  studentise(H);

  AngularSolveResult res;
  res.ok = true;
  res.w = st.w;
  res.iterations = it;
  res.used = static_cast<int>(n);
  res.inlier = in;
  // sigma0 from the studentised inlier residuals (each ~ N(0, sigma0^2)), corrected for the cut.
  double chi2 = 0;
  int n_in = 0;
  int n_info = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (!in[i]) continue;
    ++n_in;
    if (!info[i]) continue;
    chi2 += e[i] * e[i];
    ++n_info;
  }
  res.inliers = n_in;
  const double cut = o.loss == Loss::kNone ? 1.0 : truncated_variance(c);
  res.sigma0 = n_info > 3 ? std::sqrt(chi2 / (n_info * cut)) : 1.0;
  // Rejecting at |e| = c makes the estimate a skipped mean: its variance is E[psi^2] / E[psi']^2
  // = 1 / (P - 2 c phi(c)) against the 1 / P the inliers' H^-1 claims (P = P(|e| <= c)), so
  // the covariance grows by P / (P - 2 c phi(c)) = 1 / kappa(c) (10% at c = 2.5).
  res.cov = H.inverse() / cut;
  if (o.scale_covariance) res.cov *= res.sigma0 * res.sigma0;
  res.cov = 0.5 * (res.cov + res.cov.transpose()).eval();
  if (o.scale_covariance && o.jackknife_blocks > 1) {
    res.design_effect = block_jackknife(R, W, o.jackknife_blocks, res.cov);
    res.cov *= res.design_effect;
  }
  return res;
}

}  // namespace

AngularSolveResult solve_rotation_normal_flow(const FlowMeasurement* f, std::size_t n,
                                              const Vec3& v_C, const AngularSolveOptions& o,
                                              const Vec3* w_init) {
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
      AngularSolveResult res = solve_rotation_normal_flow(sub.data(), sub.size(), v_C, o, w_init);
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
  R.b.resize(n);
  R.a.resize(n);
  R.y.assign(n, 1.0);
  R.q.resize(n);
  R.c.assign(n, 0.0);
  R.var0.resize(n);
  R.Bm.resize(n);
  R.Av.resize(n);
  R.S.resize(n);
  R.x.resize(n);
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
  return irls(R, o, w_init);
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
  R.b.resize(np);
  R.a.assign(np, 0.0);
  R.y.resize(np);
  R.q.assign(np, 1.0);
  R.c.resize(np);
  R.var0.resize(np);
  R.Bm.assign(np, M23::Zero());
  R.Av.assign(np, Vec2::Zero());
  R.S.assign(np, Mat2::Zero());
  R.x.resize(np);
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
