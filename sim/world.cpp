#include "sim/world.hpp"

#include <algorithm>
#include <cmath>

namespace sim {

World::World(WorldConfig cfg) : cfg_(std::move(cfg)) {
  if (!(cfg_.dt > 0) || !std::isfinite(cfg_.dt)) throw InputError("dt: expected a positive time step");
  if (cfg_.solver.threads > 1) body_pool_ = std::make_unique<ThreadPool>(cfg_.solver.threads);
}

int World::add_body(BodyConfig bc) {
  const int idx = static_cast<int>(bodies_.size());
  bodies_.push_back(build_body(std::move(bc), bodies_, cfg_.effects.damping, cfg_.effects.gravity, cfg_.solver));
  Body& b = *bodies_.back();
  // Set-up before the first step: what a body's first step would build (a model's system matrix
  // and preconditioner) is built now, and again for a target whose mass this body's two-way
  // attachment changed, so no step pays for it (a body asleep until touched would, mid-run).
  b.model->prepare(b.state, cfg_.dt);
  if (b.cfg.attach_two_way) bodies_[b.cfg.attach_to]->model->prepare(bodies_[b.cfg.attach_to]->state, cfg_.dt);
  const size_t level = b.cfg.attachments.empty() ? 0 : body_level_[b.cfg.attach_to] + 1;
  if (levels_.size() <= level) levels_.resize(level + 1);
  levels_[level].push_back(idx);
  body_level_.push_back(level);
  contact_.add_body(b.num_vertices());
  update_tested_pairs();
  return idx;
}

Body& World::body(int i) {
  for (auto& b : contact_.bodies) b.probe_candidates.valid = false;
  return *bodies_[i];
}

void World::set_probe(Probe p) {
  probe_ = std::move(p);
  has_probe_ = true;
  probe_driven_ = drive_pending_ = false;
  probe_pos_ = probe_prev_ = probe_.path.position(t_);
}

void World::drive_probe(const Vec3& position, const Vec3& velocity) {
  if (!has_probe_) throw InputError("drive_probe: the scene has no probe");
  // std::isfinite, not allFinite(): inf − inf would raise FE_INVALID where traps are on (tests).
  auto finite = [](const Vec3& v) { return std::isfinite(v.x()) && std::isfinite(v.y()) && std::isfinite(v.z()); };
  if (!finite(position)) throw InputError("drive_probe: position: expected finite numbers");
  if (!finite(velocity)) throw InputError("drive_probe: velocity: expected finite numbers");
  probe_driven_ = drive_pending_ = true;
  drive_pos_ = position;
  drive_vel_ = velocity;
}

void World::add_pair(int a, int b) {
  const int n = static_cast<int>(bodies_.size());
  if (a < 0 || a >= n || (b != kProbe && (b < 0 || b >= n)))
    throw InputError("collision pair: expected existing bodies");
  if (b == kProbe && !has_probe_) throw InputError("collision pair: expected a probe to be defined");
  if (b != kProbe && b < a) std::swap(a, b);
  for (auto& p : pairs_)
    if (p == std::make_pair(a, b)) return;
  pairs_.emplace_back(a, b);
  update_tested_pairs();
}

void World::update_tested_pairs() {
  tested_ = pairs_;
  if (!cfg_.effects.self_collision) return;
  for (int i = 0; i < static_cast<int>(bodies_.size()); ++i)
    if (!bodies_[i]->derived.all_fixed && std::find(tested_.begin(), tested_.end(), std::make_pair(i, i)) == tested_.end())
      tested_.emplace_back(i, i);
}

ContactInputs World::contact_inputs(const Vec3& v_probe) const {
  return ContactInputs{bodies_, tested_, cfg_, has_probe_ ? &probe_ : nullptr, probe_pos_, v_probe};
}

// One step of the paper's section 3: stage 1 finds the colliding points and their depths, stage 2
// gives each a penalty force from the momentum it must lose, stages 3 and 4 spread those forces
// over the body, and the models step under them.
StepReport World::step() {
  const auto t_begin = Clock::now();
  StepReport rep;
  const Vec3 v_probe = advance_probe(rep);  // the probe to its position at t + Δt
  const ContactInputs in = contact_inputs(v_probe);
  detect(in, contact_, rep);                  // stage 1: points inside the other body's tets or the probe
  compute_depths(in, contact_, rep);          // stage 1: consistent penetration depths and directions
  penalty(in, contact_, rep);                 // stage 2: momentum-based penalty with friction, eqs. (1)–(2)
  redistribute_colliding(in, contact_, rep);  // stage 3: breadth-first from the deepest, Listing 1
  redistribute_border(in, contact_, rep);     // stage 4: from the border into μN − N_c points, Listing 2
  integrate_bodies(rep);                      // the deformable models step under the response forces
  t_ += cfg_.dt;
  ++step_;
  rep.t = t_;
  rep.step = step_;
  if (!rep.probe_force.allFinite()) throw NumericalError("non-finite probe feedback force");
  rep.wall_ms = ms_between(t_begin);
  return rep;
}

Vec3 World::advance_probe(StepReport& rep) {
  if (!has_probe_) return Vec3::Zero();
  probe_prev_ = probe_pos_;
  Vec3 v = Vec3::Zero();
  if (!probe_driven_) {
    probe_pos_ = probe_.path.position(t_ + cfg_.dt);
    v = probe_.path.velocity(t_ + cfg_.dt);
  } else if (drive_pending_) {  // a driven probe without a new position stays, at rest
    probe_pos_ = drive_pos_;
    v = drive_vel_;
    drive_pending_ = false;
  }
  rep.probe_tunnelling = (probe_pos_ - probe_prev_).norm() > probe_.radius;
  return v;
}

HapticSample World::probe_feedback(double t) {
  if (!has_probe_) return {};
  ContactInputs in = contact_inputs(probe_.path.velocity(t));
  in.probe_pos = probe_.path.position(t);
  return sim::probe_feedback(in, contact_, haptic_);
}

uint64_t World::state_hash() const {
  uint64_t h = kFnvOffset;
  auto mix = [&](const void* p, size_t n) { h = fnv1a(p, n, h); };
  mix(&t_, sizeof t_);
  for (auto& b : bodies_) {
    mix(b->state.x.data(), sizeof(double) * static_cast<size_t>(b->state.x.size()));
    mix(b->state.v.data(), sizeof(double) * static_cast<size_t>(b->state.v.size()));
  }
  return h;
}

}  // namespace sim
