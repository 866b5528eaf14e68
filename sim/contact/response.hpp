// Response-method parameters shared by stages 2–4 and the baselines, with defaults and units.
#pragma once
#include <string>

#include "sim/contact/penetration.hpp"

namespace sim {

enum class Method {
  Paper,        // stages 1–4
  Intersected,  // stage-2 force on the colliding points only (stages 3, 4 off)
  Linear,       // k·d on the colliding points only
  Exponential,  // k·(e^{αd} − 1) on the colliding points only
};
Method parse_method(const std::string& s);  // throws InputError
const char* method_name(Method m);

struct ResponseParams {
  Method method = Method::Paper;
  double attenuation = 0.5;  // λ of eq. (4): the fraction of its force a visited point keeps, [0, 1]
  double mu = 0.3;           // μ of stage 4: proportion of a body's points that respond, [0, 1]
  double depth_steps = 2.0;  // n_s: a penetration d is removed at separation speed d/(n_s·Δt), >= 1
  double stiffness = 200.0;  // k of the linear / exponential baselines, N/m
  double alpha = 300.0;      // α of the exponential baseline, 1/m
  DepthMethod depth = DepthMethod::CloseFeatures;
  bool friction = true;  // the friction/damping term f of eq. (2) (an effect a scene may drop)
  // m_i of eq. (1): "point" = the lumped vertex mass (the paper as printed); "effective" = the
  // point's inertia in an implicit step, m_i + Δt²·k_ii (k_ii: its diagonal elastic stiffness).
  bool effective_mass = true;
  double stiffness_share = 1.0;  // θ: effective mass m_i + θ·Δt²·k_ii of the push, [0, 1] (sim/METHOD.md)
  // Stage 3's share ramp, as a fraction of the body's mean edge ℓ, [0, 1]: a colliding point at
  // depth d takes part in stage 3's shares with weight min(1, d / (share_ramp·ℓ)), so a grazing
  // point joining or leaving the colliding set does not move a share of the contact force with
  // it. 0 = eq. (3)–(4) as printed (sim/METHOD.md, Listing 1, 7.).
  double share_ramp = 0.0;
  // Stage 2 variant (momentum methods): the push also cancels the normal part of the elastic and
  // gravity force already on the point, F_n = max(0, (M v* − m v_n)/Δt − f·r), so a resting
  // contact keeps no steady depth. false = eq. (1) as printed (sim/METHOD.md, "Which mass").
  // The cancellation is held at the colliding point (stages 3–4 redistribute the rest) and ramps
  // in over a depth of cancel_ramp × the mean edge, so a point joining the set at depth 0 brings no
  // force with it (0 = in full at once: fig5's force chatters).
  bool cancel_elastic = false;
  // Eq. (2)'s friction capped at |f| <= m|v_t|/Δt (the bare reduced mass): one step never reverses
  // the sliding. Off: −λ_iλ_j·v_t as printed, whatever λ_iλ_j (explicit; unstable above 2m/Δt).
  bool friction_cap = true;
  double cancel_ramp = 0.1;  // [0, 1], a fraction of the body's mean edge
  // Stages 3–4 variant: a least-squares correction of the redistributed forces that keeps their
  // sum and restores their moment to stage 2's (sim/METHOD.md, "The moment"). false = as printed.
  bool torque_correction = false;
  // Effects a scene may switch off (they only matter for the paper's method).
  bool stage3_on = true;  // redistribution among the colliding points
  bool stage4_on = true;  // diffusion into the non-colliding points
  bool stage3() const { return method == Method::Paper && stage3_on; }
  bool stage4() const { return method == Method::Paper && stage4_on; }
};

}  // namespace sim
