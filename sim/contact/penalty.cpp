#include "sim/contact/penalty.hpp"

#include <algorithm>
#include <cmath>

namespace sim {

Method parse_method(const std::string& s) {
  if (s == "paper") return Method::Paper;
  if (s == "intersected") return Method::Intersected;
  if (s == "linear") return Method::Linear;
  if (s == "exponential") return Method::Exponential;
  throw InputError("method: expected one of paper, intersected, linear, exponential; found '" + s + "'");
}

const char* method_name(Method m) {
  switch (m) {
    case Method::Paper: return "paper";
    case Method::Intersected: return "intersected";
    case Method::Linear: return "linear";
    case Method::Exponential: return "exponential";
  }
  return "?";
}

Vec3 momentum_penalty(const PenaltyInputs& in, const ResponseParams& p) {
  // Reduced mass of the point and the contact point; the point's own against the kinematic probe.
  auto reduced = [&](double a, double b) { return in.mass_other > 0 ? a * b / (a + b) : a; };
  const double m = reduced(in.mass, in.mass_other);
  const double mp = reduced(in.momentum_mass > 0 ? in.momentum_mass : in.mass,
                            in.momentum_mass_other > 0 ? in.momentum_mass_other : in.mass_other);
  const Vec3 vrel = in.v_point - in.v_contact;
  const double vn = vrel.dot(in.dir);
  const Vec3 vt = vrel - vn * in.dir;
  // Eq. (1) with the depth in it: the normal relative velocity is driven to the separation
  // speed that removes d in n_s steps; a point already separating faster gets no push. The
  // approach momentum to cancel is mp·vn (the bare masses); the push that sets the separation
  // speed meets the effective mass m. Cancelling the approach with m instead overshoots by M/m
  // and, with the implicit elastic step, drives a period-2 cycle (sim/METHOD.md).
  const double v_target = in.depth / (std::max(p.depth_steps, 1.0) * in.dt);
  // A point joining the colliding set at depth 0 brings no force with it: the cancellation ramps in.
  const double ramp = in.cancel_ramp > 0 ? std::min(1.0, in.depth / in.cancel_ramp) : 1.0;
  const double f_cancel = p.cancel_elastic ? ramp * in.f_normal : 0.0;
  const double fn = std::max(0.0, (m * v_target - mp * vn) / in.dt - f_cancel);
  Vec3 F = fn * in.dir;
  if (p.friction) {
    // Eq. (2): f = −λ_i λ_j (V(p) − V(c)) on the sliding part, capped so that one step does not
    // reverse the sliding velocity (|f|·Δt <= mp·|v_t|, the bare masses, as for the approach
    // momentum: a cap at the effective mass is the same explicit over-damping, tangentially).
    const double c = in.friction_i * in.friction_j;
    const double vt_len = vt.norm();
    if (c > 0 && vt_len > 0) {
      const double mag = p.friction_cap ? std::min(c * vt_len, mp * vt_len / in.dt) : c * vt_len;
      F -= mag * (vt / vt_len);
    }
  }
  return F;
}

Vec3 baseline_penalty(const PenaltyInputs& in, const ResponseParams& p) {
  const double d = std::max(0.0, in.depth);
  double mag =
      p.method == Method::Linear ? p.stiffness * d : p.stiffness / p.alpha * std::expm1(std::min(p.alpha * d, 50.0));
  // (k/α)(e^{αd} − 1): the same slope k as `linear` at d = 0, stiffening with depth.
  return mag * in.dir;
}

}  // namespace sim
