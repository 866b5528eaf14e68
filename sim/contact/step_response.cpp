// Stages 2–4 of a step: each colliding point's penalty force (eqs. 1–2) and its reaction, spread
// among the colliding points (Listing 1) and into the non-colliding ones (Listing 2); and the
// haptic loop's stage 2 alone (sim/contact/step.hpp).
#include <algorithm>

#include "sim/contact/step.hpp"

namespace sim {

namespace {

// The force already on B's vertices before the response: elastic at the current positions, plus
// the weight of the free ones when gravity is on. Fixed vertices get 0 (nothing moves them).
const MatX3& standing_force(const ContactInputs& in, int bi, StandingForces& sf) {
  if (sf.force.size() != in.bodies.size()) sf.reset(in.bodies.size());
  if (!sf.ready[bi]) {
    const Body& B = *in.bodies[bi];
    MatX3& f = sf.force[bi];
    B.model->elastic_forces(B.state.x, f);
    for (int v = 0; v < f.rows(); ++v) {
      if (B.cfg.fixed[v]) f.row(v).setZero();
      else if (in.cfg.effects.gravity) f.row(v) += B.rest.mass[v] * in.cfg.effects.g.transpose();
    }
    sf.ready[bi] = 1;
  }
  return sf.force[bi];
}

// The inputs of eq. (1) for contact c of body A against another body: the contact point's
// barycentric velocity and masses; a fixed or attached contact point cannot take momentum, so it
// is kinematic.
void other_body_inputs(const Body& B, const Contact& c, double keff, PenaltyInputs& pin) {
  pin.v_contact.setZero();
  pin.mass_other = 0;
  for (int k = 0; k < 4; ++k) {
    const int u = B.cfg.mesh.T(c.tet, k);
    pin.v_contact += c.bary[k] * row3(B.state.v, u);
    pin.momentum_mass_other += c.bary[k] * B.rest.mass[u];
    pin.mass_other += c.bary[k] * (B.rest.mass[u] + keff * B.derived.k_diag[u]);
  }
  pin.friction_j = B.cfg.material.friction;
  bool any_free = false;
  for (int k = 0; k < 4; ++k) any_free |= !B.cfg.fixed[B.cfg.mesh.T(c.tet, k)];
  if (!any_free) pin.mass_other = pin.momentum_mass_other = 0;
}

// cancel_elastic's normal push: the relative push of the standing forces, m_red·(f_i/m_i −
// f_c/m_c)·r with bare masses (f_c = 0 against the probe or a kinematic contact point).
double cancelled_normal(const ContactInputs& in, int ai, const Contact& c, const PenaltyInputs& pin,
                        StandingForces& sf) {
  const MatX3& fa = standing_force(in, ai, sf);
  if (c.other == kProbe) return row3(fa, c.vertex).dot(pin.dir);
  const double mi = pin.momentum_mass, mc = pin.momentum_mass_other;
  Vec3 a = row3(fa, c.vertex) / mi;
  double mred = mi;
  if (mc > 0) {
    const Body& B = *in.bodies[c.other];
    const MatX3& fb = standing_force(in, c.other, sf);
    Vec3 fc = Vec3::Zero();
    for (int k = 0; k < 4; ++k) fc += c.bary[k] * row3(fb, B.cfg.mesh.T(c.tet, k));
    a -= fc / mc;
    mred = mi * mc / (mi + mc);
  }
  return mred * a.dot(pin.dir);
}

}  // namespace

double stage2_forces(const ContactInputs& in, int ai, const std::vector<Contact>& contacts,
                     const ResponseParams& params, StandingForces& standing, PenaltyForces& out, bool& capped) {
  const Body& A = *in.bodies[ai];
  const ResponseParams& rp = in.cfg.response;
  const double dt = in.cfg.dt;
  const bool momentum = rp.method == Method::Paper || rp.method == Method::Intersected;
  const bool cap_on = momentum && A.derived.free_body;
  double v_need = 0;
  out.force.clear();
  out.held.clear();
  // Effective mass m_i + θ·Δt²·k_ii against the push, the bare m_i for the approach momentum
  // (sim/METHOD.md).
  const double keff = rp.effective_mass ? rp.stiffness_share * dt * dt : 0.0;
  const bool cancel = momentum && params.cancel_elastic;
  for (const Contact& c : contacts) {
    PenaltyInputs pin;
    pin.dt = dt;
    pin.depth = c.d.depth;
    pin.dir = c.d.dir;
    pin.v_point = row3(A.state.v, c.vertex);
    pin.momentum_mass = A.rest.mass[c.vertex];
    pin.mass = pin.momentum_mass + keff * A.derived.k_diag[c.vertex];
    pin.friction_i = A.cfg.material.friction;
    pin.cancel_ramp = rp.cancel_ramp * A.rest.mean_edge;
    if (c.other == kProbe) {
      pin.v_contact = in.v_probe;
      pin.mass_other = 0;
      pin.friction_j = in.probe->friction;
    } else {
      other_body_inputs(*in.bodies[c.other], c, keff, pin);
    }
    if (cancel) pin.f_normal = cancelled_normal(in, ai, c, pin, standing);
    out.force.push_back(penalty_force(pin, params));
    if (cancel) {
      // The cancellation's part of the force, held at the point (stages 3–4 do not move it).
      ResponseParams plain = params;
      plain.cancel_elastic = false;
      out.held.push_back(out.force.back() - penalty_force(pin, plain));
    }
    if (momentum) {
      const double vn = (pin.v_point - pin.v_contact).dot(pin.dir);
      v_need = std::max(v_need, pin.depth / (std::max(rp.depth_steps, 1.0) * dt) - vn);
    }
  }
  // Momentum cap (sim/METHOD.md): the penalty impulse on a free body (no fixed or attached
  // vertex) never exceeds what moves the whole body at the largest separation speed any of its
  // points needs. It binds when most of the body collides (total containment), where the
  // effective masses overshoot; an anchored body's anchor takes the net impulse instead.
  double scale = 1.0;
  if (cap_on) {
    Vec3 sum = Vec3::Zero();
    for (const Vec3& F : out.force) sum += F;
    const double cap = A.derived.total_mass * std::max(v_need, 0.0) / dt;
    if (sum.norm() > cap) scale = cap / sum.norm();
    capped = scale < 1.0;
  }
  return scale;
}

void penalty(const ContactInputs& in, ContactState& cs, StepReport& rep) {
  const auto t0 = Clock::now();
  const ResponseParams params = step_params(in.cfg);
  for (auto& b : cs.bodies) b.touched = false, b.held.clear();
  cs.standing.reset(in.bodies.size());
  for (size_t i = 0; i < in.bodies.size(); ++i) {
    BodyContactState& A = cs.bodies[i];
    auto& contacts = A.contacts;
    A.out.colliding.clear();
    A.out.depth.clear();
    if (contacts.empty()) continue;
    stable_sort_with(contacts, A.sort_buffer, [](const Contact& x, const Contact& y) {
      return x.vertex != y.vertex ? x.vertex < y.vertex : x.d.depth > y.d.depth;
    });
    contacts.erase(std::unique(contacts.begin(), contacts.end(),
                               [](const Contact& x, const Contact& y) { return x.vertex == y.vertex; }),
                   contacts.end());
    A.touched = true;
    bool capped = false;
    const double scale = stage2_forces(in, static_cast<int>(i), contacts, params, cs.standing, cs.penalty, capped);
    rep.momentum_capped += capped;
    const std::vector<Vec3>& held = cs.penalty.held;
    for (size_t k = 0; k < contacts.size(); ++k) {
      const Contact& c = contacts[k];
      const Vec3 F = scale * cs.penalty.force[k];
      if (held.empty()) {
        A.own_force.row(c.vertex) += F.transpose();
      } else {
        A.own_force.row(c.vertex) += (F - scale * held[k]).transpose();
        A.held.emplace_back(c.vertex, scale * held[k]);
      }
      if (c.other == kProbe) {
        rep.probe_force -= F;
      } else {
        BodyContactState& B = cs.bodies[c.other];
        B.touched = true;
        for (int q = 0; q < 4; ++q)
          B.reaction.row(in.bodies[c.other]->cfg.mesh.T(c.tet, q)) -= c.bary[q] * F.transpose();
      }
      A.out.colliding.push_back(c.vertex);
      A.out.depth.push_back(c.d.depth);
      rep.max_depth = std::max(rep.max_depth, c.d.depth);
    }
  }
  rep.ms.penalty += ms_between(t0);
}

void redistribute_colliding(const ContactInputs& in, ContactState& cs, StepReport& rep) {
  const ResponseParams& rp = in.cfg.response;
  for (size_t i = 0; i < in.bodies.size(); ++i) {
    const Body& A = *in.bodies[i];
    BodyContactState& s = cs.bodies[i];
    BodyContact& c = s.out;
    s.force_before = s.torque_before = Vec3::Zero();
    s.magnitude_before = 0;
    c.border.clear();
    c.roots.clear();
    if (c.colliding.empty()) continue;
    MatX3& F = s.own_force;
    for (int v : c.colliding) {
      s.force_before += row3(F, v), s.magnitude_before += F.row(v).norm();
      s.torque_before += row3(A.state.x, v).cross(row3(F, v));
    }
    const auto t0 = Clock::now();
    if (rp.stage3())
      stage3({A.state.x, A.rest.adj, c.colliding, c.depth, rp.attenuation, A.rest.mean_edge,
              rp.share_ramp * A.rest.mean_edge},
             F, cs.redistribution, c.roots);
    border_points(A.rest.adj, c.colliding, cs.redistribution, c.border);
    rep.ms.stage3 += ms_between(t0);
  }
}

void redistribute_border(const ContactInputs& in, ContactState& cs, StepReport& rep) {
  const ResponseParams& rp = in.cfg.response;
  for (size_t i = 0; i < in.bodies.size(); ++i) {
    const Body& A = *in.bodies[i];
    BodyContactState& s = cs.bodies[i];
    BodyContact& c = s.out;
    c.stage4.clear();
    if (c.colliding.empty()) continue;
    MatX3& F = s.own_force;
    const auto t0 = Clock::now();
    if (rp.stage4())
      stage4({A.state.x, A.rest.adj, c.colliding, c.border, rp.attenuation,
              stage4_budget(rp.mu, A.num_vertices(), static_cast<int>(c.colliding.size())), A.rest.mean_edge},
             F, cs.redistribution, c.stage4);
    if (rp.torque_correction && (rp.stage3() || rp.stage4()))
      restore_moment(A.state.x, c.colliding, c.stage4, s.torque_before, F);
    Vec3 after = Vec3::Zero(), torque = Vec3::Zero();
    for (int v : c.colliding) after += row3(F, v), torque += row3(A.state.x, v).cross(row3(F, v));
    for (int v : c.stage4) after += row3(F, v), torque += row3(A.state.x, v).cross(row3(F, v));
    rep.ms.stage4 += ms_between(t0);
    if (s.magnitude_before > 0)
      rep.conservation_error = std::max(rep.conservation_error, (after - s.force_before).norm() / s.magnitude_before);
    // The moment's change in units of Σ|F|·ℓ: 1 is the whole force moved sideways by a mean edge.
    if (s.magnitude_before > 0)
      rep.torque_error =
          std::max(rep.torque_error, (torque - s.torque_before).norm() / (s.magnitude_before * A.rest.mean_edge));
    for (const auto& [v, H] : s.held) F.row(v) += H.transpose();
    rep.n_colliding += static_cast<int>(c.colliding.size());
    rep.n_border += static_cast<int>(c.border.size());
    rep.n_stage4 += static_cast<int>(c.stage4.size());
  }
}

HapticSample probe_feedback(const ContactInputs& in, const ContactState& step, HapticState& hs) {
  HapticSample out;
  if (!in.probe) return out;
  const auto t0 = Clock::now();
  const ResponseParams params = step_params(in.cfg);
  hs.standing.reset(in.bodies.size());
  for (auto [a, b] : in.pairs) {
    if (b != kProbe) continue;
    const Body& A = *in.bodies[a];
    const ProbeCandidates& pc = step.bodies[a].probe_candidates;
    const bool cached = in.cfg.probe_candidates && pc.covers(in.probe_pos, in.probe->radius);
    probe_contacts(A.state.x, in.probe_pos, in.probe->radius, -in.v_probe, hs.sphere_hits,
                   cached ? &pc.verts : nullptr);
    hs.contacts.clear();
    for (auto& h : hs.sphere_hits) hs.contacts.push_back({h.vertex, kProbe, -1, Vec4::Zero(), h.d});
    if (hs.contacts.empty()) continue;
    bool capped = false;
    const double scale = stage2_forces(in, a, hs.contacts, params, hs.standing, hs.penalty, capped);
    for (size_t k = 0; k < hs.contacts.size(); ++k) {
      out.force -= scale * hs.penalty.force[k];
      out.max_depth = std::max(out.max_depth, hs.contacts[k].d.depth);
    }
    out.n_contacts += static_cast<int>(hs.contacts.size());
  }
  if (!out.force.allFinite()) throw NumericalError("probe feedback: non-finite force");
  out.ms = ms_between(t0);
  return out;
}

}  // namespace sim
