#include "rotation.hpp"

#include <cfloat>
#include <cmath>

#include "simd.hpp"

namespace sim {
namespace {

using namespace simd;

// One template for one tet (T = double, M = bool) and four (T = d4, M = m4), per sim/simd.hpp's
// contract, so a lane's result is bitwise the scalar one.

// cos(w/2) and sin(w/2)/w for w² = dd: Taylor to w⁴ below w² = 1e-4 (the first term left out is
// w⁶/46080 < 2.2e-17 in cos(w/2), w⁶/645120 < 1.6e-18 in sin(w/2)/w: under round-off; a warm-
// started update is almost always that small, and sin/cos were a third of its cost), else libm,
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

// One tet per lane: x_k (k = 0..3, each 3 coordinates), Dm⁻¹ (column-major, as Eigen stores it:
// dmi[r + 3c] = Dm⁻¹(r, c)), volume → F, q, R, PV.
template <class T, class M>
SIM_INLINE void tet_kernel(const T (*xv)[3], const T* dmi, const T& vol, double mu, double lambda, int max_iter,
                           double tol, const M& active, T* q, T* R, T* PV) {
  T ds[9], F[9];  // Ds (row-major: ds[3i+k] = (x_{k+1} − x_0)_i), F = Ds·Dm⁻¹
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 3; ++k) ds[3 * i + k] = xv[k + 1][i] - xv[0][i];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      F[3 * i + j] = ds[3 * i] * dmi[3 * j] + ds[3 * i + 1] * dmi[1 + 3 * j] + ds[3 * i + 2] * dmi[2 + 3 * j];
  rotation_iterate(F, q, active, max_iter, tol);
  quat_matrix(q, R);
  T S[9];
  rt_times(R, F, S);
  // σ(ε) with ε = sym(S) − I, then V·R·σ.
  const T tr = (S[0] - 1) + (S[4] - 1) + (S[8] - 1);
  T sig[9];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      const T e = 0.5 * (S[3 * i + j] + S[3 * j + i]) - (i == j ? 1.0 : 0.0);
      sig[3 * i + j] = 2.0 * mu * e + (i == j ? lambda * tr : T{});
    }
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      PV[3 * i + j] = vol * (R[3 * i] * sig[j] + R[3 * i + 1] * sig[3 + j] + R[3 * i + 2] * sig[6 + j]);
}

// Row-major 3×3 to and from Eigen's column-major Mat3.
SIM_INLINE void store(const double* r, Mat3& m) {
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) m(i, j) = r[3 * i + j];
}

void corotate_one(const TetKernel& k, int t, Eigen::Quaterniond& q, Mat3* R, Mat3& PV) {
  double xv[4][3], qq[4] = {q.w(), q.x(), q.y(), q.z()}, r[9], pv[9];
  for (int c = 0; c < 4; ++c)
    for (int i = 0; i < 3; ++i) xv[c][i] = k.x(k.T(t, c), i);
  tet_kernel<double, bool>(xv, k.Dm_inv[t].data(), k.volume[t], k.mu, k.lambda, k.max_iter, k.tol, true, qq, r, pv);
  q = Eigen::Quaterniond(qq[0], qq[1], qq[2], qq[3]);
  if (R) store(r, *R);
  store(pv, PV);
}

// The four lanes of a, b, c, d transposed in registers: a = (a0, b0, c0, d0), b = (a1, …), … .
// (Lanes built by scalar stores into a vector's memory and read back as one vector stalled store
// forwarding: the lane gather and scatter were 40 % of this function in perf.)
SIM_AVX2 void transpose4(d4& a, d4& b, d4& c, d4& d) {
  const __m256d t0 = _mm256_unpacklo_pd(a, b), t1 = _mm256_unpackhi_pd(a, b), t2 = _mm256_unpacklo_pd(c, d),
                t3 = _mm256_unpackhi_pd(c, d);
  a = _mm256_permute2f128_pd(t0, t2, 0x20), b = _mm256_permute2f128_pd(t1, t3, 0x20);
  c = _mm256_permute2f128_pd(t0, t2, 0x31), d = _mm256_permute2f128_pd(t1, t3, 0x31);
}
// Nine doubles at p[0..3] (the four tets' 3×3 matrices, column-major) as nine lane vectors.
SIM_AVX2 void load9(const double* const p[4], d4* v) {
  for (int h = 0; h < 8; h += 4) {
    for (int l = 0; l < 4; ++l) v[h + l] = _mm256_loadu_pd(p[l] + h);
    transpose4(v[h], v[h + 1], v[h + 2], v[h + 3]);
  }
  v[8] = d4{p[0][8], p[1][8], p[2][8], p[3][8]};
}
// The inverse: nine lane vectors to the four matrices at p[0..3].
SIM_AVX2 void store9(const d4* v, double* const p[4]) {
  for (int h = 0; h < 8; h += 4) {
    d4 a = v[h], b = v[h + 1], c = v[h + 2], d = v[h + 3];
    transpose4(a, b, c, d);
    _mm256_storeu_pd(p[0] + h, a), _mm256_storeu_pd(p[1] + h, b), _mm256_storeu_pd(p[2] + h, c),
        _mm256_storeu_pd(p[3] + h, d);
  }
  for (int l = 0; l < 4; ++l) p[l][8] = v[8][l];
}

