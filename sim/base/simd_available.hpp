// Whether the CPU runs the four-lane (AVX2) kernels; they are chosen at run time on this answer.
#pragma once

// A function compiled for AVX2, called only where simd_available() (declarable in any header: it
// needs no vector type).
#define SIM_AVX2_FN __attribute__((target("avx2")))

namespace sim {

bool simd_available();

}  // namespace sim
