// sim/base: ThreadPool::run's split (each item once, contiguous chunks that depend only on
// n, min_items and the pool's size), its serial cut-off, many hand-offs in a row (spinning and
// sleeping workers), each loop learning split or serial, the serial fallback, and exceptions from
// any chunk reaching the caller; SerialWorker's order, its two error policies, drop() and its
// destructor.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <utility>
#include <vector>

#include "sim/base/parallel.hpp"
#include "sim/base/serial_worker.hpp"

using sim::ThreadPool;

namespace {
// The chunks one run() hands out, sorted by their start.
std::vector<std::pair<int, int>> chunks_of(ThreadPool& pool, int n, int min_items) {
  std::mutex m;
  std::vector<std::pair<int, int>> out;
  pool.run(
      n,
      [&](int b, int e) {
        std::lock_guard<std::mutex> lk(m);
        out.emplace_back(b, e);
      },
      min_items);
  std::sort(out.begin(), out.end());
  return out;
}
}  // namespace

TEST(ThreadPool, EveryItemRunsOnceInContiguousChunksThatDependOnlyOnNAndSize) {
  for (int threads : {1, 2, 3, 4}) {
    ThreadPool pool(threads);
    EXPECT_EQ(pool.size(), threads);
    for (int n : {1, 2, 3, 7, 64, 255, 256, 511, 512, 1000, 4097}) {
      for (int min_items : {1, 16, 256}) {
        std::vector<std::atomic<int>> hits(n);
        pool.run(
            n,
            [&](int b, int e) {
              for (int i = b; i < e; ++i) hits[i].fetch_add(1);
            },
            min_items);
        for (int i = 0; i < n; ++i)
          ASSERT_EQ(hits[i].load(), 1) << "threads " << threads << " n " << n << " item " << i;
        // The chunks tile [0, n) and match the documented split.
        const auto c = chunks_of(pool, n, min_items);
        const int expect = std::clamp(n / min_items, 1, threads);
        ASSERT_EQ(static_cast<int>(c.size()), expect) << "threads " << threads << " n " << n << " min " << min_items;
        for (int k = 0; k < expect; ++k) {
          EXPECT_EQ(c[k].first, static_cast<int>(static_cast<long long>(n) * k / expect));
          EXPECT_EQ(c[k].second, static_cast<int>(static_cast<long long>(n) * (k + 1) / expect));
        }
        // The same split the second time (no state carried from one run to the next).
        EXPECT_EQ(chunks_of(pool, n, min_items), c);
      }
    }
  }
}

TEST(ThreadPool, EmptyRangeCallsNothingAndFewItemsRunOnTheCaller) {
  ThreadPool pool(2);
  int calls = 0;
  pool.run(0, [&](int, int) { ++calls; });
  pool.run(-3, [&](int, int) { ++calls; });
  EXPECT_EQ(calls, 0);
  const auto caller = std::this_thread::get_id();
  std::thread::id ran_on;
  pool.run(
      511,
      [&](int b, int e) {
        EXPECT_EQ(b, 0);
        EXPECT_EQ(e, 511);
        ran_on = std::this_thread::get_id();
      },
      256);  // 511 / 256 = 1 chunk: serial
  EXPECT_EQ(ran_on, caller);
}

TEST(ThreadPool, ManyHandOffsInARowWithSpinningAndSleepingWorkers) {
  ThreadPool pool(2);
  const int n = 1024;
  std::vector<double> out(n);
  long long sum = 0;
  for (int round = 0; round < 20000; ++round) {
    // Every 2000th round the workers have run out of spins and sleep on the condition variable.
    if (round % 2000 == 1999) std::this_thread::sleep_for(std::chrono::milliseconds(5));
    pool.run(
        n,
        [&](int b, int e) {
          for (int i = b; i < e; ++i) out[i] = round + i;
        },
        16);
    sum += static_cast<long long>(out[0]) + static_cast<long long>(out[n - 1]);
  }
  long long expect = 0;
  for (int round = 0; round < 20000; ++round) expect += 2LL * round + (n - 1);
  EXPECT_EQ(sum, expect);
}

