// Procedural tetrahedral meshes from signed distance functions (no data files needed).
// In: an SDF (negative inside, metres), a bounding box and a lattice spacing h. Out: a BCC
// lattice (dihedral angles 60°/90°) cut to the shape, boundary vertices snapped toward the
// zero level set only where every incident tet keeps min dihedral >= min_dihedral_deg and
// positive volume, so the result has no inverted tets and a guaranteed quality bound.
#pragma once
#include <functional>
#include <string>

#include "sim/mesh/mesh.hpp"

namespace sim {

using Sdf = std::function<double(const Vec3&)>;

struct MesherOptions {
  double h = 0.005;                // lattice spacing (m)
  double min_dihedral_deg = 12.0;  // quality floor kept while snapping
  int snap_passes = 4;             // projection passes toward the surface
};

TetMesh mesh_sdf(const Sdf& sdf, const Vec3& lo, const Vec3& hi, const MesherOptions& opt);

// Shapes (centred at the origin).
double sdf_sphere(const Vec3& p, double r);
double sdf_ellipsoid(const Vec3& p, const Vec3& radii);  // approximate distance, exact sign
// Kidney: bean of about 11 × 6 × 3 cm (x × y × z) bent toward −y, with a hilum notch on the
// concave (−y) side at the middle. `scale` multiplies all lengths.
double sdf_kidney(const Vec3& p, double scale = 1.0);
Vec3 kidney_half_extent(double scale = 1.0);
// Axis-aligned box of half extents `half`.
double sdf_box(const Vec3& p, const Vec3& half);

struct ShapeSpec {
  std::string shape = "sphere";        // sphere | ellipsoid | kidney | box
  Vec3 size = Vec3(0.01, 0.01, 0.01);  // sphere: radius in x; ellipsoid: radii; box: half extents; kidney: scale in x
  double h = 0.005;
  // lattice: the snapped BCC lattice (nested across h, a 12° floor, a staircase silhouette);
  // stuffing: isosurface stuffing (boundary on the surface; sim/mesh/stuffing.hpp). The API keeps
  // the lattice by default; scenes and the CLI take default_mesher(shape).
  std::string mesher = "lattice";
};
// Curved shapes are stuffed (their boundary lies on the surface); a box keeps the lattice, which fits it.
inline std::string default_mesher(const std::string& shape) { return shape == "box" ? "lattice" : "stuffing"; }
// Meshes a named shape; throws InputError on unknown shapes or a spacing that would give
// more than max_tets tets.
TetMesh mesh_shape(const ShapeSpec& s, long long max_tets = 2'000'000);

}  // namespace sim

namespace sim {
// Structured box of nx×ny×nz cubes, each split into 6 tets around its main diagonal (Kuhn),
// conforming across cubes. Used for beams and blocks in tests and validation.
TetMesh grid_box(const Vec3& lo, const Vec3& hi, int nx, int ny, int nz);
}  // namespace sim
