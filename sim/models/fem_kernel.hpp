// The co-rotational FEM's per-tet kernel: deformation gradient, warm-started polar rotation and
// stress, four tets at a time where the CPU has AVX2 (bitwise the scalar path).
#pragma once
#include "sim/base/simd_available.hpp"
#include "sim/models/rotation.hpp"

namespace sim {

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
  double tol;  // rad
};
// R may be null: then no R is stored (a caller that needs R for a few tets only gets it from
// rotation_matrix, bitwise the one the kernel used).
void corotate_tets(const TetKernel& k, int t0, int t1, Eigen::Quaterniond* q, Mat3* R, Mat3* PV, bool simd = true);

}  // namespace sim
