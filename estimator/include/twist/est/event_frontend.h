// The streaming event front-end (DESIGN 2.2): events in time order -> SAE -> robust plane fits
// (a bounded number per time slice) -> normal flows in normalised coordinates -> w_C per slice
// -> w_B = R_BC w_C with covariance R_BC cov R_BC^T, at the output rate.
//
// Fits are delayed by fit_delay_ns: fitted on arrival, an event sees only the neighbours that
// fired before it, so those along the edge are kept only when early; that truncation makes the
// surface too flat (normal speed, hence |w|, too large). Waiting until the edge has passed gives
// the fit neighbours on both sides. A slice is solved once its last event is fit_delay_ns old.
// The SAE keeps an edge's onset: a pixel's events within the refractory period are dropped,
// so that a surface is not made flatter by the trailing events of the same edge. Both times
// scale with the time an edge takes to cross a pixel, the lower quartile of |g| in the latest
// slice:  delay = fit_delay_px |g|_q25,  refractory = refractory_px |g|_q25  (clamped).
//
// With a radar, set_linear_velocity() gives v_B; the camera's own velocity carries the lever
// arm: v_C = R_BC^T (v_B + w_B x t_BC) with w_B the latest estimate. Without one (or when the
// latest velocity is older than velocity_timeout_ns) v_C = 0: rotation only (a camera mounted
// off the body's origin then also sees the flow of its own w_B x t_BC, unmodelled).
// Covariance: the solver's (model noise, sigma0, spatial jackknife) misses errors that all flows
// of a solve share (depth model, time-surface bias), and on rendered scenes it was 5-10 times too
// small in standard deviation (NEES 30-130 for 3). With consistency_scale, the front-end checks
// it against its own output: estimates L = solve_slices apart use disjoint flows, so for smooth
// motion the second difference d = w_k - 2 w_{k-L} + w_{k-2L} has covariance
// S = C_k + 4 C_{k-L} + C_{k-2L}; lambda is a running mean of d^T S^-1 d / 3 (each term capped at
// 10 lambda, so one wild solve cannot own it), and the covariances leave scaled by max(1, lambda).
// Motion that bends within 2 L slices inflates d too: the scale errs on the safe side.
// Memory is bounded: the SAE, the flows of solve_slices slices and the estimates not yet taken.
#pragma once

#include <deque>
#include <iosfwd>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "twist/calibration.h"
#include "twist/est/angular_velocity.h"
#include "twist/est/measurements.h"
#include "twist/camera.h"
#include "twist/est/normal_flow.h"
#include "twist/est/sae.h"
#include "twist/types.h"
#include "twist/io/options_fwd.h"


namespace twist::est {

// A view the front-end has seen texture in bounds |w| once it falls quiet (DESIGN 2.2, still
// phases). Through the view's texture the event rate grows with the rotation rate,
//   r(w) = r_0 + K |w|   (r_0 the sensor's noise floor, K events per radian of this view),
// and K is measured on the solves before the quiet: the view is the same, since it cannot
// change without events. A refused window with n events over T then bounds
//   |w| <= (n + 3 sqrt(n) + 3) / (K T)   (the Poisson upper limit; noise counted as motion, so
// it is conservative), and the front-end writes w = 0 with sigma = safety * bound on each axis.
// It does so only after a slow solve (the body slowing to rest, not a fast view turning to a
// blank sky, whose quiet tells nothing) and, at the start, for the quiet run just before the
// first textured solve if that solve is slow.
struct EventStillOptions {
  bool enabled = true;          // quiet windows of a view with known texture give w = 0
  double entry_rate = 1.0;      // rad/s: only after a solve slower than this; a bound above it is not written
  double texture_rate = 0.1;    // rad/s: solves at least this fast measure K (noise, about 0.1 M
                                // events/s in `realistic`, is then a small part of their events)
  int texture_solves = 64;      // K is the least of the last this many (the axis that fires least)
  double safety = 3.0;          // factor on the bound: K differs by axis (a roll about the optical
                                // axis fires about 2.5 times less per radian than a pan)
  double min_sigma = 0.005;     // rad/s: floor of sigma
  int backfill_slices = 500;    // the newest this many quiet slices before the first texture are written then
  int entry_solves = 3;         // a start at rest: the median of |w| - 3 sigma of this many first solves decides

