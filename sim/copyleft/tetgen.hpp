// The optional mesher: a closed, checked triangle surface tetrahedralized by TetGen (AGPL-3),
// run as a separate process (Debian's `tetgen` executable; none of its code is linked), its
// .node/.ele read back by the core's reader. Kept out of the core library (`sim`) in its own
// target, as libigl keeps igl/copyleft/tetgen: a build without it meshes nothing from surfaces
// and says which package to install.
#pragma once
#include <string>

#include "sim/io/surface_mesher.hpp"

namespace sim::copyleft {

// Registers mesh_with_tetgen as the scene loader's surface mesher (sim/io/surface_mesher.hpp).
void register_tetgen();

// Tetrahedralizes s (closed, oriented: check_and_repair_surface) with max edge ≈ opt.max_edge
// (TetGen's volume bound a = max_edge³ / (6√2), the regular tet's) and radius-edge ratio
// opt.quality. Throws InputError when the executable is missing or fails (its first line).
TetMesh mesh_with_tetgen(const SurfaceMesh& s, const VolumeMeshOptions& opt, const std::string& name);

}  // namespace sim::copyleft
