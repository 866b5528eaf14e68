#include "sim/io/mesh_io.hpp"

#include <filesystem>

#include "sim/io/read_file.hpp"

namespace sim {

LoadedMesh read_mesh(const std::string& path) {
  std::string ext = lower_extension(path);
  LoadedMesh out;
  if (ext == ".node" || ext == ".ele") out.mesh = read_tetgen(path);
  else if (ext == ".msh") out.mesh = read_gmsh(path);
  else if (ext == ".vtk") out.mesh = read_vtk(path);
  else throw InputError(path + ": expected a mesh file ending in .node, .ele, .msh or .vtk");
  out.report = validate_mesh(out.mesh, path);
  return out;
}

}  // namespace sim