  static const io::Fields<EventStillOptions>& fields();  // YAML keys, units, comments, checks
};

struct EventFrontEndOptions {
  enum class Route { kNormalFlow, kEpipolar };
  Route route = Route::kNormalFlow;  // "normal_flow" (general, default) or "epipolar" (paper)
  double output_rate_hz = 500.0;     // one estimate per slice of 1 / rate (s)
  int fits_per_slice = 1500;         // plane-fit budget per slice (attempts, bounds the cost)
  TimeNs fit_delay_ns = 4'000'000;    // fit delay until the edge speed is known, or always
  double fit_delay_px = 2.0;         // adaptive fit delay: edge travel (px) at the median speed; 0: fixed
  TimeNs max_fit_delay_ns = 50'000'000;  // upper clamp of the adaptive fit delay: 2 px at 40 px/s
  double refractory_px = 3.0;        // adaptive SAE refractory: edge travel (px); 0: sae.refractory_ns
  TimeNs max_refractory_ns = 30'000'000;  // upper clamp of the adaptive refractory period
  int patch_size_px = 60;            // square patches sharing one inverse depth / full flow: each
                                     // patch's depth costs one flow's information (a 10 px patch
                                     // rarely holds 2 flows of a slice), while a constant depth
                                     // over a larger one is only approximate. 10 s twins, TE back
                                     // rad/s for 30 / 45 / 60 / 90 px: dji1 0.048 / 0.032 / 0.029
                                     // / 0.027, road1 0.022 / 0.021 / 0.021 / 0.028
  int solve_slices = 3;              // slices of flows in each solve (a sliding window; the
                                     // pipeline gives the smoother 1 / solve_slices of each one's
                                     // information, since neighbours share their flows)
  TimeNs velocity_timeout_ns = 200'000'000;  // a linear velocity older than this is ignored (v = 0)
  bool warm_start = true;            // seed each solve's noise model with the previous w
  bool consistency_scale = true;     // scale covariances by the estimates' own consistency
  TimeNs consistency_time_constant_ns = 500'000'000;  // averaging time of that scale
  bool solve_thread = true;          // solves on a second thread (the same estimates, bit for bit;
                                     // false: one thread, e.g. for a core of its own)
  SaeOptions sae;                    // surface of active events
  PlaneFitOptions plane;             // local plane fit
  AngularSolveOptions solver;        // angular-velocity solve
  EventStillOptions still;           // a quiet view after slow motion: w = 0 with a bound

  static const io::Fields<EventFrontEndOptions>& fields();  // YAML keys, units, comments, checks
  // Reads the keys present over the defaults; InputError "file:line: events.key: problem".
  static EventFrontEndOptions from_yaml(const YAML::Node& node, const std::string& file = "options",
                          const std::string& path = "events");
  void print(std::ostream& os, int indent = 0) const;  // YAML with comments, read back the same
  void validate() const;  // throws InputError naming the field
};

struct EventFrontEndStats {
  std::uint64_t events = 0;
  std::uint64_t fits_attempted = 0;
  std::uint64_t fits_ok = 0;
  std::uint64_t fit_failures[7] = {0, 0, 0, 0, 0, 0, 0};  // by FitStatus
  std::uint64_t slices = 0;           // slices closed with events in them
  std::uint64_t estimates = 0;        // of them, solved
  std::uint64_t still_estimates = 0;  // w = 0 written for quiet windows (EventStillOptions)
  std::uint64_t warm_starts_kept = 0;  // of them, started from the warm start alone (no LMedS search)
  std::uint64_t fits_dropped_at_end = 0;  // chosen events the stream ended before fitting
  double covariance_scale = 1.0;      // the consistency scale applied to the latest estimate
  std::string last_refusal;           // the solver's latest reason for refusing a slice
};

namespace detail {
template <class Job>
class SolveWorker;
}

class EventFrontEnd {
 public:
  // Throws InputError for a bad calibration or bad options.
  explicit EventFrontEnd(const CameraCalibration& camera, const EventFrontEndOptions& options = {});
  ~EventFrontEnd();
  // The solve thread holds this object's address.
  EventFrontEnd(const EventFrontEnd&) = delete;
  EventFrontEnd& operator=(const EventFrontEnd&) = delete;

  // Events in time order (across calls too); throws InputError naming the event for one that
  // goes back in time or lies outside the sensor.
  void add_events(const Event* e, std::size_t n);
  void add_events(const std::vector<Event>& e) { add_events(e.data(), e.size()); }

  // Linear velocity of B (in B, body clock) from the radar or the smoother.
  void set_linear_velocity(TimeNs t, const Vec3& v_B);

  // Ends the stream: fits the waiting events and solves the slices left. Events added after
  // it are refused.
  void flush();

  // With options.solve_thread, the calls below wait for the solves handed off so far (and
  // rethrow the error of one that threw); add_events returns while they may still run.

  // Estimates of w_B (stamped on the body clock: camera stamp + time_offset_ns) since the
  // last call, oldest first.
  std::vector<VectorEstimate> take_estimates();

  const EventFrontEndStats& stats() const {
    sync();
    return stats_;
  }
  const EventFrontEndOptions& options() const { return opt_; }
  const CameraModel& camera() const { return camera_; }
  // The flows and the result of the latest solve (e.g. for a tightly coupled back-end).
  const std::vector<FlowMeasurement>& last_flows() const {
    sync();
    return solve_flows_;
  }
  const AngularSolveResult& last_result() const {
    sync();
    return last_;
  }
  // Flows and events held for slices not yet solved (what the memory bound is about).
  std::size_t buffered() const;

