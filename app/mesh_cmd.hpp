// `softcontact mesh --from SURFACE`: a surface file (STL, OBJ, PLY) checked, repaired and
// tetrahedralized by the mesher component; TetGen .node/.ele (and .msh 4.1 with --msh) written
// atomically; statistics as JSON on stdout, the mesh's volume against the surface's.
#pragma once
#include <string>

#include "sim/io/surface_mesher.hpp"

namespace app {

struct MeshFromOptions {
  std::string from, out, units = "m";
  sim::VolumeMeshOptions mesh;
  bool msh = false;
};
int run_mesh_from(const MeshFromOptions& o);

}  // namespace app
