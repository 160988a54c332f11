#include "twist/est/event_frontend.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "solve_worker.h"
#include "twist/error.h"
#include "twist/frames.h"

namespace twist::est {

namespace {

// The calibration check runs before the members that depend on it are built.
const CameraCalibration& checked(const CameraCalibration& c, const EventFrontEndOptions& o) {
  o.validate();
  if (!c.T_B_S.q.coeffs().allFinite() || !c.T_B_S.t.allFinite() ||
      std::abs(c.T_B_S.q.norm() - 1.0) > 1e-6) {
    throw InputError("camera calibration", "T_B_S", "extrinsic is not finite or not a unit quaternion");
  }
  return c;
}

}  // namespace

EventFrontEnd::EventFrontEnd(const CameraCalibration& camera, const EventFrontEndOptions& options)
    : opt_(options),
      camera_(checked(camera, options)),
      table_(camera_),
      sae_(camera.width, camera.height, options.sae),
      R_BC_(camera.T_B_S.q.normalized().toRotationMatrix()),
      t_BC_(camera.T_B_S.t),
      offset_ns_(camera.time_offset_ns),
      period_ns_(std::max<TimeNs>(1, s_to_ns(1.0 / options.output_rate_hz))),
      patches_x_((camera.width + options.patch_size_px - 1) / options.patch_size_px),
      delay_ns_(options.fit_delay_ns),
      T_B_C_(camera.T_B_S) {
  // A window's job is about 100 kB: 64 of them bound the memory of a solve thread behind.
  if (opt_.solve_thread)
    worker_ = std::make_unique<detail::SolveWorker<SolveJob>>([this](SolveJob& j) { run_solve(j); }, 64);
}

EventFrontEnd::~EventFrontEnd() = default;

void EventFrontEnd::sync() const {
  if (worker_) worker_->wait();
}

void EventFrontEnd::set_linear_velocity(TimeNs t, const Vec3& v_B) {
  if (!v_B.allFinite()) throw InputError("linear velocity", std::to_string(t), "not finite");
  if (!v_B_ || t >= v_B_->first) v_B_ = std::make_pair(t, v_B);
}

// v_C = R_BC^T (v_B + w_B x t_BC) from the latest v_B if it is recent enough (w_B the latest
// estimate, zero before the first), else v_C = 0: rotation only.
Vec3 EventFrontEnd::camera_velocity(TimeNs t_body, const std::optional<std::pair<TimeNs, Vec3>>& v_B) const {
  if (!v_B || std::abs(ns_to_s(t_body - v_B->first)) > opt_.velocity_timeout_ns / 1e9) return Vec3::Zero();
  const Vec3 w = w_B_ ? *w_B_ : Vec3::Zero();
  return sensor_velocity(R_BC_, t_BC_, v_B->second, w);
}

void EventFrontEnd::add_events(const Event* ev, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) {
    const Event& e = ev[i];
    if (flushed_) {
      throw InputError("events", "event " + std::to_string(stats_.events),
                       "added after flush() ended the stream");
    }
    if (e.x >= camera_.width() || e.y >= camera_.height()) {
      std::ostringstream s;
      s << "pixel (" << e.x << ", " << e.y << ") outside the " << camera_.width() << " x "
        << camera_.height() << " sensor";
      throw InputError("events", "event " + std::to_string(stats_.events), s.str());
    }
    if (!started_) {
      started_ = true;
      // Slices on a fixed grid of the period, so that runs over a stream cut differently agree.
      Slice first;
      first.start = e.t - ((e.t % period_ns_) + period_ns_) % period_ns_;
      slices_.push_back(std::move(first));
      last_t_ = e.t;
      next_ready_ = slices_.back().start + period_ns_ + delay_ns_;
    }
    if (e.t < last_t_) {
      std::ostringstream s;
      s << "time goes back (" << e.t << " ns after " << last_t_ << " ns)";
      throw InputError("events", "event " + std::to_string(stats_.events), s.str());
    }
    last_t_ = e.t;
    if (e.t >= slices_.back().start + period_ns_) {
      // The next slice's stride from this one's event count spreads the budget over it.
      const std::uint64_t budget = static_cast<std::uint64_t>(opt_.fits_per_slice);
      stride_ = std::max<std::uint64_t>(1, (slices_.back().events + budget - 1) / budget);
      since_fit_ = stride_ - 1;  // the first event of the next slice is a candidate
      slice_attempts_ = 0;
      Slice next;
      // A gap skips its empty slices at once.
      next.start = slices_.back().start + ((e.t - slices_.back().start) / period_ns_) * period_ns_;
      slices_.push_back(std::move(next));
      // All older slices solved: this one is the next to become ready.
      if (next_ready_ == std::numeric_limits<TimeNs>::max())
        next_ready_ = slices_.back().start + period_ns_ + delay_ns_;
    }
    ++stats_.events;
    ++slices_.back().events;
    // Budget: every stride-th event the SAE records, at most fits_per_slice per slice.
    if (sae_.add(e) && ++since_fit_ >= stride_ && slice_attempts_ < opt_.fits_per_slice) {
      since_fit_ = 0;
      ++slice_attempts_;
      pending_.push_back(e);
    }
    fit_pending(e.t, false);
    // The oldest unsolved slice becomes ready fit_delay_ns after its end: look only then.
    if (e.t >= next_ready_) solve_ready(e.t, false);
  }
}

