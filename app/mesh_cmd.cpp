#include "mesh_cmd.hpp"

#include <unistd.h>

#include <iostream>
#include <nlohmann/json.hpp>

#include "sim/io/atomic_file.hpp"
#include "sim/io/mesh_io.hpp"

namespace app {

int run_mesh_from(const MeshFromOptions& o) {
  if (o.out.empty() && o.msh) throw sim::InputError("mesh --msh: expected --out BASE (writes BASE.msh)");
  // No cache here: the command is the meshing itself.
  sim::VolumeMeshOptions vo = o.mesh;
  vo.max_tets_flag = "--max-tets";
  // On a terminal, a line while TetGen works (seconds to minutes); stdout keeps the JSON alone, and
  // a log or a pipe gets only the errors.
  if (isatty(STDERR_FILENO))
    std::cerr << "softcontact mesh: " << o.from << " → TetGen, "
              << (vo.max_edge > 0 ? "max edge " + std::to_string(vo.max_edge) + " m" : std::string("TetGen's own sizing"))
              << " …\n";
  sim::SurfaceVolume sv = sim::mesh_surface_file(o.from, sim::unit_scale(o.units), vo, "");
  const sim::ValidationReport vr = sim::validate_mesh(sv.mesh, o.from);
  const sim::MeshStats st = sim::mesh_stats(sv.mesh);
  // Without --out, as with --shape: the mesh's figures only, no file.
  if (!o.out.empty()) sim::write_tetgen(o.out, sv.mesh);
  if (o.msh) sim::write_file_atomic(o.out + ".msh", sim::to_gmsh41(sv.mesh));
  auto v3 = [](const sim::Vec3& v) { return nlohmann::json::array({v.x(), v.y(), v.z()}); };
  nlohmann::json j = {{"file", o.from},
                      {"units", o.units},
                      {"surface",
                       {{"vertices", sv.surface.vertices},
                        {"triangles", sv.surface.triangles},
                        {"welded_vertices", sv.surface.welded},
                        {"dropped_triangles", sv.surface.dropped},
                        {"flipped_triangles", sv.surface.flipped},
                        {"shells", sv.surface.components},
                        {"reversed_shells", sv.surface.reversed},
                        {"area", sv.surface.area},
                        {"volume", sv.surface.volume}}},
                      {"vertices", st.vertices},
                      {"tets", st.tets},
                      {"boundary_faces", st.boundary_faces},
                      {"volume", st.volume},
                      {"volume_over_surface", sv.surface.volume > 0 ? st.volume / sv.surface.volume : 0.0},
                      {"bbox_min", v3(st.bbox_min)},
                      {"bbox_max", v3(st.bbox_max)},
                      {"min_dihedral_deg", st.min_dihedral_deg},
                      {"max_dihedral_deg", st.max_dihedral_deg},
                      {"mean_edge_length", st.mean_edge_length},
                      {"reoriented_tets", vr.reoriented_tets},
                      {"written", o.out.empty() ? nlohmann::json::array()
                                  : o.msh           ? nlohmann::json::array({o.out + ".node", o.out + ".ele", o.out + ".msh"})
                                                    : nlohmann::json::array({o.out + ".node", o.out + ".ele"})}};
  std::cout << j.dump(2) << "\n";
  return 0;
}

}  // namespace app