TEST(ThreadPool, AnExceptionInAnyChunkReachesTheCallerAfterEveryChunkFinished) {
  ThreadPool pool(2);
  const int n = 1000;
  for (int bad_chunk : {0, 1}) {  // 0: the caller's chunk; 1: the worker's
    std::atomic<int> done{0};
    try {
      pool.run(
          n,
          [&](int b, int e) {
            if ((b == 0) == (bad_chunk == 0)) throw std::runtime_error("chunk " + std::to_string(bad_chunk));
            std::this_thread::sleep_for(std::chrono::milliseconds(20));  // finishes after the throw
            done.fetch_add(e - b);
          },
          1);
      ADD_FAILURE() << "run() returned normally";
    } catch (const std::runtime_error& e) { EXPECT_EQ(std::string(e.what()), "chunk " + std::to_string(bad_chunk)); }
    EXPECT_EQ(done.load(), n / 2) << "run() returned before the other chunk finished";
  }
  // Both chunks throw: the caller's exception wins, and the worker's does not reach the next run.
  try {
    pool.run(
        n, [&](int b, int) { throw std::runtime_error(b == 0 ? "caller" : "worker"); }, 1);
    ADD_FAILURE() << "run() returned normally";
  } catch (const std::runtime_error& e) { EXPECT_EQ(std::string(e.what()), "caller"); }
  std::atomic<int> items{0};
  EXPECT_NO_THROW(pool.run(
      n, [&](int b, int e) { items.fetch_add(e - b); }, 1));
  EXPECT_EQ(items.load(), n);
}

// After two runs in which the caller waited on a slow worker, runs go serially on the caller: an
// exception there too comes after every chunk has run.
TEST(ThreadPool, TheSerialFallbackRunsEveryChunkBeforeRethrowing) {
  const std::thread::id caller = std::this_thread::get_id();
  std::unique_ptr<ThreadPool> pool;
  // A fresh pool each attempt: its loops are still exploring (split every other run), so the
  // split runs that strike are not learnt away.
  for (int attempt = 0; attempt < 50 && !(pool && pool->serial_runs_left() > 0); ++attempt) {
    pool = std::make_unique<ThreadPool>(2);
    for (int k = 0; k < 6 && pool->serial_runs_left() == 0; ++k)
      pool->run(  // a worker's chunk takes 3 ms, the caller's 0.2 (time for a worker to claim chunk 1)
          2,
          [&](int, int) {
            const bool on_caller = std::this_thread::get_id() == caller;
            std::this_thread::sleep_for(std::chrono::microseconds(on_caller ? 200 : 3000));
          },
          1);
  }
  ASSERT_GT(pool->serial_runs_left(), 0) << "the pool never fell back to serial runs";
  std::atomic<int> ran{0};
  try {
    pool->run(
        2,
        [&](int b, int) {
          EXPECT_EQ(std::this_thread::get_id(), caller);
          if (b == 0) throw std::runtime_error("chunk 0");
          ran.fetch_add(1);
        },
        1);
    ADD_FAILURE() << "run() returned normally";
  } catch (const std::runtime_error& e) { EXPECT_EQ(std::string(e.what()), "chunk 0"); }
  EXPECT_EQ(ran.load(), 1) << "chunk 1 did not run";
}

// Each loop learns which way is faster: a loop whose chunks each take 1 ms runs split (half the
// time); one whose chunk costs 0.2 ms on a worker and nothing on the caller (a worker that must
// first be scheduled) runs on the caller — after three runs each way, bar one run in 64 that
// tries the other.
TEST(ThreadPool, EachLoopRunsTheWayItMeasuredFaster) {
  ThreadPool pool(2);
  const std::thread::id caller = std::this_thread::get_id();
  auto serial_runs = [&](auto&& body, int runs) {
    const long long before = pool.serial_by_choice();
    for (int k = 0; k < runs; ++k) pool.run(2, body, 1);
    return pool.serial_by_choice() - before;
  };
  const long long even =
      serial_runs([&](int, int) { std::this_thread::sleep_for(std::chrono::milliseconds(1)); }, 40);
  const long long lopsided = serial_runs(
      [&](int, int) {
        if (std::this_thread::get_id() != caller) std::this_thread::sleep_for(std::chrono::microseconds(200));
      },
      400);
  EXPECT_LE(even, 3 + 2) << "the 1 ms chunks should run split once explored";
  EXPECT_GE(lopsided, 400 - 3 - 400 / 64 - 10) << "the chunks that cost only on a worker should run on the caller";
}

