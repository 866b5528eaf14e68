#include "png_writer.hpp"

#include "video_encoder.hpp"

#include "sim/base/types.hpp"

namespace render {

PngWriter::PngWriter(size_t capacity) : cap_(capacity ? capacity : 1), th_([this] { run(); }) {}

PngWriter::~PngWriter() {
  {
    std::lock_guard<std::mutex> l(m_);
    stop_ = true;
  }
  cv_.notify_all();
  th_.join();
}

void PngWriter::push(std::string path, Image img) {
  std::unique_lock<std::mutex> l(m_);
  cv_.wait(l, [&] { return q_.size() < cap_ || err_; });
  if (err_) std::rethrow_exception(err_);
  q_.emplace_back(std::move(path), std::move(img));
  cv_.notify_all();
}

void PngWriter::finish() {
  std::unique_lock<std::mutex> l(m_);
  cv_.wait(l, [&] { return (q_.empty() && !busy_) || err_; });
  if (err_) std::rethrow_exception(err_);
}

Image PngWriter::spare() {
  std::lock_guard<std::mutex> l(m_);
  if (spare_.empty()) return Image{};
  Image img = std::move(spare_.back());
  spare_.pop_back();
  return img;
}

void PngWriter::run() {
  std::unique_lock<std::mutex> l(m_);
  while (true) {
    cv_.wait(l, [&] { return stop_ || !q_.empty(); });
    if (q_.empty()) return;  // stop requested and nothing left
    auto job = std::move(q_.front());
    q_.pop_front();
    busy_ = true;
    cv_.notify_all();
    l.unlock();
    const auto t0 = sim::Clock::now();
    std::exception_ptr e;
    try {
      if (!job.first.empty()) write_png(job.first, job.second);
      if (video_) video_->write(job.second);
    } catch (...) { e = std::current_exception(); }
    const double ms = sim::ms_between(t0);
    l.lock();
    busy_ = false;
    encode_ms_ += ms;
    if (e) {
      if (!err_) err_ = e;
      q_.clear();
    } else {
      written_ += !job.first.empty();
      if (spare_.size() <= cap_) spare_.push_back(std::move(job.second));
    }
    cv_.notify_all();
  }
}

}  // namespace render
