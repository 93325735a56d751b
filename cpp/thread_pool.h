// A fixed set of worker threads that split index ranges between them.
//
// parallel_for(n, body) calls body(begin, end) on disjoint ranges covering [0, n) and returns
// when all are done. The calling thread takes part. [0, n) is cut into chunks, many per thread,
// and each thread has a share of them, contiguous: it runs its own share's chunks from the
// front, then takes the others' from the back (work stealing), so a thread slowed by denser
// neighbourhoods or by another process on its core does not hold the others up, and the threads
// finish within about a chunk of each other. With threads equally fast each runs nearly the
// same indices loop after loop, its data still in its own core's cache (one school's loops over
// its fish use the same n and grain). Which thread runs which range still varies, so a body
// must give each index the same result whatever range it comes in. Threads are created once
// and bodies are passed by reference (RangeBody), so stepping a school allocates nothing and
// starts no thread (tests/test_allocations.py counts).
//
// After fork() the child has only the thread that forked: a pool it inherited runs every loop on
// that thread, and its destructor leaves the parent's threads and their mutex and condition
// variables alone (in the child they are copies that no thread will ever release).
//
// Waiting: a thread out of work spins for an eighth of the time it has just spent running
// chunks (at most 200 us), then sleeps on a condition variable: the caller waiting for the
// workers to finish their last chunks, a worker waiting for the next parallel_for. Waking a
// sleeping thread takes tens of microseconds here (64 - 81 us a parallel_for of empty bodies on
// two threads, 1 - 4 us when they spun), which a substep of 10,000 fish, a few such loops of a
// millisecond or two, lost several times over: its threads were busy 91 - 92 % of the time. But
// a fixed spin burns CPU time that these virtual machines' host takes back: spinning up to 2 ms,
// a 100-fish school stepped 10 - 130 times slower than with sleeping threads, run to run, and a
// test suite beside another on the same two cores took 25 minutes instead of 2.5; spinning
// 50 us, 2 - 7 times slower. A spin in proportion to the loop keeps the CPU time it burns to an
// eighth of the work's, and small schools' loops, microseconds long, hardly spin at all.
// Measured against sleeping at once (2026-12-21, two threads, processes in turns, 12 each): 10,000
// fish 0.89x the time a step (median; minimum 0.80x), busy 96 %; 1,000 fish 0.98x (0.89x); a
// 100-fish school's 2,000 substeps 0.07 - 0.13 s either way, also beside a 10,000-fish school;
// two test suites side by side 101 s each, against 94 s for one alone. A loop of one chunk runs
// on the calling thread alone.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <memory>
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

/// The most threads a pool takes: past a machine's cores (a few hundred at most) more threads
/// only share them, and a mistyped count (threads=10**6) would start that many.
constexpr int kMaxThreads = 1024;

/// The CPUs this process may run on: its affinity mask on Linux (taskset, a farm's cpuset),
/// else std::thread::hardware_concurrency, at least 1.
/// std::thread::hardware_concurrency alone counts the machine's, so a job pinned to 2 of a
/// node's 64 CPUs would start 64 threads over them.
int usable_cpus();

class ThreadPool {
 public:
  /// threads <= 0: one per usable CPU (usable_cpus), at most kMaxThreads. Throws
  /// std::invalid_argument past kMaxThreads.
  explicit ThreadPool(int threads);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  /// The threads that run its loops: in a forked child, the forking thread alone.
  int size() const { return forked() ? 1 : static_cast<int>(workers_.size()) + 1; }

  /// Runs body(begin, end) over [0, n) split into contiguous chunks of at least `grain`
  /// indices (the last may be shorter).
  void parallel_for(int n, RangeBody body, int grain = 64);

 private:
  // Whether the process has forked since the pool was made: then its workers are not here.
  bool forked() const;
  void worker_loop(int thread);
  // Runs chunks until none is left: thread `thread`'s share from the front, then the others'
  // from the back.
  void run_chunks(int thread);
  void run_chunk(int chunk) const;
  // Returns once ready(): spins until it is or `spin` (at most kMostSpin) has passed, then
  // sleeps on `wake`.
  template <class Ready>
  void wait(std::condition_variable& wake, std::chrono::nanoseconds spin, Ready ready);

  // How long a thread out of work spins before it sleeps: 1 / kSpinShare of the time it has
  // just spent running the loop's chunks (the caller, for the others to finish; a worker, for
  // the next loop), at most kMostSpin (above).
  static constexpr int kSpinShare = 8;
  static constexpr std::chrono::microseconds kMostSpin{200};

  std::vector<std::thread> workers_;
  // On the heap, so that a forked child can leave them be (above).
  struct Sync {
    std::mutex mutex;
    std::condition_variable start, done;
  };
  std::unique_ptr<Sync> sync_ = std::make_unique<Sync>();
  unsigned forks_at_start_ = 0;
  const RangeBody* body_ = nullptr;
  int n_ = 0;
  int chunks_ = 0;
  // Each thread's share of the chunks, [front, back) packed in one word (front low, back high)
  // so that its owner taking the front and a thief taking the back cannot both take the last
  // (the caller's is shares_[0]).
  struct alignas(64) Share {
    std::atomic<std::uint64_t> range{0};
  };
  std::vector<Share> shares_;
  // generation_ and stopping_ are written under the mutex, and the last worker to bring pending_
  // to 0 takes it before notifying: a thread checking under the mutex before it sleeps cannot
  // miss the change. Spinners read all three without it.
  std::atomic<std::uint64_t> generation_{0};
  std::atomic<int> pending_{0};  // workers still running the current body
  std::atomic<bool> stopping_{false};
};

/// The grain of a loop that does a few nanoseconds' work an index (a copy, a test): in chunks of
/// fewer indices the dispatch costs more than the work, so a school of a few thousand fish runs
/// such a loop on one thread.
constexpr int kStreamingGrain = 4096;

/// Sums term(i) over [0, n) in blocks of kOrderedSumBlock indices, each summed in turn by
/// some thread into block_sums, then the blocks' sums in turn: the same bits whatever the thread
/// count. block_sums is the caller's scratch (resized; allocates only when n grows).
constexpr int kOrderedSumBlock = 1024;
template <class T, class Term>
T ordered_sum(ThreadPool& pool, int n, std::vector<T>* block_sums, Term term) {
  const int blocks = (n + kOrderedSumBlock - 1) / kOrderedSumBlock;
  block_sums->resize(blocks);
  pool.parallel_for(
      blocks,
      [&](int b0, int b1) {
        for (int b = b0; b < b1; ++b) {
          T sum{};
          const int end = n < (b + 1) * kOrderedSumBlock ? n : (b + 1) * kOrderedSumBlock;
          for (int i = b * kOrderedSumBlock; i < end; ++i) sum += term(i);
          (*block_sums)[b] = sum;
        }
      },
      1);
  T sum{};
  for (const T& s : *block_sums) sum += s;
  return sum;
}

}  // namespace shoal
