// The preconditioned conjugate gradient on a BlockMatrix (the implicit FEM step's system), with a
// warm start moved along the velocity's last changes, block-Jacobi or SSOR (Eisenstat's trick)
// preconditioning. In: the matrix (assembled), a right-hand side and the warm start by position,
// fixed rows. Out: the solution in x(). Invariants: fixed rows keep their values (their residual
// is zero throughout); every sum is taken in position order, so any thread count gives bitwise
// the same result; AVX2 block products are bitwise the scalar ones.
#pragma once
#include "sim/base/parallel.hpp"
#include "sim/base/simd_available.hpp"
#include "sim/models/block_matrix.hpp"
#include "sim/models/material.hpp"

namespace sim {

struct CgStats {
  int iterations = 0;
  double residual = 0;  // ‖r‖ / scale' left
};

class BlockPcg {
 public:
  // A: the system (its blocks may change between solves, its pattern not); pool: may be null.
  BlockPcg(const BlockMatrix& A, const SolverOptions& opt, ThreadPool* pool);
  // The unknowns by position: the warm start before solve(), the solution after; fixed rows hold
  // their prescribed values. fixed(): per position, set before solve().
  MatX3& x() { return vp_; }
  const MatX3& x() const { return vp_; }
  std::vector<char>& fixed() { return fixed_p_; }
  // Solves A x = rhs on the free rows. The inverse diagonal blocks of the rows marked in
  // `rebuilt` are refreshed first. Stops at ‖r‖ ≤ tol·scale', scale'² = max(scale², ‖r₀‖²):
  // scale is the gross size of the terms rhs is made of (not ‖rhs‖, which vanishes at rest) — or
  // the initial residual when larger (prescribed velocities of fixed vertices put a residual into
  // a body whose own terms are all zero; a warm start is then asked for a 1/tol reduction).
  // own_threads: the pool may be used.
  CgStats solve(const MatX3& rhs, const std::vector<char>& rebuilt, double scale, bool own_threads);
  // The preconditioner's diagonal blocks of the `rebuilt` rows, inverted (solve does it first).
  void invert_diagonal(const std::vector<char>& rebuilt);

 private:
  template <class F>
  void par(int n, F&& f, int min_items = 256) {
    if (pool_ && own_threads_) pool_->run(n, f, min_items);
    else f(0, n);
  }
  bool use_avx() const;
  void matvec(const MatX3& p, MatX3& out);
  void zero_fixed_rows(MatX3& w) const;
  void precondition(const MatX3& r, MatX3& z);
  void warm_start(double scale2, double& rr);
  CgStats cg_jacobi(double rr, double scale2);
  CgStats cg_ssor(double rr, double scale2);
  template <class Rows>
  void by_rows(int min_items, const std::vector<int>& bounds, bool descending, Rows&& rows, double* sum, double* sum2);
  enum class Sweep { Start, Backward, Forward };
  double sweep(Sweep which, double beta = 0);
  template <class B>
  void ssor_update(int r0, int r1, double alpha, double* red, double* red2, double* gamma2, double* rr);
  template <class B>
  void ssor_start(int r0, int r1, double* red, double* sum);
  template <class B>
  void ssor_backward(int r0, int r1, double beta);
  template <class B>
  void ssor_forward(int r0, int r1, double* red, double* sum);
  SIM_AVX2_FN void ssor_update_avx(int r0, int r1, double alpha, double* red, double* red2, double* gamma2, double* rr);
  SIM_AVX2_FN void ssor_start_avx(int r0, int r1, double* red, double* sum);
  SIM_AVX2_FN void ssor_backward_avx(int r0, int r1, double beta);
  SIM_AVX2_FN void ssor_forward_avx(int r0, int r1, double* red, double* sum);

  const BlockMatrix& A_;
  SolverOptions opt_;
  ThreadPool* pool_;
  bool own_threads_ = true;               // this solve may use pool_
  std::vector<char> fixed_p_;             // fixed flags, by position
  std::vector<Mat3> Pinv_;                // inverse diagonal blocks
  std::vector<MatX3> hist_, dir_, adir_;  // warm starts of the last solves; extrapolation directions, A times them
  MatX3 vp_, r_, z_, p_, q_v_, rho_, drho_, s_, t_, y_;  // the solve's vectors, by position
  std::vector<double> red_, red2_;                       // per-row parts of the SSOR sums (threads), by position
  std::vector<int> all_rows_;                            // cg_ssor's one row range {0, nv}
  std::vector<double> eAe_;                              // warm_start's dᵀAd of the kept directions
};

}  // namespace sim
