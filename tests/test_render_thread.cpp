// The render thread (render/render_thread.hpp): jobs in order on one thread of its own, the same
// image as a renderer on the caller's thread, errors reaching the caller once, and a backend that
// cannot start failing in the constructor.
#include <gtest/gtest.h>

#include <atomic>
#include <stdexcept>
#include <thread>
#include <vector>

#include "render/context.hpp"
#include "render/render_thread.hpp"
#include "render/renderer.hpp"
#include "render_test_util.hpp"
#include "sim/io/scene.hpp"
#include "sim/snapshot.hpp"

using namespace render;

namespace {
const std::string kSrc = SOFTCONTACT_SOURCE_DIR;
}

TEST(RenderThread, JobsRunInOrderOnOneThreadOfItsOwn) {
  RenderThread rt("osmesa", 2);
  EXPECT_EQ(rt.backend(), "osmesa");
  std::vector<int> order;
  std::vector<std::thread::id> ids;
  for (int k = 0; k < 20; ++k)
    rt.post([&, k](Renderer&) {
      order.push_back(k);
      ids.push_back(std::this_thread::get_id());
    });
  rt.finish();  // orders the jobs' writes before these reads
  ASSERT_EQ(order.size(), 20u);
  for (int k = 0; k < 20; ++k) EXPECT_EQ(order[k], k);
  for (const auto& id : ids) EXPECT_EQ(id, ids[0]);
  EXPECT_NE(ids[0], std::this_thread::get_id());
}

// A frame drawn on the render thread is the frame a renderer on this thread draws, bit for bit.
TEST(RenderThread, DrawsTheSameImageAsARendererOnTheCallersThread) {
  const sim::FrameSnapshot snap = testutil::fig4_snapshot(kSrc);
  RenderOptions o;
  o.width = 320, o.height = 180;
  Panel p;
  p.frame = &snap;
  p.camera = frame_all(snap, 35, 16.0 / 9);
  p.hud.scene = "fig4";
  p.hud.method = "paper";
  RenderThread rt("osmesa");
  const Image there = rt.call([&](Renderer& R) { return R.render({p}, o); });
  auto ctx = create_context("osmesa");
  Renderer here(*ctx);
  const Image mine = here.render({p}, o);
  ASSERT_EQ(there.rgba.size(), size_t(320) * 180 * 4);
  EXPECT_EQ(there.rgba, mine.rgba);
}

// A job that throws: the next finish() rethrows its error, once; the jobs queued behind it are
// dropped (a frame sequence stops at its first failed frame); the thread then takes jobs again.
TEST(RenderThread, AJobsErrorReachesTheCallerOnceAndDropsTheJobsQueuedBehindIt) {
  RenderThread rt("osmesa", 2);
  std::atomic<bool> go{false}, started{false};
  int ran = 0;
  rt.post([&](Renderer&) {
    started = true;
    while (!go) std::this_thread::yield();
  });
  while (!started) std::this_thread::yield();
  rt.post([](Renderer&) { throw std::runtime_error("frame 7: disk full"); });
  rt.post([&](Renderer&) { ++ran; });  // queued behind the failing job
  go = true;
  try {
    rt.finish();
    FAIL() << "the job's error was lost";
  } catch (const std::runtime_error& e) { EXPECT_STREQ(e.what(), "frame 7: disk full"); }
  EXPECT_EQ(ran, 0);
  EXPECT_NO_THROW(rt.finish());  // reported once
  rt.post([&](Renderer&) { ++ran; });
  rt.finish();
  EXPECT_EQ(ran, 1);
  EXPECT_THROW(rt.call([](Renderer&) -> int { throw std::runtime_error("plot"); }), std::runtime_error);
  EXPECT_EQ(rt.call([](Renderer&) { return 42; }), 42);
}

TEST(RenderThread, ABackendThatCannotStartFailsInTheConstructor) {
  try {
    RenderThread rt("vulkan");
    FAIL() << "constructed without a context";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("expected 'osmesa' or 'egl'"), std::string::npos) << e.what();
  }
}
