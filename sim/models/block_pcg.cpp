#include "sim/models/block_pcg.hpp"

#include <algorithm>

#include "sim/models/block_kernels_avx2.hpp"
#include "sim/models/block_kernels_scalar.hpp"

namespace sim {
namespace {
constexpr int kSweepItems = 64, kUpdateItems = 256;  // rows per extra thread, at least

// Each row's part of a sweep's sum goes to red[r] (side by side) or is added, in row order, to
// the local acc (serial; the caller adds acc to *sum once, which starts at 0: the serial loop's
// own sum).
SIM_INLINE void reduce(double v, int r, double* red, double& acc) {
  if (red) red[r] = v;
  else acc += v;
}
}  // namespace

BlockPcg::BlockPcg(const BlockMatrix& A, const SolverOptions& opt, ThreadPool* pool) : A_(A), opt_(opt), pool_(pool) {}

bool BlockPcg::use_avx() const { return opt_.simd && simd_available(); }

void BlockPcg::matvec(const MatX3& p, MatX3& out) {
  out.resize(p.rows(), 3);
  const bool avx = use_avx();
  par(static_cast<int>(p.rows()), [&](int i0, int i1) { A_.multiply(p.data(), out.data(), i0, i1, avx); });
}

// Fixed rows (by position) of a solve vector to zero.
void BlockPcg::zero_fixed_rows(MatX3& w) const {
  for (int r = 0; r < static_cast<int>(w.rows()); ++r)
    if (fixed_p_[r]) w.row(r).setZero();
}

void BlockPcg::precondition(const MatX3& r, MatX3& z) {
  par(static_cast<int>(r.rows()), [&](int i0, int i1) {
    for (int i = i0; i < i1; ++i) z.row(i) = (Pinv_[i] * row3(r, i)).transpose();
  });
}

void BlockPcg::invert_diagonal(const std::vector<char>& rebuilt) {
  const int nv = static_cast<int>(rebuilt.size());
  Pinv_.resize(nv);
  par(nv, [&](int r0, int r1) {
    for (int r = r0; r < r1; ++r)
      if (rebuilt[r]) Pinv_[r] = A_.blocks[A_.diag[r]].inverse();
  });
}

CgStats BlockPcg::solve(const MatX3& rhs, const std::vector<char>& rebuilt, double scale, bool own_threads) {
  own_threads_ = own_threads;
  const int nv = static_cast<int>(vp_.rows());
  invert_diagonal(rebuilt);
  r_.resize(nv, 3);
  matvec(vp_, r_);
  r_ = rhs - r_;
  zero_fixed_rows(r_);
  double rr = r_.squaredNorm();
  const double scale2 = std::max({scale * scale, rr, 1e-300});
  warm_start(scale2, rr);
  return opt_.preconditioner == Preconditioner::Ssor ? cg_ssor(rr, scale2) : cg_jacobi(rr, scale2);
}

// The warm start x moved within the span of its last K changes (d_0 = x − x_1, d_j = x_j − x_(j+1),
// x_j the warm start j solves ago) to the point of least energy error ½eᵀAe there — never a worse
// start than x in the A-norm: each d_j A-orthogonalised against the ones before, then one exact
// line search along it. K matrix-vector products a solve, none when x already meets the
// tolerance; the stopping test keeps x's own scale'. rr: ‖r‖², updated.
void BlockPcg::warm_start(double scale2, double& rr) {
  const int nv = static_cast<int>(vp_.rows());
  const int K = opt_.warm_start_history;
  int k = 0;  // directions available (a history of the same size)
  while (k < static_cast<int>(hist_.size()) && hist_[k].rows() == nv) ++k;
  const bool extrapolate = k > 0 && rr > opt_.cg_tolerance * opt_.cg_tolerance * scale2;
  dir_.resize(k);
  adir_.resize(k);
  if (extrapolate)
    for (int j = 0; j < k; ++j) {
      const MatX3& newer = j == 0 ? vp_ : hist_[j - 1];
      dir_[j].resize(nv, 3);
      for (int r = 0; r < nv; ++r)
        if (fixed_p_[r]) dir_[j].row(r).setZero();
        else dir_[j].row(r) = newer.row(r) - hist_[j].row(r);
    }
  if (K > 0) {  // this step's warm start joins the history
    hist_.resize(K);
    std::rotate(hist_.rbegin(), hist_.rbegin() + 1, hist_.rend());
    hist_[0] = vp_;
  }
  if (extrapolate) {
    int kept = 0;
    std::vector<double>& eAe = eAe_;
    eAe.assign(k, 0.0);
    for (int j = 0; j < k; ++j) {
      MatX3 &e = dir_[j], &ae = adir_[j];
      ae.resize(nv, 3);
      matvec(e, ae);
      zero_fixed_rows(ae);
      const double n0 = (e.array() * ae.array()).sum();
      for (int i = 0; i < kept; ++i) {
        const double c = (e.array() * adir_[i].array()).sum() / eAe[i];
        e -= c * dir_[i];
        ae -= c * adir_[i];
      }
      const double n1 = (e.array() * ae.array()).sum();
      if (!(n1 > 1e-10 * n0)) continue;  // (nearly) in the span already, or no change at all
      const double w = (e.array() * r_.array()).sum() / n1;
      vp_ += w * e;
      r_ -= w * ae;
      if (kept != j) std::swap(dir_[kept], e), std::swap(adir_[kept], ae);
      eAe[kept++] = n1;
    }
    rr = r_.squaredNorm();
  }
}

// cg_ssor's per-row update over [r0, r1): v += αp̃, ρ −= α(p̃ + y), Dρ, r −= α·Ap̃; the parts of
// γ' = ρᵀDρ and ‖r‖² to red/red2 or to *gamma2/*rr (as reduce). Dρ by B's product, as the start
// sweep forms it.
template <class B>
SIM_INLINE void BlockPcg::ssor_update(int r0, int r1, double alpha, double* red, double* red2, double* gamma2,
                                      double* rr) {
  using CMap = Eigen::Map<const Vec3>;
  using VMap = Eigen::Map<Vec3>;
  const Mat3* A = A_.blocks.data();
  double *V = vp_.data(), *R = r_.data(), *RHO = rho_.data(), *DRHO = drho_.data();
  const double *PT = p_.data(), *Y = y_.data(), *AP = q_v_.data();
  double g = 0, n = 0;
  for (int r = r0; r < r1; ++r) {
    if (fixed_p_[r]) continue;
    VMap(V + 3 * r) += alpha * CMap(PT + 3 * r);
    const Vec3 x = CMap(RHO + 3 * r) - alpha * (CMap(PT + 3 * r) + CMap(Y + 3 * r));
    VMap(RHO + 3 * r) = x;
    B::store(B::mul(A[A_.diag[r]], RHO + 3 * r), DRHO + 3 * r);
    reduce(x.dot(CMap(DRHO + 3 * r)), r, red, g);
    const Vec3 ri = CMap(R + 3 * r) - alpha * CMap(AP + 3 * r);
    VMap(R + 3 * r) = ri;
    reduce(ri.squaredNorm(), r, red2, n);
  }
  if (gamma2) *gamma2 += g;
  if (rr) *rr += n;
}
// The SSOR sweeps of cg_ssor over positions [r0, r1), on the vectors by position; B: the block
// products' code. Start: ρ = (D + L)⁻¹ r, Dρ; the parts of γ = ρᵀDρ.
template <class B>
SIM_INLINE void BlockPcg::ssor_start(int r0, int r1, double* red, double* sum) {
  using CMap = Eigen::Map<const Vec3>;
  const double* R = r_.data();
  double *RHO = rho_.data(), *DRHO = drho_.data();
  double g = 0;
  for (int r = r0; r < r1; ++r) {
    if (fixed_p_[r]) continue;
    typename B::V acc = B::load(R + 3 * r);
    for (int k = A_.row[r]; k < A_.diag[r]; ++k) B::sub(acc, B::mul(A_.blocks[k], RHO + 3 * A_.col[k]));
    double a[3];
    B::store(acc, a);
    B::store(B::mul(Pinv_[r], a), RHO + 3 * r);
    B::store(B::mul(A_.blocks[A_.diag[r]], RHO + 3 * r), DRHO + 3 * r);
    reduce(CMap(RHO + 3 * r).dot(CMap(DRHO + 3 * r)), r, red, g);
  }
  if (sum) *sum += g;
}
// Backward: s = Dρ + βs, t = U p̃, p̃ = D⁻¹ (s − t), positions descending within [r0, r1).
template <class B>
SIM_INLINE void BlockPcg::ssor_backward(int r0, int r1, double beta) {
  using CMap = Eigen::Map<const Vec3>;
  using VMap = Eigen::Map<Vec3>;
  const double* DRHO = drho_.data();
  double *S = s_.data(), *PT = p_.data(), *T = t_.data();
  for (int r = r1 - 1; r >= r0; --r) {
    if (fixed_p_[r]) continue;
    const Vec3 si = CMap(DRHO + 3 * r) + beta * CMap(S + 3 * r);
    typename B::V acc = B::zero();
    for (int k = A_.diag[r] + 1; k < A_.row[r + 1]; ++k) B::add(acc, B::mul(A_.blocks[k], PT + 3 * A_.col[k]));
    B::store(acc, T + 3 * r);
    VMap(S + 3 * r) = si;
    const double d[3] = {si[0] - T[3 * r], si[1] - T[3 * r + 1], si[2] - T[3 * r + 2]};
    B::store(B::mul(Pinv_[r], d), PT + 3 * r);
  }
}
// Forward: y = (D + L)⁻¹ t, A p̃ = L p̃ + s, positions ascending; the parts of δ = sᵀ(p̃ + y) = p̃ᵀ A p̃.
template <class B>
SIM_INLINE void BlockPcg::ssor_forward(int r0, int r1, double* red, double* sum) {
  using CMap = Eigen::Map<const Vec3>;
  const double *S = s_.data(), *PT = p_.data(), *T = t_.data();
  double *Y = y_.data(), *AP = q_v_.data();
  double d = 0;
  for (int r = r0; r < r1; ++r) {
    if (fixed_p_[r]) continue;
    typename B::V acc = B::load(T + 3 * r), lp = B::load(S + 3 * r);
    for (int k = A_.row[r]; k < A_.diag[r]; ++k) {
      B::sub(acc, B::mul(A_.blocks[k], Y + 3 * A_.col[k]));
      B::add(lp, B::mul(A_.blocks[k], PT + 3 * A_.col[k]));
    }
    double a[3];
    B::store(acc, a);
    B::store(lp, AP + 3 * r);
    B::store(B::mul(Pinv_[r], a), Y + 3 * r);
    reduce(CMap(S + 3 * r).dot(CMap(PT + 3 * r) + CMap(Y + 3 * r)), r, red, d);
  }
  if (sum) *sum += d;
}

SIM_AVX2_FN void BlockPcg::ssor_update_avx(int r0, int r1, double alpha, double* red, double* red2, double* gamma2,
                                           double* rr) {
  ssor_update<AvxBlocks>(r0, r1, alpha, red, red2, gamma2, rr);
}
SIM_AVX2_FN void BlockPcg::ssor_start_avx(int r0, int r1, double* red, double* sum) {
  ssor_start<AvxBlocks>(r0, r1, red, sum);
}
SIM_AVX2_FN void BlockPcg::ssor_backward_avx(int r0, int r1, double beta) { ssor_backward<AvxBlocks>(r0, r1, beta); }
SIM_AVX2_FN void BlockPcg::ssor_forward_avx(int r0, int r1, double* red, double* sum) {
  ssor_forward<AvxBlocks>(r0, r1, red, sum);
}

// The CG's row loops, through rows(r0, r1, red, red2, sum, sum2) over all positions [0, nv):
// serially (red = red2 = nullptr; each row's parts go to *sum and *sum2 in position order), or —
// with threads and enough rows — over the ranges [bounds[k], bounds[k + 1]) one after another
// (k descending when `descending`), each range's rows side by side (they must not couple), each
// row's parts to red_[r] and red2_[r], summed afterwards in ascending position order, which is
// the serial loop's order: bitwise the same sums for any thread count. sum2 may be null.
template <class Rows>
void BlockPcg::by_rows(int min_items, const std::vector<int>& bounds, bool descending, Rows&& rows, double* sum,
                       double* sum2) {
  const int nv = bounds.back();
  if (!(pool_ && own_threads_ && nv >= 2 * min_items)) {
    rows(0, nv, nullptr, nullptr, sum, sum2);
    return;
  }
  red_.resize(nv);
  red2_.resize(nv);
  const int nb = static_cast<int>(bounds.size()) - 1;
  for (int k = 0; k < nb; ++k) {
    const int c = descending ? nb - 1 - k : k;
    const int c0 = bounds[c];
    par(
        bounds[c + 1] - c0, [&](int a, int b) { rows(c0 + a, c0 + b, red_.data(), red2_.data(), nullptr, nullptr); },
        min_items);
  }
  for (int r = 0; r < nv; ++r) {
    if (fixed_p_[r]) continue;
    if (sum) *sum += red_[r];
    if (sum2) *sum2 += red2_[r];
  }
}

// The sweeps run colour by colour (bounds = A_.colour_start): no two rows of a colour couple, so a
// row reads only rows of colours already swept and writes only its own.
// beta: the backward sweep's β (s = Dρ + βs); unused by the others.
double BlockPcg::sweep(Sweep which, double beta) {
  const bool avx = use_avx();
  auto rows = [&](int r0, int r1, double* red, double*, double* sum, double*) {
    if (which == Sweep::Start) {
      if (avx) ssor_start_avx(r0, r1, red, sum);
      else ssor_start<ScalarBlocks>(r0, r1, red, sum);
    } else if (which == Sweep::Backward) {
      if (avx) ssor_backward_avx(r0, r1, beta);
      else ssor_backward<ScalarBlocks>(r0, r1, beta);
    } else {
      if (avx) ssor_forward_avx(r0, r1, red, sum);
      else ssor_forward<ScalarBlocks>(r0, r1, red, sum);
    }
  };
  double sum = 0;
  const bool backward = which == Sweep::Backward;  // colours in reverse, and no sum
  by_rows(kSweepItems, A_.colour_start, backward, rows, backward ? nullptr : &sum, nullptr);
  return sum;
}

// Block-Jacobi PCG on vp_ from the residual r_ (‖r_‖² = rr); returns the iterations and ‖r‖ / scale'.
CgStats BlockPcg::cg_jacobi(double rr, double scale2) {
  const int nv = static_cast<int>(vp_.rows());
  z_.resize(nv, 3);
  p_.resize(nv, 3);
  q_v_.resize(nv, 3);
  precondition(r_, z_);
  p_ = z_;
  double rz = (r_.array() * z_.array()).sum();
  const double tol2 = opt_.cg_tolerance * opt_.cg_tolerance * scale2;
  CgStats st;
  while (st.iterations < opt_.cg_max_iterations && rr > tol2) {
    matvec(p_, q_v_);
    zero_fixed_rows(q_v_);
    double pq = (p_.array() * q_v_.array()).sum();
    if (!(pq > 0)) break;  // not positive definite along p (cannot happen for SPD A): stop
    double a = rz / pq;
    vp_ += a * p_;
    r_ -= a * q_v_;
    precondition(r_, z_);
    double rz2 = (r_.array() * z_.array()).sum();
    p_ = z_ + (rz2 / rz) * p_;
    rz = rz2;
    rr = r_.squaredNorm();
    ++st.iterations;
  }
  st.residual = std::sqrt(rr / scale2);
  return st;
}

// SSOR-preconditioned CG with Eisenstat's trick, on vp_ from the residual r_ (‖r_‖² = rr).
// A = L + D + U by 3×3 blocks in the sweep order (U = Lᵀ), M = (D + L) D⁻¹ (D + U). CG on the
// split system Â = E⁻¹ A E⁻ᵀ, E = (D + L) D^(-1/2), written in s = D^(1/2) p̂ and ρ = (D + L)⁻¹ r so
// that no square root is formed: the search direction in v-space is p̃ = (D + U)⁻¹ s, and
// Â p̂ ↔ w = p̃ + (D + L)⁻¹ (U p̃), since A p̃ = (D + L) p̃ + (D + U) p̃ − D p̃. Per iteration one
// backward sweep (the blocks after the diagonal) and one forward sweep (before it, each block
// used twice: for (D + L)⁻¹ and for L p̃, which keeps the true residual's recurrence r −= α A p̃,
// A p̃ = L p̃ + s): one pass over A, as a matrix-vector product. Fixed rows are zero in every
// vector, so their columns add nothing. With threads the sweeps and the update run side by side
// (sweep(); every sum in position order), so the same result for any thread count.
CgStats BlockPcg::cg_ssor(double rr, double scale2) {
  const int nv = static_cast<int>(vp_.rows());
  for (MatX3* w : {&rho_, &drho_, &s_, &p_, &t_, &y_, &q_v_}) w->setZero(nv, 3);
  // ρ = (D + L)⁻¹ r, Dρ, γ = ρᵀDρ (= rᵀ M⁻¹ r).
  double gamma = sweep(Sweep::Start);
  double beta = 0;
  const double tol2 = opt_.cg_tolerance * opt_.cg_tolerance * scale2;
  const bool avx = use_avx();
  all_rows_.assign({0, nv});  // the update's one range: its rows never couple (a member: no allocation a solve)
  const std::vector<int>& all_rows = all_rows_;
  CgStats st;
  while (st.iterations < opt_.cg_max_iterations && rr > tol2) {
    sweep(Sweep::Backward, beta);
    const double delta = sweep(Sweep::Forward);
    if (!(delta > 0)) break;  // not positive definite along p̃ (cannot happen for SPD A): stop
    const double alpha = gamma / delta;
    double gamma2 = 0;
    rr = 0;
    by_rows(
        kUpdateItems, all_rows, false,
        [&](int r0, int r1, double* red, double* red2, double* g, double* n) {
          if (avx) ssor_update_avx(r0, r1, alpha, red, red2, g, n);
          else ssor_update<ScalarBlocks>(r0, r1, alpha, red, red2, g, n);
        },
        &gamma2, &rr);
    beta = gamma2 / gamma;
    gamma = gamma2;
    ++st.iterations;
  }
  st.residual = std::sqrt(rr / scale2);
  return st;
}

}  // namespace sim
