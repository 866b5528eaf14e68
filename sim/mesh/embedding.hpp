// Points embedded in a tet mesh, and points against a closed surface: the attachments' binding
// and the study's sampling regions. Degenerate tets (|6·volume| ≤ 1e-12·ℓ³, ℓ the mean edge) are
// skipped, never divided by.
#pragma once
#include <vector>

#include "sim/base/types.hpp"

namespace sim {

struct PointEmbedding {
  int vertex;  // the embedded point's row
  int tet;     // the tet it sits in (or nearest to being in)
  Vec4 bary;   // its barycentric coordinates in that tet
};

// For each row v of X_points listed in `vertices`: the tet of (X, T) that best contains it (the
// largest minimum barycentric coordinate), with its coordinates. A point no tet can hold (all
// degenerate) is left out. X, X_points: #V×3; T: #T×4.
std::vector<PointEmbedding> embed_points(const MatX3& X, const MatX4i& T, const std::vector<int>& vertices,
                                         const MatX3& X_points);

// p against the closed triangle surface (V, F): inside by a ray cast along +x (an odd number of
// crossings), and the squared distance to the nearest triangle. ray_length must exceed the
// surface's extent seen from p.
struct SurfaceSide {
  bool inside = false;
  double dist2 = 0;  // m²
};
SurfaceSide point_vs_surface(const Vec3& p, const MatX3& V, const MatX3i& F, double ray_length);

}  // namespace sim
