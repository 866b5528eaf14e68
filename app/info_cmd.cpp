#include "app/info_cmd.hpp"

#include <iostream>
#include <nlohmann/json.hpp>

#include "app/scene_load.hpp"
#include "sim/io/mesh_io.hpp"
#include "sim/io/surface.hpp"
#include "sim/mesh/mesher.hpp"

namespace app {
namespace {
// Keys in the order written, the summary first: `info FILE | head -5` shows what matters.
using json = nlohmann::ordered_json;

json stats_json(const sim::MeshStats& s) {
  auto v3 = [](const sim::Vec3& v) { return json::array({v.x(), v.y(), v.z()}); };
  return {{"tets", s.tets},
          {"volume", s.volume},
          {"min_dihedral_deg", s.min_dihedral_deg},
          {"max_dihedral_deg", s.max_dihedral_deg},
          {"vertices", s.vertices},
          {"boundary_faces", s.boundary_faces},
          {"bbox_min", v3(s.bbox_min)},
          {"bbox_max", v3(s.bbox_max)},
          {"mean_edge_length", s.mean_edge_length},
          {"reoriented_tets", s.reoriented_tets}};
}

int info_scene(const std::string& file, const std::vector<std::string>& sets) {
  const sim::Scene s = app::load_scene(file, sets);
  json j;
  j["name"] = s.name;
  j["method"] = s.normalized["simulation"]["method"];
  j["dt"] = s.world.dt;
  j["duration"] = s.duration;
  j["steps"] = s.steps();
  j["frames"] = s.frames();
  j["scene"] = file;
  j["description"] = s.description;
  j["bodies"] = json::array();
  for (size_t i = 0; i < s.bodies.size(); ++i) {
    const auto& b = s.bodies[i];
    int fixed = 0;
    for (auto f : b.fixed) fixed += f != 0;
    auto st = sim::mesh_stats(b.mesh);
    json jb = stats_json(st);
    jb["name"] = b.name;
    jb["model"] = b.model;
    jb["fixed_vertices"] = fixed;
    jb["attached_vertices"] = b.attachments.size();
    if (b.attach_to >= 0) {
      jb["attached_to"] = s.bodies[b.attach_to].name;
      jb["attach_two_way"] = b.attach_two_way;
    }
    jb["node"] = s.body_node[i] >= 0 ? s.nodes[s.body_node[i]].name : "";
    j["bodies"].push_back(jb);
  }
  j["pairs"] = json::array();
  const sim::World world = sim::build_world(s);  // the pairs by the World's own rule
  for (auto [a, b] : world.tested_pairs())
    j["pairs"].push_back({s.bodies[a].name, b == sim::kProbe ? std::string("probe") : s.bodies[b].name});
  j["effects"] = s.normalized["simulation"]["effects"];
  j["probe"] = s.probe ? json(s.normalized["probe"]) : json(nullptr);
  std::cout << j.dump(2) << "\n";
  return 0;
}

// A surface (STL, OBJ, PLY): what the check found and repaired, in the file's own units, and the
// command that meshes it.
int info_surface(const std::string& file) {
  sim::SurfaceMesh sm = sim::read_surface(file);
  const sim::SurfaceReport r = sim::check_and_repair_surface(sm, file);
  const sim::Vec3 lo = sm.V.colwise().minCoeff().transpose(), hi = sm.V.colwise().maxCoeff().transpose();
  json j;
  j["surface"] = file;
  j["triangles"] = r.triangles;
  j["shells"] = r.components;
  j["volume"] = r.volume;
  j["area"] = r.area;
  j["vertices"] = r.vertices;
  j["bbox_min"] = {lo.x(), lo.y(), lo.z()};
  j["bbox_max"] = {hi.x(), hi.y(), hi.z()};
  j["units"] = "the file's own (a surface names none; mesh --from takes --units)";
  j["welded_vertices"] = r.welded;
  j["dropped_triangles"] = r.dropped;
  j["flipped_triangles"] = r.flipped;
  j["reversed_shells"] = r.reversed;
  j["closed_manifold_oriented"] = true;  // else the check above refused it
  j["to_mesh"] = "softcontact mesh --from " + file + " --units UNITS --max-edge METRES --out BASE";
  std::cout << j.dump(2) << "\n";
  return 0;
}

}  // namespace

int run_info(const std::string& file, const std::vector<std::string>& sets) {
  if (std::filesystem::path(file).extension() == ".json") return info_scene(file, sets);
  if (sim::is_surface_file(file)) return info_surface(file);
  auto lm = sim::read_mesh(file);
  auto st = sim::mesh_stats(lm.mesh);
  st.reoriented_tets = lm.report.reoriented_tets;
  auto j = stats_json(st);
  j["file"] = file;
  j["removed_unreferenced_vertices"] = lm.report.removed_unreferenced_vertices;
  std::cout << j.dump(2) << "\n";
  return 0;
}

int run_mesh_shape(const std::string& shape, double h, const std::string& mesher, const std::string& out) {
  sim::ShapeSpec s;
  s.shape = shape;
  s.mesher = mesher.empty() ? sim::default_mesher(shape) : mesher;
  s.size = shape == "kidney" ? sim::Vec3(1, 1, 1) : sim::Vec3(0.01, 0.01, 0.01);
  s.h = h;
  auto m = sim::mesh_shape(s);
  auto rep = sim::validate_mesh(m, shape);
  auto st = sim::mesh_stats(m);
  st.reoriented_tets = rep.reoriented_tets;
  auto j = stats_json(st);
  j["shape"] = shape;
  j["h"] = h;
  j["mesher"] = s.mesher;
  if (!out.empty()) {
    sim::write_tetgen(out, m);
    j["written"] = out;
  }
  std::cout << j.dump(2) << "\n";
  return 0;
}


}  // namespace app