void EventFrontEnd::fit_pending(TimeNs now, bool all) {
  while (!pending_.empty() && (all || pending_.front().t + delay_ns_ <= now)) {
    const Event e = pending_.front();
    pending_.pop_front();
    ++stats_.fits_attempted;
    FitStatus why = FitStatus::kOk;
    const auto f = fit_normal_flow(sae_, e, opt_.plane, &why);
    if (!f || !table_.valid(e.x, e.y)) {
      ++stats_.fit_failures[static_cast<int>(f ? FitStatus::kOutside : why)];
      continue;
    }
    ++stats_.fits_ok;
    const int patch = e.x / opt_.patch_size_px + patches_x_ * (e.y / opt_.patch_size_px);
    // The flow belongs to the slice of its event (the newest slices are at the back).
    for (auto it = slices_.rbegin(); it != slices_.rend(); ++it) {
      if (it->start <= e.t) {
        it->flows.push_back(to_measurement(*f, e, table_, patch));
        it->g_px.push_back(f->g.norm());
        break;
      }
    }
  }
}

// A slice is ready once every event chosen in it has been fitted: fit_delay_ns after its end.
void EventFrontEnd::solve_ready(TimeNs now, bool all) {
  std::size_t first_unsolved = 0;
  for (std::size_t i = 0; i < slices_.size(); ++i) {
    Slice& s = slices_[i];
    if (s.solved) {
      first_unsolved = i + 1;
      continue;
    }
    const bool complete = i + 1 < slices_.size() || all;
    if (!complete || (!all && now < s.start + period_ns_ + delay_ns_)) break;
    solve(i);
    s.solved = true;
    first_unsolved = i + 1;
  }
  next_ready_ = std::numeric_limits<TimeNs>::max();
  for (const Slice& s : slices_) {
    if (!s.solved) {
      next_ready_ = s.start + period_ns_ + delay_ns_;
      break;
    }
  }
  // Keep the solved slices the next window still needs.
  const std::size_t keep = static_cast<std::size_t>(opt_.solve_slices - 1);
  while (first_unsolved > keep && !slices_.empty()) {
    slices_.pop_front();
    --first_unsolved;
  }
}

void EventFrontEnd::adapt_times(std::vector<double>& g_px) {
  if (g_px.size() < 20) return;  // too few fits to know the speed: keep the last times
  // The lower quartile of |g|: edges across the flow cross a pixel in 1 / |flow|; edges at an
  // angle look slower (normal speed |flow| cos), and the median would overstate the time.
  auto q = g_px.begin() + static_cast<std::ptrdiff_t>(g_px.size() / 4);
  std::nth_element(g_px.begin(), q, g_px.end());
  const double per_px = *q;  // s per pixel of edge travel
  if (opt_.fit_delay_px > 0)
    delay_ns_ = s_to_ns(std::min(opt_.fit_delay_px * per_px, opt_.max_fit_delay_ns / 1e9));
  if (opt_.refractory_px > 0)
    sae_.set_refractory_ns(s_to_ns(std::min(opt_.refractory_px * per_px, opt_.max_refractory_ns / 1e9)));
}

