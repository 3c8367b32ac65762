// ThreadPool: run(n, fn) calls each fn(k) exactly once and returns after
// all of them, whether its workers are still spinning from the last run()
// or asleep (then the caller takes the parts they have not started), and
// a pool grown between runs gives its new workers only the runs that come
// after.
#include <gtest/gtest.h>

#include <array>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <mutex>
#include <thread>
#include <vector>

#include "threading/pool.h"

namespace catmull::detail {
namespace {

constexpr int kMaxThreads = 6;

// A pool that loses a wake-up hangs its caller: each test runs under a
// watchdog that ends the program with an error after a minute (each takes
// well under a second), so that ctest reports a failure, not a hang.
class Watchdog {
 public:
  Watchdog() : thread_([this] {
      std::unique_lock<std::mutex> lock(mutex_);
      if (!cv_.wait_for(lock, std::chrono::seconds(60), [this] { return done_; })) {
        std::fprintf(stderr, "thread_pool_test: a run() did not return within 60 s (a lost wake-up?)\n");
        std::_Exit(1);
      }
    }) {}
  ~Watchdog() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      done_ = true;
    }
    cv_.notify_one();
    thread_.join();
  }

 private:
  std::mutex mutex_;
  std::condition_variable cv_;
  bool done_ = false;
  std::thread thread_;
};

// fn(k) for one run: counts each k's calls, and writes a plain (non-atomic)
// slot that the caller reads after run() returns.
struct Counts {
  std::array<std::atomic<int>, kMaxThreads> calls{};
  std::array<int, kMaxThreads> value{};
};

void run_and_check(ThreadPool& pool, int n, int round) {
  Counts c;
  pool.run(n, [&](int k) {
    ASSERT_GE(k, 0);
    ASSERT_LT(k, n);
    c.calls[size_t(k)].fetch_add(1);
    c.value[size_t(k)] = round * 100 + k;
  });
  for (int k = 0; k < kMaxThreads; ++k) {
    EXPECT_EQ(c.calls[size_t(k)].load(), k < n ? 1 : 0) << "k " << k << " n " << n << " round " << round;
    if (k < n) {
      EXPECT_EQ(c.value[size_t(k)], round * 100 + k) << "k " << k << " round " << round;
    }
  }
}

TEST(ThreadPool, BackToBackRunsCallEachIndexOnce) {
  Watchdog watchdog;
  // Runs in quick succession: the workers take them while still spinning.
  ThreadPool pool;
  pool.ensure(4);
  for (int round = 0; round < 3000; ++round) run_and_check(pool, 1 + round % 4, round);
}

TEST(ThreadPool, RunsAfterTheWorkersSleptCallEachIndexOnce) {
  Watchdog watchdog;
  // Gaps longer than the spin: every run wakes sleeping workers (and the
  // caller, waiting for a worker that sleeps in its fn, sleeps too).
  ThreadPool pool;
  pool.ensure(3);
  for (int round = 0; round < 12; ++round) {
    std::this_thread::sleep_for(ThreadPool::kSpin * 4);
    Counts c;
    pool.run(3, [&](int k) {
      if (k == 2) std::this_thread::sleep_for(ThreadPool::kSpin * 3);
      c.calls[size_t(k)].fetch_add(1);
      c.value[size_t(k)] = round;
    });
    for (int k = 0; k < 3; ++k) {
      EXPECT_EQ(c.calls[size_t(k)].load(), 1) << "k " << k << " round " << round;
      EXPECT_EQ(c.value[size_t(k)], round) << "k " << k << " round " << round;
    }
  }
}

TEST(ThreadPool, TheCallerTakesThePartsOfWorkersStillAsleep) {
  Watchdog watchdog;
  // After a gap the workers sleep; the caller's own part is empty, so it
  // is done long before a worker's wake-up (microseconds at best) and runs
  // the other parts itself instead of waiting. Each part still runs once,
  // and the late workers find nothing to do (the next runs check that).
  ThreadPool pool;
  pool.ensure(3);
  int caller_took = 0;
  for (int round = 0; round < 20; ++round) {
    std::this_thread::sleep_for(ThreadPool::kSpin * 4);
    Counts c;
    std::array<std::thread::id, 3> ran_on{};
    pool.run(3, [&](int k) {
      c.calls[size_t(k)].fetch_add(1);
      ran_on[size_t(k)] = std::this_thread::get_id();
    });
    for (int k = 0; k < 3; ++k) EXPECT_EQ(c.calls[size_t(k)].load(), 1) << "k " << k << " round " << round;
    EXPECT_EQ(ran_on[0], std::this_thread::get_id());
    caller_took += ran_on[1] == std::this_thread::get_id() || ran_on[2] == std::this_thread::get_id();
    run_and_check(pool, 3, round);  // (straight after: the late workers' wake-ups)
  }
  EXPECT_GT(caller_took, 0) << "the caller never ran a sleeping worker's part";
}

TEST(ThreadPool, WorkersAddedBetweenRunsTakeOnlyLaterRuns) {
  Watchdog watchdog;
  ThreadPool pool;
  int round = 0;
  for (int threads = 1; threads <= kMaxThreads; ++threads) {
    // ensure() alone, then runs of the old and the new size, at once and
    // after a sleep: a new worker must not rerun the last run's job.
    pool.ensure(threads);
    run_and_check(pool, std::max(1, threads - 1), round++);
    run_and_check(pool, threads, round++);
    std::this_thread::sleep_for(ThreadPool::kSpin * 2);
    run_and_check(pool, threads, round++);
  }
  // Growing inside run() (run's own ensure), straight after another run.
  ThreadPool grown;
  for (int n = 1; n <= kMaxThreads; ++n) run_and_check(grown, n, round++);
}

TEST(ThreadPool, DestroysWhileWorkersSpinOrSleep) {
  Watchdog watchdog;
  for (int sleeping = 0; sleeping < 2; ++sleeping) {
    for (int i = 0; i < 20; ++i) {
      ThreadPool pool;
      std::atomic<int> calls{0};
      pool.run(3, [&](int) { calls.fetch_add(1); });
      EXPECT_EQ(calls.load(), 3);
      if (sleeping) std::this_thread::sleep_for(ThreadPool::kSpin * 2);
    }  // (the destructor joins the workers: a hang here never ends the test)
  }
}

}  // namespace
}  // namespace catmull::detail
