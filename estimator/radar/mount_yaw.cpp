// Mount yaw of level 2-D radars on a road vehicle (see twist/est/mount_yaw.h for the model).
#include "twist/est/mount_yaw.h"

#include <Eigen/Cholesky>
#include <cmath>
#include <utility>

namespace twist::est {
namespace {

// A prior on every yaw, N(0, (10 rad)^2), only keeps H invertible while a radar has no group
// yet (it moves a yaw by 1e-9 of itself); a yaw counts as determined once the data alone hold
// it to 1 deg.
constexpr double kPriorInfo = 1e-2;
constexpr double kDeterminedInfo = 1.0 / (M_PI / 180.0 * M_PI / 180.0);

Eigen::Matrix2d rot(double a) {
  Eigen::Matrix2d R;
  R << std::cos(a), -std::sin(a), std::sin(a), std::cos(a);
  return R;
}

}  // namespace

bool level_2d(const RadarCalibration& r) {
  return r.dims == 2 && std::abs(r.T_B_S.R()(2, 2)) > std::cos(5.0 * M_PI / 180.0);
}

MountYawCalibrator::MountYawCalibrator(std::vector<RadarCalibration> radars, const MountYawOptions& opt)
    : radars_(std::move(radars)), opt_(opt) {
  const std::size_t K = radars_.size();
  for (const auto& r : radars_) level_.push_back(level_2d(r));
  latest_.resize(K);
  yaw_ = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(K));
  sigma_ = Eigen::VectorXd::Constant(static_cast<Eigen::Index>(K), nan());
}

void MountYawCalibrator::add(std::size_t k, TimeNs t, const Eigen::Vector2d& v_S, const Eigen::Matrix2d& cov) {
  if (k >= radars_.size() || !level_[k] || !v_S.allFinite() || !cov.allFinite()) return;
  const Eigen::Matrix2d C = cov + opt_.group_sigma * opt_.group_sigma * Eigen::Matrix2d::Identity();
  latest_[k] = {t, v_S, C.inverse(), true};

  // The group: this scan and the latest of every other radar within the window, each with A_j
  // (theta -> the mount's velocity in its plane).
  Group gr;
  for (std::size_t j = 0; j < latest_.size(); ++j) {
    if (!latest_[j].valid || t - latest_[j].t < 0 || t - latest_[j].t > opt_.group_window_ns) continue;
    const auto& rc = radars_[j];
    Eigen::Matrix<double, 3, 2> U;
    U << 1.0, -rc.T_B_S.t.y(), 0.0, rc.T_B_S.t.x(), 0.0, 0.0;
    gr.radar.push_back(j);
    gr.A.push_back((rc.T_B_S.R().transpose() * U).topRows<2>());
    gr.v.push_back(latest_[j].v);
    gr.W.push_back(latest_[j].W);
  }
  if (gr.radar.size() < 2) return;
  // theta at the current yaws; a member whose residual is beyond the gate (a lock onto a moving
  // object) leaves the group, once.
  Eigen::Vector2d theta;
  if (!group_theta(gr, theta)) return;
  Group kept;
  for (std::size_t i = 0; i < gr.radar.size(); ++i) {
    const Eigen::Vector2d e = rot(yaw_(static_cast<Eigen::Index>(gr.radar[i]))) * gr.v[i] - gr.A[i] * theta;
    if (e.dot(gr.W[i] * e) > opt_.gate * opt_.gate) continue;
    kept.radar.push_back(gr.radar[i]);
    kept.A.push_back(gr.A[i]);
    kept.v.push_back(gr.v[i]);
    kept.W.push_back(gr.W[i]);
  }
  if (kept.radar.size() < 2 || !group_theta(kept, theta) || !(std::abs(theta.x()) >= opt_.min_speed)) return;
  groups_list_.push_back(std::move(kept));
  if (static_cast<int>(groups_list_.size()) > opt_.max_groups) groups_list_.pop_front();
  ++groups_;
  if (groups_ % opt_.solve_every == 0 || groups_ < 4 * opt_.solve_every) solve();
}

