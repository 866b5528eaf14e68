#include "image.hpp"

#include <spng.h>

#include <algorithm>
#include <cstdlib>
#include <memory>
#include <stdexcept>

#include "sim/base/atomic_file.hpp"
#include "sim/base/read_file.hpp"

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

DiffResult compare_images(const Image& a, const Image& b, const DiffOptions& o, Image* diff) {
  DiffResult r;
  if (a.width != b.width || a.height != b.height) {
    r.same_size = false;
    return r;
  }
  const int w = a.width, h = a.height;
  auto cdiff = [](const uint8_t* p, const uint8_t* q) {
    int m = 0;
    for (int c = 0; c < 4; ++c) m = std::max(m, std::abs(int(p[c]) - int(q[c])));
    return m;
  };
  auto matches_near = [&](const Image& src, const Image& other, int x, int y) {
    const uint8_t* p = src.px(x, y);
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        int xx = x + dx, yy = y + dy;
        if (xx < 0 || yy < 0 || xx >= w || yy >= h) continue;
        if (cdiff(p, other.px(xx, yy)) <= o.channel_tolerance) return true;
      }
    return false;
  };
  if (diff) {
    diff->width = w;
    diff->height = h;
    diff->rgba.assign(static_cast<size_t>(w) * h * 4, 0);
  }
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      int d = cdiff(a.px(x, y), b.px(x, y));
      r.max_channel_diff = std::max(r.max_channel_diff, d);
      bool bad = d > o.channel_tolerance;
      if (bad && o.forgive_antialiasing && matches_near(a, b, x, y) && matches_near(b, a, x, y)) bad = false;
      if (bad) ++r.differing;
      if (diff) {
        uint8_t* q = diff->px(x, y);
        const uint8_t* s = a.px(x, y);
        uint8_t g = static_cast<uint8_t>((s[0] + s[1] + s[2]) / 12 + 170);  // faded original
        q[0] = bad ? 255 : (d > o.channel_tolerance ? 255 : g);
        q[1] = bad ? 0 : (d > o.channel_tolerance ? 200 : g);
        q[2] = bad ? 0 : g;
        q[3] = 255;
      }
    }
  r.fraction = (w > 0 && h > 0) ? double(r.differing) / (double(w) * h) : 0.0;
  r.match = r.fraction <= o.max_fraction;
  return r;
}

}  // namespace render
