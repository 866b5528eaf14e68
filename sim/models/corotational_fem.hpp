// Co-rotational linear FEM (Müller & Gross 2004 warped stiffness), implicit Euler.
// Per tet: R from F = Ds·Dm⁻¹ by the warm-started polar rotation (fem_kernel.hpp); force
// f_a = −V·R·σ(sym(RᵀF) − I)·g_a; stiffness blocks K_ab = V(λ ĝ_a ĝ_bᵀ + μ(ĝ_a·ĝ_b)I + μ ĝ_b ĝ_aᵀ),
// ĝ = R g (the rest shape-function gradients). Step: (M(1 + hα) + (hβ + h²)K) v⁺ = M v +
// h (f_e(x) + f_ext + M g), x⁺ = x + h v⁺, by the preconditioned CG (block_pcg.hpp) on a block
// matrix held in the sweep order (block_matrix.hpp). A tet's stiffness is rebuilt only once its
// rotation has turned more than solver.stiffness_reuse. Threads (solver.threads): the rotations,
// the per-row gathers of forces and stiffness blocks and the solve run in parallel, each item
// writing only its own output, every sum in one fixed order: any thread count is bitwise the same.
#pragma once
#include <memory>

#include "sim/base/parallel.hpp"
#include "sim/base/simd_available.hpp"
#include "sim/models/block_matrix.hpp"
#include "sim/models/block_pcg.hpp"
#include "sim/models/deformable.hpp"
#include "sim/models/fem_kernel.hpp"

namespace sim {

class CorotationalFEM final : public DeformableModel {
 public:
  // rest and rd are referenced, not copied: they must outlive the model (rd's masses are read
  // at every step, so a two-way attachment can add to them).
  CorotationalFEM(const TetMesh& rest, const RestData& rd, const Material& mat, const SolverOptions& opt);
  const char* name() const override { return "corotational"; }
  void elastic_forces(const MatX3& x, MatX3& f) const override;
  double elastic_energy(const MatX3& x) const override;
  StepStats step(BodyState& s, const StepInputs& in) override;
  // The rotations, the stiffness blocks and the preconditioner at s for step dt.
  void prepare(const BodyState& s, double dt) override;

 private:
  TetKernel kernel(const MatX3& x, int max_iter, double tol) const;
  void converged_rotations(const MatX3& x, std::vector<Mat3>& PV, std::vector<Mat3>* R = nullptr) const;
  Mat3 deformation_gradient(const MatX3& x, int t) const;
  static Mat3 strain(const Mat3& F, const Mat3& R);
  template <class F>
  void par(int n, F&& f, int min_items = 256) {
    if (pool_ && own_threads_) pool_->run(n, f, min_items);
    else f(0, n);
  }
  bool use_avx() const;
  template <class B>
  void assemble_rows(int i0, int i1, double h, double cK, bool rebuild_all);
  SIM_AVX2_FN void assemble_rows_avx(int i0, int i1, double h, double cK, bool rebuild_all);
  void fixed_loads(const std::vector<uint8_t>& fixed, double h, MatX3& out) const;
  // The phases of step(): rotations and the gradients of the turned tets; the system's rows;
  // its right-hand side (returns the residual's scale); the CG's start and fixed velocities.
  bool rotate_tets(const BodyState& s, double h);
  void assemble(int nv, double h, double cK, bool rebuild_all);
  double build_rhs(const BodyState& s, const StepInputs& in, double h);
  void start_velocities(const BodyState& s, const StepInputs& in);

  MatX4i T_;
  const RestData& rd_;
  double mu_, lambda_, alpha_, beta_;
  SolverOptions opt_;
  std::vector<Eigen::Quaterniond> q_, q_built_;  // current rotation; the one its stiffness was built with
  std::vector<char> stale_, row_stale_;          // this step rebuilds the tet's / row's (by position) stiffness
  double h_built_ = -1;                          // Δt the stiffness blocks were built for
  BlockMatrix A_;                                // the system matrix, in the sweep order
  std::vector<int> slot_;             // per incidence m (tet t, corner a), 4 each: the slot of block (a, b) in A_
  std::vector<unsigned char> upper_;  // per incidence: bit b set when b's position ≥ a's (the blocks a row sums)
  std::vector<int> inc_row_, inc_;    // (tet, corner) pairs at each vertex
  std::vector<Mat3> PV_;              // per tet V·P
  std::vector<std::array<Vec3, 4>> G_, G_old_;  // rotated gradients the blocks hold; the ones they held before
  std::unique_ptr<ThreadPool> pool_;
  bool own_threads_ = true;  // this step may use pool_
  BlockPcg cg_;
  MatX3 fe_;   // elastic forces, by vertex
  MatX3 rhs_;  // the step's right-hand side, by position
};

}  // namespace sim
