// A fixed set of worker threads that split index ranges between them.
//
// parallel_for(n, body) calls body(begin, end) on disjoint ranges covering [0, n) and returns
// when all are done. The calling thread takes part. The ranges are handed out one at a time as
// threads come free, several per thread, so a thread slowed by denser neighbourhoods or by
// another process on its core does not hold the others up; which thread runs which range
// varies, so a body must give each index the same result whatever range it comes in. Threads
// are created once and bodies are passed by reference (RangeBody), so stepping a school allocates
// nothing and starts no thread (tests/test_allocations.py counts).
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <thread>
#include <type_traits>
#include <vector>

namespace shoal {

/// A callable body(begin, end), referred to, not owned: unlike std::function, making one never
/// allocates, whatever the callable captures. It must outlive the call it is passed to.
class RangeBody {
 public:
  template <class F, class = std::enable_if_t<!std::is_same<std::decay_t<F>, RangeBody>::value>>
  RangeBody(F&& body)  // NOLINT: implicit, so a lambda can be passed as it is
      : object_(const_cast<void*>(static_cast<const void*>(&body))),
        call_([](void* o, int begin, int end) { (*static_cast<std::remove_reference_t<F>*>(o))(begin, end); }) {}
  void operator()(int begin, int end) const { call_(object_, begin, end); }

 private:
  void* object_;
  void (*call_)(void*, int, int);
};

class ThreadPool {
 public:
  /// threads <= 0: one per hardware thread.
  explicit ThreadPool(int threads);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  int size() const { return static_cast<int>(workers_.size()) + 1; }

  /// Runs body(begin, end) over [0, n) split into contiguous chunks of at least `grain`
  /// indices (the last may be shorter).
  void parallel_for(int n, RangeBody body, int grain = 64);

 private:
  void worker_loop();
  void run_chunks();

  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable start_;
  std::condition_variable done_;
  const RangeBody* body_ = nullptr;
  int n_ = 0;
  int chunks_ = 0;
  std::atomic<int> next_chunk_{0};
  std::uint64_t generation_ = 0;
  int pending_ = 0;
  bool stopping_ = false;
};

}  // namespace shoal