void EventFrontEnd::solve(std::size_t index) {
  Slice& s = slices_[index];
  adapt_times(s.g_px);
  if (s.events == 0) return;
  ++stats_.slices;
  const std::size_t first =
      index + 1 >= static_cast<std::size_t>(opt_.solve_slices) ? index + 1 - opt_.solve_slices : 0;
  // Inline, one job is reused: its buffer and solve_flows_ trade places, so nothing is allocated.
  SolveJob fresh;
  SolveJob& job = worker_ ? fresh : inline_job_;
  job.flows.clear();
  job.events = 0;
  for (std::size_t j = first; j <= index; ++j)
    job.flows.insert(job.flows.end(), slices_[j].flows.begin(), slices_[j].flows.end());
  job.t_mid = (slices_[first].start + s.start + period_ns_) / 2 + offset_ns_;
  for (std::size_t j = first; j <= index; ++j) job.events += static_cast<double>(slices_[j].events);
  job.seconds = ns_to_s(static_cast<TimeNs>(index - first + 1) * period_ns_);
  job.v_B = v_B_;
  if (worker_) {
    worker_->push(std::move(job));
  } else {
    run_solve(job);
  }
}

void EventFrontEnd::run_solve(SolveJob& job) {
  solve_flows_.swap(job.flows);
  const TimeNs t_mid = job.t_mid;
  const double window_events = job.events, window_s = job.seconds;
  const Vec3 v_C = camera_velocity(t_mid, job.v_B);
  Vec3 w_C_prev;
  const Vec3* w_init = nullptr;
  if (opt_.warm_start && w_B_) {
    w_C_prev = R_BC_.transpose() * *w_B_;
    w_init = &w_C_prev;
  }
  // The warm start alone starts the solve while it scores like the previous solve did, with a
  // full LMedS search at least every ransac_search_every solves (a warm start locked on a wrong
  // w would score like itself forever).
  const bool search = ++solves_since_search_ >= opt_.solver.ransac_search_every;
  const double prev_score = search ? nan() : score_;
  last_ = opt_.route == EventFrontEndOptions::Route::kEpipolar
              ? solve_rotation_epipolar(solve_flows_.data(), solve_flows_.size(), v_C, opt_.solver)
              : solve_rotation_normal_flow(solve_flows_.data(), solve_flows_.size(), v_C,
                                           opt_.solver, w_init, prev_score);
  if (last_.searched) solves_since_search_ = 0;
  score_ = last_.ok ? last_.score : nan();
  if (!last_.ok) {
    stats_.last_refusal = last_.reason;
    quiet(t_mid, window_events, window_s);
    return;
  }
  // The view's events per radian, from solves fast enough that noise is a small part of them.
  const double rate = last_.w.norm();
  if (rate >= opt_.still.texture_rate) {
    texture_k_.push_back(window_events / window_s / rate);
    while (texture_k_.size() > static_cast<std::size_t>(opt_.still.texture_solves)) texture_k_.pop_front();
  }
  slow_ = rate < opt_.still.entry_rate;
  if (w_init && !last_.searched) ++stats_.warm_starts_kept;
  ++stats_.estimates;
  VectorEstimate est;
  est.t = t_mid;
  est.value = R_BC_ * last_.w;
  const double scale = opt_.consistency_scale ? consistency({t_mid, last_.w, last_.cov}) : 1.0;
  stats_.covariance_scale = scale;
  est.cov = scale * (R_BC_ * last_.cov * R_BC_.transpose());
  w_B_ = est.value;
  if (waiting_.empty()) {
    out_.push_back(est);
    return;
  }
  // A quiet run came before the first texture (a start at rest): its estimates wait for the
  // verdict of the first entry_solves solves, which are held back meanwhile (output in time order).
  held_.push_back(est);
  held_rates_.push_back(rate - 3.0 * std::sqrt(est.cov.trace()));  // the slowest |w| it admits
  if (held_.size() >= static_cast<std::size_t>(opt_.still.entry_solves)) decide_start();
}

// The quiet run before the first texture is still if the motion began slowly: the median of
// |w| - 3 sigma over the first solves after it is below entry_rate. The first solves of a motion
// that starts from rest see few flows (their sigma is large) and one can be an outlier; the
// median of several, each taken at the slowest rate its covariance admits, is what they say
// together. Then the quiet slices are written with the bound, before the held solves.
void EventFrontEnd::decide_start() {
  if (!held_rates_.empty() && !texture_k_.empty()) {
    std::vector<double> r = held_rates_;
    std::nth_element(r.begin(), r.begin() + static_cast<std::ptrdiff_t>(r.size() / 2), r.end());
    if (r[r.size() / 2] < opt_.still.entry_rate)
      for (const Quiet& q : waiting_) write_still(q.t, q.n, q.T);
  }
  waiting_.clear();
  for (const VectorEstimate& e : held_) out_.push_back(e);
  if (!held_.empty()) w_B_ = held_.back().value;
  held_.clear();
  held_rates_.clear();
}

