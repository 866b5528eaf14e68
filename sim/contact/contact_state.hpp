// The contact step's state: what stages 1–4 find and compute in one step, indexed by body, and
// the buffers they reuse across steps; the stages are functions over it (sim/contact/step.hpp).
// The World owns one; the haptic loop has its own (HapticState), so evaluating the probe's force
// between steps never touches what a step holds.
#pragma once
#include <utility>
#include <vector>

#include "sim/base/stable_sort.hpp"
#include "sim/contact/penetration.hpp"
#include "sim/contact/redistribute.hpp"
#include "sim/contact/spatial_hash.hpp"

namespace sim {

constexpr int kProbe = -1;  // the "other body" of a contact with the probe

// A body's contact output of its last step (what a frame shows).
struct BodyContact {
  std::vector<int> colliding, border, stage4;  // vertex lists: colliding, border ascending; stage4 as visited
  std::vector<int> roots;                      // stage 3's roots: each connected colliding region's deepest point
  std::vector<double> depth;                   // per colliding point (m)
  MatX3 response;                              // #V×3 total response force (N)
};

// Probe-detection candidates (WorldConfig::probe_candidates): every vertex within `reach` of
// `centre` when built; `moved` bounds every vertex's displacement since. Valid for a probe at c
// of radius R while |c − centre| + moved + R < reach.
struct ProbeCandidates {
  std::vector<int> verts;
  Vec3 centre = Vec3::Zero();
  double reach = 0, moved = 0;
  bool valid = false;
  bool covers(const Vec3& c, double R) const { return valid && (c - centre).norm() + moved + R < reach * (1 - 1e-9); }
};

// A colliding point: its vertex, the other body (kProbe for the probe) with the tet the point is
// in and its barycentric coordinates there (a body only), and its depth and direction.
struct Contact {
  int vertex, other, tet;
  Vec4 bary;
  DepthResult d;
};

// One direction of a declared pair that detection tests this step, in pair order: body's
// vertices against other's tets (or the probe, other = kProbe), within region.
struct Query {
  int body = 0, other = 0;
  bool self = false;
  Aabb region;
  std::vector<PointInTet> hits;  // stage 1: body's vertices inside other's tets
  std::vector<Contact> probe;    // stage 1 with the probe: contacts with their sphere depths
};

// Stage 2's forces for one body's contacts, in their order.
struct PenaltyForces {
  std::vector<Vec3> force;  // per contact, N (before the momentum cap's scale)
  std::vector<Vec3> held;   // per contact: cancel_elastic's part of force, kept at the point (empty without)
};

// Each body's standing force (elastic + gravity now), computed at most once per step, on demand.
struct StandingForces {
  std::vector<MatX3> force;
  std::vector<char> ready;
  void reset(size_t n_bodies) {
    if (force.size() != n_bodies) force.assign(n_bodies, MatX3());
    ready.assign(n_bodies, 0);
  }
};

// One body's part of the step.
struct BodyContactState {
  BodyContact out;
  std::vector<Contact> contacts;  // its colliding points' contacts (stage 2 keeps one each, the deepest)
  bool touched = false;           // it has a response force this step
  MatX3 own_force;                // #V×3: stage 2's forces on its colliding points, then stages 3–4's spread
  MatX3 reaction;                 // #V×3: the reactions of other bodies' contacts, on the tets they are in
  MatX3 normals;                  // vertex normals of its surface, when another body's points need them
  bool normals_ready = false;
  Aabb box;  // its bounding box this step, when a pair needs it
  bool box_ready = false;
  Vec3 force_before = Vec3::Zero(), torque_before = Vec3::Zero();  // Σ F, Σ x×F of its colliding points before stage 3
  double magnitude_before = 0;                                     // Σ |F| over them
  std::vector<std::pair<int, Vec3>> held;  // cancel_elastic's parts, added back after stage 4
  ProbeCandidates probe_candidates;
  std::vector<Contact> sort_buffer;  // penalty's stable sort of `contacts`
};

struct ContactState {
  std::vector<BodyContactState> bodies;
  std::vector<Query> queries;  // the first n_queries are this step's
  size_t n_queries = 0;
  SpatialHash point_hash, triangle_hash;
  PointsInTetsScratch hash_scratch;
  std::vector<SphereHit> sphere_hits;
  std::vector<DepthResult> depths;
  DepthScratch depth_scratch;
  RedistScratch redistribution;
  PenaltyForces penalty;
  StandingForces standing;
  void add_body(int n_vertices);
};

// The haptic loop's own buffers (World::probe_feedback).
struct HapticState {
  std::vector<Contact> contacts;
  std::vector<SphereHit> sphere_hits;
  PenaltyForces penalty;
  StandingForces standing;
};

}  // namespace sim
