// A small fixed pool for data-parallel loops. In: n items and a body f(begin, end). Out: f run
// over [0, n) split into size() contiguous chunks, chunk 0 on the calling thread. Invariants: the
// split depends only on n and size(); callers whose per-item work does not depend on the split
// (each item writes only its own output) get bitwise the same result for any thread count.
#pragma once
#include <atomic>
#include <condition_variable>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace sim {

class ThreadPool {
 public:
  explicit ThreadPool(int threads);  // threads >= 1 (1: run() calls f on the caller, no threads)
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;
  int size() const { return static_cast<int>(workers_.size()) + 1; }
  // Blocks until every chunk is done. Below `min_items` items per extra thread it runs serially.
  void run(int n, const std::function<void(int, int)>& f, int min_items = 256);

 private:
  void work(int index);
  // Workers spin briefly on `generation_` before sleeping on `go_`: a CG solve issues a parallel
  // loop every few microseconds, and a condition-variable wake-up costs more than the loop.
  std::vector<std::thread> workers_;
  std::mutex m_;
  std::condition_variable go_;
  const std::function<void(int, int)>* job_ = nullptr;
  int n_ = 0, chunks_ = 1;
  std::atomic<unsigned long long> generation_{0};
  std::atomic<int> pending_{0}, sleepers_{0};
  std::atomic<bool> stop_{false};
};

}  // namespace sim
