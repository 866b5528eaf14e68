#include "sim/base/simd_available.hpp"

namespace sim {

bool simd_available() {
  static const bool avx2 = [] {
    __builtin_cpu_init();  // harmless after libgcc's own initialisation; needed before it
    return __builtin_cpu_supports("avx2") != 0;
  }();
  return avx2;
}

}  // namespace sim
