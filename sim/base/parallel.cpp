#include "sim/base/parallel.hpp"

#include <algorithm>
#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#define SIM_PAUSE() _mm_pause()
#else
#define SIM_PAUSE() ((void)0)
#endif

namespace sim {

namespace {
constexpr int kSpins = 4000;  // ~tens of microseconds of polling before a worker sleeps
}

ThreadPool::ThreadPool(int threads) {
  for (int i = 1; i < std::max(1, threads); ++i) workers_.emplace_back([this, i] { work(i); });
}

ThreadPool::~ThreadPool() {
  stop_.store(true);
  {
    std::lock_guard<std::mutex> lk(m_);
    generation_.fetch_add(1);
  }
  go_.notify_all();
  for (auto& t : workers_) t.join();
}

void ThreadPool::run(int n, RangeFn f, int min_items) {
  if (n <= 0) return;
  const int chunks = std::clamp(n / std::max(1, min_items), 1, size());
  if (chunks == 1) {
    f(0, n);
    return;
  }
  job_ = &f;
  n_ = n;
  chunks_ = chunks;
  pending_.store(static_cast<int>(workers_.size()));  // every worker acknowledges every generation
  generation_.fetch_add(1);                           // publishes job_, n_, chunks_ (seq_cst)
  if (sleepers_.load() > 0) {
    std::lock_guard<std::mutex> lk(m_);
    go_.notify_all();
  }
  std::exception_ptr caller_error;
  try {
    f(0, n / chunks);  // chunk 0
  } catch (...) { caller_error = std::current_exception(); }
  while (pending_.load() != 0) SIM_PAUSE();  // f's captures must outlive every chunk
  job_ = nullptr;
  std::exception_ptr worker_error;
  if (worker_failed_.load() && worker_failed_.exchange(false)) {  // taken in every case: none reaches the next run
    std::lock_guard<std::mutex> lk(m_);
    worker_error.swap(worker_error_);
  }
  if (caller_error) std::rethrow_exception(caller_error);
  if (worker_error) std::rethrow_exception(worker_error);
}

void ThreadPool::work(int index) {
  unsigned long long seen = 0;
  for (;;) {
    int spins = 0;
    while (generation_.load() == seen && spins < kSpins) ++spins, SIM_PAUSE();
    if (generation_.load() == seen) {
      sleepers_.fetch_add(1);
      std::unique_lock<std::mutex> lk(m_);
      go_.wait(lk, [&] { return generation_.load() != seen; });
      sleepers_.fetch_sub(1);
    }
    if (stop_.load()) return;
    seen = generation_.load();
    const int chunks = chunks_;
    if (index < chunks) {
      const int n = n_;
      const int b = static_cast<int>(static_cast<long long>(n) * index / chunks);
      const int e = static_cast<int>(static_cast<long long>(n) * (index + 1) / chunks);
      try {
        (*job_)(b, e);
      } catch (...) {
        std::lock_guard<std::mutex> lk(m_);
        if (!worker_error_) worker_error_ = std::current_exception();
        worker_failed_.store(true);  // before pending_ drops: the caller sees it once all are done
      }
    }
    pending_.fetch_sub(1);  // so no worker can lag a generation behind
  }
}

}  // namespace sim
