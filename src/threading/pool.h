// A small fixed pool of worker threads. run(n, fn) calls fn(0) .. fn(n-1)
// once each, on the calling thread and the workers, and returns when all
// have finished. Workers live as long as the pool: nothing is allocated per
// call. One run() at a time (the Renderer that owns the pool serialises).
//
// A frame is several run() calls in a row (vertex stage, setup and
// binning, raster) with little between them, so a worker that has finished
// its part, and the caller waiting for the others, first spin for a short
// while (kSpin) on the pool's atomics and only then sleep on the condition
// variables. A sleeping thread's wake-up is a system call on one side and
// a reschedule on the other; on a virtual machine whose idle vCPU the host
// has taken back, measured at 0.1 to 3.6 ms a call (docs/PERFORMANCE.md).
// So that such a wake-up never holds the caller up, each fn(k) is claimed
// by whoever starts it first: the caller, done with fn(0), runs every
// fn(k) that no worker has started yet itself (the jobs split their work
// dynamically or by k, so this changes only who computes what), and a
// worker that wakes too late finds its part taken.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <type_traits>
#include <mutex>
#include <thread>
#include <vector>

namespace catmull::detail {

class ThreadPool {
 public:
  // How long a thread spins before it sleeps: longer than the gaps between
  // a frame's run() calls, short enough that an idle pool costs little.
  static constexpr std::chrono::microseconds kSpin{500};

  ThreadPool() = default;
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  // Makes sure `threads - 1` workers exist (the caller is the last thread).
  void ensure(int threads);

  // fn(k) for k in [0, n); n <= threads given to ensure(). `fn` is called
  // through a plain pointer: nothing is allocated per call. The calls may
  // run one after another on one thread (see above): fn(k) must not wait
  // for another fn(j).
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
  // A worker's thread and the last generation whose job index it (or the
  // caller, for it) claimed. (Behind a pointer: the caller adds workers
  // while late ones may still read theirs.)
  struct Worker {
    std::thread thread;
    std::atomic<uint64_t> claimed{0};
  };
  // Whether this call takes job index `w`'s part of generation g (once per
  // generation, and never for a generation older than one already taken).
  static bool claim(Worker& w, uint64_t g);
  void run_job(int n, Job job);
  void worker_main(Worker& self, int index, uint64_t seen);

  std::vector<std::unique_ptr<Worker>> workers_;
  std::mutex mutex_;
  std::condition_variable start_cv_, done_cv_;
  // Written under mutex_; generation_ and stop_ are also read by the
  // spinning workers, pending_ by the spinning caller.
  Job job_;
  int job_count_ = 0;
  std::atomic<int> pending_{0};
  std::atomic<uint64_t> generation_{0};
  std::atomic<bool> stop_{false};
};

}  // namespace catmull::detail
