#include "thread_pool.h"

#include <algorithm>
#include <mutex>
#include <stdexcept>
#include <string>

#if defined(__x86_64__) || defined(_M_X64)
#include <immintrin.h>
#endif
#if defined(__unix__) || defined(__APPLE__)
#include <pthread.h>
#endif
#if defined(__linux__)
#include <sched.h>
#endif

namespace shoal {

namespace {
// Chunks per thread: enough that the last ones even out the threads' finishing times, few
// enough that each is long next to taking it (the caller's grain).
constexpr int kChunksPerThread = 32;
// Checks of the condition between readings of the clock while spinning.
constexpr int kChecksPerClock = 64;

inline void cpu_relax() {
#if defined(__x86_64__) || defined(_M_X64)
  _mm_pause();
#endif
}

// How many times this process is a fork's child: counted by a handler run in the child.
std::atomic<unsigned> g_forks{0};
void count_fork() { g_forks.fetch_add(1, std::memory_order_relaxed); }
unsigned watch_forks() {
#if defined(__unix__) || defined(__APPLE__)
  static std::once_flag once;
  std::call_once(once, [] { pthread_atfork(nullptr, nullptr, count_fork); });
#endif
  return g_forks.load(std::memory_order_relaxed);
}
}  // namespace

int usable_cpus() {
#if defined(__linux__)
  cpu_set_t set;
  CPU_ZERO(&set);
  if (sched_getaffinity(0, sizeof set, &set) == 0 && CPU_COUNT(&set) > 0) return CPU_COUNT(&set);
#endif
  const int hardware = static_cast<int>(std::thread::hardware_concurrency());
  return hardware > 0 ? hardware : 1;
}

ThreadPool::ThreadPool(int threads) : forks_at_start_(watch_forks()) {
  if (threads > kMaxThreads) {
    throw std::invalid_argument("threads must be at most " + std::to_string(kMaxThreads) +
                                " (0 or less: one per CPU the process may use), got " + std::to_string(threads));
  }
  if (threads <= 0) threads = std::min(usable_cpus(), kMaxThreads);
  shares_ = std::vector<Share>(threads);
  for (int w = 1; w < threads; ++w) workers_.emplace_back([this, w] { worker_loop(w); });
}

ThreadPool::~ThreadPool() {
  if (forked()) {
    // The workers are the parent's; joining them, or destroying a mutex or condition variable
    // they held or waited on, could block for ever. A forked child leaves them (a few bytes).
    new std::vector<std::thread>(std::move(workers_));
    sync_.release();
    return;
  }
  {
    std::lock_guard<std::mutex> lock(sync_->mutex);
    stopping_.store(true, std::memory_order_release);
  }
  sync_->start.notify_all();
  for (std::thread& t : workers_) t.join();
}

bool ThreadPool::forked() const { return g_forks.load(std::memory_order_relaxed) != forks_at_start_; }

template <class Ready>
void ThreadPool::wait(std::condition_variable& wake, std::chrono::nanoseconds spin, Ready ready) {
  const auto until = std::chrono::steady_clock::now() + std::min<std::chrono::nanoseconds>(spin, kMostSpin);
  for (;;) {
    for (int k = 0; k < kChecksPerClock; ++k) {
      if (ready()) return;
      cpu_relax();
    }
    if (std::chrono::steady_clock::now() >= until) break;
  }
  // Whoever makes ready() true does so under the mutex or takes it before notifying: no lost
  // wake-up.
  std::unique_lock<std::mutex> lock(sync_->mutex);
  wake.wait(lock, ready);
}

void ThreadPool::run_chunk(int chunk) const {
  const int begin = static_cast<int>(static_cast<std::int64_t>(n_) * chunk / chunks_);
  const int end = static_cast<int>(static_cast<std::int64_t>(n_) * (chunk + 1) / chunks_);
  if (begin < end) (*body_)(begin, end);
}

namespace {
// A share's range as one word: [front, back).
std::uint64_t pack_range(int front, int back) {
  return static_cast<std::uint64_t>(back) << 32 | static_cast<std::uint32_t>(front);
}
int front_of(std::uint64_t range) { return static_cast<int>(range & 0xffffffffu); }
int back_of(std::uint64_t range) { return static_cast<int>(range >> 32); }

// Takes the first chunk of a share, or its last; -1 once it is empty.
int take_front(std::atomic<std::uint64_t>& share) {
  std::uint64_t r = share.load(std::memory_order_relaxed);
  while (front_of(r) < back_of(r)) {
    if (share.compare_exchange_weak(r, pack_range(front_of(r) + 1, back_of(r)), std::memory_order_relaxed)) {
      return front_of(r);
    }
  }
  return -1;
}
int take_back(std::atomic<std::uint64_t>& share) {
  std::uint64_t r = share.load(std::memory_order_relaxed);
  while (front_of(r) < back_of(r)) {
    if (share.compare_exchange_weak(r, pack_range(front_of(r), back_of(r) - 1), std::memory_order_relaxed)) {
      return back_of(r) - 1;
    }
  }
  return -1;
}
}  // namespace

void ThreadPool::run_chunks(int thread) {
  for (int chunk; (chunk = take_front(shares_[thread].range)) >= 0;) run_chunk(chunk);
  const int threads = size();
  for (int k = 1; k < threads; ++k) {
    for (int chunk; (chunk = take_back(shares_[(thread + k) % threads].range)) >= 0;) run_chunk(chunk);
  }
}

void ThreadPool::parallel_for(int n, RangeBody body, int grain) {
  const int by_size = grain > 1 ? (n + grain - 1) / grain : n;
  if (workers_.empty() || by_size < 2 || forked()) {  // one chunk: no one to share it with
    if (n > 0) body(0, n);
    return;
  }
  {
    std::lock_guard<std::mutex> lock(sync_->mutex);
    body_ = &body;
    n_ = n;
    chunks_ = by_size < size() * kChunksPerThread ? by_size : size() * kChunksPerThread;
    for (int t = 0; t < size(); ++t) {
      shares_[t].range.store(pack_range(chunks_ * t / size(), chunks_ * (t + 1) / size()), std::memory_order_relaxed);
    }
    pending_.store(static_cast<int>(workers_.size()), std::memory_order_relaxed);
    // Release: a worker that sees the new generation sees the body and its range too.
    generation_.fetch_add(1, std::memory_order_release);
  }
  sync_->start.notify_all();
  const auto start = std::chrono::steady_clock::now();
  run_chunks(0);
  // The others are finishing their last chunks, each a fraction of the loop this thread ran.
  wait(sync_->done, (std::chrono::steady_clock::now() - start) / kSpinShare,
       [this] { return pending_.load(std::memory_order_acquire) == 0; });
  body_ = nullptr;
}

void ThreadPool::worker_loop(int thread) {
  std::uint64_t seen = 0;
  std::chrono::nanoseconds last_loop{0};
  for (;;) {
    // The next loop of a school's substep tends to follow this one after a short serial pass.
    wait(sync_->start, last_loop / kSpinShare, [&] {
      return stopping_.load(std::memory_order_acquire) || generation_.load(std::memory_order_acquire) != seen;
    });
    if (stopping_.load(std::memory_order_acquire)) return;
    seen = generation_.load(std::memory_order_acquire);
    const auto start = std::chrono::steady_clock::now();
    run_chunks(thread);
    last_loop = std::chrono::steady_clock::now() - start;
    // Acq_rel: the body's writes are seen by the caller once it sees pending_ reach 0.
    if (pending_.fetch_sub(1, std::memory_order_acq_rel) == 1) {
      // The caller is spinning, or has checked pending_ under the mutex and is waiting on done:
      // taking the mutex first, the notification cannot fall between the two.
      { std::lock_guard<std::mutex> lock(sync_->mutex); }
      sync_->done.notify_one();
    }
  }
}

}  // namespace shoal
