#include "png_writer.hpp"

#include "video_encoder.hpp"

#include "sim/base/types.hpp"

namespace render {

PngWriter::PngWriter(size_t capacity) : cap_(capacity ? capacity : 1), worker_(cap_) {}

void PngWriter::push(std::string path, Image img) {
  worker_.push([this, path = std::move(path), img = std::move(img)]() mutable {
    const auto t0 = sim::Clock::now();
    if (!path.empty()) write_png(path, img);
    if (video_) video_->write(img);
    encode_ms_ += sim::ms_between(t0);
    written_ += !path.empty();
    std::lock_guard<std::mutex> l(m_);
    if (spare_.size() <= cap_) spare_.push_back(std::move(img));
  });
}

Image PngWriter::spare() {
  std::lock_guard<std::mutex> l(m_);
  if (spare_.empty()) return Image{};
  Image img = std::move(spare_.back());
  spare_.pop_back();
  return img;
}

}  // namespace render
