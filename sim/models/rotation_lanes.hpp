// The polar rotation's iteration as one template over a scalar (T = double, M = bool) and four
// lanes (T = simd::d4, M = simd::m4), shared by extract_rotation and the per-tet FEM kernel, so a
// lane's result is bitwise the scalar one. Include only in files built with -ffp-contract=off.
#pragma once
#include <cfloat>
#include <cmath>

#include "sim/base/simd.hpp"

namespace sim::rotation_lanes {

using namespace simd;

// One template for one tet (T = double, M = bool) and four (T = d4, M = m4), per sim/base/simd.hpp's
// contract, so a lane's result is bitwise the scalar one.

// cos(w/2) and sin(w/2)/w for w² = dd: Taylor to w⁴ below w² = 1e-4 (the first term left out is
// w⁶/46080 < 2.2e-17 in cos(w/2), w⁶/645120 < 1.6e-18 in sin(w/2)/w: under round-off; a warm-
// started update is almost always that small, and libm's sin and cos are not cheap), else libm,
// lane by lane.
SIM_INLINE void half_angle(double dd, double& c, double& s) {
  if (dd < 1e-4) {
    c = 1.0 + dd * (-1.0 / 8.0 + dd * (1.0 / 384.0));
    s = 0.5 + dd * (-1.0 / 48.0 + dd * (1.0 / 3840.0));
  } else {
    const double w = std::sqrt(dd);
    c = std::cos(0.5 * w);
    s = std::sin(0.5 * w) / w;
  }
}
SIM_INLINE void half_angle(d4 dd, d4& c, d4& s) {
  c = 1.0 + dd * (-1.0 / 8.0 + dd * (1.0 / 384.0));
  s = 0.5 + dd * (-1.0 / 48.0 + dd * (1.0 / 3840.0));
  const m4 big = dd >= 1e-4;
  if (any(big))
    for (int l = 0; l < 4; ++l)
      if (big[l]) {
        double cl, sl;
        half_angle(dd[l], cl, sl);
        c[l] = cl, s[l] = sl;
      }
}

// R (row-major r[3i+j]) of the unit quaternion (w, x, y, z).
template <class T>
SIM_INLINE void quat_matrix(const T* q, T* r) {
  const T w = q[0], x = q[1], y = q[2], z = q[3];
  const T tx = 2 * x, ty = 2 * y, tz = 2 * z;
  const T twx = tx * w, twy = ty * w, twz = tz * w, txx = tx * x, txy = ty * x, txz = tz * x, tyy = ty * y,
          tyz = tz * y, tzz = tz * z;
  r[0] = 1 - (tyy + tzz), r[1] = txy - twz, r[2] = txz + twy;
  r[3] = txy + twz, r[4] = 1 - (txx + tzz), r[5] = tyz - twx;
  r[6] = txz - twy, r[7] = tyz + twx, r[8] = 1 - (txx + tyy);
}

// S = RᵀA (row-major).
template <class T>
SIM_INLINE void rt_times(const T* r, const T* a, T* s) {
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) s[3 * i + j] = r[i] * a[j] + r[3 + i] * a[3 + j] + r[6 + i] * a[6 + j];
}

