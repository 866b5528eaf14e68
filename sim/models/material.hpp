// Material and solver parameters with documented defaults and SI units.
#pragma once
#include <string>

namespace sim {

struct Material {
  double young_modulus = 20e3;   // E, Pa (soft tissue: 1e3 .. 1e5)
  double poisson_ratio = 0.45;   // ν, dimensionless, in [0, 0.49]
  double density = 1050.0;       // ρ, kg/m³
  double rayleigh_alpha = 0.5;   // mass damping α, 1/s   (D = αM + βK)
  double rayleigh_beta = 0.005;  // stiffness damping β, s
  double friction = 1.0;         // λ of the paper's equation (2), √(N·s/m) per body; the product
                                 // of two bodies' values is the damping coefficient in N·s/m
  double lame_mu() const { return young_modulus / (2.0 * (1.0 + poisson_ratio)); }
  double lame_lambda() const {
    return young_modulus * poisson_ratio / ((1.0 + poisson_ratio) * (1.0 - 2.0 * poisson_ratio));
  }
};

// The conjugate-gradient preconditioner (sim/METHOD.md, "The linear solve").
enum class Preconditioner {
  Ssor,         // symmetric block Gauss–Seidel, applied with Eisenstat's trick (one pass over A per
                // iteration, as a matrix-vector product); with threads, its sweeps colour by colour
  BlockJacobi,  // the 3×3 diagonal blocks' inverses; matrix-vector products on the pool
};

struct SolverOptions {
  Preconditioner preconditioner = Preconditioner::Ssor;
  int cg_max_iterations = 60;  // conjugate-gradient cap per step
  double cg_tolerance = 1e-3;  // ‖r‖ ≤ tol·max(‖Mv‖ + h(‖f_elastic‖ + ‖f_ext‖ + ‖Mg‖), ‖r₀‖)
  int rotation_iterations = 8;       // warm-started rotation-extraction iterations per tet (at most)
  double rotation_tolerance = 1e-7;  // rad: a tet's rotation update smaller than this ends its iterations
  // rad: a tet's stiffness blocks R·K·Rᵀ are rebuilt only once its rotation has turned more than
  // this since they were last built (the elastic force always uses the current rotation); 0 =
  // rebuild every step (sim/METHOD.md, "Lagged stiffness", for the choice of 1e-2).
  double stiffness_reuse = 1e-2;
  // A row where fewer than half its tets turned is updated by those tets' changes only; false
  // sums every such row afresh (the same matrix up to round-off; the reference it is tested
  // against — not a scene key).
  bool stiffness_incremental = true;
  // The per-tet rotations and stresses four tets at a time, and the solve's 3×3 block products a
  // block column to a register, where the CPU has AVX2 (bitwise the same as the scalar code; false
  // is the scalar code everywhere, the reference it is tested against — not a scene key).
  bool simd = true;
  // CG starts from the best point, in the energy norm, of v plus the span of the velocity's last
  // warm_start_history changes (that many matrix-vector products a step; sim/METHOD.md); 0
  // starts from v (scene key solver.warm_start_history, 0–8).
  int warm_start_history = 2;
  int xpbd_iterations = 10;  // XPBD: Gauss–Seidel sweeps per step
  int threads = 1;  // FEM rotation phase, assembly and CG row loops and sweeps of a body; independent bodies side by
                    // side; any count gives bitwise the same result
};

}  // namespace sim
