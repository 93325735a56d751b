#include "thread_pool.h"

namespace shoal {

ThreadPool::ThreadPool(int threads) {
  if (threads <= 0) threads = static_cast<int>(std::thread::hardware_concurrency());
  if (threads <= 0) threads = 1;
  for (int w = 1; w < threads; ++w) workers_.emplace_back([this] { worker_loop(); });
}

ThreadPool::~ThreadPool() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  start_.notify_all();
  for (std::thread& t : workers_) t.join();
}

namespace {
// Chunks per thread: enough that the last ones even out the threads' finishing times, few
// enough that each is long next to taking it (the caller's grain).
constexpr int kChunksPerThread = 8;
}  // namespace

void ThreadPool::run_chunks() {
  for (;;) {
    const int chunk = next_chunk_.fetch_add(1, std::memory_order_relaxed);
    if (chunk >= chunks_) return;
    const int begin = static_cast<int>(static_cast<std::int64_t>(n_) * chunk / chunks_);
    const int end = static_cast<int>(static_cast<std::int64_t>(n_) * (chunk + 1) / chunks_);
    if (begin < end) (*body_)(begin, end);
  }
}

void ThreadPool::parallel_for(int n, RangeBody body, int grain) {
  if (workers_.empty() || n < 2) {
    if (n > 0) body(0, n);
    return;
  }
  {
    std::lock_guard<std::mutex> lock(mutex_);
    body_ = &body;
    n_ = n;
    const int by_size = grain > 1 ? (n + grain - 1) / grain : n;
    chunks_ = by_size < size() * kChunksPerThread ? by_size : size() * kChunksPerThread;
    next_chunk_.store(0, std::memory_order_relaxed);
    pending_ = static_cast<int>(workers_.size());
    ++generation_;
  }
  start_.notify_all();
  run_chunks();
  std::unique_lock<std::mutex> lock(mutex_);
  done_.wait(lock, [this] { return pending_ == 0; });
  body_ = nullptr;
}

void ThreadPool::worker_loop() {
  std::uint64_t seen = 0;
  for (;;) {
    {
      std::unique_lock<std::mutex> lock(mutex_);
      start_.wait(lock, [&] { return stopping_ || generation_ != seen; });
      if (stopping_) return;
      seen = generation_;
    }
    run_chunks();
    {
      std::lock_guard<std::mutex> lock(mutex_);
      --pending_;
    }
    done_.notify_one();
  }
}

}  // namespace shoal