TEST(ThreadPool, EveryItemOnceForAnyThreadCountAndSize) {
  for (int threads : {1, 2, 3, 5}) {
    sim::ThreadPool pool(threads);
    for (int n : {0, 1, 7, 255, 256, 1000, 4097}) {
      for (int rep = 0; rep < 20; ++rep) {
        std::vector<int> hit(static_cast<size_t>(n), 0);
        pool.run(
            n,
            [&](int b, int e) {
              for (int i = b; i < e; ++i) ++hit[static_cast<size_t>(i)];
            },
            1);
        for (int i = 0; i < n; ++i) ASSERT_EQ(hit[static_cast<size_t>(i)], 1) << threads << " threads, n " << n;
      }
    }
  }
}

// Jobs run in order on one thread that is not the caller's; the destructor runs what is queued,
// then at_exit on that thread.
TEST(SerialWorker, RunsJobsInOrderOnItsThreadAndDrainsOnDestruction) {
  std::vector<int> order;
  std::vector<std::thread::id> ids;
  std::thread::id exit_id;
  {
    sim::SerialWorker w(2, sim::SerialWorker::AfterError::Refuse, [&] { exit_id = std::this_thread::get_id(); });
    for (int k = 0; k < 50; ++k)
      w.push([&, k] {
        if (k % 7 == 0) std::this_thread::sleep_for(std::chrono::milliseconds(1));  // the queue fills
        order.push_back(k);
        ids.push_back(std::this_thread::get_id());
      });
  }  // no finish(): the destructor runs the rest
  ASSERT_EQ(order.size(), 50u);
  for (int k = 0; k < 50; ++k) EXPECT_EQ(order[k], k);
  for (const auto& id : ids) EXPECT_EQ(id, ids[0]);
  EXPECT_NE(ids[0], std::this_thread::get_id());
  EXPECT_EQ(exit_id, ids[0]);
}

// Refuse (a writer): after a failed job every push and finish rethrows it, nothing more runs.
// ReportOnce (a service): rethrown once, then the worker goes on. Both drop the jobs behind it.
TEST(SerialWorker, AFailedJobRefusesOrIsReportedOnceAndDropsTheJobsBehindIt) {
  for (auto policy : {sim::SerialWorker::AfterError::Refuse, sim::SerialWorker::AfterError::ReportOnce}) {
    const bool refuse = policy == sim::SerialWorker::AfterError::Refuse;
    sim::SerialWorker w(8, policy);
    std::atomic<bool> go{false};
    std::atomic<int> ran{0};
    w.push([&] {
      while (!go.load()) std::this_thread::yield();  // hold the queue until both are in
    });
    w.push([] { throw std::runtime_error("frame 3: disk full"); });
    w.push([&] { ++ran; });
    go = true;
    try {
      w.finish();
      ADD_FAILURE() << "finish() returned normally";
    } catch (const std::runtime_error& e) { EXPECT_STREQ(e.what(), "frame 3: disk full"); }
    EXPECT_EQ(ran.load(), 0);
    if (refuse) {
      EXPECT_THROW(w.push([&] { ++ran; }), std::runtime_error);
      EXPECT_THROW(w.finish(), std::runtime_error);
      EXPECT_EQ(ran.load(), 0);
    } else {
      EXPECT_NO_THROW(w.finish());
      w.push([&] { ++ran; });
      w.finish();
      EXPECT_EQ(ran.load(), 1);
    }
  }
}

TEST(SerialWorker, DropDiscardsTheJobsNotYetStarted) {
  std::atomic<bool> go{false}, started{false};
  std::atomic<int> ran{0};
  sim::SerialWorker w(8);
  w.push([&] {
    started = true;
    while (!go.load()) std::this_thread::yield();
    ++ran;
  });
  for (int k = 0; k < 5; ++k) w.push([&] { ++ran; });
  while (!started.load()) std::this_thread::yield();
  w.drop();
  go = true;
  w.finish();
  EXPECT_EQ(ran.load(), 1);  // the running job ends; the five queued behind it never run
}