// theta = (s, w_z) of a group at the current yaws: weighted least squares on Rz(d^_j) v_Sj = A_j theta.
bool MountYawCalibrator::group_theta(const Group& gr, Eigen::Vector2d& theta) const {
  Eigen::Matrix2d N = Eigen::Matrix2d::Zero();
  Eigen::Vector2d r = Eigen::Vector2d::Zero();
  for (std::size_t i = 0; i < gr.radar.size(); ++i) {
    const Eigen::Vector2d b = rot(yaw_(static_cast<Eigen::Index>(gr.radar[i]))) * gr.v[i];
    N += gr.A[i].transpose() * gr.W[i] * gr.A[i];
    r += gr.A[i].transpose() * gr.W[i] * b;
  }
  if (!(std::abs(N.determinant()) > 1e-12 * N.squaredNorm())) return false;
  theta = N.ldlt().solve(r);
  return true;
}

// Gauss-Newton over the groups kept (relinearised every iteration, so that the first groups,
// taken while the yaws were still far off, weigh right). Per group, with b = Rz(d^) v_S,
//   b = A theta + c e,  c = -J A theta^,  e = d - d^,
// theta is eliminated by the Schur complement and the information on e summed: H e = g.
void MountYawCalibrator::solve() {
  const Eigen::Index K = static_cast<Eigen::Index>(radars_.size());
  Eigen::Matrix2d J;
  J << 0.0, -1.0, 1.0, 0.0;
  Eigen::MatrixXd H(K, K);
  for (int iter = 0; iter < 3; ++iter) {
    H = kPriorInfo * Eigen::MatrixXd::Identity(K, K);
    Eigen::VectorXd g = -kPriorInfo * yaw_;  // the prior pulls the yaws towards 0
    for (const Group& gr : groups_list_) {
      Eigen::Vector2d theta;
      if (!group_theta(gr, theta)) continue;
      const Eigen::Index m = static_cast<Eigen::Index>(gr.radar.size());
      Eigen::Matrix2d Htt = Eigen::Matrix2d::Zero();
      Eigen::Vector2d gt = Eigen::Vector2d::Zero();
      Eigen::MatrixXd Hte(2, m), Hee = Eigen::MatrixXd::Zero(m, m);
      Eigen::VectorXd ge(m);
      for (Eigen::Index a = 0; a < m; ++a) {
        const std::size_t i = static_cast<std::size_t>(a);
        const Eigen::Vector2d b = rot(yaw_(static_cast<Eigen::Index>(gr.radar[i]))) * gr.v[i];
        const Eigen::Vector2d r = b - gr.A[i] * theta;  // residual at e = 0
        const Eigen::Vector2d c = -J * gr.A[i] * theta;
        Htt += gr.A[i].transpose() * gr.W[i] * gr.A[i];
        gt += gr.A[i].transpose() * gr.W[i] * r;
        Hte.col(a) = gr.A[i].transpose() * gr.W[i] * c;
        Hee(a, a) = c.dot(gr.W[i] * c);
        ge(a) = c.dot(gr.W[i] * r);
      }
      const Eigen::Matrix2d Htt_inv = Htt.inverse();
      const Eigen::MatrixXd He = Hee - Hte.transpose() * Htt_inv * Hte;
      const Eigen::VectorXd gE = ge - Hte.transpose() * Htt_inv * gt;
      for (Eigen::Index a = 0; a < m; ++a) {
        const Eigen::Index ja = static_cast<Eigen::Index>(gr.radar[static_cast<std::size_t>(a)]);
        g(ja) += gE(a);
        for (Eigen::Index c = 0; c < m; ++c) H(ja, static_cast<Eigen::Index>(gr.radar[static_cast<std::size_t>(c)])) += He(a, c);
      }
    }
    const Eigen::VectorXd step = H.ldlt().solve(g);
    yaw_ += step;
    if (step.cwiseAbs().maxCoeff() < 1e-12) break;
  }
  const Eigen::MatrixXd C = H.ldlt().solve(Eigen::MatrixXd::Identity(K, K));
  for (Eigen::Index j = 0; j < K; ++j)
    sigma_(j) = H(j, j) - kPriorInfo >= kDeterminedInfo && C(j, j) > 0 ? std::sqrt(C(j, j)) : nan();
}

double MountYawCalibrator::yaw(std::size_t k) const {
  return k < radars_.size() && std::isfinite(sigma_(static_cast<Eigen::Index>(k))) ? yaw_(static_cast<Eigen::Index>(k)) : nan();
}

double MountYawCalibrator::sigma(std::size_t k) const {
  return k < radars_.size() ? sigma_(static_cast<Eigen::Index>(k)) : nan();
}

}  // namespace twist::est