  // The smoother's measurements of this front-end's output.
  // An estimate as a loosely coupled measurement: w_C = R_BC^T w_B on the camera's clock. Each
  // flow enters solve_slices consecutive solves (a sliding window), so consecutive estimates
  // share their data: the measurement carries one solve_slices-th of the estimate's information,
  // cov_C = solve_slices R_BC^T cov_B R_BC.
  AngularVelocityMeasurement angular_measurement(const VectorEstimate& estimate) const;
  // Tightly coupled: the latest solve's inlier flows (flow_patches with its sigma0, at least 1)
  // that no earlier call handed over; empty when there was no solve since the last call. Only
  // the latest solve is seen, so call it after every output period of events at most.
  std::vector<NormalFlowPatchMeasurement> take_flow_patches();

 private:
  struct Slice {
    TimeNs start = 0;
    std::uint64_t events = 0;
    std::vector<FlowMeasurement> flows;
    std::vector<double> g_px;  // |g| (s/px) of its fits, for the adaptive times
    bool solved = false;
  };
  // What a solve takes from the fitting half, copied when the window is complete.
  struct SolveJob {
    TimeNs t_mid = 0;          // the window's middle (body clock)
    double events = 0;         // events in the window
    double seconds = 0;        // its length
    std::vector<FlowMeasurement> flows;
    std::optional<std::pair<TimeNs, Vec3>> v_B;  // the linear velocity known then
  };
  void fit_pending(TimeNs now, bool all);
  void solve_ready(TimeNs now, bool all);
  void solve(std::size_t index);     // hands the window ending at slice index to run_solve
  void run_solve(SolveJob& job);     // the solve and what follows from it (either thread)
  void sync() const;                 // waits for the solve thread (no-op without it)
  void adapt_times(std::vector<double>& g_px);
  // A refused window of n events over T seconds ending the slice stamped t (EventStillOptions).
  void quiet(TimeNs t, double n, double T);
  void write_still(TimeNs t, double n, double T);
  Vec3 camera_velocity(TimeNs t_body, const std::optional<std::pair<TimeNs, Vec3>>& v_B) const;

  EventFrontEndOptions opt_;
  CameraModel camera_;
  UndistortionTable table_;
  Sae sae_;
  Mat3 R_BC_;
  Vec3 t_BC_;
  TimeNs offset_ns_;
  TimeNs period_ns_;
  int patches_x_;

  TimeNs delay_ns_;

  bool started_ = false;
  bool flushed_ = false;
  TimeNs next_ready_ = 0;  // when the oldest unsolved slice becomes ready
  TimeNs last_t_ = 0;
  // Slices from the oldest one the next solve needs to the one receiving events.
  std::deque<Slice> slices_;
  int slice_attempts_ = 0;
  std::uint64_t stride_ = 1;
  std::uint64_t since_fit_ = 0;
  std::deque<Event> pending_;  // events chosen for a fit, waiting for fit_delay_ns
  std::vector<FlowMeasurement> solve_flows_;

  // The last 2 solve_slices + 1 solves (stamp, w_C, unscaled cov) and the running scale.
  std::deque<VectorEstimate> recent_;
  double lambda_ = 1.0;
  double consistency(const VectorEstimate& now);
  std::optional<Vec3> w_B_;  // latest estimate (lever arm, warm start)
  double score_ = std::numeric_limits<double>::quiet_NaN();  // its LMedS score (AngularSolveResult::score)
  int solves_since_search_ = 0;  // solves since the last full LMedS search
  // Still phases: K of the last textured solves (events / s per rad / s), whether the latest
  // solve was slow (true before the first), and the quiet windows before the first K.
  struct Quiet {
    TimeNs t;
    double n, T;
  };
  std::deque<double> texture_k_;
  bool slow_ = true;
  std::deque<Quiet> waiting_;
  std::vector<VectorEstimate> held_;  // the first solves after waiting_, until decide_start()
  std::vector<double> held_rates_;    // their |w| - 3 sigma
  void decide_start();
  std::optional<std::pair<TimeNs, Vec3>> v_B_;
  AngularSolveResult last_;
  std::vector<VectorEstimate> out_;
  EventFrontEndStats stats_;
  Pose T_B_C_;  // the calibration's extrinsic, handed to the smoother as it is
  std::uint64_t solves_handed_ = 0;  // take_flow_patches: solves seen and the newest flow handed
  TimeNs flows_handed_until_ = std::numeric_limits<TimeNs>::min();
  SolveJob inline_job_;  // the job of every solve without the thread
  // Last: it runs run_solve on the members above, so it is destroyed (joined) first.
  std::unique_ptr<detail::SolveWorker<SolveJob>> worker_;
};

// The normal flows of one front-end solve as the smoother's patch measurements: n = g / |g|,
// s = 1 / |g| and var(s) = sigma_scale^2 n^T cov_g n / |g|^4 (normalised coordinates), one per
// patch index. Only flows stamped after `after` (those a previous solve's window did not hand
// over already) and, with `inlier` (one flag per flow), the solve's inliers. sigma_scale is the
// solve's a-posteriori sigma0: the plane fits' covariances alone are too confident.
std::vector<NormalFlowPatchMeasurement> flow_patches(const std::vector<FlowMeasurement>& flows, const Pose& T_B_C,
                                                     const std::vector<std::uint8_t>* inlier = nullptr,
                                                     double sigma_scale = 1.0,
                                                     TimeNs after = std::numeric_limits<TimeNs>::min());

}  // namespace twist::est
