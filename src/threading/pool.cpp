#include "threading/pool.h"

#if defined(__SSE2__)
#include <immintrin.h>
#endif

namespace catmull::detail {

namespace {

inline void cpu_relax() {
#if defined(__SSE2__)
  _mm_pause();
#endif
}

// Spins until done() or ThreadPool::kSpin has passed; true if done() came.
// Every 64 rounds (a pause is 10 to 140 cycles) it reads the clock and
// yields, so that with more threads than cores a spinning one gives its
// core to one that has work.
template <class Done>
bool spin_until(Done&& done) {
  const auto until = std::chrono::steady_clock::now() + ThreadPool::kSpin;
  for (unsigned i = 1;; ++i) {
    if (done()) return true;
    cpu_relax();
    if (i % 64 == 0) {
      if (std::chrono::steady_clock::now() >= until) return done();
      std::this_thread::yield();
    }
  }
}

}  // namespace

ThreadPool::~ThreadPool() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_.store(true);
  }
  start_cv_.notify_all();
  for (const std::unique_ptr<Worker>& w : workers_) w->thread.join();
}

bool ThreadPool::claim(Worker& w, uint64_t g) {
  uint64_t prev = w.claimed.load();
  while (prev < g)
    if (w.claimed.compare_exchange_weak(prev, g)) return true;
  return false;
}

void ThreadPool::ensure(int threads) {
  while (int(workers_.size()) < threads - 1) {
    const int index = int(workers_.size()) + 1;  // job index 0 is the caller's
    Worker& w = *workers_.emplace_back(std::make_unique<Worker>());
    w.claimed.store(generation_.load());
    // (It waits for the generation after this one: the next run().)
    w.thread = std::thread([this, &w, index, seen = generation_.load()] { worker_main(w, index, seen); });
  }
}

void ThreadPool::worker_main(Worker& self, int index, uint64_t seen) {
  for (;;) {
    spin_until([&] { return stop_.load(std::memory_order_relaxed) ||
                            generation_.load(std::memory_order_relaxed) != seen; });
    Job job;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      start_cv_.wait(lock, [&] { return stop_.load() || generation_.load() != seen; });
      if (stop_.load()) return;
      seen = generation_.load();
      if (index >= job_count_) continue;
      job = job_;
    }
    if (!claim(self, seen)) continue;  // the caller took it
    job(index);
    if (pending_.fetch_sub(1) == 1) {
      // The last one: wake the caller if it sleeps (under the lock, so that
      // a caller between its test and its wait cannot miss it).
      std::lock_guard<std::mutex> lock(mutex_);
      done_cv_.notify_one();
    }
  }
}

void ThreadPool::run_job(int n, Job fn) {
  ensure(n);
  if (n <= 1) {
    for (int k = 0; k < n; ++k) fn(k);
    return;
  }
  {
    std::lock_guard<std::mutex> lock(mutex_);
    job_ = fn;
    job_count_ = n;
    pending_.store(n - 1);
    generation_.fetch_add(1);
  }
  const uint64_t g = generation_.load();  // (only this thread changes it)
  start_cv_.notify_all();
  fn(0);
  // The parts no worker has started: here, at once, rather than after the
  // worker's wake-up.
  for (int k = 1; k < n; ++k) {
    if (claim(*workers_[size_t(k - 1)], g)) {
      fn(k);
      pending_.fetch_sub(1);
    }
  }
  if (spin_until([&] { return pending_.load() == 0; })) return;
  std::unique_lock<std::mutex> lock(mutex_);
  done_cv_.wait(lock, [&] { return pending_.load() == 0; });
}

}  // namespace catmull::detail
