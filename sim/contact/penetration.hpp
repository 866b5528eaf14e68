// Stage 1 (depths): penetration depth d and direction r (unit, pointing out of the other body)
// for each colliding point. Probe: exact (radius − distance, radial). Between deformable bodies:
// Heidelberger et al. 2004 "close surface features" (intersection edges → border depths →
// breadth-first propagation inward), or the simpler "closest surface" (nearest boundary triangle).
// Invariants: d >= 0 and finite, |r| = 1; every weight 1/‖·‖² is clamped at (1e-6·ℓ)⁻².
#pragma once
#include "sim/contact/spatial_hash.hpp"
#include "sim/mesh/geometry.hpp"
#include "sim/mesh/mesh.hpp"

namespace sim {

enum class DepthMethod { CloseFeatures, ClosestSurface };

struct DepthResult {
  double depth = 0;
  Vec3 dir = Vec3::UnitX();
  bool fallback = false;  // close-features could not reach this point: closest surface used
};

// Points of A inside the sphere (c, radius): ascending vertices with exact depth and radial
// direction. A point at the very centre takes `fallback_dir` (normalised; +z if zero).
struct SphereHit {
  int vertex;
  DepthResult d;
};
// `subset` (ascending vertex indices), when given, limits the test to those vertices — the same
// hits in the same order as the full pass whenever it holds every vertex inside the sphere.
void probe_contacts(const MatX3& XA, const Vec3& c, double radius, const Vec3& fallback_dir,
                    std::vector<SphereHit>& out, const std::vector<int>* subset = nullptr);
// Vertices of XA strictly within `reach` of c, ascending (one pass over every vertex).
void vertices_within(const MatX3& XA, const Vec3& c, double reach, std::vector<int>& out);

// Surface of body B in its current configuration, for depth queries.
struct SurfaceView {
  const MatX3* X;   // B positions
  const MatX3i* F;  // B boundary faces
  const MatX3* N;   // B vertex normals (current)
};

// Heidelberger depths for the colliding points `hits` of A (ascending vertices) inside B.
// XA, adjA: A's positions and edge adjacency; ell: A's mean edge length.
// out[k] corresponds to hits[k]. self: A is B (self-collision); triangles touching a point's
// 1-ring are not crossings for it (its own surface patch).
struct CloseFeatureQuery {
  const MatX3& XA;
  const Adjacency& adjA;
  double ell;
  const std::vector<PointInTet>& hits;
  const SurfaceView& B;
  Aabb region;
  bool self = false;
};
// The passes' per-call buffers, kept by the caller so a step allocates nothing once they have grown.
struct DepthScratch {
  std::vector<int> seen_stamp, ring, next;
  std::vector<char> done, in_next;
  std::vector<DepthResult> vals;
};
void close_feature_depths(const CloseFeatureQuery& q, SpatialHash& tri_hash, DepthScratch& scratch,
                          std::vector<DepthResult>& out);
inline void close_feature_depths(const CloseFeatureQuery& q, SpatialHash& tri_hash, std::vector<DepthResult>& out) {
  DepthScratch scratch;  // a one-off call
  close_feature_depths(q, tri_hash, scratch, out);
}

// Distance to B's nearest boundary triangle; direction toward it (the face normal when the
// distance is below 1e-9·ℓ). Self-collision: with self_adj given, p is B's own vertex
// `self_vertex` and triangles touching its 1-ring {v} ∪ N(v) are skipped (its own surface).
DepthResult closest_surface_depth(const Vec3& p, const SurfaceView& B, double ell, int self_vertex = -1,
                                  const Adjacency* self_adj = nullptr);

}  // namespace sim
