// Four-lane double vectors for the FEM's per-tet kernels (internal to sim/): GCC's vector
// extension, used only inside functions compiled for AVX2 and chosen at run time (simd_available).
// Contract: a kernel written once as a template over double / d4 performs in each lane exactly the
// scalar operations, in the same order — +, −, ×, ÷, √ and selects, no FMA (the files using this
// are built with -ffp-contract=off) — so the lanes are bitwise the scalar results.
#pragma once
#include <immintrin.h>

#include "sim/base/simd_available.hpp"

#include <cmath>

// The helpers are always inlined into the AVX2 functions, so GCC's ABI note about passing
// 32-byte vectors by value does not apply; sim/CMakeLists.txt builds their user with -Wno-psabi
// (a #pragma here did not silence the note).

namespace sim::simd {

typedef double d4 __attribute__((vector_size(32)));
typedef decltype(d4{} < d4{}) m4;

#define SIM_INLINE __attribute__((always_inline)) inline
// Helpers on d4 that use AVX intrinsics, and the AVX2 functions that call them.
#define SIM_AVX2 __attribute__((always_inline, target("avx2"))) inline
SIM_INLINE bool any(bool m) { return m; }
SIM_INLINE bool any(m4 m) { return (m[0] | m[1] | m[2] | m[3]) != 0; }
SIM_INLINE bool all(bool m) { return m; }
SIM_INLINE bool all(m4 m) { return (m[0] & m[1] & m[2] & m[3]) != 0; }
SIM_INLINE double vsqrt(double x) { return std::sqrt(x); }
// Per lane; the user is built with -fno-math-errno, so this is vsqrtpd (correctly rounded, as
// std::sqrt is) and not four sqrtsd with an errno branch each.
SIM_INLINE d4 vsqrt(d4 x) { return d4{std::sqrt(x[0]), std::sqrt(x[1]), std::sqrt(x[2]), std::sqrt(x[3])}; }
SIM_INLINE double sel(bool m, double a, double b) { return m ? a : b; }
SIM_INLINE d4 sel(m4 m, d4 a, d4 b) { return m ? a : b; }
SIM_INLINE double vabs(double x) { return x < 0 ? -x : x; }
SIM_INLINE d4 vabs(d4 x) { return x < 0 ? -x : x; }

}  // namespace sim::simd
