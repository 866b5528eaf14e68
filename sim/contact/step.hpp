// Stages 1–4 of one step, as functions over the bodies (read only) and the contact state.
// In: ContactInputs (bodies, declared pairs, the probe where this step puts it, the config).
// Out: the ContactState (per body: contacts, forces, the sets a frame shows) and the report's
// counts and stage times. World::step calls them in order; the haptic loop calls stage 2 alone.
#pragma once
#include <memory>
#include <vector>

#include "sim/body.hpp"
#include "sim/contact/contact_state.hpp"
#include "sim/contact/penalty.hpp"
#include "sim/contact/probe.hpp"
#include "sim/step_report.hpp"
#include "sim/world_config.hpp"

namespace sim {

struct ContactInputs {
  const std::vector<std::unique_ptr<Body>>& bodies;
  const std::vector<std::pair<int, int>>& pairs;  // declared pairs; kProbe for the probe, (a, a) self
  const WorldConfig& cfg;
  const Probe* probe = nullptr;  // null: no probe
  Vec3 probe_pos = Vec3::Zero();  // m, where the probe is this step
  Vec3 v_probe = Vec3::Zero();    // m/s, its velocity (the v_j of eq. (1))
};

// The response parameters with the scene's effects applied (friction off drops eq. (2)'s f).
ResponseParams step_params(const WorldConfig& cfg);

// Stage 1: the declared pairs whose boxes overlap, each direction a query in pair order.
void detect(const ContactInputs& in, ContactState& cs, StepReport& rep);
// Stage 1: consistent depths and directions of the points found, the contacts in query order.
void compute_depths(const ContactInputs& in, ContactState& cs, StepReport& rep);
// Stage 2: one contact per colliding point (the deepest), its force and the reaction on the other
// body (spread over the tet it is in) or on the probe.
void penalty(const ContactInputs& in, ContactState& cs, StepReport& rep);
// Stage 3 on each body's own penalty forces, then its border points.
void redistribute_colliding(const ContactInputs& in, ContactState& cs, StepReport& rep);
// Stage 4 from each body's border into at most ⌊μN − N_c⌋ non-colliding points, the conservation
// check of stages 3 and 4 together, and the set sizes.
void redistribute_border(const ContactInputs& in, ContactState& cs, StepReport& rep);

// Stage 2 for one body's contacts (one per vertex, ascending): each one's penalty force into
// out, and the momentum cap's scale (1 when it does not bind). Changes nothing but out and the
// standing-force cache, so the haptic loop can call it between steps.
double stage2_forces(const ContactInputs& in, int body, const std::vector<Contact>& contacts,
                     const ResponseParams& params, StandingForces& standing, PenaltyForces& out, bool& capped);

// The probe's feedback force at time t against the latest deformation (no state changes).
struct HapticSample {
  Vec3 force = Vec3::Zero();  // N, on the probe
  int n_contacts = 0;         // body vertices inside the probe
  double max_depth = 0;       // m
  double ms = 0;              // wall time of the evaluation
};
// Stage 1 (probe pairs) and stage 2 with the probe at in.probe_pos, moving at in.v_probe, against
// the bodies as they are; the probe candidates are the step's (read only), the buffers hs's own.
HapticSample probe_feedback(const ContactInputs& in, const ContactState& step, HapticState& hs);

}  // namespace sim
