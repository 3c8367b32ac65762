// A small fixed pool of worker threads. run(n, fn) calls fn(0) .. fn(n-1)
// once each, on the calling thread and the workers, and returns when all
// have finished. Workers live as long as the pool: nothing is allocated per
// call. One run() at a time (the Renderer that owns the pool serialises).
#pragma once

#include <condition_variable>
#include <type_traits>
#include <mutex>
#include <thread>
#include <vector>

namespace catmull::detail {

class ThreadPool {
 public:
  ThreadPool() = default;
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  // Makes sure `threads - 1` workers exist (the caller is the last thread).
  void ensure(int threads);

  // fn(k) for k in [0, n); n <= threads given to ensure(). `fn` is called
  // through a plain pointer: nothing is allocated per call.
  template <class Fn>
  void run(int n, Fn&& fn) {
    using F = std::remove_reference_t<Fn>;
    run_job(n, Job{[](void* f, int k) { (*static_cast<F*>(f))(k); }, const_cast<void*>(static_cast<const void*>(&fn))});
  }

 private:
  struct Job {
    void (*call)(void*, int) = nullptr;
    void* fn = nullptr;
    void operator()(int k) const { call(fn, k); }
  };
  void run_job(int n, Job job);
  void worker_main(int index);

  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable start_cv_, done_cv_;
  Job job_;
  int job_count_ = 0;
  int pending_ = 0;
  unsigned generation_ = 0;
  bool stop_ = false;
};

}  // namespace catmull::detail
