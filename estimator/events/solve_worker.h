// A second thread for the event front-end's solves (EventFrontEndOptions::solve_thread).
//
// The front-end's two halves meet at the hand-off of one window: the SAE and the plane fits
// (event time, this thread) make the window's flows; the solve, the still-phase logic and the
// consistency scale (the other thread) turn them into an estimate. The jobs run one at a time
// in hand-off order, and everything a solve reads from the first half is copied into its job at
// the moment the inline path would have solved it, so the estimates are the same, bit for bit.
// Whoever reads what the solves wrote calls wait() first.
#pragma once

#include <condition_variable>
#include <cstddef>
#include <deque>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>

namespace twist::est::detail {

template <class Job>
class SolveWorker {
 public:
  // run(job) is called on the worker thread, jobs in order; at most `max_queued` wait.
  SolveWorker(std::function<void(Job&)> run, std::size_t max_queued)
      : run_(std::move(run)), max_queued_(max_queued > 0 ? max_queued : 1), thread_([this] { loop(); }) {}
  // Jobs not started are dropped (the owner is going away, e.g. unwinding from an error).
  ~SolveWorker() {
    {
      std::lock_guard<std::mutex> l(m_);
      stop_ = true;
      queue_.clear();
    }
    cv_.notify_all();
    thread_.join();
  }
  SolveWorker(const SolveWorker&) = delete;
  SolveWorker& operator=(const SolveWorker&) = delete;

  // Queues a job; blocks while max_queued jobs wait (bounds memory when the solves are slower).
  void push(Job job) {
    std::unique_lock<std::mutex> l(m_);
    cv_.wait(l, [&] { return queue_.size() < max_queued_ || error_; });
    if (error_) rethrow(l);
    queue_.push_back(std::move(job));
    l.unlock();
    cv_.notify_all();
  }

  // Returns once every queued job has run; rethrows the first job's exception.
  void wait() {
    std::unique_lock<std::mutex> l(m_);
    cv_.wait(l, [&] { return (queue_.empty() && !busy_) || error_; });
    if (error_) rethrow(l);
  }

 private:
  void loop() {
    std::unique_lock<std::mutex> l(m_);
    for (;;) {
      cv_.wait(l, [&] { return stop_ || !queue_.empty(); });
      if (queue_.empty()) return;  // stop_, nothing left
      Job job = std::move(queue_.front());
      queue_.pop_front();
      busy_ = true;
      l.unlock();
      cv_.notify_all();  // room in the queue
      std::exception_ptr e;
      try {
        run_(job);
      } catch (...) {
        e = std::current_exception();
      }
      l.lock();
      busy_ = false;
      if (e && !error_) {
        error_ = e;
        queue_.clear();  // the state the later jobs would build on is gone
      }
      cv_.notify_all();
    }
  }

  // The error stays: every later push and wait rethrows it (the solves' state is lost).
  [[noreturn]] void rethrow(std::unique_lock<std::mutex>& l) {
    std::exception_ptr e = error_;
    l.unlock();
    std::rethrow_exception(e);
  }

  std::function<void(Job&)> run_;
  const std::size_t max_queued_;
  std::mutex m_;
  std::condition_variable cv_;
  std::deque<Job> queue_;
  bool busy_ = false;
  bool stop_ = false;
  std::exception_ptr error_;
  std::thread thread_;  // last: it starts once the members above exist
};

}  // namespace twist::est::detail
