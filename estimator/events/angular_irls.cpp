// The robust solver of the angular routes (angular_rows.h): LMedS start, IRLS, inlier refit,
// sigma0, covariance and the block jackknife. The math is in twist/est/angular_velocity.h.
#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <optional>
#include <random>
#include <sstream>

#include "angular_rows.h"
#include "twist/select.h"

namespace twist::est::detail {
namespace {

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
  return std::max(1.4826 * kth_smallest(abs_e.data(), abs_e.size(), abs_e.size() / 2), 1e-12);
}

// Condition number of a symmetric positive semi-definite 3x3 matrix (inf when singular).
double condition(const Mat3& H) {
  Eigen::SelfAdjointEigenSolver<Mat3> es(H, Eigen::EigenvaluesOnly);
  const Vec3 ev = es.eigenvalues();
  if (!(ev[0] > 0.0)) return std::numeric_limits<double>::infinity();
  return ev[2] / ev[0];
}

struct State {
  Vec3 w = Vec3::Zero();
  std::vector<double> rho;
  std::vector<std::uint8_t> elim;
};

// Whether a patch's rows constrain its rho_k: h = sum W a^2 (+ prior) against hb = sum W |b|^2.
// v = 0 (or a patch seen along v) leaves rho_k unobservable and irrelevant: not eliminated.
bool constrains_rho(double h, double hb) { return h > 1e-20 * hb && h > 0; }

// The median of the per-row depths rho_i = (y_i - b_i^T w) / a_i over the rows rows[0, m) with
// a_i != 0 (none: nullopt). cand is scratch.
std::optional<double> median_depth(const Rows& R, const int* rows, int m, const Vec3& w, std::vector<double>& cand) {
  cand.clear();
  for (int j = 0; j < m; ++j) {
    const int i = rows[j];
    if (R.a[i] != 0.0) cand.push_back((R.y[i] - R.b[i].dot(w)) / R.a[i]);
  }
  if (cand.empty()) return std::nullopt;
  return kth_smallest(cand.data(), cand.size(), cand.size() / 2);
}

// One patch's share of the normal equations in (w, rho_k), over its rows with W > 0:
//   Hbb = sum W b b^T, rb = sum W b y, h = sum W a^2 + prior_h, u = sum W a b,
//   q = sum W a y + prior_h prior_m, hb = sum W |b|^2,
// and with rho_k eliminated (Schur complement): H_k = Hbb - u u^T / h, y_k = rb - u q / h.
struct PatchSums {
  Mat3 Hbb = Mat3::Zero();
  Vec3 rb = Vec3::Zero(), u = Vec3::Zero();
  double h = 0, q = 0, hb = 0;
  int first = -1;  // the patch's first row with W > 0 (-1: none)
  bool eliminates() const { return constrains_rho(h, hb); }
  Mat3 H() const { return eliminates() ? Mat3(Hbb - u * u.transpose() / h) : Hbb; }
  Vec3 y() const { return eliminates() ? Vec3(rb - u * (q / h)) : rb; }
};

// The hottest loop of a solve (every IRLS iteration sums every patch): scalar accumulators and
// the 6 distinct entries of the symmetric Hbb.
PatchSums patch_sums(const Rows& R, int k, const std::vector<double>& W) {
  PatchSums s;
  double h00 = 0, h01 = 0, h02 = 0, h11 = 0, h12 = 0, h22 = 0;
  double r0 = 0, r1 = 0, r2 = 0, u0 = 0, u1 = 0, u2 = 0;
  double h = R.prior_h, q = R.prior_h * R.prior_m, hb = 0;
  for (int j = R.groups.start[k]; j < R.groups.start[k + 1]; ++j) {
    const int i = R.groups.order[j];
    const double wi = W[i];
    if (wi <= 0) continue;
    if (s.first < 0) s.first = i;
    const double b0 = R.b[i][0], b1 = R.b[i][1], b2 = R.b[i][2];
    const double wb0 = wi * b0, wb1 = wi * b1, wb2 = wi * b2;
    h00 += wb0 * b0;
    h01 += wb0 * b1;
    h02 += wb0 * b2;
    h11 += wb1 * b1;
    h12 += wb1 * b2;
    h22 += wb2 * b2;
    const double wy = wi * R.y[i], wa = wi * R.a[i];
    r0 += wy * b0;
    r1 += wy * b1;
    r2 += wy * b2;
    u0 += wa * b0;
    u1 += wa * b1;
    u2 += wa * b2;
    h += wa * R.a[i];
    q += wa * R.y[i];
    hb += wi * (b0 * b0 + b1 * b1 + b2 * b2);
  }
  s.Hbb << h00, h01, h02, h01, h11, h12, h02, h12, h22;
  s.rb << r0, r1, r2;
  s.u << u0, u1, u2;
  s.h = h;
  s.q = q;
  s.hb = hb;
  return s;
}

// rho_k minimising sum_k W (b^T w + rho a - y)^2 (+ prior_h (rho - prior_m)^2); elim_k when
// the patch constrains rho (h_k > 0 relative to its rows).
void solve_rho(const Rows& R, const std::vector<double>& W, State& st) {
  const int K = R.patches();
  st.rho.assign(static_cast<std::size_t>(K), 0.0);
  st.elim.assign(static_cast<std::size_t>(K), 0);
  for (int k = 0; k < K; ++k) {
    double h = R.prior_h, q = R.prior_h * R.prior_m, hb = 0;
    for (int j = R.groups.start[k]; j < R.groups.start[k + 1]; ++j) {
      const int i = R.groups.order[j];
      h += W[i] * R.a[i] * R.a[i];
      q += W[i] * R.a[i] * (R.y[i] - R.b[i].dot(st.w));
      hb += W[i] * R.b[i].squaredNorm();
    }
    if (constrains_rho(h, hb)) {
      st.elim[k] = 1;
      st.rho[k] = q / h;
    }
  }
}

// rho_k robustly for a given w (before any weights exist): each row alone gives
// rho_i = (y_i - b_i^T w) / a_i; take their median. Unweighted on purpose: an outlying flow
// is a leverage point (large |a_i| / sigma_i), which would own a weighted median.
void robust_rho(const Rows& R, State& st) {
  const int K = R.patches();
  st.rho.assign(static_cast<std::size_t>(K), 0.0);
  st.elim.assign(static_cast<std::size_t>(K), 0);
  std::vector<double> cand;
  for (int k = 0; k < K; ++k) {
    double hb = 0, h = 0;
    for (int j = R.groups.start[k]; j < R.groups.start[k + 1]; ++j) {
      const int i = R.groups.order[j];
      const double wi = 1.0 / R.var0[i];
      h += wi * R.a[i] * R.a[i];
      hb += wi * R.b[i].squaredNorm();
    }
    if (!constrains_rho(h, hb)) continue;
    const int m = R.groups.start[k + 1] - R.groups.start[k];
    if (const auto rho = median_depth(R, R.groups.order.data() + R.groups.start[k], m, st.w, cand)) {
      st.rho[k] = *rho;
      st.elim[k] = 1;
    }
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

// The LMedS score of a hypothesis w: the median over a strided subset of rows (every
// stride-th in patch order, at most ransac_score_flows; whole patches kept together) of
//   |e_i| = |b_i^T w + rho_k a_i - y_i| / sqrt(var0_i),
// rho_k the median of the patch's per-row depths (robust_rho on the subset). A search scores
// its 40 hypotheses on the same rows, so what does not depend on w is found once: the rows by
// patch and which patches constrain rho. A hypothesis only has to beat the best so far: its
// score is below `best` iff more than half of its |e_i| are, and that count is cheaper than the
// median, which is then taken only for the winners (the same value, bit for bit).
class LmedsScorer {
 public:
  LmedsScorer(const Rows& R, const AngularSolveOptions& o) : R_(R) {
    const std::size_t n = R.size();
    const std::size_t stride =
        n > static_cast<std::size_t>(o.ransac_score_flows) ? (n + o.ransac_score_flows - 1) / o.ransac_score_flows : 1;
    std::vector<std::uint8_t> subset(n, 0);
    for (std::size_t j = 0; j < n; j += stride) subset[R.groups.order[j]] = 1;
    const int K = R.patches();
    start_.push_back(0);
    for (int k = 0; k < K; ++k) {
      double hb = 0, h = 0;
      for (int j = R.groups.start[k]; j < R.groups.start[k + 1]; ++j) {
        const int i = R.groups.order[j];
        if (!subset[i]) continue;
        rows_.push_back(i);
        const double wi = 1.0 / R.var0[i];
        h += wi * R.a[i] * R.a[i];
        hb += wi * R.b[i].squaredNorm();
      }
      start_.push_back(static_cast<int>(rows_.size()));
      elim_.push_back(constrains_rho(h, hb));  // robust_rho's test, on the subset
    }
    e_.resize(rows_.size());
  }

  // The score at w, or +inf when it is not below `best` (or no row scores).
  double operator()(const Vec3& w, double best = std::numeric_limits<double>::infinity()) {
    if (rows_.empty()) return std::numeric_limits<double>::infinity();
    const Rows& R = R_;
    for (std::size_t k = 0; k + 1 < start_.size(); ++k) {
      double rho = 0.0;
      if (elim_[k]) rho = median_depth(R, rows_.data() + start_[k], start_[k + 1] - start_[k], w, cand_).value_or(0.0);
      for (int j = start_[k]; j < start_[k + 1]; ++j) {
        const int i = rows_[j];
        const double r = R.b[i].dot(w) + rho * R.a[i] - R.y[i];
        e_[j] = std::abs(r) / std::sqrt(R.var0[i]);
      }
    }
    const std::size_t m = e_.size(), half = m / 2;
    if (best < std::numeric_limits<double>::infinity()) {
      std::size_t below = 0;
      for (std::size_t j = 0; j < m; ++j) below += e_[j] < best;
      if (below <= half) return std::numeric_limits<double>::infinity();
    }
    return kth_smallest(e_.data(), m, half);
  }

 private:
  const Rows& R_;
  std::vector<int> rows_;          // the scoring rows, by patch
  std::vector<int> start_;         // K + 1 offsets into rows_
  std::vector<std::uint8_t> elim_; // the patch constrains rho: its median depth (else 0)
  std::vector<double> cand_, e_;
};

// Random minimal sets: 3 rows, or (when rho is eliminated) 3 patches of 2 rows each, whose
// pair (i, j) gives (a_j b_i - a_i b_j)^T w = a_j y_i - a_i y_j free of rho.
// The warm start w_prev is scored first; when its score is within ransac_skip_ratio of
// prev_score (the previous solve's own score on its rows), it still fits and the hypotheses
// are not drawn: a failed warm start scores several times worse (its median row is an outlier).
bool ransac_start(const Rows& R, const AngularSolveOptions& o, LmedsScorer& lmeds_score, const Vec3* w_prev,
                  double prev_score, Vec3& w_out, bool& searched) {
  searched = false;
  const std::size_t n = R.size();
  const int K = R.patches();
  bool any_a = false;
  for (std::size_t i = 0; i < n && !any_a; ++i) any_a = R.a[i] != 0.0;
  std::vector<int> multi;  // patches with >= 2 rows
  for (int k = 0; k < K; ++k)
    if (R.groups.start[k + 1] - R.groups.start[k] >= 2) multi.push_back(k);
  if (any_a && multi.size() < 3) return false;

  std::mt19937 rng(o.seed);
  double best = std::numeric_limits<double>::infinity();
  if (w_prev && w_prev->allFinite()) {
    best = lmeds_score(*w_prev);
    w_out = *w_prev;
    if (o.ransac_skip_ratio > 0 && best <= o.ransac_skip_ratio * prev_score) return std::isfinite(best);
  }
  searched = true;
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
    const double score = lmeds_score(w, best);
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


// The IRLS of one solve. Its state (weights, residuals, inlier flags) lives in one object so
// that the phases below (iterate, refit, result) share it without one long function of lambdas.
class Irls {
 public:
  Irls(const Rows& R, const AngularSolveOptions& o)
      : R_(R), o_(o), n_(R.size()), K_(R.patches()), c_(o.loss_scale),
        var_(n_), r_(n_), e_(n_), W_(n_), in_(n_, 1), info_(n_, 1), lmeds_(R, o) {}

  AngularSolveResult run(const Vec3* w_prev, double prev_score) {
    bool searched = false;
    if (o_.ransac_hypotheses > 0 || w_prev) {
      Vec3 w0;
      if (ransac_start(R_, o_, lmeds_, w_prev, prev_score, w0, searched)) {
        st_.w = w0;
        robust_rho(R_, st_);
        have_ = robust_start_ = true;
      }
    }
    if (!have_) st_.rho.assign(static_cast<std::size_t>(K_), 0.0);
    int it = 0;
    if (!iterate(it)) return fail_conditioning();
    if (o_.loss != Loss::kNone) {
      if (!refit_inliers()) return fail_conditioning();
    } else {
      for (std::size_t i = 0; i < n_; ++i) W_[i] = R_.q[i] / var_[i];
    }
    compute_e();
    studentise();
    AngularSolveResult res = result(it);
    res.searched = searched;
    if (o_.ransac_skip_ratio > 0) res.score = lmeds_(st_.w);
    return res;
  }

 private:
  // Residuals at the current state, normalised by their noise model.
  void compute_e() {
    for (int k = 0; k < K_; ++k) {
      for (int j = R_.groups.start[k]; j < R_.groups.start[k + 1]; ++j) {
        const int i = R_.groups.order[j];
        var_[i] = have_ ? row_var(R_, i, st_.w, st_.rho[k]) : R_.var0[i];
        r_[i] = R_.b[i].dot(st_.w) + st_.rho[k] * R_.a[i] - R_.y[i];
        e_[i] = r_[i] / std::sqrt(var_[i]);
      }
    }
  }

  // Their scale: MAD first, then (as the outliers inflate the median) the spread of the rows
  // inside c MADs, corrected for the cut.
  double scale_of() {
    double sc = 1.0;
    if (!(o_.robust_scale && have_)) return sc;
    tmp_.clear();
    for (std::size_t i = 0; i < n_; ++i)
      if (info_[i]) tmp_.push_back(std::abs(e_[i]));
    sc = mad_scale(tmp_);
    double sum = 0;
    int m = 0;
    for (std::size_t i = 0; i < n_; ++i) {
      if (info_[i] && std::abs(e_[i]) <= c_ * sc) {
        sum += e_[i] * e_[i];
        ++m;
      }
    }
    if (m > 3) sc = std::max(std::sqrt(sum / (m * truncated_variance(c_))), 1e-12);
    return sc;
  }

  // Studentises e after a fit with weights W: a fitted row's residual has variance
  // (1 - h_i) sigma^2, a left-out row's prediction error (1 + h_i) sigma^2, with the leverage
  //   h_i = W_i (a_i^2 / h_k + bt_i^T H^-1 bt_i),  bt_i = b_i - a_i u_k / h_k
  // (rho_k profiled out). Without it the cut would prefer flows the fit already bent to.
  // Rows that a fit reproduces exactly (leverage 1: the last flow of a patch whose depth is
  // free) say nothing about the noise; they stay out of the scale and of sigma0 (info = 0).
  void studentise() {
    const Mat3 Hi = H_.inverse();
    for (int k = 0; k < K_; ++k) {
      const PatchSums s = patch_sums(R_, k, W_);
      const double h = s.h;
      const Vec3& u = s.u;
      const bool el = s.eliminates();
      for (int j = R_.groups.start[k]; j < R_.groups.start[k + 1]; ++j) {
        const int i = R_.groups.order[j];
        const bool fitted = W_[i] > 0;
        const double wi = fitted ? W_[i] : R_.q[i] / var_[i];
        const Vec3 bt = el ? Vec3(R_.b[i] - (R_.a[i] / h) * u) : R_.b[i];
        const double lev = wi * ((el ? R_.a[i] * R_.a[i] / h : 0.0) + bt.dot(Hi * bt));
        info_[i] = !fitted || lev < 1.0 - 1e-6;
        e_[i] = info_[i] ? e_[i] / std::sqrt(fitted ? 1.0 - lev : 1.0 + lev) : 0.0;
      }
    }
  }

  AngularSolveResult fail_conditioning() const {
    std::ostringstream m;
    m << "ill-conditioned normal equations (condition " << condition(H_) << " > " << o_.max_condition
      << "): flows too few, too alike or all outliers";
    return refuse(m.str());
  }

  // Solves for w with weights W, then each patch's rho; false when ill-conditioned.
  bool solve_weighted() {
    Vec3 w_new;
    if (!solve_w(R_, W_, w_new, H_, o_.max_condition)) return false;
    const Vec3 dw = w_new - st_.w;
    step_ = dw.norm();
    step_sq_info_ = dw.dot(H_ * dw);
    st_.w = w_new;
    solve_rho(R_, W_, st_);
    return true;
  }

  // IRLS: W_i = q_i psi(e_i / s) / (e_i / s) / var_i, Huber first (without a robust start)
  // when the loss is Cauchy, until |dw| < tolerance or the step is below relative_tolerance
  // standard deviations of w (IRLS converges linearly: polishing w far below its own noise
  // took all 20 iterations in most solves). `it` counts the iterations.
  bool iterate(int& it) {
    for (; it < std::max(1, o_.max_iterations); ++it) {
      compute_e();
      const double s = scale_of();
      const Loss loss =
          !robust_start_ && it < o_.huber_iterations && o_.loss == Loss::kCauchy ? Loss::kHuber : o_.loss;
      for (std::size_t i = 0; i < n_; ++i)
        W_[i] = R_.q[i] * (have_ ? robust_weight(loss, e_[i] / s, c_) : 1.0) / var_[i];
      const bool was = have_;
      if (!solve_weighted()) return false;
      have_ = true;
      // The step in standard deviations of w: cov(w) ~ s^2 H^-1, so |dw|_cov = sqrt(dw^T H dw) / s.
      const bool small = step_ < o_.tolerance ||
                         step_sq_info_ < o_.relative_tolerance * o_.relative_tolerance * s * s;
      if (was && it >= (robust_start_ ? 1 : o_.huber_iterations) && small) {
        ++it;
        break;
      }
    }
    return true;
  }

  // A robust loss still lends outliers some weight (Cauchy: 14% at 4 c): refit on the rows
  // inside c scales with their noise-model weights only, until the inlier set settles.
  bool refit_inliers() {
    for (int round = 0; round < 4; ++round) {
      if (round == 0) {
        // First classify with each patch's median depth: a least-squares rho_k can be dragged
        // by one outlying flow of large |a_i| until it fits and the patch's inliers do not.
        robust_rho(R_, st_);
        compute_e();
      } else {
        compute_e();
        studentise();
      }
      const double s = scale_of();
      bool changed = false;
      for (std::size_t i = 0; i < n_; ++i) {
        const std::uint8_t now = std::abs(e_[i]) <= c_ * s;
        changed = changed || now != in_[i];
        in_[i] = now;
      }
      if (round > 1 && !changed) break;
      for (std::size_t i = 0; i < n_; ++i) W_[i] = in_[i] ? R_.q[i] / var_[i] : 0.0;
      if (!solve_weighted()) return false;
    }
    return true;
  }

  // sigma0 from the studentised inlier residuals (each ~ N(0, sigma0^2)), corrected for the cut.
  // Rejecting at |e| = c makes the estimate a skipped mean: its variance is E[psi^2] / E[psi']^2
  // = 1 / (P - 2 c phi(c)) against the 1 / P the inliers' H^-1 claims (P = P(|e| <= c)), so
  // the covariance grows by P / (P - 2 c phi(c)) = 1 / kappa(c) (10% at c = 2.5).
  AngularSolveResult result(int it) const {
    AngularSolveResult res;
    res.ok = true;
    res.w = st_.w;
    res.iterations = it;
    res.used = static_cast<int>(n_);
    res.inlier = in_;
    double chi2 = 0;
    int n_in = 0;
    int n_info = 0;
    for (std::size_t i = 0; i < n_; ++i) {
      if (!in_[i]) continue;
      ++n_in;
      if (!info_[i]) continue;
      chi2 += e_[i] * e_[i];
      ++n_info;
    }
    res.inliers = n_in;
    const double cut = o_.loss == Loss::kNone ? 1.0 : truncated_variance(c_);
    res.sigma0 = n_info > 3 ? std::sqrt(chi2 / (n_info * cut)) : 1.0;
    res.cov = H_.inverse() / cut;
    if (o_.scale_covariance) res.cov *= res.sigma0 * res.sigma0;
    res.cov = 0.5 * (res.cov + res.cov.transpose()).eval();
    if (o_.scale_covariance && o_.jackknife_blocks > 1) {
      res.design_effect = block_jackknife(R_, W_, o_.jackknife_blocks, res.cov);
      res.cov *= res.design_effect;
    }
    return res;
  }

  const Rows& R_;
  const AngularSolveOptions& o_;
  const std::size_t n_;
  const int K_;
  const double c_;
  State st_;
  bool have_ = false;          // a state to take the noise model from
  bool robust_start_ = false;  // the LMedS start succeeded
  double step_ = 0;            // |dw| of the last solve
  double step_sq_info_ = 0;    // dw^T H dw of the last solve
  Mat3 H_ = Mat3::Zero();      // normal matrix of the last solve
  std::vector<double> var_, r_, e_, W_, tmp_;
  std::vector<std::uint8_t> in_, info_;
  LmedsScorer lmeds_;
};

}  // namespace

AngularSolveResult irls(const Rows& R, const AngularSolveOptions& o, const Vec3* w_prev, double prev_score) {
  return Irls(R, o).run(w_prev, prev_score);
}

}  // namespace twist::est::detail
