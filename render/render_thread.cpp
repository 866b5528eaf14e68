#include "render_thread.hpp"

#include <memory>

#include "context.hpp"
#include "renderer.hpp"

namespace render {

RenderThread::RenderThread(const std::string& backend, size_t capacity)
    : backend_(backend), cap_(capacity ? capacity : 1) {
  th_ = std::thread([this] { run(); });
  std::unique_lock<std::mutex> l(m_);
  cv_.wait(l, [&] { return ready_ || err_; });
  if (err_) {  // the thread has ended: nothing was created
    l.unlock();
    th_.join();
    std::rethrow_exception(err_);
  }
}

RenderThread::~RenderThread() {
  {
    std::lock_guard<std::mutex> l(m_);
    stop_ = true;
    q_.clear();
  }
  cv_.notify_all();
  if (th_.joinable()) th_.join();
}

void RenderThread::post(Job job) {
  std::unique_lock<std::mutex> l(m_);
  cv_.wait(l, [&] { return q_.size() < cap_ || err_; });
  if (err_) std::rethrow_exception(std::exchange(err_, nullptr));
  q_.push_back(std::move(job));
  cv_.notify_all();
}

void RenderThread::finish() {
  std::unique_lock<std::mutex> l(m_);
  cv_.wait(l, [&] { return (q_.empty() && !busy_) || err_; });
  if (err_) std::rethrow_exception(std::exchange(err_, nullptr));  // the failed job has ended
}

void RenderThread::run() {
  // The context and the renderer live and die on this thread, GL objects with them.
  std::unique_ptr<GlContext> ctx;
  std::unique_ptr<Renderer> renderer;
  try {
    ctx = create_context(backend_);
    renderer = std::make_unique<Renderer>(*ctx);
  } catch (...) {
    renderer.reset();
    ctx.reset();
    std::lock_guard<std::mutex> l(m_);
    err_ = std::current_exception();
    cv_.notify_all();
    return;
  }
  std::unique_lock<std::mutex> l(m_);
  ready_ = true;
  cv_.notify_all();
  while (true) {
    cv_.wait(l, [&] { return stop_ || !q_.empty(); });
    if (stop_) break;
    Job job = std::move(q_.front());
    q_.pop_front();
    busy_ = true;
    cv_.notify_all();
    l.unlock();
    std::exception_ptr e;
    try {
      job(*renderer);
    } catch (...) { e = std::current_exception(); }
    job = nullptr;  // what it captured goes now, not with the next job
    l.lock();
    busy_ = false;
    if (e) {
      if (!err_) err_ = e;
      q_.clear();
    }
    cv_.notify_all();
  }
  l.unlock();
  renderer.reset();
  ctx.reset();
}

}  // namespace render
