// How the core reaches a volume mesher without linking one: the application registers a
// function (sim/copyleft/tetgen.hpp) that the scene loader and `softcontact mesh` call on a
// checked surface. With none registered, meshing a surface throws one line naming the package.
#pragma once
#include <string>

#include "sim/io/surface.hpp"

namespace sim {

struct VolumeMeshOptions {
  double max_edge = 0;       // m: the target longest edge inside; 0 = TetGen's own sizing from the surface
  double quality = 1.4;      // radius-edge ratio bound, >= 1.1 (TetGen -q)
  double min_dihedral = 10;  // degrees, TetGen's dihedral bound (-q ratio/angle)
  long long max_tets = 500000;  // refuse, before meshing, a max_edge expected to make more tets
  std::string max_tets_flag = "mesh.max_tets";  // what lifts it, for the message
};
// The tets a max_edge is expected to make in `volume` (m³): 3 × the volume over the largest tet
// TetGen may make (the regular tet of that edge). The factor is measured, not derived: on the
// shipped lump TetGen's quality bound made 3.3× and 2.5× that count (0.8 and 0.5 mm). 0 without
// a max_edge.
double expected_tets(double volume, double max_edge);

using SurfaceMesher = TetMesh (*)(const SurfaceMesh&, const VolumeMeshOptions&, const std::string& name);
void register_surface_mesher(SurfaceMesher m);
// The registered mesher on s, or InputError "<name>: meshing a surface needs TetGen: …".
TetMesh mesh_surface(const SurfaceMesh& s, const VolumeMeshOptions& opt, const std::string& name);

// A surface file to a volume mesh: read, scaled by `scale` (its units to metres), checked and
// repaired, meshed by the registered mesher, the result cached in cache_dir under a hash of the
// file's bytes, the scale and the options (.node/.ele, and a .stamp holding the key and their
// hashes, checked on use; "" = no cache), so a scene loaded again does not mesh again.
struct SurfaceVolume {
  TetMesh mesh;
  SurfaceReport surface;
  bool from_cache = false;
  std::string cache_file;  // the .node in the cache ("" without a cache)
};
SurfaceVolume mesh_surface_file(const std::string& path, double scale, const VolumeMeshOptions& opt,
                                const std::string& cache_dir);
// The cache folder: $SOFTCONTACT_CACHE if set ("" disables), else $XDG_CACHE_HOME/softcontact,
// else ~/.cache/softcontact.
std::string default_mesh_cache();
// "m", "cm", "mm" → metres per unit (InputError otherwise).
double unit_scale(const std::string& units);

}  // namespace sim
