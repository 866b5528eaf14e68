// Mesh file readers: TetGen .node/.ele, Gmsh ASCII .msh (1, 2.2, 4.1), legacy VTK ASCII .vtk, one
// file a format in sim/mesh/io/, behind the one read_mesh entry.
// In: a path. Out: a validated TetMesh (see validate_mesh). Only 4-node tetrahedra are taken.
// Invariant: malformed input throws InputError "<file>:<line>: expected …" and never returns
// a partial mesh; counts are checked against the file size before anything is allocated.
#pragma once
#include <string>

#include "sim/mesh/mesh.hpp"

namespace sim {

struct LoadedMesh {
  TetMesh mesh;
  ValidationReport report;
};

LoadedMesh read_mesh(const std::string& path);             // dispatch on the extension
TetMesh read_tetgen(const std::string& node_or_ele_path);  // .node + .ele beside it
TetMesh read_gmsh(const std::string& path);
TetMesh read_vtk(const std::string& path);
// Parsers over in-memory text (used by the readers and the fuzz targets); `name` prefixes errors.
TetMesh parse_tetgen(const std::string& node_text, const std::string& ele_text, const std::string& node_name,
                     const std::string& ele_name);
TetMesh parse_gmsh(const std::string& text, const std::string& name);
TetMesh parse_vtk(const std::string& text, const std::string& name);

// Writers (used by tests and `softcontact mesh`): 0-based TetGen, Gmsh 2.2, VTK.
void write_tetgen(const std::string& base_path, const TetMesh& m, int first_index = 0);
std::string to_vtk(const TetMesh& m);
std::string to_gmsh41(const TetMesh& m);  // ASCII .msh 4.1: one volume entity, 4-node tets

}  // namespace sim