void EventFrontEnd::quiet(TimeNs t, double n, double T) {
  if (!held_.empty()) decide_start();  // the verdict cannot wait past a later slice
  if (!opt_.still.enabled || !slow_) return;
  if (texture_k_.empty()) {
    waiting_.push_back({t, n, T});
    while (waiting_.size() > static_cast<std::size_t>(opt_.still.backfill_slices)) waiting_.pop_front();
    return;
  }
  write_still(t, n, T);
}

// sigma = max(min_sigma, safety (n + 3 sqrt(n) + 3) / (K T)), K the smallest events-per-radian
// rate of the recent textured solves (the least texture seen lately: the most conservative bound).
void EventFrontEnd::write_still(TimeNs t, double n, double T) {
  const double k = *std::min_element(texture_k_.begin(), texture_k_.end());
  const double sigma = std::max(opt_.still.min_sigma, opt_.still.safety * (n + 3.0 * std::sqrt(n) + 3.0) / (k * T));
  if (!(sigma < opt_.still.entry_rate)) return;  // too many events to rule out motion
  VectorEstimate est;
  est.t = t;
  est.value = Vec3::Zero();
  est.cov = Mat3::Identity() * (sigma * sigma);
  w_B_ = est.value;
  out_.push_back(est);
  ++stats_.still_estimates;
}

// The running scale lambda of the header: z = d^T S^-1 d / 3 from the second difference of
// solves L slices apart (disjoint flows), lambda += a (min(z, 10 lambda) - lambda) with
// a = period / tau (one update per solve). Returns max(1, lambda).
double EventFrontEnd::consistency(const VectorEstimate& now) {
  const std::size_t L = static_cast<std::size_t>(opt_.solve_slices);
  const TimeNs step = static_cast<TimeNs>(L) * period_ns_;
  // The solves L and 2 L slices back (disjoint windows), when the front-end made them.
  const VectorEstimate* back[2] = {nullptr, nullptr};
  for (const VectorEstimate& r : recent_) {
    if (r.t == now.t - step) back[0] = &r;
    if (r.t == now.t - 2 * step) back[1] = &r;
  }
  if (back[0] && back[1]) {
    const Vec3 d = now.value - 2.0 * back[0]->value + back[1]->value;
    const Mat3 S = now.cov + 4.0 * back[0]->cov + back[1]->cov;
    const Eigen::LDLT<Mat3> ldlt(S);
    if (ldlt.info() == Eigen::Success && ldlt.isPositive()) {
      const double z = d.dot(ldlt.solve(d)) / 3.0;
      if (std::isfinite(z)) {
        // One update per solve, each of them a period apart.
        const double a = std::min(1.0, ns_to_s(period_ns_) / (opt_.consistency_time_constant_ns / 1e9));
        lambda_ += a * (std::min(z, 10.0 * lambda_) - lambda_);
      }
    }
  }
  recent_.push_back(now);
  while (!recent_.empty() && recent_.front().t < now.t - 2 * step) recent_.pop_front();
  return std::max(1.0, lambda_);
}

void EventFrontEnd::flush() {
  if (flushed_) return;
  flushed_ = true;
  // Events whose neighbours ahead never came (the stream ended within half their delay, before
  // the edge moved a pixel on) would give truncated, biased fits: they are dropped, not fitted.
  fit_pending(last_t_ + delay_ns_ / 2, false);
  stats_.fits_dropped_at_end += pending_.size();
  pending_.clear();
  solve_ready(last_t_, true);
  sync();
  if (!held_.empty()) decide_start();
}

std::size_t EventFrontEnd::buffered() const {
  sync();  // the jobs queued hold flows too
  std::size_t n = pending_.size();
  for (const auto& s : slices_) n += s.flows.size();
  return n;
}

std::vector<VectorEstimate> EventFrontEnd::take_estimates() {
  sync();
  std::vector<VectorEstimate> r;
  r.swap(out_);
  return r;
}

}  // namespace twist::est
