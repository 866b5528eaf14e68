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

// The attached vertices' velocities that keep them on their targets over the step (v_fixed,
// #V×3, 0 elsewhere); true when one of them moves.
bool attached_velocities(const Body& B, const Body& T, double dt, MatX3& v_fixed) {
  bool moving = false;
  v_fixed = MatX3::Zero(B.num_vertices(), 3);
  for (auto& a : B.cfg.attachments) {
    Eigen::RowVector3d v = (attachment_target(T, a) - row3(B.state.x, a.vertex)).transpose() / dt;
    v_fixed.row(a.vertex) = v;
    moving |= v.squaredNorm() > 0;
  }
  return moving;
}

// Attached vertices land exactly on their targets (no drift from h·v round-off); returns the
// largest correction (m), for the probe candidates' displacement bound.
double snap_attached(Body& B, const Body& T) {
  double snap2 = 0;
  for (auto& a : B.cfg.attachments) {
    const Vec3 target = attachment_target(T, a);
    snap2 = std::max(snap2, (target - row3(B.state.x, a.vertex)).squaredNorm());
    B.state.x.row(a.vertex) = target.transpose();
  }
  return std::sqrt(snap2);
}

// Divergence guard: a body that grows 10× its rest size has blown up (an explicit penalty too
// stiff for Δt); stop with a clear error instead of feeding huge boxes to detection.
void check_divergence(const Body& B, double t) {
  const Aabb bb = bounds(B.state.x);
  if (!((bb.hi - bb.lo).norm() <= 10.0 * B.derived.rest_diag))
    throw NumericalError(
        "body '" + B.cfg.name + "' diverged at t = " + std::to_string(t) +
        " s: it grew to more than 10x its rest size (the response is too stiff for this time step" +
        (B.cfg.attach_two_way || B.attach.load.size()
             ? "; or its two-way attachment: the target feels the attached body a step late, "
               "which a stiff attached body on light target vertices needs a smaller dt for — or attach one way)"
             : ")"));
}

// A body slow (and untouched) for sleep_steps in a row falls asleep at rest, keeping the
// attachment load of its last step.
void update_sleep(Body& B, bool slow, int sleep_steps) {
  if (!slow) {
    B.sleep.slow_steps = 0;
    return;
  }
  if (++B.sleep.slow_steps >= sleep_steps) {
    B.sleep.asleep = true;
    if (B.attach.load.size()) B.attach.applied = B.attach.load;  // what this, its last step, had
    B.state.v.setZero();
  }
}
}  // namespace

// Integrate, level by level (attachment targets first). Each body's step reads only its own
// forces and its (already stepped) target, so the bodies of a level may run side by side; an
// exception in one is re-thrown here, the first in body order.
void World::integrate_bodies(StepReport& rep) {
  const auto t0 = Clock::now();
  const int nb = static_cast<int>(bodies_.size());
  IntegrationState& is = integration_;
  is.results.assign(nb, BodyStepResult{});
  is.errors.assign(nb, nullptr);
  for (const auto& level : levels_) {
    const bool side_by_side = body_pool_ && level.size() > 1;
    auto run = [&](int k0, int k1) {
      for (int k = k0; k < k1; ++k) {
        const int i = level[k];
        BodyContactState& c = contact_.bodies[i];
        MatX3& response = c.out.response;
        try {
          if (c.touched) response = c.own_force + c.reaction;
          else if (response.size() && response.cwiseAbs().maxCoeff() > 0) response.setZero();
          is.results[i] = integrate(i, !side_by_side);
          if (c.touched) {
            c.own_force.setZero();
            c.reaction.setZero();
          }
        } catch (...) { is.errors[i] = std::current_exception(); }
      }
    };
    if (side_by_side) body_pool_->run(static_cast<int>(level.size()), run, 1);
    else run(0, static_cast<int>(level.size()));
    for (int i : level)
      if (is.errors[i]) std::rethrow_exception(is.errors[i]);
  }
  gather_attachment_loads();
  for (const BodyStepResult& r : is.results) {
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
    if (T.attach.load.size() == 0) continue;
    auto attached = [&](int bi) { return bodies_[bi]->cfg.attach_two_way && bodies_[bi]->cfg.attach_to == ti; };
    bool any = false;
    for (int bi = ti + 1; bi < nb; ++bi) any |= attached(bi) && integration_.results[bi].stepped;
    if (!any) continue;
    MatX3& load = integration_.next_load;
    load.setZero(T.num_vertices(), 3);
    for (int bi = ti + 1; bi < nb; ++bi) {
      if (!attached(bi)) continue;
      const Body& B = *bodies_[bi];
      for (const Attachment& a : B.cfg.attachments)
        for (int k = 0; k < 4; ++k)
          load.row(T.cfg.mesh.T(a.tet, k)) += a.bary[k] * B.attach.reaction.row(a.vertex);
    }
    T.attach.load.swap(load);
  }
}

