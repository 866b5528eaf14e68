#include "render/image_diff.hpp"

#include <algorithm>
#include <cmath>

namespace render {
namespace {

constexpr double kMaxYiq = 35215.0;  // the YIQ distance of black to white

double blend(double c, double a) { return 255 + (c - 255) * a; }  // over white
double rgb2y(double r, double g, double b) { return r * 0.29889531 + g * 0.58662247 + b * 0.11448223; }
double rgb2i(double r, double g, double b) { return r * 0.59597799 - g * 0.27417610 - b * 0.32180189; }
double rgb2q(double r, double g, double b) { return r * 0.21147017 - g * 0.52261711 + b * 0.31114694; }

// The YIQ distance of p and q, negative when p is the brighter (its sign: lighter or darker);
// `y_only`: the brightness difference y(p) − y(q) alone.
double color_delta(const uint8_t* p, const uint8_t* q, bool y_only) {
  if (p[0] == q[0] && p[1] == q[1] && p[2] == q[2] && p[3] == q[3]) return 0;
  double r1 = p[0], g1 = p[1], b1 = p[2], r2 = q[0], g2 = q[1], b2 = q[2];
  if (p[3] < 255) {
    const double a = p[3] / 255.0;
    r1 = blend(r1, a), g1 = blend(g1, a), b1 = blend(b1, a);
  }
  if (q[3] < 255) {
    const double a = q[3] / 255.0;
    r2 = blend(r2, a), g2 = blend(g2, a), b2 = blend(b2, a);
  }
  const double y1 = rgb2y(r1, g1, b1), y2 = rgb2y(r2, g2, b2), y = y1 - y2;
  if (y_only) return y;
  const double i = rgb2i(r1, g1, b1) - rgb2i(r2, g2, b2), qq = rgb2q(r1, g1, b1) - rgb2q(r2, g2, b2);
  const double d = 0.5053 * y * y + 0.299 * i * i + 0.1957 * qq * qq;
  return y1 > y2 ? -d : d;
}

// Three or more of (x, y)'s neighbours have exactly its colour (an image border counts as one).
bool has_many_siblings(const Image& img, int x1, int y1) {
  const int x0 = std::max(x1 - 1, 0), y0 = std::max(y1 - 1, 0);
  const int x2 = std::min(x1 + 1, img.width - 1), y2 = std::min(y1 + 1, img.height - 1);
  int zeroes = (x1 == x0 || x1 == x2 || y1 == y0 || y1 == y2) ? 1 : 0;
  const uint8_t* p = img.px(x1, y1);
  for (int x = x0; x <= x2; ++x)
    for (int y = y0; y <= y2; ++y) {
      if (x == x1 && y == y1) continue;
      const uint8_t* q = img.px(x, y);
      if (p[0] == q[0] && p[1] == q[1] && p[2] == q[2] && p[3] == q[3]) ++zeroes;
      if (zeroes > 2) return true;
    }
  return false;
}

// pixelmatch's detector: (x, y) of `img` lies on an anti-aliased edge when its neighbours hold
// both a darker and a brighter pixel, at most two equal ones, and the darkest or the brightest of
// them sits in a flat region in both images.
bool antialiased(const Image& img, int x1, int y1, const Image& other) {
  const int x0 = std::max(x1 - 1, 0), y0 = std::max(y1 - 1, 0);
  const int x2 = std::min(x1 + 1, img.width - 1), y2 = std::min(y1 + 1, img.height - 1);
  int zeroes = (x1 == x0 || x1 == x2 || y1 == y0 || y1 == y2) ? 1 : 0;
  double lo = 0, hi = 0;
  int lox = 0, loy = 0, hix = 0, hiy = 0;
  const uint8_t* p = img.px(x1, y1);
  for (int x = x0; x <= x2; ++x)
    for (int y = y0; y <= y2; ++y) {
      if (x == x1 && y == y1) continue;
      const double d = color_delta(p, img.px(x, y), true);
      if (d == 0) {
        if (++zeroes > 2) return false;
      } else if (d < lo) {
        lo = d, lox = x, loy = y;
      } else if (d > hi) {
        hi = d, hix = x, hiy = y;
      }
    }
  if (lo == 0 || hi == 0) return false;
  return (has_many_siblings(img, lox, loy) && has_many_siblings(other, lox, loy)) ||
         (has_many_siblings(img, hix, hiy) && has_many_siblings(other, hix, hiy));
}

}  // namespace

DiffResult compare_images(const Image& a, const Image& b, const DiffOptions& o, Image* diff) {
  DiffResult r;
  if (a.width != b.width || a.height != b.height) {
    r.same_size = false;
    return r;
  }
  const int w = a.width, h = a.height;
  const double max_delta = kMaxYiq * o.threshold * o.threshold;
  if (diff) {
    diff->width = w, diff->height = h;
    diff->rgba.assign(static_cast<size_t>(w) * h * 4, 255);
  }
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const double d = std::abs(color_delta(a.px(x, y), b.px(x, y), false));
      r.max_delta = std::max(r.max_delta, d);
      int kind = 0;  // 0 same, 1 anti-aliased, 2 differs
      if (d > max_delta) kind = o.detect_antialiasing && (antialiased(a, x, y, b) || antialiased(b, x, y, a)) ? 1 : 2;
      r.antialiased += kind == 1;
      r.differing += kind == 2;
      if (diff) {
        uint8_t* q = diff->px(x, y);
        const uint8_t* s = a.px(x, y);
        const auto grey = static_cast<uint8_t>(255 + (rgb2y(s[0], s[1], s[2]) - 255) * 0.1);
        const uint8_t colour[3][3] = {{grey, grey, grey}, {255, 255, 0}, {255, 0, 0}};
        std::copy_n(colour[kind], 3, q);
      }
    }
  const double n = static_cast<double>(w) * h;
  r.fraction = n > 0 ? r.differing / n : 0.0;
  r.max_delta = std::sqrt(r.max_delta / kMaxYiq);
  r.match = r.differing <= o.max_pixels || r.differing <= o.max_fraction * n;
  return r;
}

}  // namespace render
