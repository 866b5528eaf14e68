// softcontact CLI: a thin layer over sim/ and render/. Exit codes: 0 done, 1 run failed,
// 2 bad input or usage (one line on stderr).
#include <CLI/CLI.hpp>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>

#include "sim/mesh_io.hpp"
#include "sim/mesher.hpp"

namespace {

nlohmann::json stats_json(const sim::MeshStats& s) {
  auto v3 = [](const sim::Vec3& v) { return nlohmann::json::array({v.x(), v.y(), v.z()}); };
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

int cmd_info(const std::string& file) {
  auto lm = sim::read_mesh(file);
  auto st = sim::mesh_stats(lm.mesh);
  st.reoriented_tets = lm.report.reoriented_tets;
  auto j = stats_json(st);
  j["file"] = file;
  j["removed_unreferenced_vertices"] = lm.report.removed_unreferenced_vertices;
  std::cout << j.dump() << "\n";
  return 0;
}

int cmd_mesh_stats(const std::string& shape, double h) {
  sim::ShapeSpec s;
  s.shape = shape;
  s.size = shape == "kidney" ? sim::Vec3(1, 1, 1) : sim::Vec3(0.01, 0.01, 0.01);
  s.h = h;
  auto m = sim::mesh_shape(s);
  auto rep = sim::validate_mesh(m, shape);
  auto st = sim::mesh_stats(m);
  st.reoriented_tets = rep.reoriented_tets;
  auto j = stats_json(st);
  j["shape"] = shape;
  j["h"] = h;
  std::cout << j.dump(2) << "\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"softcontact: collision response between deformable tissues (Wang et al.), off-screen"};
  app.require_subcommand(1);
  std::string file;
  auto* info = app.add_subcommand("info", "Print statistics of a mesh file as one JSON object");
  info->add_option("FILE", file, "mesh file (.node/.ele, .msh, .vtk)")->required();
  std::string shape = "kidney";
  double h = 0.005;
  auto* mesh = app.add_subcommand("mesh", "Mesh a procedural shape and print its statistics");
  mesh->add_option("--shape", shape, "sphere | ellipsoid | kidney | box")->capture_default_str();
  mesh->add_option("--h", h, "lattice spacing (m)")->capture_default_str()->check(CLI::PositiveNumber);
  std::string out = "out/demo";
  auto* demo = app.add_subcommand("demo", "The demo: mesh the procedural kidney and print its statistics");
  demo->add_option("--out", out, "output folder");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    int rc = app.exit(e);
    return rc == 0 ? 0 : 2;
  }
  try {
    if (*info) return cmd_info(file);
    if (*mesh) return cmd_mesh_stats(shape, h);
    if (*demo) return cmd_mesh_stats("kidney", 0.005);
  } catch (const sim::InputError& e) {
    std::cerr << "softcontact: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "softcontact: error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
