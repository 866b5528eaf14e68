#include "sim/mesh/embedding.hpp"

#include <limits>

#include "sim/mesh/geometry.hpp"
#include "sim/mesh/mesh.hpp"

namespace sim {

std::vector<PointEmbedding> embed_points(const MatX3& XT, const MatX4i& TT, const std::vector<int>& verts,
                                         const MatX3& XP) {
  std::vector<PointEmbedding> out;
  const double ell = mean_edge_length(XT, TT);
  for (int v : verts) {
    Vec3 p = row3(XP, v);
    double best = -1e300;
    PointEmbedding a{v, -1, Vec4::Zero()};
    for (int t = 0; t < TT.rows(); ++t) {
      auto w = barycentric(p, row3(XT, TT(t, 0)), row3(XT, TT(t, 1)), row3(XT, TT(t, 2)), row3(XT, TT(t, 3)),
                           1e-12 * ell * ell * ell);
      if (!w) continue;
      double m = w->minCoeff();
      if (m > best) {
        best = m;
        a.tet = t;
        a.bary = *w;
      }
    }
    if (a.tet >= 0) out.push_back(a);
  }
  return out;
}

SurfaceSide point_vs_surface(const Vec3& p, const MatX3& V, const MatX3i& F, double ray_length) {
  // The ray is tilted off the axis by a hair so that it does not run along edges of axis-aligned
  // meshes.
  const Vec3 q = p + Vec3(ray_length, 1.234567e-7, 2.345678e-7);
  double d2 = std::numeric_limits<double>::infinity();
  int crossings = 0;
  for (int f = 0; f < F.rows(); ++f) {
    const Vec3 a = V.row(F(f, 0)), b = V.row(F(f, 1)), c = V.row(F(f, 2));
    d2 = std::min(d2, (closest_point_triangle(p, a, b, c) - p).squaredNorm());
    if (segment_triangle(p, q, a, b, c)) ++crossings;
  }
  return {crossings % 2 == 1, d2};
}

}  // namespace sim
