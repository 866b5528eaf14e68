// `diff`: what a user's CI compares between a golden run and a new one. Two PNGs (pixelmatch's
// perceptual test, render/image_diff.hpp), two run folders (every frame, and forces.csv), two
// forces.csv (column by column within tolerances) or two run.json (every recorded result).
// Out: one summary line per difference and one verdict line on stdout; diff images on request.
// Exit code 0 match, 1 differ; bad input throws sim::InputError (exit 2).
#pragma once
#include <string>

namespace app {

struct DiffCliOptions {
  std::string a, b;
  std::string out;  // a PNG pair: the diff image; two folders: a folder of diff images
  double threshold = 0.1;
  bool detect_antialiasing = true;
  long long max_pixels = 0;
  double max_fraction = 0;
  double rtol = 1e-6, atol = 1e-9;  // numbers (forces.csv, run.json): |a − b| ≤ atol + rtol·|b|
};

int run_diff(const DiffCliOptions& o);

}  // namespace app
