// A step allocates nothing once its buffers have grown (a real-time step must not wait on the
// allocator): every operator new of this binary is counted while a flag is up. And the contact
// sort that replaced std::stable_sort (which allocates a buffer per call) orders as it does.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <memory>
#include <new>
#include <random>

#include "sim/base/stable_sort.hpp"
#include "sim/io/scene.hpp"

namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_allocations{0};
void count() {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace

// Every operator new of this test binary (alloc_tests, a binary of its own for this reason, and
// not in the sanitizer tree, whose runtime owns operator new).
void* operator new(size_t n) {
  count();
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, size_t) noexcept { std::free(p); }

namespace {
long allocations_in(sim::World& w, int steps) {
  g_allocations = 0;
  g_counting = true;
  for (int k = 0; k < steps; ++k) w.step();
  g_counting = false;
  return g_allocations.load();
}
}  // namespace

// fig4's two tumours in contact: stages 1–4 and the FEM on both bodies every step. After 300
// steps (the contact set has reached its size) the next 300 allocate nothing.
TEST(StepAllocations, AContactStepAllocatesNothingOnceItsBuffersHaveGrown) {
  const sim::Scene sc = sim::load_scene(std::string(SOFTCONTACT_SOURCE_DIR) + "/scenes/fig4_two_tumours.json", {});
  sim::World w = sim::build_world(sc);
  for (int k = 0; k < 300; ++k) w.step();
  {  // the counter sees an allocation (an untouched hook would pass the test below vacuously)
    g_allocations = 0;
    g_counting = true;
    auto v = std::make_unique<std::vector<double>>(1000);
    g_counting = false;
    ASSERT_GE(g_allocations.load(), 2) << v->size();
  }
  EXPECT_GT(w.contact(0).colliding.size() + w.contact(1).colliding.size(), 0u) << "the tumours should be in contact";
  EXPECT_EQ(allocations_in(w, 300), 0);
}

TEST(StepAllocations, StableSortWithABufferOrdersAsStdStableSort) {
  std::mt19937 rng(7);
  std::vector<std::pair<int, int>> buf;
  for (int n : {0, 1, 2, 3, 7, 64, 100, 1000}) {
    std::vector<std::pair<int, int>> v(n);
    for (int i = 0; i < n; ++i) v[i] = {static_cast<int>(rng() % 10), i};  // many ties: the second says where from
    auto want = v;
    auto by_key = [](const auto& a, const auto& b) { return a.first < b.first; };
    std::stable_sort(want.begin(), want.end(), by_key);
    sim::stable_sort_with(v, buf, by_key);
    EXPECT_EQ(v, want) << n;
  }
}
