#include "twist/est/radar_multi.h"

#include <yaml-cpp/yaml.h>

#include "twist/io/options.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <cmath>
#include <ostream>

#include "twist/error.h"

namespace twist::est {
namespace {

using MatX = Eigen::MatrixXd;
using VecX = Eigen::VectorXd;

// Pseudo-inverse of a symmetric positive semi-definite information matrix over the subspace
// its data constrain, and which unknowns lie in that subspace.
struct PseudoInverse {
  MatX inv;
  int rank = 0;
  std::vector<bool> observable;
};

PseudoInverse pseudo_inverse(const MatX& A, const BodyVelocityOptions& opt) {
  const Eigen::SelfAdjointEigenSolver<MatX> es(A);
  const VecX& lam = es.eigenvalues();
  const MatX& U = es.eigenvectors();
  const Eigen::Index n = A.rows();
  const double top = lam.maxCoeff();
  PseudoInverse p;
  p.inv = MatX::Zero(n, n);
  MatX null_basis(n, 0);
  for (Eigen::Index i = 0; i < n; ++i) {
    if (top > 0.0 && lam[i] > opt.rank_tolerance * top) {
      p.inv += U.col(i) * U.col(i).transpose() / lam[i];
      ++p.rank;
    } else {
      null_basis.conservativeResize(n, null_basis.cols() + 1);
      null_basis.col(null_basis.cols() - 1) = U.col(i);
    }
  }
  // Unknown j is determined by the data when e_j is orthogonal to the unobservable directions.
  p.observable.resize(static_cast<std::size_t>(n));
  for (Eigen::Index j = 0; j < n; ++j)
    p.observable[static_cast<std::size_t>(j)] =
        null_basis.cols() == 0 || null_basis.row(j).norm() < opt.observable_tolerance;
  return p;
}

// Rows radar k observes: x, y (, z) (the first m), the matching block of its covariance
// inverted. Rows are selected with head / topRows, never by a 0 / 1 matrix: the unobserved z
// of a 2-D radar is NaN and 0 * NaN is NaN.
struct Rows {
  int m = 3;
  MatX W;  // inverse covariance of v_S.head(m)
};

BodyVelocityResult refuse(std::string reason) {
  BodyVelocityResult r;
  r.reason = std::move(reason);
  return r;
}

}  // namespace

SensorVelocity sensor_velocity(const RadarEgoResult& res, const RadarCalibration& radar) {
  SensorVelocity s;
  s.v_S = res.v_S;
  s.cov = res.cov;
  s.vz_observable = res.vz_observable;
  s.T_B_S = radar.T_B_S;
  return s;
}

namespace {

// Per radar: the observed rows and their weight. Refuses (non-empty) what cannot be weighted.
std::string weigh_inputs(const std::vector<SensorVelocity>& radars,
                         const std::optional<KnownAngularVelocity>& w, std::vector<Rows>& rows,
                         int& total_rows) {
  const int K = static_cast<int>(radars.size());
  rows.assign(static_cast<std::size_t>(K), Rows{});
  total_rows = 0;
  for (int k = 0; k < K; ++k) {
    const SensorVelocity& s = radars[static_cast<std::size_t>(k)];
    const int m = s.vz_observable ? 3 : 2;
    Rows& r = rows[static_cast<std::size_t>(k)];
    r.m = m;
    const MatX C = s.cov.topLeftCorner(m, m);
    if (!s.v_S.head(m).allFinite() || !C.allFinite())
      return "radar " + std::to_string(k) + ": non-finite velocity or covariance";
    if (!s.T_B_S.t.allFinite() || !s.T_B_S.q.coeffs().allFinite() ||
        std::abs(s.T_B_S.q.norm() - 1.0) > 1e-6)
      return "radar " + std::to_string(k) + ": T_B_S is not a finite rigid transform";
    const Eigen::LLT<MatX> llt(C);
    if (llt.info() != Eigen::Success || (C - C.transpose()).norm() > 1e-9 * C.norm())
      return "radar " + std::to_string(k) +
             ": covariance is not symmetric positive definite";
    r.W = llt.solve(MatX::Identity(m, m));
    total_rows += m;
  }
  if (w && (!w->w_B.allFinite() || !w->cov.allFinite()))
    return "the given w_B or its covariance is not finite";
  if (w) {
    const Eigen::SelfAdjointEigenSolver<Mat3> es(w->cov);
    if (es.eigenvalues().minCoeff() < -1e-12 * std::max(1.0, es.eigenvalues().maxCoeff()) ||
        (w->cov - w->cov.transpose()).norm() > 1e-9 * std::max(1e-300, w->cov.norm()))
      return "the covariance of the given w_B is not symmetric positive semi-definite";
  }
  return {};
}

// v_B given w_B (or, with one radar and no w_B, under w_B = 0).
void solve_v_given_w(const std::vector<SensorVelocity>& radars, const std::vector<Rows>& rows,
                     int total_rows, const std::optional<KnownAngularVelocity>& w,
                     const BodyVelocityOptions& opt, BodyVelocityResult& res) {
  const int K = static_cast<int>(radars.size());
  // v_B only. With w known: z_k = v_Sk + R_k^T [t_k]x w = R_k^T v_B, so
  //   v_B = Lambda^+ sum N_k^T W_k z_k,   N_k = S_k R_k^T,   Lambda = sum N_k^T W_k N_k,
  // and w's covariance reaches v_B through G = dv_B/dw = Lambda^+ sum N_k^T W_k S_k R_k^T [t_k]x.
  const Vec3 w_B = w ? w->w_B : Vec3::Zero();
  const Mat3 Cw = w ? w->cov : Mat3::Zero();
  MatX Lambda = MatX::Zero(3, 3);
  Vec3 eta = Vec3::Zero();
  Mat3 Gsum = Mat3::Zero();
  for (int k = 0; k < K; ++k) {
    const SensorVelocity& s = radars[static_cast<std::size_t>(k)];
    const Rows& r = rows[static_cast<std::size_t>(k)];
    const Mat3 Rt = s.T_B_S.R().transpose();
    const MatX N = Rt.topRows(r.m);
    const MatX L = N.transpose() * r.W;
    Lambda += L * N;
    eta += L * (s.v_S + Rt * skew(s.T_B_S.t) * w_B).head(r.m);
    Gsum += L * (Rt * skew(s.T_B_S.t)).topRows(r.m);
  }
  const PseudoInverse p = pseudo_inverse(Lambda, opt);
  const Vec3 v = p.inv * eta;
  const Mat3 G = p.inv * Gsum;
  Mat6 cov = Mat6::Zero();
  cov.topLeftCorner<3, 3>() = p.inv + G * Cw * G.transpose();
  cov.topRightCorner<3, 3>() = G * Cw;
  cov.bottomLeftCorner<3, 3>() = Cw * G.transpose();
  cov.bottomRightCorner<3, 3>() = Cw;
  res.rank = p.rank;
  res.chi2 = 0.0;
  for (int k = 0; k < K; ++k) {
    const SensorVelocity& s = radars[static_cast<std::size_t>(k)];
    const Rows& r = rows[static_cast<std::size_t>(k)];
    const Mat3 Rt = s.T_B_S.R().transpose();
    const VecX e = (s.v_S - Rt * (v + w_B.cross(s.T_B_S.t))).head(r.m);
    res.chi2 += e.dot(r.W * e);
  }
  res.dof = total_rows - p.rank;
  res.v_B = v;
  res.cov = cov;
  for (int j = 0; j < 3; ++j) res.observable[static_cast<std::size_t>(j)] = p.observable[static_cast<std::size_t>(j)];
  if (w) {
    res.w_given = true;
    res.w_B = w_B;
    for (int j = 3; j < 6; ++j) res.observable[static_cast<std::size_t>(j)] = true;
  } else {
    res.w_assumed_zero = true;
    res.note = "one radar: w_B is not observable, v_B assumes w_B = 0 (give w_B to remove "
               "the lever-arm error w_B x t_BS)";
    res.w_B = Vec3::Constant(nan());
    for (int j = 3; j < 6; ++j) res.observable[static_cast<std::size_t>(j)] = false;
  }
}

// (v_B, w_B) jointly from two or more radars.
void solve_v_and_w(const std::vector<SensorVelocity>& radars, const std::vector<Rows>& rows,
                   int total_rows, const BodyVelocityOptions& opt, BodyVelocityResult& res) {
  const int K = static_cast<int>(radars.size());
  // (v_B, w_B): v_Sk = M_k x with M_k = [R_k^T, -R_k^T [t_k]x];
  //   x = Lambda^+ sum M_k^T S_k^T W_k S_k v_Sk,   cov = Lambda^+.
  MatX Lambda = MatX::Zero(6, 6);
  VecX eta = VecX::Zero(6);
  std::vector<MatX> M(static_cast<std::size_t>(K));
  for (int k = 0; k < K; ++k) {
    const SensorVelocity& s = radars[static_cast<std::size_t>(k)];
    const Rows& r = rows[static_cast<std::size_t>(k)];
    const Mat3 Rt = s.T_B_S.R().transpose();
    Eigen::Matrix<double, 3, 6> Mk;
    Mk << Rt, -Rt * skew(s.T_B_S.t);
    M[static_cast<std::size_t>(k)] = Mk.topRows(r.m);
    const MatX L = M[static_cast<std::size_t>(k)].transpose() * r.W;
    Lambda += L * M[static_cast<std::size_t>(k)];
    eta += L * s.v_S.head(r.m);
  }
  const PseudoInverse p = pseudo_inverse(Lambda, opt);
  const Vec6 x = p.inv * eta;
  res.rank = p.rank;
  res.chi2 = 0.0;
  for (int k = 0; k < K; ++k) {
    const Rows& r = rows[static_cast<std::size_t>(k)];
    const VecX e = radars[static_cast<std::size_t>(k)].v_S.head(r.m) -
                   M[static_cast<std::size_t>(k)] * x;
    res.chi2 += e.dot(r.W * e);
  }
  res.dof = total_rows - p.rank;
  res.v_B = x.head<3>();
  res.w_B = x.tail<3>();
  res.cov = p.inv;
  for (int j = 0; j < 6; ++j) res.observable[static_cast<std::size_t>(j)] = p.observable[static_cast<std::size_t>(j)];
  if (p.rank < 6)
    res.note = "rank " + std::to_string(p.rank) + " of 6: radars on one line leave the "
               "rotation about it unobservable; 2-D radars leave out-of-plane motion";
}

}  // namespace

BodyVelocityResult body_velocity_from_radars(const std::vector<SensorVelocity>& radars,
                                             const std::optional<KnownAngularVelocity>& w,
                                             const BodyVelocityOptions& opt) {
  if (std::string bad = opt.validate(); !bad.empty()) return refuse("invalid options: " + bad);
  if (radars.empty()) return refuse("no radar velocities");
  std::vector<Rows> rows;
  int total_rows = 0;
  if (std::string bad = weigh_inputs(radars, w, rows, total_rows); !bad.empty()) return refuse(bad);
  BodyVelocityResult res;
  res.ok = true;
  if (w || radars.size() == 1)
    solve_v_given_w(radars, rows, total_rows, w, opt, res);
  else
    solve_v_and_w(radars, rows, total_rows, opt, res);
  for (int j = 0; j < 6; ++j) {
    if (res.observable[static_cast<std::size_t>(j)]) continue;
    (j < 3 ? res.v_B[j] : res.w_B[j - 3]) = nan();
    res.cov.row(j).setConstant(nan());
    res.cov.col(j).setConstant(nan());
  }
  return res;
}

// ---------------------------------------------------------------------------------------------
// Options

const io::Fields<BodyVelocityOptions>& BodyVelocityOptions::fields() {
  using S = BodyVelocityOptions;
  static const io::Fields<S> f = io::Fields<S>()
      .value("rank_tolerance", &S::rank_tolerance, "", "eigenvalues below this times the largest are unobservable",
             io::in(0, 1, "()"))
      .value("observable_tolerance", &S::observable_tolerance, "", "observable when its unobservable part is below",
             io::in(0, 1, "()"));
  return f;
}

std::string BodyVelocityOptions::validate() const { return fields().problem(*this, "body_velocity"); }

BodyVelocityOptions BodyVelocityOptions::from_yaml(const YAML::Node& node, const std::string& file,
                                                   const std::string& path) {
  return io::read_options(fields(), node, file, path);
}

void BodyVelocityOptions::print(std::ostream& os, int indent) const { fields().print(os, *this, indent); }

}  // namespace twist::est
