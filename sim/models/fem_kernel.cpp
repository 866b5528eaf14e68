#include "sim/models/fem_kernel.hpp"

#include "sim/models/rotation_lanes.hpp"

namespace sim {
namespace {

using namespace rotation_lanes;

// One tet per lane. In: x_k (k = 0..3, each 3 coordinates), Dm⁻¹ (column-major, as Eigen stores
// it: dmi[r + 3c] = Dm⁻¹(r, c)), the volume, q (w, x, y, z) the warm start. Out: q, R and PV
// (row-major).
template <class T>
struct TetLanes {
  T x[4][3], dmi[9], vol, q[4], R[9], PV[9];
};

template <class T, class M>
SIM_INLINE void tet_kernel(const TetKernel& kern, const M& active, TetLanes<T>& L) {
  const auto& xv = L.x;
  const T *dmi = L.dmi, &vol = L.vol;
  T *q = L.q, *R = L.R, *PV = L.PV;
  const double mu = kern.mu, lambda = kern.lambda;
  T ds[9], F[9];  // Ds (row-major: ds[3i+k] = (x_{k+1} − x_0)_i), F = Ds·Dm⁻¹
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 3; ++k) ds[3 * i + k] = xv[k + 1][i] - xv[0][i];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      F[3 * i + j] = ds[3 * i] * dmi[3 * j] + ds[3 * i + 1] * dmi[1 + 3 * j] + ds[3 * i + 2] * dmi[2 + 3 * j];
  rotation_iterate(F, q, active, kern.max_iter, kern.tol);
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

void corotate_one(const TetKernel& k, int t, Eigen::Quaterniond& q, Mat3* R, Mat3& PV) {
  TetLanes<double> L;
  for (int c = 0; c < 4; ++c)
    for (int i = 0; i < 3; ++i) L.x[c][i] = k.x(k.T(t, c), i);
  for (int e = 0; e < 9; ++e) L.dmi[e] = k.Dm_inv[t].data()[e];
  L.vol = k.volume[t];
  L.q[0] = q.w(), L.q[1] = q.x(), L.q[2] = q.y(), L.q[3] = q.z();
  tet_kernel<double, bool>(k, true, L);
  q = Eigen::Quaterniond(L.q[0], L.q[1], L.q[2], L.q[3]);
  if (R) store(L.R, *R);
  store(L.PV, PV);
}

// The four lanes of a, b, c, d transposed in registers: a = (a0, b0, c0, d0), b = (a1, …), … .
// (Lanes built by scalar stores into a vector's memory and read back as one vector stall store
// forwarding.)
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
  TetLanes<d4> L;
  // Corner c's vertex of each tet: (x, y) as one 16-byte load, z alone; (x, y) pairs 0|2 and 1|3
  // in one register each, then unpacked into x and y (no read past a vertex's 3 coordinates).
  const double* xd = k.x.data();
  for (int c = 0; c < 4; ++c) {
    const double* p[4];
    for (int l = 0; l < 4; ++l) p[l] = xd + 3 * static_cast<ptrdiff_t>(k.T(t + l, c));
    const __m256d a02 = _mm256_insertf128_pd(_mm256_castpd128_pd256(_mm_loadu_pd(p[0])), _mm_loadu_pd(p[2]), 1);
    const __m256d a13 = _mm256_insertf128_pd(_mm256_castpd128_pd256(_mm_loadu_pd(p[1])), _mm_loadu_pd(p[3]), 1);
    L.x[c][0] = _mm256_unpacklo_pd(a02, a13);
    L.x[c][1] = _mm256_unpackhi_pd(a02, a13);
    L.x[c][2] = d4{p[0][2], p[1][2], p[2][2], p[3][2]};
  }
  {
    const double* p[4];
    for (int l = 0; l < 4; ++l) p[l] = k.Dm_inv[t + l].data();
    load9(p, L.dmi);
  }
  L.vol = _mm256_loadu_pd(k.volume.data() + t);
  // Eigen's quaternion coefficients are (x, y, z, w).
  for (int l = 0; l < 4; ++l) L.q[l] = _mm256_loadu_pd(q[t + l].coeffs().data());
  transpose4(L.q[0], L.q[1], L.q[2], L.q[3]);  // now x, y, z, w
  {
    const d4 w = L.q[3];
    L.q[3] = L.q[2], L.q[2] = L.q[1], L.q[1] = L.q[0], L.q[0] = w;  // the kernel's (w, x, y, z)
  }
  const m4 all = d4{} == d4{};
  tet_kernel<d4, m4>(k, all, L);
  {
    d4 x = L.q[1], y = L.q[2], z = L.q[3], w = L.q[0];
    transpose4(x, y, z, w);
    _mm256_storeu_pd(q[t].coeffs().data(), x), _mm256_storeu_pd(q[t + 1].coeffs().data(), y);
    _mm256_storeu_pd(q[t + 2].coeffs().data(), z), _mm256_storeu_pd(q[t + 3].coeffs().data(), w);
  }
  // The kernel's R and PV are row-major, Mat3 column-major: the element order (r, c) → r + 3c.
  d4 cm[9];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) cm[i + 3 * j] = L.PV[3 * i + j];
  {
    double* p[4];
    for (int l = 0; l < 4; ++l) p[l] = PV[t + l].data();
    store9(cm, p);
  }
  if (R) {
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) cm[i + 3 * j] = L.R[3 * i + j];
    double* p[4];
    for (int l = 0; l < 4; ++l) p[l] = R[t + l].data();
    store9(cm, p);
  }
}

}  // namespace

void corotate_tets(const TetKernel& k, int t0, int t1, Eigen::Quaterniond* q, Mat3* R, Mat3* PV, bool simd) {
  int t = t0;
  if (simd && simd_available())
    for (; t + 4 <= t1; t += 4) corotate_four(k, t, q, R, PV);
  for (; t < t1; ++t) corotate_one(k, t, q[t], R ? R + t : nullptr, PV[t]);
}

}  // namespace sim
