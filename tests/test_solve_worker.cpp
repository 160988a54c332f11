// LIBS: twist_events
// LABELS: unit
// The event front-end's solve thread (estimator/events/solve_worker.h): jobs run in order, one
// at a time, wait() returns only when all have run, a bounded queue blocks the producer, and a
// job's exception comes back to the owner at the next wait() or push() instead of being lost.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <stdexcept>
#include <thread>
#include <vector>

#include "../estimator/events/solve_worker.h"

using twist::est::detail::SolveWorker;

TEST(SolveWorker, RunsEveryJobInOrderBeforeWaitReturns) {
  std::vector<int> seen;  // written by the worker only, read after wait()
  SolveWorker<int> w([&](int& j) { seen.push_back(j); }, 4);
  for (int i = 0; i < 1000; ++i) w.push(i);
  w.wait();
  ASSERT_EQ(seen.size(), 1000u);
  for (int i = 0; i < 1000; ++i) EXPECT_EQ(seen[static_cast<std::size_t>(i)], i);
  w.wait();  // idle: returns at once
}

TEST(SolveWorker, BoundedQueueBlocksTheProducer) {
  std::atomic<bool> release{false};
  std::atomic<int> done{0};
  SolveWorker<int> w(
      [&](int&) {
        while (!release) std::this_thread::sleep_for(std::chrono::milliseconds(1));
        ++done;
      },
      2);
  std::atomic<int> pushed{0};
  std::thread producer([&] {
    for (int i = 0; i < 6; ++i) {
      w.push(i);
      ++pushed;
    }
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  // One job runs and two wait: the fourth push blocks until the worker moves on.
  EXPECT_LE(pushed.load(), 3);
  release = true;
  producer.join();
  w.wait();
  EXPECT_EQ(done.load(), 6);
}

TEST(SolveWorker, AJobsExceptionReachesTheOwner) {
  int ran = 0;
  SolveWorker<int> w(
      [&](int& j) {
        if (j == 3) throw std::runtime_error("job 3 failed");
        ++ran;
      },
      64);
  for (int i = 0; i < 10; ++i) {
    try {
      w.push(i);
    } catch (const std::runtime_error&) {
      break;  // a push after the failure may report it already
    }
  }
  try {
    w.wait();
    FAIL() << "wait() returned after a failed job";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "job 3 failed");
  }
  EXPECT_EQ(ran, 3);  // the jobs after the failure were dropped, not run on a broken state
  EXPECT_THROW(w.wait(), std::runtime_error);  // and it stays reported
  EXPECT_THROW(w.push(11), std::runtime_error);
}
