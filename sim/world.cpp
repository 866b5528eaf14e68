#include "sim/world.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>

namespace sim {
StageTimes& StageTimes::operator+=(const StageTimes& o) {
  detect += o.detect;
  depth += o.depth;
  penalty += o.penalty;
  stage3 += o.stage3;
  stage4 += o.stage4;
  integrate += o.integrate;
  model += o.model;
  return *this;
}

World::World(WorldConfig cfg) : cfg_(std::move(cfg)) {
  if (!(cfg_.dt > 0) || !std::isfinite(cfg_.dt)) throw InputError("dt: expected a positive time step");
  if (cfg_.solver.threads > 1) body_pool_ = std::make_unique<ThreadPool>(cfg_.solver.threads);
}

int World::add_body(BodyConfig bc) {
  const int idx = static_cast<int>(bodies_.size());
  auto b = std::make_unique<Body>();
  const int nv = static_cast<int>(bc.mesh.V.rows());
  if (!bc.fixed.empty() && static_cast<int>(bc.fixed.size()) != nv)
    throw InputError(bc.name + ": expected one fixed flag per vertex");
  if (bc.fixed.empty()) bc.fixed.assign(nv, 0);
  if (!bc.attachments.empty()) {
    if (bc.attach_to < 0 || bc.attach_to >= idx)
      throw InputError(bc.name + ": attachments: expected a target body added before this one");
    for (auto& a : bc.attachments) {
      if (a.vertex < 0 || a.vertex >= nv || a.tet < 0 || a.tet >= bodies_[bc.attach_to]->cfg.mesh.T.rows())
        throw InputError(bc.name + ": attachments: expected vertex and tet indices in range");
      bc.fixed[a.vertex] = 1;
    }
    if (bc.attach_two_way && bc.model != "corotational")
      throw InputError(bc.name + ": attach.two_way: expected the corotational model (XPBD reports no reactions)");
  } else if (bc.attach_two_way) {
    throw InputError(bc.name + ": attach.two_way: expected attachments");
  }
  Material mat = bc.material;
  if (!cfg_.effects.damping) mat.rayleigh_alpha = mat.rayleigh_beta = 0;
  b->rest = compute_rest_data(bc.mesh, mat.density);
  b->faces = std::make_shared<const MatX3i>(b->rest.faces);
  b->derived.k_diag = Eigen::VectorXd::Zero(nv);
  for (int t = 0; t < bc.mesh.T.rows(); ++t) {
    const std::array<Vec3, 4>& g = b->rest.grads[t];
    for (int a = 0; a < 4; ++a)
      b->derived.k_diag[bc.mesh.T(t, a)] +=
          b->rest.volume[t] * g[a].squaredNorm() * (mat.lame_lambda() + 4 * mat.lame_mu()) / 3.0;
  }
  {
    const Aabb bb = bounds(bc.mesh.V);
    b->derived.rest_diag = (bb.hi - bb.lo).norm();
  }
  b->state.x = bc.mesh.V;
  b->state.v = MatX3::Zero(nv, 3);
  b->cfg = std::move(bc);
  b->model = make_model(b->cfg.model, b->cfg.mesh, b->rest, mat, cfg_.solver);
  b->contact.response = MatX3::Zero(nv, 3);
  if (b->cfg.attach_two_way) {
    // The attached vertices move with the target, so the target carries their mass (and with it
    // their inertia and weight), spread over each attachment's tet by its barycentric weights
    // (clamped at 0 and renormalised: a vertex bound just outside its tet has one slightly < 0).
    // The target's model reads its masses from target.rest (it holds a reference) at every step.
    b->scratch.attach_reaction = MatX3::Zero(nv, 3);
    Body& target = *bodies_[b->cfg.attach_to];
    if (target.scratch.attach_load.size() == 0)
      target.scratch.attach_load = target.scratch.load_applied = MatX3::Zero(target.num_vertices(), 3);
    for (const Attachment& a : b->cfg.attachments) {
      const Vec4 w = a.bary.cwiseMax(0.0);
      const double m = b->rest.mass[a.vertex];
      for (int k = 0; k < 4; ++k) target.rest.mass[target.cfg.mesh.T(a.tet, k)] += m * w[k] / w.sum();
      target.derived.total_mass += m;
    }
  }
  b->derived.total_mass = b->rest.mass.sum();
  b->derived.free_body = std::none_of(b->cfg.fixed.begin(), b->cfg.fixed.end(), [](uint8_t f) { return f != 0; });
  b->derived.all_fixed = std::all_of(b->cfg.fixed.begin(), b->cfg.fixed.end(), [](uint8_t f) { return f != 0; });
  // A body starts in its rest shape at rest: with no gravity that is an equilibrium.
  b->scratch.asleep = !cfg_.effects.gravity;
  bodies_.push_back(std::move(b));
  {
    const Body& nb = *bodies_.back();
    const size_t level = nb.cfg.attachments.empty() ? 0 : body_level_[nb.cfg.attach_to] + 1;
    if (levels_.size() <= level) levels_.resize(level + 1);
    levels_[level].push_back(idx);
    body_level_.push_back(level);
  }
  contacts_.emplace_back();
  own_force_.push_back(MatX3::Zero(nv, 3));
  reaction_.push_back(MatX3::Zero(nv, 3));
  normals_.emplace_back();
  return idx;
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
}

// Stage 2 for one body's contacts (one per vertex, ascending): the penalty force of each into
// cf_, and the momentum cap's scale (1 when it does not bind). Reads the state, changes nothing
// else, so the haptic feedback (probe_feedback) can call it between steps.
double World::stage2_forces(const Body& A, const std::vector<Contact>& cs, double dt, const Vec3& v_probe,
                            const ResponseParams& params, bool& capped) {
  const ResponseParams& rp = cfg_.response;
  const bool momentum = rp.method == Method::Paper || rp.method == Method::Intersected;
  const bool cap_on = momentum && A.derived.free_body;
  double v_need = 0;
  cf_.clear();
  hold_.clear();
  // Effective mass m_i + θ·Δt²·k_ii against the push, the bare m_i for the approach momentum
  // (sim/METHOD.md).
  const double keff = rp.effective_mass ? rp.stiffness_share * dt * dt : 0.0;
  const bool cancel = momentum && params.cancel_elastic;
  const MatX3* fa = cancel ? &standing_force(A) : nullptr;
  for (auto& c : cs) {
    PenaltyInputs in;
    in.dt = dt;
    in.depth = c.d.depth;
    in.dir = c.d.dir;
    in.v_point = row3(A.state.v, c.vertex);
    in.momentum_mass = A.rest.mass[c.vertex];
    in.mass = in.momentum_mass + keff * A.derived.k_diag[c.vertex];
    in.friction_i = A.cfg.material.friction;
    in.cancel_ramp = rp.cancel_ramp * A.rest.mean_edge;
    if (c.other == kProbe) {
      in.v_contact = v_probe;
      in.mass_other = 0;
      in.friction_j = probe_.friction;
      if (cancel) in.f_normal = row3(*fa, c.vertex).dot(in.dir);
    } else {
      const Body& B = *bodies_[c.other];
      in.v_contact.setZero();
      in.mass_other = 0;
      for (int k = 0; k < 4; ++k) {
        const int u = B.cfg.mesh.T(c.tet, k);
        in.v_contact += c.bary[k] * row3(B.state.v, u);
        in.momentum_mass_other += c.bary[k] * B.rest.mass[u];
        in.mass_other += c.bary[k] * (B.rest.mass[u] + keff * B.derived.k_diag[u]);
      }
      in.friction_j = B.cfg.material.friction;
      // A fixed or attached contact point cannot take momentum: treat it as kinematic.
      bool any_free = false;
      for (int k = 0; k < 4; ++k) any_free |= !B.cfg.fixed[B.cfg.mesh.T(c.tet, k)];
      if (!any_free) in.mass_other = in.momentum_mass_other = 0;
      if (cancel) {
        // The relative push of the standing forces: m_red·(f_i/m_i − f_c/m_c)·r, bare masses.
        const double mi = in.momentum_mass, mc = in.momentum_mass_other;
        Vec3 a = row3(*fa, c.vertex) / mi;
        double mred = mi;
        if (mc > 0) {
          const MatX3& fb = standing_force(B);
          Vec3 fc = Vec3::Zero();
          for (int k = 0; k < 4; ++k) fc += c.bary[k] * row3(fb, B.cfg.mesh.T(c.tet, k));
          a -= fc / mc;
          mred = mi * mc / (mi + mc);
        }
        in.f_normal = mred * a.dot(in.dir);
      }
    }
    cf_.push_back(penalty_force(in, params));
    if (cancel) {
      // The cancellation's part of the force, held at the point (stages 3–4 do not move it).
      ResponseParams plain = params;
      plain.cancel_elastic = false;
      hold_.push_back(cf_.back() - penalty_force(in, plain));
    }
    if (momentum) {
      const double vn = (in.v_point - in.v_contact).dot(in.dir);
      v_need = std::max(v_need, in.depth / (std::max(rp.depth_steps, 1.0) * dt) - vn);
    }
  }
  // Momentum cap (sim/METHOD.md): the penalty impulse on a free body (no fixed or attached
  // vertex) never exceeds what moves the whole body at the largest separation speed any of its
  // points needs. It binds when most of the body collides (total containment), where the
  // effective masses overshoot; an anchored body's anchor takes the net impulse instead.
  double scale = 1.0;
  if (cap_on) {
    Vec3 sum = Vec3::Zero();
    for (const Vec3& F : cf_) sum += F;
    const double cap = A.derived.total_mass * std::max(v_need, 0.0) / dt;
    if (sum.norm() > cap) scale = cap / sum.norm();
    capped = scale < 1.0;
  }
  return scale;
}

// The force already on B's vertices before the response: elastic at the current positions, plus
// the weight of the free ones when gravity is on. Fixed vertices get 0 (nothing moves them).
const MatX3& World::standing_force(const Body& B) {
  size_t i = 0;
  while (i < bodies_.size() && bodies_[i].get() != &B) ++i;
  if (standing_.size() != bodies_.size()) {
    standing_.assign(bodies_.size(), MatX3());
    standing_ready_.assign(bodies_.size(), 0);
  }
  if (!standing_ready_[i]) {
    MatX3& f = standing_[i];
    B.model->elastic_forces(B.state.x, f);
    for (int v = 0; v < f.rows(); ++v) {
      if (B.cfg.fixed[v]) f.row(v).setZero();
      else if (cfg_.effects.gravity) f.row(v) += B.rest.mass[v] * cfg_.effects.g.transpose();
    }
    standing_ready_[i] = 1;
  }
  return standing_[i];
}

// One step of the paper's section 3: stage 1 finds the colliding points and their depths, stage 2
// gives each a penalty force from the momentum it must lose, stages 3 and 4 spread those forces
// over the body, and the models step under them.
StepReport World::step() {
  StepReport rep;
  const Vec3 v_probe = advance_probe(rep);  // the probe to its position at t + Δt
  detect(rep, v_probe);                     // stage 1: points inside the other body's tets or the probe
  compute_depths(rep);                      // stage 1: consistent penetration depths and directions
  penalty(rep, v_probe);                    // stage 2: momentum-based penalty with friction, eqs. (1)–(2)
  redistribute_colliding(rep);              // stage 3: breadth-first from the deepest, Listing 1
  redistribute_border(rep);                 // stage 4: from the border into μN − N_c points, Listing 2
  integrate_bodies(rep);                    // the deformable models step under the response forces
  t_ += cfg_.dt;
  ++step_;
  rep.t = t_;
  rep.step = step_;
  if (!rep.probe_force.allFinite()) throw NumericalError("non-finite probe feedback force");
  return rep;
}

ResponseParams World::step_params() const {
  ResponseParams params = cfg_.response;
  params.friction = params.friction && cfg_.effects.friction;
  return params;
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

// Each body's box once per step, on demand (timed as detection).
const Aabb& World::box_of(int i) {
  if (!box_ready_[i]) {
    boxes_[i] = bounds(bodies_[i]->state.x);
    box_ready_[i] = 1;
  }
  return boxes_[i];
}

// Stage 1 for the declared pairs whose boxes overlap, each direction a query in pair order.
void World::detect(StepReport& rep, const Vec3& v_probe) {
  const int nb = static_cast<int>(bodies_.size());
  boxes_.resize(nb);
  box_ready_.assign(nb, 0);
  n_queries_ = 0;
  auto next_query = [&]() -> Query& {
    if (queries_.size() <= n_queries_) queries_.resize(n_queries_ + 1);
    return queries_[n_queries_++];
  };
  for (auto [a, b] : pairs_) {
    Body& A = *bodies_[a];
    if (b == kProbe) {
      // The candidates when they still cover the probe, else one pass over A's vertices that
      // rebuilds them (a box test first would cost the same pass again).
      auto t0 = Clock::now();
      const std::vector<int>* subset = nullptr;
      if (cfg_.probe_candidates) {
        auto& pc = A.scratch.probe_cand;
        if (!pc.covers(probe_pos_, probe_.radius)) {
          pc.centre = probe_pos_;
          pc.reach = 2 * probe_.radius;
          pc.moved = 0;
          vertices_within(A.state.x, pc.centre, pc.reach, pc.verts);
          pc.valid = true;
        }
        subset = &pc.verts;
      }
      probe_contacts(A.state.x, probe_pos_, probe_.radius, -v_probe, sphere_hits_, subset);
      Query& q = next_query();
      q.body = a, q.other = kProbe, q.self = false;
      q.hits.clear();
      q.probe.clear();
      for (auto& h : sphere_hits_) q.probe.push_back({h.vertex, kProbe, -1, Vec4::Zero(), h.d});
      rep.ms.detect += ms_between(t0);
      continue;
    }
    const auto tb = Clock::now();
    const Aabb boxA = box_of(a);
    const Aabb boxB = box_of(b);
    rep.ms.detect += ms_between(tb);
    // A self pair (b == a) is one direction: A's vertices in A's own tets away from their 1-ring
    // (see sim/METHOD.md).
    const bool self = b == a;
    const Aabb region = self ? boxA : boxA.intersect(boxB);
    if (region.empty()) continue;
    for (int dir = 0; dir < (self ? 1 : 2); ++dir) {
      const int ia = dir ? b : a, ib = dir ? a : b;
      const Body& P = *bodies_[ia];
      const Body& Q = *bodies_[ib];
      auto t0 = Clock::now();
      Query& q = next_query();
      q.body = ia, q.other = ib, q.self = self, q.region = region;
      q.probe.clear();
      const double cell = self ? P.rest.mean_edge : 0.5 * (P.rest.mean_edge + Q.rest.mean_edge);
      const double ellq = Q.rest.mean_edge;
      detect_points_in_tets(P.state.x, Q.state.x, Q.cfg.mesh.T, region, cell, 1e-12 * ellq * ellq * ellq, hash_,
                            scratch_, q.hits, self ? &P.rest.adj : nullptr);
      if (self) rep.n_self += static_cast<int>(q.hits.size());
      rep.ms.detect += ms_between(t0);
    }
  }
}

// Stage 1's depths: each point inside a tet gets its depth and direction against the other body's
// surface (against its own away from its 1-ring for self-collision); the contacts in query order.
void World::compute_depths(StepReport& rep) {
  const ResponseParams& rp = cfg_.response;
  for (auto& c : contacts_) c.clear();
  normals_ready_.assign(bodies_.size(), 0);
  for (size_t qi = 0; qi < n_queries_; ++qi) {
    Query& q = queries_[qi];
    if (q.other == kProbe) {
      contacts_[q.body].insert(contacts_[q.body].end(), q.probe.begin(), q.probe.end());
      continue;
    }
    if (q.hits.empty()) continue;
    const auto t0 = Clock::now();
    const Body& P = *bodies_[q.body];
    const Body& Q = *bodies_[q.other];
    if (!normals_ready_[q.other]) {
      normals_[q.other] = vertex_normals(Q.state.x, Q.rest.faces);
      normals_ready_[q.other] = 1;
    }
    SurfaceView sv{&Q.state.x, &Q.rest.faces, &normals_[q.other]};
    if (rp.depth == DepthMethod::CloseFeatures) {
      close_feature_depths(P.state.x, P.rest.adj, P.rest.mean_edge, q.hits, sv, q.region, tri_hash_, depths_, q.self);
    } else {
      depths_.resize(q.hits.size());
      for (size_t k = 0; k < q.hits.size(); ++k)
        depths_[k] = closest_surface_depth(row3(P.state.x, q.hits[k].vertex), sv, P.rest.mean_edge,
                                           q.self ? q.hits[k].vertex : -1, q.self ? &P.rest.adj : nullptr);
    }
    for (size_t k = 0; k < q.hits.size(); ++k) {
      contacts_[q.body].push_back({q.hits[k].vertex, q.other, q.hits[k].tet, q.hits[k].bary, depths_[k]});
      rep.depth_fallbacks += depths_[k].fallback;
    }
    rep.ms.depth += ms_between(t0);
  }
}

// Stage 2: one contact per colliding point (the deepest), its force and the reaction on the other
// body (spread over the tet it is in) or on the probe.
void World::penalty(StepReport& rep, const Vec3& v_probe) {
  const auto t0 = Clock::now();
  const int nb = static_cast<int>(bodies_.size());
  const ResponseParams params = step_params();
  touched_.assign(nb, 0);
  standing_ready_.assign(nb, 0);
  held_.resize(nb);
  for (auto& h : held_) h.clear();
  for (int i = 0; i < nb; ++i) {
    auto& cs = contacts_[i];
    Body& A = *bodies_[i];
    A.contact.colliding.clear();
    A.contact.depth.clear();
    if (cs.empty()) continue;
    std::stable_sort(cs.begin(), cs.end(), [](const Contact& x, const Contact& y) {
      return x.vertex != y.vertex ? x.vertex < y.vertex : x.d.depth > y.d.depth;
    });
    cs.erase(std::unique(cs.begin(), cs.end(), [](const Contact& x, const Contact& y) { return x.vertex == y.vertex; }),
             cs.end());
    touched_[i] = 1;
    bool capped = false;
    const double scale = stage2_forces(A, cs, cfg_.dt, v_probe, params, capped);
    rep.momentum_capped += capped;
    for (size_t k = 0; k < cs.size(); ++k) {
      const Contact& c = cs[k];
      const Vec3 F = scale * cf_[k];
      if (hold_.empty()) {
        own_force_[i].row(c.vertex) += F.transpose();
      } else {
        own_force_[i].row(c.vertex) += (F - scale * hold_[k]).transpose();
        held_[i].emplace_back(c.vertex, scale * hold_[k]);
      }
      if (c.other == kProbe) {
        rep.probe_force -= F;
      } else {
        touched_[c.other] = 1;
        for (int q = 0; q < 4; ++q)
          reaction_[c.other].row(bodies_[c.other]->cfg.mesh.T(c.tet, q)) -= c.bary[q] * F.transpose();
      }
      A.contact.colliding.push_back(c.vertex);
      A.contact.depth.push_back(c.d.depth);
      rep.max_depth = std::max(rep.max_depth, c.d.depth);
    }
  }
  rep.ms.penalty += ms_between(t0);
}

// Stage 3 on each body's own penalty forces, then its border points (colliding points with a
// non-colliding neighbour), where stage 4 starts.
void World::redistribute_colliding(StepReport& rep) {
  const ResponseParams& rp = cfg_.response;
  const int nb = static_cast<int>(bodies_.size());
  redist_before_.assign(nb, Vec3::Zero());
  redist_mag_.assign(nb, 0.0);
  redist_torque_.assign(nb, Vec3::Zero());
  for (int i = 0; i < nb; ++i) {
    Body& A = *bodies_[i];
    BodyContact& c = A.contact;
    c.border.clear();
    if (c.colliding.empty()) continue;
    MatX3& F = own_force_[i];
    for (int v : c.colliding) {
      redist_before_[i] += row3(F, v), redist_mag_[i] += F.row(v).norm();
      redist_torque_[i] += row3(A.state.x, v).cross(row3(F, v));
    }
    const auto t0 = Clock::now();
    if (rp.stage3())
      stage3(A.state.x, A.rest.adj, c.colliding, c.depth, rp.attenuation, A.rest.mean_edge, F, rscratch_, roots_,
             rp.share_ramp * A.rest.mean_edge);
    border_points(A.rest.adj, c.colliding, rscratch_, c.border);
    rep.ms.stage3 += ms_between(t0);
  }
}

// Stage 4 from each body's border into at most ⌊μN − N_c⌋ non-colliding points (N the body's
// point count); then the conservation check of stages 3 and 4 together and the set sizes.
void World::redistribute_border(StepReport& rep) {
  const ResponseParams& rp = cfg_.response;
  for (size_t i = 0; i < bodies_.size(); ++i) {
    Body& A = *bodies_[i];
    BodyContact& c = A.contact;
    c.stage4.clear();
    if (c.colliding.empty()) continue;
    MatX3& F = own_force_[i];
    const auto t0 = Clock::now();
    if (rp.stage4())
      stage4(A.state.x, A.rest.adj, c.colliding, c.border, rp.attenuation,
             stage4_budget(rp.mu, A.num_vertices(), static_cast<int>(c.colliding.size())), A.rest.mean_edge, F,
             rscratch_, c.stage4);
    if (rp.torque_correction && (rp.stage3() || rp.stage4()))
      restore_moment(A.state.x, c.colliding, c.stage4, redist_torque_[i], F);
    Vec3 after = Vec3::Zero(), torque = Vec3::Zero();
    for (int v : c.colliding) after += row3(F, v), torque += row3(A.state.x, v).cross(row3(F, v));
    for (int v : c.stage4) after += row3(F, v), torque += row3(A.state.x, v).cross(row3(F, v));
    rep.ms.stage4 += ms_between(t0);
    if (redist_mag_[i] > 0)
      rep.conservation_error = std::max(rep.conservation_error, (after - redist_before_[i]).norm() / redist_mag_[i]);
    // The moment's change in units of Σ|F|·ℓ: 1 is the whole force moved sideways by a mean edge.
    if (redist_mag_[i] > 0)
      rep.torque_error =
          std::max(rep.torque_error, (torque - redist_torque_[i]).norm() / (redist_mag_[i] * A.rest.mean_edge));
    for (const auto& [v, H] : held_[i]) F.row(v) += H.transpose();
    rep.n_colliding += static_cast<int>(c.colliding.size());
    rep.n_border += static_cast<int>(c.border.size());
    rep.n_stage4 += static_cast<int>(c.stage4.size());
  }
}

HapticSample World::probe_feedback(double t) {
  HapticSample hs;
  if (!has_probe_) return hs;
  const auto t0 = Clock::now();
  const double dt = cfg_.dt;
  const ResponseParams params = step_params();
  const Vec3 pos = probe_.path.position(t), v_probe = probe_.path.velocity(t);
  standing_ready_.assign(bodies_.size(), 0);
  std::vector<Contact> cs;
  for (auto [a, b] : pairs_) {
    if (b != kProbe) continue;
    const Body& A = *bodies_[a];
    const bool cached = cfg_.probe_candidates && A.scratch.probe_cand.covers(pos, probe_.radius);
    probe_contacts(A.state.x, pos, probe_.radius, -v_probe, sphere_hits_,
                   cached ? &A.scratch.probe_cand.verts : nullptr);
    cs.clear();
    for (auto& h : sphere_hits_) cs.push_back({h.vertex, kProbe, -1, Vec4::Zero(), h.d});
    if (cs.empty()) continue;
    bool capped = false;
    const double scale = stage2_forces(A, cs, dt, v_probe, params, capped);
    for (size_t k = 0; k < cs.size(); ++k) {
      hs.force -= scale * cf_[k];
      hs.max_depth = std::max(hs.max_depth, cs[k].d.depth);
    }
    hs.n_contacts += static_cast<int>(cs.size());
  }
  if (!hs.force.allFinite()) throw NumericalError("probe feedback: non-finite force");
  hs.ms = ms_between(t0);
  return hs;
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