// Tets t .. t+3.
SIM_AVX2_FN void corotate_four(const TetKernel& k, int t, Eigen::Quaterniond* q, Mat3* R, Mat3* PV) {
  d4 xv[4][3], dmi[9], qq[4], r[9], pv[9];
  // Corner c's vertex of each tet: (x, y) as one 16-byte load, z alone; (x, y) pairs 0|2 and 1|3
  // in one register each, then unpacked into x and y (no read past a vertex's 3 coordinates).
  const double* xd = k.x.data();
  for (int c = 0; c < 4; ++c) {
    const double* p[4];
    for (int l = 0; l < 4; ++l) p[l] = xd + 3 * static_cast<ptrdiff_t>(k.T(t + l, c));
    const __m256d a02 = _mm256_insertf128_pd(_mm256_castpd128_pd256(_mm_loadu_pd(p[0])), _mm_loadu_pd(p[2]), 1);
    const __m256d a13 = _mm256_insertf128_pd(_mm256_castpd128_pd256(_mm_loadu_pd(p[1])), _mm_loadu_pd(p[3]), 1);
    xv[c][0] = _mm256_unpacklo_pd(a02, a13);
    xv[c][1] = _mm256_unpackhi_pd(a02, a13);
    xv[c][2] = d4{p[0][2], p[1][2], p[2][2], p[3][2]};
  }
  {
    const double* p[4];
    for (int l = 0; l < 4; ++l) p[l] = k.Dm_inv[t + l].data();
    load9(p, dmi);
  }
  const d4 vol = _mm256_loadu_pd(k.volume.data() + t);
  // Eigen's quaternion coefficients are (x, y, z, w).
  for (int l = 0; l < 4; ++l) qq[l] = _mm256_loadu_pd(q[t + l].coeffs().data());
  transpose4(qq[0], qq[1], qq[2], qq[3]);  // now x, y, z, w
  {
    const d4 w = qq[3];
    qq[3] = qq[2], qq[2] = qq[1], qq[1] = qq[0], qq[0] = w;  // the kernel's (w, x, y, z)
  }
  const m4 all = d4{} == d4{};
  tet_kernel<d4, m4>(xv, dmi, vol, k.mu, k.lambda, k.max_iter, k.tol, all, qq, r, pv);
  {
    d4 x = qq[1], y = qq[2], z = qq[3], w = qq[0];
    transpose4(x, y, z, w);
    _mm256_storeu_pd(q[t].coeffs().data(), x), _mm256_storeu_pd(q[t + 1].coeffs().data(), y);
    _mm256_storeu_pd(q[t + 2].coeffs().data(), z), _mm256_storeu_pd(q[t + 3].coeffs().data(), w);
  }
  // The kernel's R and PV are row-major, Mat3 column-major: the element order (r, c) → r + 3c.
  d4 cm[9];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) cm[i + 3 * j] = pv[3 * i + j];
  {
    double* p[4];
    for (int l = 0; l < 4; ++l) p[l] = PV[t + l].data();
    store9(cm, p);
  }
  if (R) {
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) cm[i + 3 * j] = r[3 * i + j];
    double* p[4];
    for (int l = 0; l < 4; ++l) p[l] = R[t + l].data();
    store9(cm, p);
  }
}

}  // namespace

int extract_rotation(const Mat3& A, Eigen::Quaterniond& q, int max_iter, double tol) {
  double a[9], qq[4] = {q.w(), q.x(), q.y(), q.z()};
  for (int i = 0; i < 9; ++i) a[i] = A(i / 3, i % 3);
  const int it = rotation_iterate<double, bool>(a, qq, true, max_iter, tol);
  q = Eigen::Quaterniond(qq[0], qq[1], qq[2], qq[3]);
  return it;
}

bool simd_available() {
  static const bool avx2 = [] {
    __builtin_cpu_init();  // harmless after libgcc's own initialisation; needed before it
    return __builtin_cpu_supports("avx2") != 0;
  }();
  return avx2;
}

void corotate_tets(const TetKernel& k, int t0, int t1, Eigen::Quaterniond* q, Mat3* R, Mat3* PV, bool simd) {
  int t = t0;
  if (simd && simd_available())
    for (; t + 4 <= t1; t += 4) corotate_four(k, t, q, R, PV);
  for (; t < t1; ++t) corotate_one(k, t, q[t], R ? R + t : nullptr, PV[t]);
}

Mat3 rotation_matrix(const Eigen::Quaterniond& q) {
  const double qq[4] = {q.w(), q.x(), q.y(), q.z()};
  double r[9];
  quat_matrix(qq, r);
  Mat3 R;
  store(r, R);
  return R;
}

}  // namespace sim
