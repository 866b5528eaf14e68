// Two images compared as a visual-regression check: pixelmatch's perceptual test (Kotsarenko &
// Ramos' YIQ colour distance per pixel, and its anti-aliasing detector), so that a rasteriser's
// edge pixels are forgiven while any real change of colour — one contact point — counts.
// In: two RGBA8 images of one size. Out: the differing pixels and, optionally, a diff image
// (the first image faded to grey, differing pixels red, forgiven anti-aliased pixels yellow).
#pragma once
#include "render/image.hpp"

namespace render {

struct DiffOptions {
  double threshold = 0.1;           // 0–1: largest YIQ distance a pixel may move, of black-to-white (pixelmatch's)
  bool detect_antialiasing = true;  // pixels on an anti-aliased edge (pixelmatch's test) are not counted
  long long max_pixels = 0;         // the images match if at most this many pixels differ,
  double max_fraction = 0;          // or at most this fraction of the pixels (the looser of the two)
};

struct DiffResult {
  bool same_size = true;
  long long differing = 0;    // pixels beyond the threshold, not anti-aliased
  long long antialiased = 0;  // pixels beyond the threshold forgiven as anti-aliasing
  double fraction = 0;        // differing / pixels
  double max_delta = 0;       // the largest YIQ distance found, 0–1 (as the threshold)
  bool match = false;
};

DiffResult compare_images(const Image& a, const Image& b, const DiffOptions& o, Image* diff_out = nullptr);

}  // namespace render
