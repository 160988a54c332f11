// The event front-end's output as the smoother's measurements (DESIGN 2.3).
#include <algorithm>
#include <cmath>
#include <map>

#include "twist/est/event_frontend.h"

namespace twist::est {

AngularVelocityMeasurement EventFrontEnd::angular_measurement(const VectorEstimate& e) const {
  AngularVelocityMeasurement m;
  m.t = e.t - offset_ns_;  // the smoother applies the camera's offset itself
  m.R_BC = T_B_C_.R();
  m.w_C = m.R_BC.transpose() * e.value;
  m.cov = static_cast<double>(opt_.solve_slices) * (m.R_BC.transpose() * e.cov * m.R_BC);
  return m;
}

std::vector<NormalFlowPatchMeasurement> EventFrontEnd::take_flow_patches() {
  sync();
  if (stats_.estimates <= solves_handed_) return {};
  // A solve's window repeats the flows of the slices before its newest: each flow goes once.
  solves_handed_ = stats_.estimates;
  const bool per_flow = last_.inlier.size() == solve_flows_.size();
  auto out = flow_patches(solve_flows_, T_B_C_, per_flow ? &last_.inlier : nullptr, std::max(last_.sigma0, 1.0),
                          flows_handed_until_);
  for (const auto& f : solve_flows_) flows_handed_until_ = std::max(flows_handed_until_, f.t);
  return out;
}

std::vector<NormalFlowPatchMeasurement> flow_patches(const std::vector<FlowMeasurement>& flows, const Pose& T_B_C,
                                                     const std::vector<std::uint8_t>* inlier, double sigma_scale,
                                                     TimeNs after) {
  std::map<int, NormalFlowPatchMeasurement> by_patch;
  std::map<int, double> t_sum;
  for (std::size_t i = 0; i < flows.size(); ++i) {
    const auto& f = flows[i];
    if (f.t <= after || (inlier && (i >= inlier->size() || !(*inlier)[i]))) continue;
    const double g2 = f.g.squaredNorm();
    if (!(g2 > 0) || !std::isfinite(g2)) continue;
    NormalFlowObservation o;
    o.x = f.x;
    o.n = f.g / std::sqrt(g2);
    o.s = 1.0 / std::sqrt(g2);
    const double var = o.n.dot(f.cov_g * o.n) / (g2 * g2);
    o.sigma = sigma_scale * std::sqrt(std::max(var, 1e-12) / std::max(f.weight, 1e-6));
    auto& m = by_patch[f.patch];
    m.T_B_C = T_B_C;
    m.flows.push_back(o);
    t_sum[f.patch] += static_cast<double>(f.t);
  }
  std::vector<NormalFlowPatchMeasurement> out;
  for (auto& [patch, m] : by_patch) {
    m.t = static_cast<TimeNs>(t_sum[patch] / m.flows.size());
    out.push_back(std::move(m));
  }
  return out;
}

}  // namespace twist::est
