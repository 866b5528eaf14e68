// Deformable-model interface: the paper's response is independent of the model, so is ours.
// In: state (x, v), external forces f_ext, per-vertex fixed flags with prescribed velocity,
// time step. Out: the new state. Invariants: fixed vertices move only with their prescribed
// velocity; a step never writes NaN/Inf (a failed solve throws NumericalError instead); it
// reports the largest speed and the largest vertex displacement it produced.
#pragma once
#include <memory>

#include "sim/mesh/mesh.hpp"
#include "sim/models/material.hpp"

namespace sim {

struct NumericalError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct BodyState {
  MatX3 x;  // #V×3 positions (m)
  MatX3 v;  // #V×3 velocities (m/s)
};

struct StepInputs {
  double dt = 1e-3;                             // s
  const MatX3* f_ext = nullptr;                 // #V×3 external forces (N), may be null
  const std::vector<uint8_t>* fixed = nullptr;  // #V flags, may be null
  const MatX3* v_fixed = nullptr;               // prescribed velocities of fixed vertices, null = 0
  Vec3 gravity = Vec3::Zero();                  // m/s², applied when gravity_on
  bool gravity_on = false;
  bool own_threads = true;  // the model may use its threads (false: bodies run side by side)
  // Out, if set (co-rotational FEM only; XPBD throws; needs `fixed`): #V×3, at each fixed vertex
  // the elastic force (N) of the implicit step, f_e − Δt·K·v⁺, from its tets that have a free
  // vertex — what the free part of the body pulls on it with (no damping, no f_ext, no weight or
  // inertia of its own); 0 elsewhere. At rest under gravity they sum to the free vertices' weight;
  // without damping, Σ over free vertices of their forces plus these is 0 (momentum).
  MatX3* fixed_load = nullptr;
};

// Wall time of a model step's phases, ms; a phase a model does not have stays 0. Co-rotational
// FEM: `rotate` the per-tet rotations and stresses (and the turned tets' rotated gradients),
// `assemble` the forces and the system matrix's rows, `solve` the rest of the step (right-hand
// side, warm start, preconditioner, CG, x⁺). XPBD: the whole step is `solve`.
struct PhaseTimes {
  double rotate = 0, assemble = 0, solve = 0;
  PhaseTimes& operator+=(const PhaseTimes& o) {
    rotate += o.rotate, assemble += o.assemble, solve += o.solve;
    return *this;
  }
};

struct StepStats {
  int iterations = 0;
  double residual = 0;
  double max_speed = 0;         // m/s: max over vertices |v⁺| after the step
  double max_displacement = 0;  // m: max over vertices |x⁺ − x| of the step (up to round-off)
  PhaseTimes ms;
};

class DeformableModel {
 public:
  virtual ~DeformableModel() = default;
  virtual const char* name() const = 0;
  // Internal elastic forces at positions x (N), #V×3. Equals −∂E/∂x.
  virtual void elastic_forces(const MatX3& x, MatX3& f) const = 0;
  virtual double elastic_energy(const MatX3& x) const = 0;
  virtual StepStats step(BodyState& s, const StepInputs& in) = 0;
  // Builds, at state s and step dt, what the next step would otherwise build from nothing (the
  // same values, so the step's result is unchanged); called again, it starts afresh.
  virtual void prepare(const BodyState& s, double dt) {
    (void)s;
    (void)dt;
  }
};

}  // namespace sim
