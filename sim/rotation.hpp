// Rotation of a 3×3 matrix (the R of its polar decomposition A = R·S), warm started; and the
// co-rotational per-tet kernel built on it, four tets at a time where the CPU has AVX2.
// In: A (a tet's deformation gradient; may be inverted or degenerate), q (the last step's rotation).
// Out: q, a unit quaternion; returns the iterations used (≤ max_iter). Invariants: q stays a unit
// quaternion and finite for any finite A; iterations end once the remaining error is below `tol`
// (rad): a step smaller than tol, or a Newton step d with |d|³ < tol (its error is then ≈ 0.6·|d|³).
// The scalar and the four-lane code are one template, so both give bitwise the same results.
#pragma once
#include "types.hpp"

namespace sim {

// Newton iteration on the rotation: with S = RᵀA, the increment δ (in R's frame) solves
// (tr S·I − sym S)·δ = vee(S − Sᵀ) — the linearisation of "RᵀA symmetric" — and R ← R·exp([δ]×).
// Converges quadratically near the polar rotation. Where tr S·I − sym S is not safely positive
// definite (inverted or flattened tets, far-from-converged starts) or the Newton step exceeds
// 0.5 rad, it takes Müller et al. 2016's scalar step δ = vee(S − Sᵀ) / |tr S| instead, which
// converges linearly (factor ~1/3 near the solution) but from anywhere.
int extract_rotation(const Mat3& A, Eigen::Quaterniond& q, int max_iter, double tol);

// The co-rotational per-tet phase over tets [t0, t1): F = Ds·Dm⁻¹ (Ds the edges x_k − x_0),
// the rotation q[t] warm started as extract_rotation(F, q[t], max_iter, tol), R[t] = the matrix of
// q[t], and PV[t] = V·R·σ(ε), ε = sym(RᵀF) − I, σ = 2μ ε + λ tr ε I (the first Piola stress times
// the rest volume). x: #V×3 positions; T: #T×4 tets; Dm_inv, volume: per tet; q, R, PV: #T each,
// indexed by tet. simd = false takes the scalar path everywhere (for the test that both agree).
struct TetKernel {
  const MatX3& x;
  const MatX4i& T;
  const std::vector<Mat3>& Dm_inv;
  const std::vector<double>& volume;
  double mu, lambda;  // Lamé parameters (Pa)
  int max_iter;
  double tol;         // rad
};
// R may be null: then no R is stored (a caller that needs R for a few tets only gets it from
// rotation_matrix, bitwise the one the kernel used).
void corotate_tets(const TetKernel& k, int t0, int t1, Eigen::Quaterniond* q, Mat3* R, Mat3* PV,
                   bool simd = true);

// The rotation matrix of a unit quaternion, exactly as corotate_tets computes its R.
Mat3 rotation_matrix(const Eigen::Quaterniond& q);

// Whether corotate_tets runs four tets at a time here (the CPU has AVX2).
bool simd_available();

}  // namespace sim
