#include "sim/base/parallel.hpp"

#include <algorithm>
#include <chrono>
#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#define SIM_PAUSE() _mm_pause()
#else
#define SIM_PAUSE() ((void)0)
#endif

namespace sim {

namespace {
constexpr int kSpins = 4000;       // ~tens of microseconds of polling before a worker sleeps
constexpr int kCallerSpins = 256;  // the caller's polling for claimed chunks before it yields its core
constexpr unsigned long long kMask = (1ull << 12) - 1;
constexpr long long kSerialBase = 1024, kSerialMax = 1 << 20;  // runs taken serially after two strikes
using PoolClock = std::chrono::steady_clock;

// Where chunk k of `chunks` over [0, n) begins (chunk k ends where chunk k + 1 begins).
int chunk_begin(int n, int k, int chunks) { return static_cast<int>(static_cast<long long>(n) * k / chunks); }
}  // namespace

ThreadPool::ThreadPool(int threads) {
  for (int i = 1; i < std::max(1, threads); ++i) workers_.emplace_back([this] { work(); });
}

ThreadPool::~ThreadPool() {
  {
    std::lock_guard<std::mutex> lk(m_);
    stop_.store(true);
    claim_.store((generation_ + 1) << (2 * kChunkBits));  // wakes every worker, nothing to claim
  }
  go_.notify_all();
  for (auto& t : workers_) t.join();
}

bool ThreadPool::claim(unsigned long long gen, int& k, int& chunks) {
  unsigned long long c = claim_.load();
  for (;;) {
    if ((c >> (2 * kChunkBits)) != gen) return false;
    const int ch = static_cast<int>((c >> kChunkBits) & kMask), next = static_cast<int>(c & kMask);
    if (next >= ch) return false;
    if (claim_.compare_exchange_weak(c, c + 1)) {
      k = next, chunks = ch;
      return true;
    }
  }
}

void ThreadPool::run_chunk(int k, int chunks, bool on_caller, std::exception_ptr& caller_error) {
  // A claimed chunk keeps its run from returning, so job_ and n_ are this run's here.
  try {
    (*job_)(chunk_begin(n_, k, chunks), chunk_begin(n_, k + 1, chunks));
  } catch (...) {
    if (on_caller) {
      if (!caller_error) caller_error = std::current_exception();
    } else {
      std::lock_guard<std::mutex> lk(m_);
      if (!worker_error_) worker_error_ = std::current_exception();
      worker_failed_.store(true);  // before done_ counts it: the caller sees it once all are done
    }
  }
  done_.fetch_add(1);
}

ThreadPool::Site* ThreadPool::site_of(uintptr_t key, int n) {
  const int bucket = 31 - __builtin_clz(static_cast<unsigned>(n));
  const size_t h = (key * 0x9E3779B97F4A7C15ull ^ static_cast<size_t>(bucket)) % sites_.size();
  for (size_t i = 0; i < 8; ++i) {  // a short probe; a full neighbourhood leaves the loop unlearnt
    Site& s = sites_[(h + i) % sites_.size()];
    if (s.bucket < 0) s.key = key, s.bucket = bucket;
    if (s.key == key && s.bucket == bucket) return &s;
  }
  return nullptr;
}

void ThreadPool::run(int n, RangeFn f, int min_items) {
  if (n <= 0) return;
  const int chunks = std::clamp(n / std::max(1, min_items), 1, size());
  if (chunks == 1) {
    f(0, n);
    return;
  }
  if (serial_left_ > 0) {  // held up by preempted workers lately
    --serial_left_;
    run_serial(n, f, chunks);
    return;
  }
  Site* s = site_of(f.site(), n);
  bool serial = false;
  if (s) {
    ++s->runs;
    const bool exploring = s->seen[0] < 3 || s->seen[1] < 3;
    const bool serial_faster = s->ns_per_item[1] <= s->ns_per_item[0];
    serial = exploring ? s->runs % 2 == 0 : serial_faster != (s->runs % 64 == 0);
    serial_by_choice_ += serial;
  }
  const auto t0 = PoolClock::now();
  if (serial) run_serial(n, f, chunks);
  else run_parallel(n, f, chunks);
  if (s) {
    const double ns = std::chrono::duration<double, std::nano>(PoolClock::now() - t0).count() / n;
    double& avg = s->ns_per_item[serial];
    avg = s->seen[serial]++ == 0 ? ns : 0.8 * avg + 0.2 * ns;
  }
}

// The split of a parallel run, every chunk on the caller (an exception after every chunk, as there).
void ThreadPool::run_serial(int n, const RangeFn& f, int chunks) {
  std::exception_ptr first;
  for (int k = 0; k < chunks; ++k) {
    try {
      f(chunk_begin(n, k, chunks), chunk_begin(n, k + 1, chunks));
    } catch (...) {
      if (!first) first = std::current_exception();
    }
  }
  if (first) std::rethrow_exception(first);
}

void ThreadPool::run_parallel(int n, const RangeFn& f, int chunks) {
  job_ = &f;
  n_ = n;
  done_.store(0);
  const unsigned long long gen = ++generation_;
  // Chunk 0 is the caller's from the start (next = 1); the store publishes job_ and n_ (seq_cst).
  claim_.store(gen << (2 * kChunkBits) | static_cast<unsigned long long>(chunks) << kChunkBits | 1u);
  if (sleepers_.load() > 0) {
    std::lock_guard<std::mutex> lk(m_);
    go_.notify_all();
  }
  std::exception_ptr caller_error;
  const auto t0 = PoolClock::now();
  run_chunk(0, chunks, true, caller_error);
  for (int k = 0, ch = 0; claim(gen, k, ch);) run_chunk(k, ch, true, caller_error);
  const auto t1 = PoolClock::now();
  bool waited = false;
  // The chunks workers claimed: f's captures must outlive them.
  for (int spins = 0; done_.load() != chunks; ++spins) {
    waited = true;
    if (spins < kCallerSpins) {
      SIM_PAUSE();
    } else {
      std::this_thread::yield();  // a worker preempted mid-chunk may be waiting for this core
    }
  }
  job_ = nullptr;
  note_wait(waited && PoolClock::now() - t1 > t1 - t0);
  std::exception_ptr worker_error;
  if (worker_failed_.load() && worker_failed_.exchange(false)) {  // taken in every case: none reaches the next run
    std::lock_guard<std::mutex> lk(m_);
    worker_error.swap(worker_error_);
  }
  if (caller_error) std::rethrow_exception(caller_error);
  if (worker_error) std::rethrow_exception(worker_error);
}

void ThreadPool::note_wait(bool strike) {
  if (!strike) {
    strikes_ = 0;
    if (serial_len_ > 0 && serial_left_ == 0) serial_len_ = std::max(kSerialBase, serial_len_ / 2);
    return;
  }
  if (++strikes_ < 2) return;
  strikes_ = 0;
  serial_len_ = serial_len_ == 0 ? kSerialBase : std::min(kSerialMax, serial_len_ * 2);
  serial_left_ = serial_len_;
}

void ThreadPool::work() {
  unsigned long long seen = 0;  // the last generation this worker took part in
  for (;;) {
    auto current = [&] { return claim_.load() >> (2 * kChunkBits); };
    int spins = 0;
    while (current() == seen && spins < kSpins) ++spins, SIM_PAUSE();
    if (current() == seen) {
      sleepers_.fetch_add(1);
      std::unique_lock<std::mutex> lk(m_);
      go_.wait(lk, [&] { return current() != seen; });
      sleepers_.fetch_sub(1);
    }
    if (stop_.load()) return;
    seen = current();
    std::exception_ptr unused;
    for (int k = 0, ch = 0; claim(seen, k, ch);) run_chunk(k, ch, false, unused);
  }
}

}  // namespace sim
