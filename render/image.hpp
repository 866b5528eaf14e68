// RGBA8 images in memory (rows top-down) and PNG encode/decode (the comparison of two is
// render/image_diff.hpp).
// Invariants: encode_png/decode_png never write partial files; write_png is atomic.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

namespace render {

struct Image {
  int width = 0, height = 0;
  std::vector<uint8_t> rgba;  // width·height·4, row 0 at the top
  uint8_t* px(int x, int y) { return &rgba[(static_cast<size_t>(y) * width + x) * 4]; }
  const uint8_t* px(int x, int y) const { return &rgba[(static_cast<size_t>(y) * width + x) * 4]; }
};

// zlib level 1, no row filter; 8-bit RGB when every pixel is opaque (the renderer's frames),
// RGBA otherwise — decoding gives back the same RGBA either way. On the shipped scenes' frames this
// encodes faster than RGBA with the "up" filter, into smaller files (docs/performance.md).
std::string encode_png(const Image& img, int compression_level = 1);
Image decode_png(const std::string& bytes, const std::string& name);  // throws InputError-like runtime_error
Image read_png(const std::string& path);
void write_png(const std::string& path, const Image& img);  // atomic

}  // namespace render
