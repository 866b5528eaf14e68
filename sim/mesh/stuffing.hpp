// Isosurface stuffing (Labelle & Shewchuk, SIGGRAPH 2007) over the BCC lattice of bcc.hpp: the
// lattice is cut where the SDF changes sign along its edges, vertices too close to a cut are
// warped onto it, and each lattice tet is filled by a fixed stencil. The boundary lies on the
// zero level set (its vertices are roots of the SDF), so silhouettes are smooth where the
// snapped lattice of mesh_sdf keeps a staircase. Quadrilaterals shared by two stencils are split
// by the diagonal through their lowest-numbered vertex (Dompierre et al. 1999), so the mesh
// conforms. Not nested across spacings; 5–10 % more tets than the snapped lattice at the same h.
// Measured over sphere, ellipsoid and kidney at h = 1.5–12 mm: min dihedral 10.95° (the paper's
// bound for its own quad parities is 10.7°).
#pragma once
#include "sim/mesh/mesher.hpp"

namespace sim {

struct StuffingOptions {
  double h = 0.005;              // lattice spacing (m)
  double alpha_long = 0.24999;   // warp a vertex onto a cut closer than this fraction of a long edge
  double alpha_short = 0.41189;  // ... of a short edge (the paper's values for 10.7°–164.8° on smooth surfaces)
};

TetMesh mesh_sdf_stuffed(const Sdf& sdf, const Vec3& lo, const Vec3& hi, const StuffingOptions& opt);

}  // namespace sim
