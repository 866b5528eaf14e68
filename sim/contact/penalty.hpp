// Stage 2: penalty force of one colliding point from momentum conservation (eqs. 1 and 2), and
// the linear / exponential baselines. In: depth d, direction r (out of the other body), the
// point's and the contact point's velocities and masses, Δt. Out: the force on the point (N);
// its reaction −F goes to the other body. Invariants: finite output for finite input; no force
// pulls the point inward (no adhesion); friction never reverses the sliding velocity in a step.
#pragma once
#include "sim/contact/response.hpp"

namespace sim {

struct PenaltyInputs {
  double dt = 1e-3;               // s
  double depth = 0;               // m, >= 0
  Vec3 dir = Vec3::UnitZ();       // unit
  Vec3 v_point = Vec3::Zero();    // V(p_i), m/s
  Vec3 v_contact = Vec3::Zero();  // V(c): barycentric velocity of the other body, or the probe's
  double mass = 1;                // M_i: the point's effective mass m_i + θΔt²k_ii (kg), the inertia a push meets
  double mass_other = 0;          // effective mass at the contact point (kg); 0 = kinematic (the probe)
  // The bare lumped masses (kg) whose momentum the point carries into the step; 0 = the same as
  // mass / mass_other (no effective mass). The push changes the velocity against M, the
  // approach velocity to cancel is carried by m (sim/METHOD.md, "Which mass").
  double momentum_mass = 0, momentum_mass_other = 0;
  double friction_i = 0, friction_j = 0;  // λ_i, λ_j of eq. (2)
  // With ResponseParams::cancel_elastic: the elastic and gravity force on the point along dir (N),
  // relative to the contact point's (m_red·(f_i/m_i − f_c/m_c)·r, bare masses); < 0 pushes inward.
  double f_normal = 0;
  double cancel_ramp = 0;  // m: the cancellation grows as min(1, depth / cancel_ramp); 0 = in full at any depth
};

// The paper's stage-2 force (see METHOD.md "Equation (1)" and "Equation (2)").
Vec3 momentum_penalty(const PenaltyInputs& in, const ResponseParams& p);
// Baselines on the colliding points: k·d·r and k·(e^{αd} − 1)·r (αd clamped at 50).
Vec3 baseline_penalty(const PenaltyInputs& in, const ResponseParams& p);

inline Vec3 penalty_force(const PenaltyInputs& in, const ResponseParams& p) {
  return (p.method == Method::Linear || p.method == Method::Exponential) ? baseline_penalty(in, p)
                                                                         : momentum_penalty(in, p);
}

}  // namespace sim
