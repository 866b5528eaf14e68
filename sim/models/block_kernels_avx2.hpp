// The AVX2 twin of block_kernels_scalar.hpp: a block's rows 0–2 in lanes 0–2 of one register,
// the same operations per entry, so bitwise the scalar result. Used only inside functions compiled
// for AVX2 (SIM_AVX2_FN) and chosen at run time (simd_available).
#pragma once
#include <cstring>

#include "sim/base/simd.hpp"
#include "sim/base/types.hpp"
#include "sim/models/block_kernels_scalar.hpp"  // ScaledGrad

namespace sim {

struct AvxBlocks {
  using V = simd::d4;
  static SIM_INLINE V load(const double* p) { return V{p[0], p[1], p[2], 0.0}; }
  static SIM_INLINE V zero() { return V{}; }
  static SIM_INLINE void store(const V& a, double* p) { std::memcpy(p, &a, 3 * sizeof(double)); }
  static SIM_INLINE V mul(const Mat3& B, const double* x) {
    // Columns 0 and 1 as 32-byte loads, column 2 from entries 5–8 moved down one lane (no read
    // past the block); lane 3 of the columns is zeroed, so the extra lane stays 0 whatever x.
    const double* b = B.data();
    V c0, c1, t;
    std::memcpy(&c0, b, sizeof(V));
    std::memcpy(&c1, b + 3, sizeof(V));
    std::memcpy(&t, b + 5, sizeof(V));
    const simd::m4 keep = {-1, -1, -1, 0};
    c0 = (V)((simd::m4)c0 & keep);
    c1 = (V)((simd::m4)c1 & keep);
    const V c2 = (V)((simd::m4)__builtin_shufflevector(t, t, 1, 2, 3, 3) & keep);
    return (c0 * x[0] + c1 * x[1]) + c2 * x[2];
  }
  static SIM_INLINE void add(V& a, const V& t) { a += t; }
  static SIM_INLINE void sub(V& a, const V& t) { a -= t; }
  // The block's nine entries, column-major, as two lane vectors (entries 0–3: (k, c) = (0,0),
  // (1,0), (2,0), (0,1); 4–7: (1,1), (2,1), (0,2), (1,2)) and entry 8 = (2,2) alone; the diagonal
  // ones are lane 0 of each vector and entry 8. The same per-entry operations as ScalarBlocks.
  static SIM_INLINE V k0(const Vec3& a) { return V{a[0], a[1], a[2], a[0]}; }
  static SIM_INLINE V c0(const Vec3& a) { return V{a[0], a[0], a[0], a[1]}; }
  static SIM_INLINE V k1(const Vec3& a) { return V{a[1], a[2], a[0], a[1]}; }
  static SIM_INLINE V c1(const Vec3& a) { return V{a[1], a[1], a[2], a[2]}; }
  static SIM_INLINE void add_entries(Mat3& B, V e0, V e1, double e8, double d) {
    const simd::m4 lane0 = {-1, 0, 0, 0};
    e0 = lane0 ? e0 + d : e0;
    e1 = lane0 ? e1 + d : e1;
    double* b = B.data();
    V b0, b1;
    std::memcpy(&b0, b, sizeof(V));
    std::memcpy(&b1, b + 4, sizeof(V));
    b0 += e0, b1 += e1;
    std::memcpy(b, &b0, sizeof(V));
    std::memcpy(b + 4, &b1, sizeof(V));
    b[8] += e8 + d;
  }
  static SIM_INLINE void add_block(Mat3& B, const ScaledGrad& a, const Vec3& gb, double d) {
    const Vec3 &la = a.l, &ma = a.m;
    add_entries(B, k0(la) * c0(gb) + k0(gb) * c0(ma), k1(la) * c1(gb) + k1(gb) * c1(ma), la[2] * gb[2] + gb[2] * ma[2],
                d);
  }
  static SIM_INLINE void update_block(Mat3& B, const ScaledGrad& a, const ScaledGrad& a_old, const Vec3& gb,
                                      const Vec3& ob, double d) {
    const Vec3 &la = a.l, &ma = a.m, &lo = a_old.l, &mo = a_old.m;
    add_entries(B, (k0(la) * c0(gb) - k0(lo) * c0(ob)) + (k0(gb) * c0(ma) - k0(ob) * c0(mo)),
                (k1(la) * c1(gb) - k1(lo) * c1(ob)) + (k1(gb) * c1(ma) - k1(ob) * c1(mo)),
                (la[2] * gb[2] - lo[2] * ob[2]) + (gb[2] * ma[2] - ob[2] * mo[2]), d);
  }
};

}  // namespace sim
