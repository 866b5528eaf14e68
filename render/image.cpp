#include "image.hpp"

#include <spng.h>

#include <algorithm>
#include <cstdlib>
#include <memory>
#include <stdexcept>

#include "sim/io/atomic_file.hpp"
#include "sim/io/read_file.hpp"

namespace render {
namespace {
struct CtxFree {
  void operator()(spng_ctx* c) const { spng_ctx_free(c); }
};
using Ctx = std::unique_ptr<spng_ctx, CtxFree>;
}  // namespace

std::string encode_png(const Image& img, int level) {
  Ctx ctx(spng_ctx_new(SPNG_CTX_ENCODER));
  if (!ctx) throw std::runtime_error("png: out of memory");
  spng_set_option(ctx.get(), SPNG_ENCODE_TO_BUFFER, 1);
  spng_set_option(ctx.get(), SPNG_IMG_COMPRESSION_LEVEL, level);
  spng_set_option(ctx.get(), SPNG_FILTER_CHOICE, SPNG_DISABLE_FILTERING);
  const size_t n = static_cast<size_t>(img.width) * img.height;
  bool opaque = true;
  for (size_t i = 0; i < n && opaque; ++i) opaque = img.rgba[4 * i + 3] == 255;
  std::vector<uint8_t> rgb;
  if (opaque) {
    rgb.resize(3 * n);
    for (size_t i = 0; i < n; ++i)
      rgb[3 * i] = img.rgba[4 * i], rgb[3 * i + 1] = img.rgba[4 * i + 1], rgb[3 * i + 2] = img.rgba[4 * i + 2];
  }
  spng_ihdr ihdr{};
  ihdr.width = static_cast<uint32_t>(img.width);
  ihdr.height = static_cast<uint32_t>(img.height);
  ihdr.bit_depth = 8;
  ihdr.color_type = opaque ? SPNG_COLOR_TYPE_TRUECOLOR : SPNG_COLOR_TYPE_TRUECOLOR_ALPHA;
  spng_set_ihdr(ctx.get(), &ihdr);
  int err = opaque ? spng_encode_image(ctx.get(), rgb.data(), rgb.size(), SPNG_FMT_PNG, SPNG_ENCODE_FINALIZE)
                   : spng_encode_image(ctx.get(), img.rgba.data(), img.rgba.size(), SPNG_FMT_PNG, SPNG_ENCODE_FINALIZE);
  if (err) throw std::runtime_error(std::string("png: encode failed: ") + spng_strerror(err));
  size_t len = 0;
  void* buf = spng_get_png_buffer(ctx.get(), &len, &err);
  if (!buf || err) throw std::runtime_error(std::string("png: encode failed: ") + spng_strerror(err));
  std::string out(static_cast<const char*>(buf), len);
  std::free(buf);
  return out;
}

Image decode_png(const std::string& bytes, const std::string& name) {
  Ctx ctx(spng_ctx_new(0));
  if (!ctx) throw std::runtime_error("png: out of memory");
  spng_set_image_limits(ctx.get(), 16384, 16384);
  spng_set_chunk_limits(ctx.get(), 64u << 20, 64u << 20);
  spng_set_png_buffer(ctx.get(), bytes.data(), bytes.size());
  spng_ihdr ihdr{};
  int err = spng_get_ihdr(ctx.get(), &ihdr);
  if (err) throw sim::InputError(name + ": expected a PNG image (" + spng_strerror(err) + ")");
  size_t size = 0;
  err = spng_decoded_image_size(ctx.get(), SPNG_FMT_RGBA8, &size);
  if (err) throw sim::InputError(name + ": expected a PNG image (" + spng_strerror(err) + ")");
  Image img;
  img.width = static_cast<int>(ihdr.width);
  img.height = static_cast<int>(ihdr.height);
  img.rgba.resize(size);
  err = spng_decode_image(ctx.get(), img.rgba.data(), size, SPNG_FMT_RGBA8, 0);
  if (err) throw sim::InputError(name + ": expected a complete PNG image (" + spng_strerror(err) + ")");
  return img;
}

Image read_png(const std::string& path) { return decode_png(sim::read_binary_file(path), path); }

void write_png(const std::string& path, const Image& img) { sim::write_file_atomic(path, encode_png(img)); }

}  // namespace render