// The iteration of rotation_iterate on A (scale sc), lanes in `active`. Returns the iterations run
// (the most of any lane).
template <class T, class M>
SIM_INLINE int iterate_on(const T* A, const T& sc, T* q, M active, int max_iter, double tol) {
  const double tol2 = tol * tol;
  int it = 0;
  while (it < max_iter && any(active)) {
    ++it;
    T R[9], S[9];
    quat_matrix(q, R);
    rt_times(R, A, S);
    const T t0 = S[7] - S[5], t1 = S[2] - S[6], t2 = S[3] - S[1];
    const T tr = S[0] + S[4] + S[8];
    // G = tr S·I − sym S. Positive definite by Sylvester's criterion, with margins relative to
    // the matrix's own scale, or the scalar step is taken. G is symmetric: [g00 g01 g02; g01 g11
    // g12; g02 g12 g22]; its adjugate gives both the leading minors and the Newton step G⁻¹τ =
    // adj(G)·τ / det G.
    const T g00 = tr - S[0], g11 = tr - S[4], g22 = tr - S[8];
    const T g01 = -0.5 * (S[1] + S[3]), g02 = -0.5 * (S[2] + S[6]), g12 = -0.5 * (S[5] + S[7]);
    const T c00 = g11 * g22 - g12 * g12, c01 = g02 * g12 - g01 * g22, c02 = g01 * g12 - g02 * g11;
    const T m2 = g00 * g11 - g01 * g01, m3 = g00 * c00 + g01 * c01 + g02 * c02;
    const T c11 = g00 * g22 - g02 * g02, c12 = g01 * g02 - g00 * g12;
    const M pd = (g00 > 1e-3 * sc) & (m2 > 1e-6 * sc * sc) & (m3 > 1e-9 * sc * sc * sc);
    const T im3 = 1.0 / sel(pd, m3, T{} + 1.0);
    T d0 = (c00 * t0 + c01 * t1 + c02 * t2) * im3, d1 = (c01 * t0 + c11 * t1 + c12 * t2) * im3,
      d2 = (c02 * t0 + c12 * t1 + m2 * t2) * im3;
    const M newton = pd & (d0 * d0 + d1 * d1 + d2 * d2 <= 0.25);
    const T is = 1.0 / (vabs(tr) + 1e-9 * sc);
    d0 = sel(newton, d0, t0 * is), d1 = sel(newton, d1, t1 * is), d2 = sel(newton, d2, t2 * is);
    const T dd = d0 * d0 + d1 * d1 + d2 * d2;
    active = active & (dd >= tol2);
    if (!any(active)) break;
    // q ← q·exp([d]×), normalised.
    T c, s;
    half_angle(dd, c, s);
    const T ex = s * d0, ey = s * d1, ez = s * d2;
    const T w = q[0], x = q[1], y = q[2], z = q[3];
    T nw = w * c - x * ex - y * ey - z * ez, nx = w * ex + x * c + y * ez - z * ey,
      ny = w * ey + y * c + z * ex - x * ez, nz = w * ez + z * c + x * ey - y * ex;
    const T inv = 1.0 / vsqrt(nw * nw + nx * nx + ny * ny + nz * nz);
    q[0] = sel(active, nw * inv, w), q[1] = sel(active, nx * inv, x), q[2] = sel(active, ny * inv, y),
    q[3] = sel(active, nz * inv, z);
    // After a Newton step of |d| the error left is ≈ 0.6·|d|³ (measured: third order near a
    // symmetric stretch, constant ≤ 0.62 up to 40 % strain; tests/test_rotation.cpp): with
    // |d|³ < tol it is below the tolerance already, so no iteration is spent to confirm it.
    active = active & !(newton & (dd * vsqrt(dd) < tol));
  }
  return it;
}

// The warm-started iteration on q = (w, x, y, z) for A = a (row-major), lanes in `active`.
// Returns the iterations run (the most of any lane).
template <class T, class M>
SIM_INLINE int rotation_iterate(const T* a, T* q, M active, int max_iter, double tol) {
  T n2 = a[0] * a[0];
  for (int k = 1; k < 9; ++k) n2 += a[k] * a[k];
  const T scale = vsqrt(n2);
  active = active & (scale > 0) & (scale <= DBL_MAX);  // nothing to rotate towards: keep q
  // Every lane regular (the usual case): iterate on a itself. Otherwise the lanes that start
  // inactive iterate on the identity (no division by a zero scale). The same values either way;
  // the first saves the copy and its registers (the four-lane kernel spilled them).
  if (all(active)) return iterate_on(a, scale, q, active, max_iter, tol);
  T A[9];
  for (int k = 0; k < 9; ++k) A[k] = sel(active, a[k], T{} + (k % 4 == 0 ? 1.0 : 0.0));
  return iterate_on(A, sel(active, scale, T{} + 1.0), q, active, max_iter, tol);
}

// Row-major 3×3 to and from Eigen's column-major Mat3.
SIM_INLINE void store(const double* r, Mat3& m) {
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) m(i, j) = r[3 * i + j];
}

}  // namespace sim::rotation_lanes
