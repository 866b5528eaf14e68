// Stage 1 of a step: which points of which bodies are inside another body (or the probe), and
// their consistent depths (sim/contact/step.hpp).
#include "sim/contact/step.hpp"

namespace sim {

void ContactState::add_body(int n_vertices) {
  BodyContactState& b = bodies.emplace_back();
  b.out.response = MatX3::Zero(n_vertices, 3);
  b.own_force = MatX3::Zero(n_vertices, 3);
  b.reaction = MatX3::Zero(n_vertices, 3);
}

ResponseParams step_params(const WorldConfig& cfg) {
  ResponseParams params = cfg.response;
  params.friction = params.friction && cfg.effects.friction;
  return params;
}

namespace {

// Each body's box once per step, on demand (timed as detection).
const Aabb& box_of(const ContactInputs& in, ContactState& cs, int i) {
  BodyContactState& b = cs.bodies[i];
  if (!b.box_ready) {
    b.box = bounds(in.bodies[i]->state.x);
    b.box_ready = true;
  }
  return b.box;
}

Query& next_query(ContactState& cs) {
  if (cs.queries.size() <= cs.n_queries) cs.queries.resize(cs.n_queries + 1);
  return cs.queries[cs.n_queries++];
}

// The probe against body a: the candidates when they still cover the probe, else one pass over
// the body's vertices that rebuilds them (a box test first would cost the same pass again).
void detect_probe(const ContactInputs& in, ContactState& cs, int a, StepReport& rep) {
  const Body& A = *in.bodies[a];
  const auto t0 = Clock::now();
  const std::vector<int>* subset = nullptr;
  if (in.cfg.probe_candidates) {
    ProbeCandidates& pc = cs.bodies[a].probe_candidates;
    if (!pc.covers(in.probe_pos, in.probe->radius)) {
      pc.centre = in.probe_pos;
      pc.reach = 2 * in.probe->radius;
      pc.moved = 0;
      vertices_within(A.state.x, pc.centre, pc.reach, pc.verts);
      pc.valid = true;
    }
    subset = &pc.verts;
  }
  probe_contacts(A.state.x, in.probe_pos, in.probe->radius, -in.v_probe, cs.sphere_hits, subset);
  Query& q = next_query(cs);
  q.body = a, q.other = kProbe, q.self = false;
  q.hits.clear();
  q.probe.clear();
  for (auto& h : cs.sphere_hits) q.probe.push_back({h.vertex, kProbe, -1, Vec4::Zero(), h.d});
  rep.ms.detect += ms_between(t0);
}

// Bodies a and b (a self pair when b == a: one direction, A's vertices in A's own tets away from
// their 1-ring, see sim/METHOD.md), each direction within the boxes' overlap.
void detect_bodies(const ContactInputs& in, ContactState& cs, int a, int b, StepReport& rep) {
  const auto tb = Clock::now();
  const Aabb boxA = box_of(in, cs, a);
  const Aabb boxB = box_of(in, cs, b);
  rep.ms.detect += ms_between(tb);
  const bool self = b == a;
  const Aabb region = self ? boxA : boxA.intersect(boxB);
  if (region.empty()) return;
  for (int dir = 0; dir < (self ? 1 : 2); ++dir) {
    const int ia = dir ? b : a, ib = dir ? a : b;
    const Body& P = *in.bodies[ia];
    const Body& Q = *in.bodies[ib];
    auto t0 = Clock::now();
    Query& q = next_query(cs);
    q.body = ia, q.other = ib, q.self = self, q.region = region;
    q.probe.clear();
    const double cell = self ? P.rest.mean_edge : 0.5 * (P.rest.mean_edge + Q.rest.mean_edge);
    const double ellq = Q.rest.mean_edge;
    detect_points_in_tets(
        {P.state.x, Q.state.x, Q.cfg.mesh.T, region, cell, 1e-12 * ellq * ellq * ellq, self ? &P.rest.adj : nullptr},
        cs.point_hash, cs.hash_scratch, q.hits);
    if (self) rep.n_self += static_cast<int>(q.hits.size());
    rep.ms.detect += ms_between(t0);
  }
}

}  // namespace

void detect(const ContactInputs& in, ContactState& cs, StepReport& rep) {
  for (auto& b : cs.bodies) b.box_ready = false;
  cs.n_queries = 0;
  for (auto [a, b] : in.pairs) {
    if (b == kProbe) detect_probe(in, cs, a, rep);
    else detect_bodies(in, cs, a, b, rep);
  }
}

void compute_depths(const ContactInputs& in, ContactState& cs, StepReport& rep) {
  const ResponseParams& rp = in.cfg.response;
  for (auto& b : cs.bodies) b.contacts.clear(), b.normals_ready = false;
  for (size_t qi = 0; qi < cs.n_queries; ++qi) {
    Query& q = cs.queries[qi];
    std::vector<Contact>& contacts = cs.bodies[q.body].contacts;
    if (q.other == kProbe) {
      contacts.insert(contacts.end(), q.probe.begin(), q.probe.end());
      continue;
    }
    if (q.hits.empty()) continue;
    const auto t0 = Clock::now();
    const Body& P = *in.bodies[q.body];
    const Body& Q = *in.bodies[q.other];
    BodyContactState& other = cs.bodies[q.other];
    if (!other.normals_ready) {
      vertex_normals(Q.state.x, Q.rest.faces, other.normals);
      other.normals_ready = true;
    }
    SurfaceView sv{&Q.state.x, &Q.rest.faces, &other.normals};
    if (rp.depth == DepthMethod::CloseFeatures) {
      close_feature_depths({P.state.x, P.rest.adj, P.rest.mean_edge, q.hits, sv, q.region, q.self}, cs.triangle_hash,
                           cs.depth_scratch, cs.depths);
    } else {
      cs.depths.resize(q.hits.size());
      for (size_t k = 0; k < q.hits.size(); ++k)
        cs.depths[k] = closest_surface_depth(row3(P.state.x, q.hits[k].vertex), sv, P.rest.mean_edge,
                                             q.self ? q.hits[k].vertex : -1, q.self ? &P.rest.adj : nullptr);
    }
    for (size_t k = 0; k < q.hits.size(); ++k) {
      contacts.push_back({q.hits[k].vertex, q.other, q.hits[k].tet, q.hits[k].bary, cs.depths[k]});
      rep.depth_fallbacks += cs.depths[k].fallback;
    }
    rep.ms.depth += ms_between(t0);
  }
}

}  // namespace sim
