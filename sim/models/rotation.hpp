// Rotation of a 3×3 matrix (the R of its polar decomposition A = R·S), warm started (the
// per-tet FEM kernel built on it is sim/models/fem_kernel.hpp).
// In: A (a tet's deformation gradient; may be inverted or degenerate), q (the last step's rotation).
// Out: q, a unit quaternion; returns the iterations used (≤ max_iter). Invariants: q stays a unit
// quaternion and finite for any finite A; iterations end once the remaining error is below `tol`
// (rad): a step smaller than tol, or a Newton step d with |d|³ < tol (its error is then ≈ 0.6·|d|³).
// The scalar and the four-lane code are one template, so both give bitwise the same results.
#pragma once
#include "sim/base/types.hpp"

namespace sim {

// Newton iteration on the rotation: with S = RᵀA, the increment δ (in R's frame) solves
// (tr S·I − sym S)·δ = vee(S − Sᵀ) — the linearisation of "RᵀA symmetric" — and R ← R·exp([δ]×).
// Converges quadratically near the polar rotation. Where tr S·I − sym S is not safely positive
// definite (inverted or flattened tets, far-from-converged starts) or the Newton step exceeds
// 0.5 rad, it takes Müller et al. 2016's scalar step δ = vee(S − Sᵀ) / |tr S| instead, which
// converges linearly (factor ~1/3 near the solution) but from anywhere.
int extract_rotation(const Mat3& A, Eigen::Quaterniond& q, int max_iter, double tol);

// The rotation matrix of a unit quaternion, exactly as corotate_tets computes its R.
Mat3 rotation_matrix(const Eigen::Quaterniond& q);

}  // namespace sim
