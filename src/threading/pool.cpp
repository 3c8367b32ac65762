#include "threading/pool.h"

namespace catmull::detail {

ThreadPool::~ThreadPool() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  start_cv_.notify_all();
  for (std::thread& t : workers_) t.join();
}

void ThreadPool::ensure(int threads) {
  while (int(workers_.size()) < threads - 1) {
    const int index = int(workers_.size()) + 1;  // job index 0 is the caller's
    workers_.emplace_back([this, index] { worker_main(index); });
  }
}

void ThreadPool::worker_main(int index) {
  unsigned seen = 0;
  for (;;) {
    Job job;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      start_cv_.wait(lock, [&] { return stop_ || generation_ != seen; });
      if (stop_) return;
      seen = generation_;
      if (index >= job_count_) continue;
      job = job_;
    }
    job(index);
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (--pending_ == 0) done_cv_.notify_one();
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
    pending_ = n - 1;
    ++generation_;
  }
  start_cv_.notify_all();
  fn(0);
  std::unique_lock<std::mutex> lock(mutex_);
  done_cv_.wait(lock, [&] { return pending_ == 0; });
}

}  // namespace catmull::detail
