// A stable sort into a caller's buffer: std::stable_sort allocates its buffer on every call, and
// a step must not allocate once its buffers have grown. Bottom-up merge sort; the same order as
// std::stable_sort (std::merge keeps equal elements of the first run first).
#pragma once
#include <algorithm>
#include <vector>

namespace sim {

template <class T, class Less>
void stable_sort_with(std::vector<T>& v, std::vector<T>& buf, Less less) {
  const size_t n = v.size();
  if (n < 2) return;
  buf.resize(n);
  for (size_t w = 1; w < n; w *= 2) {
    for (size_t lo = 0; lo < n; lo += 2 * w) {
      const size_t mid = std::min(lo + w, n), hi = std::min(lo + 2 * w, n);
      std::merge(v.begin() + lo, v.begin() + mid, v.begin() + mid, v.begin() + hi, buf.begin() + lo, less);
    }
    v.swap(buf);
  }
}

}  // namespace sim
