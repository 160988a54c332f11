#include "smoother_marginaliser.h"

#include <ceres/ceres.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "twist/est/information.h"
#include "twist/est/smoother_costs.h"

namespace twist::est::detail {
namespace {

// A patch inverse depth's coupling h_l touches only the blocks of its patch: kept sparse.
struct Local {
  double hll = 0, gl = 0;
  std::vector<int> idx;
  std::vector<double> h;
};

// The term's Jacobian at the current values; `idx` maps its columns to the n variables (-1:
// not one of them), `local_col` names the inverse-depth column (-1: none).
struct TermJacobian {
  Eigen::MatrixXd J;
  Eigen::VectorXd r;
  std::vector<int> idx;
  const double* local_block = nullptr;
  int local_col = -1;
};

void evaluate(const Term& t, const std::unordered_map<const double*, int>& index, const ClockSet& clocks,
              std::vector<double>& jac, std::vector<double*>& jptr, TermJacobian* out) {
  const auto& sizes = t.cost->parameter_block_sizes();
  const int m = t.cost->num_residuals();
  int cols = 0;
  for (int sz : sizes) cols += sz;
  jac.assign(static_cast<std::size_t>(m) * cols, 0.0);
  jptr.resize(sizes.size());
  for (std::size_t k = 0, off = 0; k < sizes.size(); off += static_cast<std::size_t>(m) * sizes[k], ++k)
    jptr[k] = jac.data() + off;
  Eigen::VectorXd& r = out->r;
  r.resize(m);
  std::vector<const double*> params(t.blocks.begin(), t.blocks.end());
  t.cost->Evaluate(params.data(), r.data(), jptr.data());
  Eigen::MatrixXd& J = out->J;
  J.resize(m, cols);
  out->idx.assign(cols, -1);
  out->local_block = nullptr;
  out->local_col = -1;
  for (std::size_t k = 0, col = 0; k < sizes.size(); col += sizes[k], ++k) {
    J.middleCols(col, sizes[k]) = Eigen::Map<Eigen::Matrix<double, -1, -1, Eigen::RowMajor>>(jptr[k], m, sizes[k]);
    auto f = index.find(t.blocks[k]);
    if (f != index.end()) {
      for (int i = 0; i < sizes[k]; ++i) out->idx[col + i] = f->second + i;
    } else if (t.blocks[k] == t.depth) {
      out->local_block = t.blocks[k];
      out->local_col = static_cast<int>(col);
    }
  }
}

}  // namespace

// With Lambda, U the eigen-system of the Jacobi-scaled S = D^-1/2 H D^-1/2:
//   A = Lambda^1/2 U^T D^1/2,   c = Lambda^-1/2 U^T D^-1/2 g   (eigenvalues above eps only).
void sqrt_information(const Eigen::MatrixXd& H, const Eigen::VectorXd& g, double eps,
                      Eigen::MatrixXd* A, Eigen::VectorXd* c) {
  const int n = static_cast<int>(H.rows());
  Eigen::VectorXd d(n), di(n);
  const double dmax = n ? H.diagonal().cwiseAbs().maxCoeff() : 0.0;
  for (int i = 0; i < n; ++i) {
    const bool ok = H(i, i) > 1e-14 * dmax && H(i, i) > 0.0;
    d[i] = ok ? std::sqrt(H(i, i)) : 0.0;
    di[i] = ok ? 1.0 / d[i] : 0.0;
  }
  const Eigen::MatrixXd S = di.asDiagonal() * H * di.asDiagonal();
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(S);
  int m = 0;
  for (int i = 0; i < n; ++i) m += es.eigenvalues()[i] > eps ? 1 : 0;
  A->resize(m, n);
  c->resize(m);
  for (int i = 0, r = 0; i < n; ++i) {
    const double l = es.eigenvalues()[i];
    if (l <= eps) continue;
    const Eigen::VectorXd u = es.eigenvectors().col(i);
    A->row(r) = std::sqrt(l) * (u.cwiseProduct(d)).transpose();
    (*c)[r] = u.dot(di.cwiseProduct(g)) / std::sqrt(l);
    ++r;
  }
}

// Each inverse depth appears in the terms of one patch only, so H_ll is diagonal and
//   H -= h_l h_l^T / H_ll,   g -= h_l g_l / H_ll.
void linearise(const std::vector<const Term*>& terms,
               const std::unordered_map<const double*, int>& index, int n, const ClockSet& clocks,
               const ceres::LossFunction* loss, Eigen::MatrixXd* Hout, Eigen::VectorXd* gout) {
  Eigen::MatrixXd& Hs = *Hout;
  Eigen::VectorXd& g = *gout;
  Hs.setZero(n, n);
  g.setZero(n);
  // In order of first appearance, not of address: the Schur terms below are summed in this
  // order, and an address order made the bytes of a tightly coupled estimate depend on the heap
  // layout (ASLR, the length of the output path).
  std::vector<Local> locals;
  std::unordered_map<const double*, std::size_t> local_slot;
  std::vector<double> jac;
  std::vector<double*> jptr;
  TermJacobian tj;
  for (const Term* t : terms) {
    evaluate(*t, index, clocks, jac, jptr, &tj);
    Eigen::MatrixXd& J = tj.J;
    Eigen::VectorXd& r = tj.r;
    const std::vector<int>& idx = tj.idx;
    const int cols = static_cast<int>(idx.size());
    if (t->robust) {
      // IRLS weight sqrt(rho'(s)) on residual and Jacobian (rho'' dropped, as in VINS/OKVIS).
      double rho[3];
      loss->Evaluate(r.squaredNorm(), rho);
      const double w = std::sqrt(std::max(rho[1], 0.0));
      r *= w;
      J *= w;
    }
    // H += J^T J (into the lower triangle, mirrored once at the end) and g += J^T r, as dot
    // products of J's columns: a term has 3 to 24 rows, where a general matrix product's
    // temporaries and packing cost more than the arithmetic.
    for (int a = 0; a < cols; ++a) {
      if (idx[a] < 0) continue;
      const auto ja = J.col(a);
      g[idx[a]] += ja.dot(r);
      for (int c = 0; c <= a; ++c) {
        if (idx[c] < 0) continue;
        const double v = ja.dot(J.col(c));
        Hs(std::max(idx[a], idx[c]), std::min(idx[a], idx[c])) += v;
      }
    }
    if (!tj.local_block) continue;
    const auto slot = local_slot.emplace(tj.local_block, locals.size());
    if (slot.second) locals.emplace_back();
    Local& L = locals[slot.first->second];
    const int lc = tj.local_col;
    const auto jl = J.col(lc);
    L.hll += jl.squaredNorm();
    L.gl += jl.dot(r);
    for (int a = 0; a < cols; ++a) {
      if (idx[a] < 0) continue;
      const double h = J.col(a).dot(jl);
      auto it = std::find(L.idx.begin(), L.idx.end(), idx[a]);
      if (it == L.idx.end()) {
        L.idx.push_back(idx[a]);
        L.h.push_back(h);
      } else {
        L.h[it - L.idx.begin()] += h;
      }
    }
  }
  Hs.triangularView<Eigen::StrictlyUpper>() = Hs.transpose();
  for (const Local& L : locals) {
    if (!(L.hll > 0.0)) continue;  // unobserved depth (v = 0): it couples to nothing either
    for (std::size_t a = 0; a < L.idx.size(); ++a) {
      g[L.idx[a]] -= L.h[a] * (L.gl / L.hll);
      for (std::size_t c = 0; c < L.idx.size(); ++c) Hs(L.idx[a], L.idx[c]) -= L.h[a] * L.h[c] / L.hll;
    }
  }
}

void AffineTerms::build(const std::vector<const Term*>& terms, const std::unordered_map<const double*, int>& index,
                        int n, const ClockSet& clocks) {
  n_robust_ = 0;
  H_fixed_.setZero(n, n);
  g_fixed_.setZero(n);
  std::vector<double> jac;
  std::vector<double*> jptr;
  TermJacobian tj;
  std::vector<int> cols, idx;
  Eigen::MatrixXd J, JtJ;
  Eigen::VectorXd Jtr;
  for (const Term* t : terms) {
    evaluate(*t, index, clocks, jac, jptr, &tj);
    if (tj.local_block) throw std::logic_error("AffineTerms: a term with an inverse depth is not affine");
    cols.clear();
    idx.clear();
    for (int a = 0; a < static_cast<int>(tj.idx.size()); ++a) {
      if (tj.idx[a] < 0) continue;  // a held offset
      cols.push_back(a);
      idx.push_back(tj.idx[a]);
    }
    J = tj.J(Eigen::all, cols);
    // Coefficient-wise products: a term has 3 to 24 columns, where a general product's packing
    // costs more than the arithmetic.
    JtJ.noalias() = J.transpose().lazyProduct(J);
    Jtr.noalias() = J.transpose().lazyProduct(tj.r);
    if (t->robust) {
      // The entries of the last window are overwritten: their storage stays.
      if (n_robust_ == robust_.size()) robust_.emplace_back();
      Robust& r = robust_[n_robust_++];
      r.idx = idx;
      r.J = J;
      r.JtJ = JtJ;
      r.r0 = tj.r;
      r.Jtr0 = Jtr;
      continue;
    }
    for (std::size_t a = 0; a < idx.size(); ++a) {
      g_fixed_[idx[a]] += Jtr[static_cast<Eigen::Index>(a)];
      for (std::size_t c = 0; c < idx.size(); ++c)
        H_fixed_(idx[a], idx[c]) += JtJ(static_cast<Eigen::Index>(a), static_cast<Eigen::Index>(c));
    }
  }
}

void AffineTerms::normal_equations(const Eigen::VectorXd& dx, const ceres::LossFunction* loss, Eigen::MatrixXd* Hout,
                                   Eigen::VectorXd* gout) const {
  Eigen::MatrixXd& H = *Hout;
  Eigen::VectorXd& g = *gout;
  H = H_fixed_;
  g = g_fixed_;
  g.noalias() += H_fixed_.selfadjointView<Eigen::Lower>() * dx;
  // Plain loops over the term's few columns: the indexed temporaries of Eigen expressions were
  // a heap allocation per term and step.
  for (std::size_t k = 0; k < n_robust_; ++k) {
    const Robust& t = robust_[k];
    const int m = static_cast<int>(t.idx.size()), rows = static_cast<int>(t.r0.size());
    double s = 0.0;
    for (int i = 0; i < rows; ++i) {
      double ri = t.r0[i];
      for (int a = 0; a < m; ++a) ri += t.J(i, a) * dx[t.idx[a]];
      s += ri * ri;
    }
    double rho[3];
    loss->Evaluate(s, rho);
    const double w = std::max(rho[1], 0.0);
    for (int a = 0; a < m; ++a) {
      double jtr = t.Jtr0[a];
      for (int c = 0; c < m; ++c) jtr += t.JtJ(c, a) * dx[t.idx[c]];
      g[t.idx[a]] += w * jtr;
      for (int c = 0; c < m; ++c) H(t.idx[c], t.idx[a]) += w * t.JtJ(c, a);
    }
  }
}

void marginalise_knot(const std::vector<Term>& terms, TimeNs s, double* v, double* w,
                      const ClockSet& clocks, const ceres::LossFunction* loss, double eps,
                      Prior* prior) {
  // The terms of segment s are the only ones touching knot s besides the old prior (the
  // smoothness of segment s included).
  std::vector<const Term*> sel;
  for (const auto& t : terms) {
    if (t.segment == s && (t.dead == nullptr || !*t.dead)) sel.push_back(&t);
  }
  Term prior_term;
  if (!prior->empty()) {
    prior_term.cost.reset(make_linear_cost(prior->A, prior->c, prior->sizes));
    prior_term.blocks = prior->blocks;
    sel.push_back(&prior_term);
  }
  // Layout: the dropped knot first, then every other block in order of appearance.
  std::unordered_map<const double*, int> index;
  std::vector<double*> kept;
  std::vector<int> kept_size;
  int n = 0;
  index[v] = 0;
  index[w] = 3;
  n = kKnotDim;
  for (const Term* t : sel) {
    const auto& sizes = t->cost->parameter_block_sizes();
    for (std::size_t k = 0; k < t->blocks.size(); ++k) {
      double* p = t->blocks[k];
      if (index.count(p) || clocks.is_constant(p)) continue;
      if (p == t->depth) continue;  // eliminated in linearise()
      index[p] = n;
      kept.push_back(p);
      kept_size.push_back(sizes[k]);
      n += sizes[k];
    }
  }
  Eigen::MatrixXd Hm;
  Eigen::VectorXd gm;
  linearise(sel, index, n, clocks, loss, &Hm, &gm);
  std::vector<int> drop(kKnotDim);
  for (int i = 0; i < kKnotDim; ++i) drop[i] = i;
  // marginalize() works on 1/2 x^T H x - b^T x, i.e. b = -g.
  const Marginal mg = marginalize(Hm, -gm, drop, eps);
  Eigen::VectorXd x0(n - kKnotDim);
  for (std::size_t k = 0, o = 0; k < kept.size(); o += kept_size[k], ++k)
    for (int i = 0; i < kept_size[k]; ++i) x0[o + i] = kept[k][i];
  Eigen::MatrixXd A;
  Eigen::VectorXd c;
  sqrt_information(mg.H, -mg.b, eps, &A, &c);
  // r = A (x - x0) + c  =  A x + (c - A x0)
  prior->blocks = kept;
  prior->sizes = kept_size;
  prior->A = A;
  prior->c = c - A * x0;
  for (const Term* t : sel)
    if (t->dead) *t->dead = true;
}

void append_prior(Prior* prior, double* block, int size, double sigma) {
  const int m = static_cast<int>(prior->A.rows()), n = static_cast<int>(prior->A.cols());
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(m + size, n + size);
  A.topLeftCorner(m, n) = prior->A;
  Eigen::VectorXd c(m + size);
  c.head(m) = prior->c;
  for (int i = 0; i < size; ++i) {
    A(m + i, n + i) = 1.0 / sigma;
    c[m + i] = -block[i] / sigma;
  }
  prior->A = std::move(A);
  prior->c = std::move(c);
  prior->blocks.push_back(block);
  prior->sizes.push_back(size);
}

// 1/2 |A x + c|^2 = 1/2 x^T H x - b^T x + const with H = A^T A, b = -A^T c.
void diffuse_prior(Prior* prior, const double* block, double var, double eps) {
  if (!(var > 0.0)) return;
  int first = 0;
  std::size_t k = 0;
  for (; k < prior->blocks.size() && prior->blocks[k] != block; ++k) first += prior->sizes[k];
  if (k == prior->blocks.size()) return;
  Eigen::MatrixXd H = prior->A.transpose() * prior->A;
  Eigen::VectorXd b = -prior->A.transpose() * prior->c;
  diffuse_block(&H, &b, first, prior->sizes[k], var);
  sqrt_information(H, -b, eps, &prior->A, &prior->c);
}

}  // namespace twist::est::detail
