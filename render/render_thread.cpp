#include "render_thread.hpp"

#include "context.hpp"
#include "renderer.hpp"

namespace render {

RenderThread::RenderThread(const std::string& backend, size_t capacity)
    : backend_(backend), worker_(capacity, sim::SerialWorker::AfterError::ReportOnce, [this] {
        renderer_.reset();  // GL objects go before their context, on the context's thread
        ctx_.reset();
      }) {
  worker_.push([this] {
    ctx_ = create_context(backend_);
    renderer_ = std::make_unique<Renderer>(*ctx_);
  });
  worker_.finish();  // create_context's or the Renderer's error, here (the worker then ends)
}

RenderThread::~RenderThread() { worker_.drop(); }

void RenderThread::post(Job job) {
  worker_.push([this, job = std::move(job)] { job(*renderer_); });
}

}  // namespace render
