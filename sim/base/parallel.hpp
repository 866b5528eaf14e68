// A small fixed pool for data-parallel loops. In: n items and a body f(begin, end). Out: f run
// over [0, n) split into at most size() contiguous chunks, chunk 0 on the calling thread. Invariants:
// the split depends only on n, min_items and size(); callers whose per-item work does not depend on
// the split (each item writes only its own output) get bitwise the same result for any thread count.
// An exception from f in any chunk is rethrown by run() after every chunk has finished. A loop
// may run its chunks on the caller alone when that measured faster (Site), the same chunks.
#pragma once
#include <atomic>
#include <array>
#include <condition_variable>
#include <cstdint>
#include <exception>
#include <mutex>
#include <thread>
#include <type_traits>
#include <vector>

namespace sim {

// A non-owning reference to a callable void(int, int): no allocation, no copy of the captures
// (a std::function built per call would allocate once the captures pass its small buffer). The
// callable must outlive the reference — true for ThreadPool::run, which blocks until done.
class RangeFn {
 public:
  template <class F>
  requires(!std::is_same_v<std::decay_t<F>, RangeFn>) RangeFn(F&& f)  // NOLINT: implicit, like std::function
      : obj_(const_cast<void*>(static_cast<const void*>(&f))),
        call_([](void* o, int b, int e) { (*static_cast<std::remove_reference_t<F>*>(o))(b, e); }) {}
  void operator()(int b, int e) const { call_(obj_, b, e); }
  // The callable's type (one per lambda in the source): which loop of the code this is.
  uintptr_t site() const { return reinterpret_cast<uintptr_t>(call_); }

 private:
  void* obj_;
  void (*call_)(void*, int, int);
};

class ThreadPool {
 public:
  explicit ThreadPool(int threads);  // threads >= 1 (1: run() calls f on the caller, no threads)
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;
  int size() const { return static_cast<int>(workers_.size()) + 1; }
  // Blocks until every chunk is done. Chunks: n / min_items, clamped to [1, size()]; one chunk runs
  // f(0, n) on the caller. Chunk k is [n·k / chunks, n·(k + 1) / chunks). If chunks throw, the
  // caller's exception is rethrown, else the first caught on a worker; the rest are dropped.
  // Not reentrant: one run() at a time per pool, and not from inside f.
  void run(int n, RangeFn f, int min_items = 256);
  // Runs still to go serially on the caller after workers held it up (see note_wait); 0 normally.
  long long serial_runs_left() const { return serial_left_; }
  // Of the runs so far, how many went serially because that loop measured faster so (see Site).
  long long serial_by_choice() const { return serial_by_choice_; }

 private:
  void work();
  // Claims the next unstarted chunk of generation `gen`: its index and the run's chunk count.
  bool claim(unsigned long long gen, int& k, int& chunks);
  // Runs chunk k of `chunks` and counts it done; a worker's exception is kept for the caller.
  void run_chunk(int k, int chunks, bool on_caller, std::exception_ptr& caller_error);
  void note_wait(bool strike);  // after a parallel run: was the caller held up by a worker?
  void run_serial(int n, const RangeFn& f, int chunks);
  void run_parallel(int n, const RangeFn& f, int chunks);
  // Each loop (the callable's type, and n to a power of two) learns whether it is faster split or
  // on the caller alone: the wall time per item of each way, an average of the recent runs
  // (explored three times each, then the faster taken, the other tried one run in 64 so that a
  // change of load is seen). Both ways run the same chunks, so the result is the same bits.
  struct Site {
    uintptr_t key = 0;
    int bucket = -1;
    double ns_per_item[2] = {0, 0};  // [0] split, [1] serial
    int seen[2] = {0, 0};
    unsigned runs = 0;
  };
  Site* site_of(uintptr_t key, int n);
  std::array<Site, 256> sites_{};
  long long serial_by_choice_ = 0;
  // Chunks are claimed, not assigned: the caller takes chunk 0, then whichever chunks no worker
  // has started, so a worker the OS has not scheduled (a busy machine) never holds a run up. One
  // atomic word holds the run's generation (high bits), its chunk count and the next chunk, so a
  // worker that wakes late cannot claim a chunk of a later run. Workers spin briefly on it before
  // sleeping on `go_`: a CG solve issues a parallel loop every few microseconds, and a
  // condition-variable wake-up costs more than the loop.
  // A busy machine: when the caller, done with its own chunks, waits longer for a worker's than
  // it took for them (the worker was preempted), that is a strike; two strikes in a row and the
  // next `serial_len_` runs go serially on the caller (the same chunks, so bitwise the same
  // result), doubling up to ~1M runs while strikes continue, back to the base after a clean probe.
  int strikes_ = 0;
  long long serial_left_ = 0, serial_len_ = 0;
  static constexpr int kChunkBits = 12;  // chunks <= size() <= 64
  std::vector<std::thread> workers_;
  std::mutex m_;
  std::condition_variable go_;
  const RangeFn* job_ = nullptr;
  int n_ = 0;
  unsigned long long generation_ = 0;  // the caller's count of runs
  std::atomic<unsigned long long> claim_{0};
  std::atomic<int> done_{0}, sleepers_{0};
  std::atomic<bool> stop_{false};
  std::exception_ptr worker_error_;         // the first exception a worker caught this run (under m_)
  std::atomic<bool> worker_failed_{false};  // worker_error_ is set
};

}  // namespace sim
