// Small geometry kernels over Eigen vectors: boxes, barycentric coordinates, segment–triangle
// intersection, point–triangle squared distance. Degenerate inputs are reported, never divided by.
#pragma once
#include <optional>

#include "sim/base/types.hpp"

namespace sim {

struct Aabb {
  Vec3 lo = Vec3::Constant(1e300), hi = Vec3::Constant(-1e300);
  void add(const Vec3& p) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  bool empty() const { return (lo.array() > hi.array()).any(); }
  bool overlaps(const Aabb& o) const {
    return !((hi.array() < o.lo.array()).any() || (o.hi.array() < lo.array()).any());
  }
  bool contains(const Vec3& p) const { return (p.array() >= lo.array()).all() && (p.array() <= hi.array()).all(); }
  Aabb intersect(const Aabb& o) const { return {lo.cwiseMax(o.lo), hi.cwiseMin(o.hi)}; }
  Aabb inflated(double r) const { return {lo.array() - r, hi.array() + r}; }
};
Aabb bounds(const MatX3& X);

// Barycentric coordinates (b0..b3, summing to 1) of p in tet (a,b,c,d); nullopt when the tet is
// degenerate: |det| <= vol_eps (6·volume units, m³).
std::optional<Vec4> barycentric(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d,
                                double vol_eps);
inline bool inside_bary(const Vec4& w) { return (w.array() >= 0.0).all(); }

struct SegmentHit {
  double t;     // along the segment, 0 at p, 1 at q
  double u, v;  // barycentric of the hit in the triangle: w0 = 1-u-v, w1 = u, w2 = v
};
// Möller–Trumbore; nullopt when parallel (|det| <= eps relative to the edge lengths) or missed.
std::optional<SegmentHit> segment_triangle(const Vec3& p, const Vec3& q, const Vec3& a, const Vec3& b, const Vec3& c);

// Closest point on triangle (a,b,c) to p (Ericson, Real-Time Collision Detection 5.1.5).
Vec3 closest_point_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c);

}  // namespace sim
