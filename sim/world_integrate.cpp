// World's integration: the bodies level by level (attachment targets first, a level's bodies
// side by side with threads), each body's model step under its response force and attachment
// load, the attached vertices snapped onto their targets, sleep, and the two-way loads gathered.
#include <algorithm>
#include <cmath>

#include "sim/world.hpp"

namespace sim {

namespace {
// Where attachment a sits in its target body T now (barycentric in a's tet).
Vec3 attachment_target(const Body& T, const Attachment& a) {
  Vec3 target = Vec3::Zero();
  for (int k = 0; k < 4; ++k) target += a.bary[k] * row3(T.state.x, T.cfg.mesh.T(a.tet, k));
  return target;
}
}  // namespace

// Integrate, level by level (attachment targets first). Each body's step reads only its own
// forces and its (already stepped) target, so the bodies of a level may run side by side; an
// exception in one is re-thrown here, the first in body order.
void World::integrate_bodies(StepReport& rep) {
  const auto t0 = Clock::now();
  const int nb = static_cast<int>(bodies_.size());
  integrated_.assign(nb, Integrated{});
  errors_.assign(nb, nullptr);
  for (const auto& level : levels_) {
    const bool side_by_side = body_pool_ && level.size() > 1;
    auto run = [&](int k0, int k1) {
      for (int k = k0; k < k1; ++k) {
        const int i = level[k];
        Body& B = *bodies_[i];
        MatX3& response = B.contact.response;
        try {
          if (touched_[i]) response = own_force_[i] + reaction_[i];
          else if (response.size() && response.cwiseAbs().maxCoeff() > 0) response.setZero();
          integrated_[i] = integrate(B, !side_by_side);
          if (touched_[i]) {
            own_force_[i].setZero();
            reaction_[i].setZero();
          }
        } catch (...) { errors_[i] = std::current_exception(); }
      }
    };
    if (side_by_side) body_pool_->run(static_cast<int>(level.size()), run, 1);
    else run(0, static_cast<int>(level.size()));
    for (int i : level)
      if (errors_[i]) std::rethrow_exception(errors_[i]);
  }
  gather_attachment_loads();
  for (const Integrated& r : integrated_) {
    if (!r.stepped) continue;
    ++rep.bodies_integrated;
    rep.solver_iterations += r.iterations;
    rep.max_residual = std::max(rep.max_residual, r.residual);
    rep.ms.model += r.ms;
  }
  rep.ms.integrate += ms_between(t0);
}

// Each target's attachment load for its next step: every two-way attached body's last forces on
// its attached vertices, spread over the attachment's tet by its barycentric weights (the weights
// that place the vertex, so the load does the same work; they sum to 1, so does the load), summed
// serially in body and attachment order. A target none of whose attached bodies stepped keeps its
// load (theirs are unchanged).
void World::gather_attachment_loads() {
  const int nb = static_cast<int>(bodies_.size());
  for (int ti = 0; ti < nb; ++ti) {
    Body& T = *bodies_[ti];
    if (T.scratch.attach_load.size() == 0) continue;
    auto attached = [&](int bi) { return bodies_[bi]->cfg.attach_two_way && bodies_[bi]->cfg.attach_to == ti; };
    bool any = false;
    for (int bi = ti + 1; bi < nb; ++bi) any |= attached(bi) && integrated_[bi].stepped;
    if (!any) continue;
    load_scratch_.setZero(T.num_vertices(), 3);
    for (int bi = ti + 1; bi < nb; ++bi) {
      if (!attached(bi)) continue;
      const Body& B = *bodies_[bi];
      for (const Attachment& a : B.cfg.attachments)
        for (int k = 0; k < 4; ++k)
          load_scratch_.row(T.cfg.mesh.T(a.tet, k)) += a.bary[k] * B.scratch.attach_reaction.row(a.vertex);
    }
    T.scratch.attach_load.swap(load_scratch_);
  }
}

World::Integrated World::integrate(Body& B, bool own_threads) {
  Integrated out;
  if (B.derived.all_fixed) return out;
  const double dt = cfg_.dt;
  const bool has_force = !B.contact.colliding.empty() || B.contact.response.cwiseAbs().maxCoeff() > 0;
  // A steady attachment load is like gravity: it keeps no body awake. One that has changed since
  // the body's last step by more than could move a vertex at the sleep velocity in a step wakes it.
  const bool loaded = B.scratch.attach_load.size() && B.scratch.attach_load.cwiseAbs().maxCoeff() > 0;
  bool load_wakes = false;
  if (B.scratch.asleep && B.scratch.attach_load.size())
    for (int i = 0; i < B.num_vertices() && !load_wakes; ++i)
      load_wakes = (B.scratch.attach_load.row(i) - B.scratch.load_applied.row(i)).norm() >
                   B.rest.mass[i] * cfg_.sleep_velocity / dt;
  MatX3 v_fixed;
  bool moving_attach = false;
  if (!B.cfg.attachments.empty()) {
    const Body& T = *bodies_[B.cfg.attach_to];
    v_fixed = MatX3::Zero(B.num_vertices(), 3);
    for (auto& a : B.cfg.attachments) {
      Eigen::RowVector3d v = (attachment_target(T, a) - row3(B.state.x, a.vertex)).transpose() / dt;
      v_fixed.row(a.vertex) = v;
      moving_attach |= v.squaredNorm() > 0;
    }
  }
  if (B.scratch.asleep && !has_force && !moving_attach && !load_wakes) return out;
  B.scratch.asleep = false;
  StepInputs in;
  in.dt = dt;
  in.f_ext = has_force ? &B.contact.response : nullptr;
  if (loaded) {
    if (has_force) B.scratch.ext_scratch = B.contact.response + B.scratch.attach_load;
    else B.scratch.ext_scratch = B.scratch.attach_load;
    in.f_ext = &B.scratch.ext_scratch;
  }
  in.fixed_load = B.cfg.attach_two_way ? &B.scratch.attach_reaction : nullptr;
  in.fixed = &B.cfg.fixed;
  in.v_fixed = v_fixed.size() ? &v_fixed : nullptr;
  in.gravity = cfg_.effects.g;
  in.gravity_on = cfg_.effects.gravity;
  in.own_threads = own_threads;
  const StepStats ss = B.model->step(B.state, in);
  if (B.cfg.attach_two_way && has_force)  // and the external forces on the attached vertices
    for (const Attachment& a : B.cfg.attachments)
      B.scratch.attach_reaction.row(a.vertex) += B.contact.response.row(a.vertex);
  out = {true, ss.iterations, ss.residual, ss.ms};
  {
    // Divergence guard: a body that grows 10× its rest size has blown up (an explicit penalty
    // too stiff for Δt); stop with a clear error instead of feeding huge boxes to detection.
    const Aabb bb = bounds(B.state.x);
    if (!((bb.hi - bb.lo).norm() <= 10.0 * B.derived.rest_diag))
      throw NumericalError(
          "body '" + B.cfg.name + "' diverged at t = " + std::to_string(t_ + dt) +
          " s: it grew to more than 10x its rest size (the response is too stiff for this time step" +
          (B.cfg.attach_two_way || B.scratch.attach_load.size()
               ? "; or its two-way attachment: the target feels the attached body a step late, "
                 "which a stiff attached body on light target vertices needs a smaller dt for — or attach one way)"
               : ")"));
  }
  // The step's largest vertex displacement, for the probe candidates: the model's, plus the
  // round-off-sized correction that snaps attached vertices onto their targets.
  double moved = ss.max_displacement, snap2 = 0;
  if (!B.cfg.attachments.empty()) {
    // Attached vertices land exactly on their targets (no drift from h·v round-off).
    const Body& T = *bodies_[B.cfg.attach_to];
    for (auto& a : B.cfg.attachments) {
      const Vec3 target = attachment_target(T, a);
      snap2 = std::max(snap2, (target - row3(B.state.x, a.vertex)).squaredNorm());
      B.state.x.row(a.vertex) = target.transpose();
    }
    moved += std::sqrt(snap2);
  }
  if (B.scratch.probe_cand.valid) B.scratch.probe_cand.moved += moved;
  if (!has_force && !moving_attach && ss.max_speed < cfg_.sleep_velocity) {
    if (++B.scratch.slow_steps >= cfg_.sleep_steps) {
      B.scratch.asleep = true;
      if (B.scratch.attach_load.size())
        B.scratch.load_applied = B.scratch.attach_load;  // what this, its last step, had
      B.state.v.setZero();
    }
  } else {
    B.scratch.slow_steps = 0;
  }
  return out;
}

}  // namespace sim
