#include "sim/mesh/geometry.hpp"

#include <cmath>

namespace sim {

Aabb bounds(const MatX3& X) {
  Aabb b;
  if (X.rows()) {
    b.lo = X.colwise().minCoeff().transpose();
    b.hi = X.colwise().maxCoeff().transpose();
  }
  return b;
}

std::optional<Vec4> barycentric(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d,
                                double vol_eps) {
  Mat3 M;
  M.col(0) = b - a;
  M.col(1) = c - a;
  M.col(2) = d - a;
  double det = M.determinant();
  if (!(std::abs(det) > vol_eps)) return std::nullopt;
  Vec3 l = M.inverse() * (p - a);
  return Vec4(1.0 - l.sum(), l.x(), l.y(), l.z());
}

std::optional<SegmentHit> segment_triangle(const Vec3& p, const Vec3& q, const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 dir = q - p, e1 = b - a, e2 = c - a;
  const Vec3 h = dir.cross(e2);
  const double det = e1.dot(h);
  const double scale = dir.norm() * e1.norm() * e2.norm();
  if (!(std::abs(det) > 1e-12 * scale)) return std::nullopt;
  const double inv = 1.0 / det;
  const Vec3 s = p - a;
  const double u = inv * s.dot(h);
  if (u < 0.0 || u > 1.0) return std::nullopt;
  const Vec3 qv = s.cross(e1);
  const double v = inv * dir.dot(qv);
  if (v < 0.0 || u + v > 1.0) return std::nullopt;
  const double t = inv * e2.dot(qv);
  if (t < 0.0 || t > 1.0) return std::nullopt;
  return SegmentHit{t, u, v};
}

Vec3 closest_point_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  Vec3 ab = b - a, ac = c - a, ap = p - a;
  double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;
  Vec3 bp = p - b;
  double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;
  double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) {
    double den = d1 - d3;
    return den > 0 ? Vec3(a + (d1 / den) * ab) : a;
  }
  Vec3 cp = p - c;
  double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;
  double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) {
    double den = d2 - d6;
    return den > 0 ? Vec3(a + (d2 / den) * ac) : a;
  }
  double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    double den = (d4 - d3) + (d5 - d6);
    return den > 0 ? Vec3(b + ((d4 - d3) / den) * (c - b)) : b;
  }
  double sum = va + vb + vc;
  if (!(sum > 0)) return a;  // degenerate triangle
  double v = vb / sum, w = vc / sum;
  return a + ab * v + ac * w;
}

}  // namespace sim
