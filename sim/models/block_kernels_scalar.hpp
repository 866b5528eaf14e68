// The 3×3 block products and block updates of the FEM's system matrix and its solver, scalar code
// (the AVX2 twin, bitwise the same per entry, is block_kernels_avx2.hpp). Include only in files
// built with -ffp-contract=off.
#pragma once
#include <array>

#include "sim/base/simd.hpp"
#include "sim/base/types.hpp"

namespace sim {

// Corner a's rotated gradient scaled for the assembly: l = Vλ·g_a, m = Vμ·g_a.
struct ScaledGrad {
  Vec3 l, m;
};

// The solve's 3×3 block products (a block column-major, as Mat3 stores it; vectors as 3 doubles):
// t = B·x entry by entry as (B(i,0)·x0 + B(i,1)·x1) + B(i,2)·x2, then acc + t or acc − t. Scalar
// code (three entries) and AVX2 code (rows 0–2 in the lanes 0–2 of one register, lane 3 zero) do
// exactly these operations per entry, so both give bitwise the same result (sim/base/simd.hpp's
// contract; their users are built with -ffp-contract=off).
struct ScalarBlocks {
  using V = std::array<double, 3>;
  static SIM_INLINE V load(const double* p) { return {p[0], p[1], p[2]}; }
  static SIM_INLINE V zero() { return {0.0, 0.0, 0.0}; }
  static SIM_INLINE void store(const V& a, double* p) { p[0] = a[0], p[1] = a[1], p[2] = a[2]; }
  static SIM_INLINE V mul(const Mat3& B, const double* x) {
    const double* b = B.data();
    V t;
    for (int i = 0; i < 3; ++i) t[i] = (b[i] * x[0] + b[3 + i] * x[1]) + b[6 + i] * x[2];
    return t;
  }
  static SIM_INLINE void add(V& a, const V& t) { a[0] += t[0], a[1] += t[1], a[2] += t[2]; }
  static SIM_INLINE void sub(V& a, const V& t) { a[0] -= t[0], a[1] -= t[1], a[2] -= t[2]; }
  // The assembly's block updates (a tet corner pair's R·K·Rᵀ block, scaled): per entry (k, c),
  // B(k, c) += e + (k == c ? d : nothing), e = la_k gb_c + gb_k ma_c (add_block) or
  // (la_k gb_c − lo_k ob_c) + (gb_k ma_c − ob_k mo_c) (update_block: new minus old in one pass),
  // (la, ma) the corner's ScaledGrad, (lo, mo) the one the block was built with.
  template <class E>
  static SIM_INLINE void add_entries(Mat3& B, E&& e, double d) {
    for (int c = 0; c < 3; ++c)
      for (int k = 0; k < 3; ++k) {
        double v = e(k, c);
        if (k == c) v += d;
        B(k, c) += v;
      }
  }
  static SIM_INLINE void add_block(Mat3& B, const ScaledGrad& a, const Vec3& gb, double d) {
    const Vec3 &la = a.l, &ma = a.m;
    add_entries(
        B, [&](int k, int c) { return la[k] * gb[c] + gb[k] * ma[c]; }, d);
  }
  static SIM_INLINE void update_block(Mat3& B, const ScaledGrad& a, const ScaledGrad& a_old, const Vec3& gb,
                                      const Vec3& ob, double d) {
    const Vec3 &la = a.l, &ma = a.m, &lo = a_old.l, &mo = a_old.m;
    add_entries(
        B, [&](int k, int c) { return (la[k] * gb[c] - lo[k] * ob[c]) + (gb[k] * ma[c] - ob[k] * mo[c]); }, d);
  }
};

}  // namespace sim
