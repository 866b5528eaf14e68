// A renderer on a thread of its own, so a frame sequence's simulation steps on while the last
// frame is drawn. In: jobs (functions of the Renderer), posted in order. Out: their effects, in
// that order, all on the one thread that created the GL context (a context is current on one
// thread only). Invariants: at most `capacity` jobs wait (post blocks beyond); a job's exception is
// rethrown once, by the next post(), call() or finish(), and the jobs queued after it are dropped.
#pragma once
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <utility>

#include "sim/base/serial_worker.hpp"

namespace render {

class Renderer;
class GlContext;

class RenderThread {
 public:
  using Job = std::function<void(Renderer&)>;
  // Starts the thread, which creates the context (`backend` as create_context takes it) and the
  // Renderer; returns once both exist, and throws create_context's or the Renderer's error here,
  // in the caller.
  explicit RenderThread(const std::string& backend, size_t capacity = 2);
  // Drops the jobs still queued (finish() first to run them), lets the running one end, joins.
  ~RenderThread();
  RenderThread(const RenderThread&) = delete;
  RenderThread& operator=(const RenderThread&) = delete;

  void post(Job job);
  // Returns when every accepted job has run.
  void finish() { worker_.finish(); }
  // f(renderer) on the render thread, after the jobs before it; its result (or exception) here.
  template <class F>
  auto call(F&& f) {
    std::optional<decltype(f(std::declval<Renderer&>()))> out;
    post([&](Renderer& r) { out.emplace(f(r)); });
    finish();
    return std::move(*out);
  }
  const std::string& backend() const { return backend_; }

 private:
  std::string backend_;
  // Made, used and destroyed on the worker's thread only.
  std::unique_ptr<GlContext> ctx_;
  std::unique_ptr<Renderer> renderer_;
  sim::SerialWorker worker_;  // last: destroyed first, tearing the two above down on its thread
};

}  // namespace render
