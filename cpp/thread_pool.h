// A fixed set of worker threads that split index ranges between them.
//
// parallel_for(n, body) calls body(begin, end) on disjoint ranges covering [0, n) and returns
// when all are done. The calling thread takes part. Threads are created once, so stepping a
// school allocates nothing and starts no thread.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace shoal {

class ThreadPool {
 public:
  /// threads <= 0: one per hardware thread.
  explicit ThreadPool(int threads);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  int size() const { return static_cast<int>(workers_.size()) + 1; }

  /// Runs body(begin, end) over [0, n) split into size() contiguous chunks.
  void parallel_for(int n, const std::function<void(int, int)>& body);

 private:
  void worker_loop(int worker);
  void run_chunk(int chunk) const;

  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable start_;
  std::condition_variable done_;
  const std::function<void(int, int)>* body_ = nullptr;
  int n_ = 0;
  std::uint64_t generation_ = 0;
  int pending_ = 0;
  bool stopping_ = false;
};

}  // namespace shoal
