#include "app/info_cmd.hpp"

#include <iostream>
#include <nlohmann/json.hpp>

#include "app/scene_load.hpp"
#include "sim/io/mesh_io.hpp"
#include "sim/mesh/mesher.hpp"

namespace app {
namespace {
using nlohmann::json;

json stats_json(const sim::MeshStats& s) {
  auto v3 = [](const sim::Vec3& v) { return json::array({v.x(), v.y(), v.z()}); };
  return {{"vertices", s.vertices},
          {"tets", s.tets},
          {"boundary_faces", s.boundary_faces},
          {"volume", s.volume},
          {"bbox_min", v3(s.bbox_min)},
          {"bbox_max", v3(s.bbox_max)},
          {"min_dihedral_deg", s.min_dihedral_deg},
          {"max_dihedral_deg", s.max_dihedral_deg},
          {"mean_edge_length", s.mean_edge_length},
          {"reoriented_tets", s.reoriented_tets}};
}

int info_scene(const std::string& file, const std::vector<std::string>& sets) {
  const sim::Scene s = app::load_scene(file, sets);
  json j;
  j["scene"] = file;
  j["name"] = s.name;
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
  j["method"] = s.normalized["simulation"]["method"];
  j["dt"] = s.world.dt;
  j["duration"] = s.duration;
  j["steps"] = s.steps();
  j["frames"] = s.frames();
  j["probe"] = s.probe ? s.normalized["probe"] : json(nullptr);
  std::cout << j.dump(2) << "\n";
  return 0;
}

}  // namespace

int run_info(const std::string& file, const std::vector<std::string>& sets) {
  if (std::filesystem::path(file).extension() == ".json") return info_scene(file, sets);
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
