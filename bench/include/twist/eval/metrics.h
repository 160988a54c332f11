// Scoring an estimate against ground truth the way the field does (DESIGN section 2.4).
// AVE = mean over ground-truth samples of |x_est - x_gt|_2, with the estimate interpolated
// linearly at the ground-truth times it covers.
#pragma once

#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "twist/io/sequence.h"
#include "twist/types.h"

namespace twist::eval {

// A time series of 3-vectors; NaN components mark what the estimator could not observe.
struct Series {
  std::vector<TimeNs> t;
  std::vector<Vec3> v;
  bool empty() const { return t.empty(); }
};

struct EvalOptions {
  double max_gap_factor = 3.0;  // no interpolation across a gap longer than this x the median spacing
  double trajectory_window_s = 5.0;  // window of the aligned trajectory error
  double still_rate = 0.05;     // rad/s: ground truth with |w_B| below this is a still phase
};

// The estimate at each time in `at`, linearly interpolated; nullopt where not covered (outside
// the estimate's span, across a long gap, or all components NaN).
std::vector<std::optional<Vec3>> interpolate(const Series& est, const std::vector<TimeNs>& at,
                                             const EvalOptions& opt = {});

struct ErrorStats {
  double ave = 0;       // mean |e|_2 over covered samples
  double rmse = 0;      // sqrt(mean |e|_2^2)
  Vec3 mean_error = Vec3::Zero();  // per-axis mean of (est - gt), NaN for an axis never observed
  Vec3 mean_abs_error = Vec3::Zero();
  double coverage = 0;  // covered ground-truth samples / all ground-truth samples
  std::size_t samples = 0;
};
// Errors of `est` at the times of `gt`; components NaN in the estimate are left out of |e|.
ErrorStats compare(const Series& est, const Series& gt, const EvalOptions& opt = {});

// The angular estimate where the body is still (|w_gt| < still_rate): is it there, and right?
// A still camera sees no motion; an estimator that writes NaN there is honest, one that
// extrapolates its spline through it is not, and the whole-sequence AVE hides both.
struct StillStats {
  std::size_t samples = 0;  // still ground-truth samples
  double finite = 0;        // fraction of them with a finite estimate (all 3 components)
  double ave = 0;           // mean |w_est - w_gt| over those (NaN when none)
  double max = 0;           // largest |w_est - w_gt| over those
};
StillStats still(const Series& est, const Series& gt_angular, const EvalOptions& opt = {});

// Normalised estimation error squared of an estimate's covariances: e^T P^-1 e over the
// observable components, ground truth interpolated at each estimate's time.
struct NeesStats {
  double mean = 0;      // mean NEES; equals the number of observable components when consistent
  double dof = 0;       // mean number of observable components
  double lo95 = 0, hi95 = 0;  // 95% interval of the mean for a consistent estimator
  std::size_t samples = 0;
};
NeesStats nees(const std::vector<VectorEstimate>& est, const Series& gt, const EvalOptions& opt = {});

// dst_i ~ R src_i + t in the least-squares sense (Umeyama 1991, no scale).
struct Rigid {
  Mat3 R = Mat3::Identity();
  Vec3 t = Vec3::Zero();
};
Rigid umeyama(const std::vector<Vec3>& src, const std::vector<Vec3>& dst);

// Position error of an integrated trajectory: each window is SE(3)-aligned to the ground truth
// (Umeyama) and its position RMSE taken.
struct TrajectoryError {
  double window_s = 0;
  std::size_t windows = 0;
  double mean_rmse = 0;  // m
  double max_rmse = 0;   // m
};
TrajectoryError trajectory_error(const std::vector<GroundTruthSample>& gt, const std::vector<StampedPose>& est,
                                 const EvalOptions& opt = {});

// One part of the estimator (front-end or smoother).
struct PartReport {
  std::optional<ErrorStats> lin, ang;
  std::optional<NeesStats> lin_nees, ang_nees;  // where the part's files have covariances
  std::optional<StillStats> still;  // angular, where the sequence has still phases
  double coverage = 0;  // fraction of gt samples covered by every vector this part has
};

struct Report {
  std::optional<PartReport> front, back;
  std::optional<TrajectoryError> trajectory;
};

// One 3-vector member of each sample as a Series, e.g. series_of(gt, &GroundTruthSample::v_B).
template <class Sample>
Series series_of(const std::vector<Sample>& samples, Vec3 Sample::*member) {
  Series s;
  s.t.reserve(samples.size());
  s.v.reserve(samples.size());
  for (const auto& x : samples) {
    s.t.push_back(x.t);
    s.v.push_back(x.*member);
  }
  return s;
}
inline Series linear_of(const std::vector<GroundTruthSample>& gt) { return series_of(gt, &GroundTruthSample::v_B); }
inline Series angular_of(const std::vector<GroundTruthSample>& gt) { return series_of(gt, &GroundTruthSample::w_B); }
inline Series series_of(const std::vector<VectorEstimate>& est) { return series_of(est, &VectorEstimate::value); }

Report evaluate(const std::vector<GroundTruthSample>& gt, const io::Estimate& est, const EvalOptions& opt = {});
void print_report(std::ostream& os, const Report& r);
// {"front": {"lin_ave", "ang_ave", "lin_rmse", "ang_rmse", "coverage", ...}, "back": {...}, ...};
// a part the estimate lacks is absent, not zero.
std::string to_json(const Report& r);

}  // namespace twist::eval