BodyStepResult World::integrate(int bi, bool own_threads) {
  Body& B = *bodies_[bi];
  const BodyContact& contact = contact_.bodies[bi].out;
  ProbeCandidates& candidates = contact_.bodies[bi].probe_candidates;
  BodyStepResult out;
  if (B.derived.all_fixed) return out;
  const double dt = cfg_.dt;
  const bool has_force = !contact.colliding.empty() || contact.response.cwiseAbs().maxCoeff() > 0;
  // A steady attachment load is like gravity: it keeps no body awake. One that has changed since
  // the body's last step by more than could move a vertex at the sleep velocity in a step wakes it.
  const bool loaded = B.attach.load.size() && B.attach.load.cwiseAbs().maxCoeff() > 0;
  bool load_wakes = false;
  if (B.sleep.asleep && B.attach.load.size())
    for (int i = 0; i < B.num_vertices() && !load_wakes; ++i)
      load_wakes = (B.attach.load.row(i) - B.attach.applied.row(i)).norm() >
                   B.rest.mass[i] * cfg_.sleep_velocity / dt;
  MatX3 v_fixed;
  const bool moving_attach =
      !B.cfg.attachments.empty() && attached_velocities(B, *bodies_[B.cfg.attach_to], dt, v_fixed);
  if (B.sleep.asleep && !has_force && !moving_attach && !load_wakes) return out;
  B.sleep.asleep = false;
  StepInputs in;
  in.dt = dt;
  in.f_ext = has_force ? &contact.response : nullptr;
  if (loaded) {
    if (has_force) B.attach.external = contact.response + B.attach.load;
    else B.attach.external = B.attach.load;
    in.f_ext = &B.attach.external;
  }
  in.fixed_load = B.cfg.attach_two_way ? &B.attach.reaction : nullptr;
  in.fixed = &B.cfg.fixed;
  in.v_fixed = v_fixed.size() ? &v_fixed : nullptr;
  in.gravity = cfg_.effects.g;
  in.gravity_on = cfg_.effects.gravity;
  in.own_threads = own_threads;
  const StepStats ss = B.model->step(B.state, in);
  if (B.cfg.attach_two_way && has_force)  // and the external forces on the attached vertices
    for (const Attachment& a : B.cfg.attachments)
      B.attach.reaction.row(a.vertex) += contact.response.row(a.vertex);
  out = {true, ss.iterations, ss.residual, ss.ms};
  check_divergence(B, t_ + dt);
  // The step's largest vertex displacement, for the probe candidates: the model's, plus the
  // round-off-sized correction that snaps attached vertices onto their targets.
  double moved = ss.max_displacement;
  if (!B.cfg.attachments.empty()) moved += snap_attached(B, *bodies_[B.cfg.attach_to]);
  if (candidates.valid) candidates.moved += moved;
  update_sleep(B, !has_force && !moving_attach && ss.max_speed < cfg_.sleep_velocity, cfg_.sleep_steps);
  return out;
}

}  // namespace sim
