#include "sim/mesh/mesh_io.hpp"

#include <filesystem>

namespace sim {
namespace {

std::string lower_ext(const std::string& p) {
  std::string e = std::filesystem::path(p).extension().string();
  for (auto& c : e) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return e;
}

}  // namespace

LoadedMesh read_mesh(const std::string& path) {
  std::string ext = lower_ext(path);
  LoadedMesh out;
  if (ext == ".node" || ext == ".ele") out.mesh = read_tetgen(path);
  else if (ext == ".msh") out.mesh = read_gmsh(path);
  else if (ext == ".vtk") out.mesh = read_vtk(path);
  else throw InputError(path + ": expected a mesh file ending in .node, .ele, .msh or .vtk");
  out.report = validate_mesh(out.mesh, path);
  return out;
}

}  // namespace sim
