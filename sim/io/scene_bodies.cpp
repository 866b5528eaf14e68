// The scene's bodies, nodes, probe and pairs (sim/io/scene_sections.hpp): what each names, checked
// and resolved into world space.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "sim/io/scene_sections.hpp"
#include "sim/io/read_file.hpp"
#include "sim/io/mesh_io.hpp"
#include "sim/io/path_csv.hpp"
#include "sim/io/surface_mesher.hpp"
#include "sim/mesh/embedding.hpp"
#include "sim/mesh/geometry.hpp"
#include "sim/mesh/mesher.hpp"

namespace sim {
namespace {

long long g_mesh_limit = 20000000;  // set_procedural_mesh_limit

// A required file path relative to the scene's folder, which must exist.
std::string existing_file(JsonObject& o, const std::string& key, const std::string& base_dir, const std::string& what) {
  std::filesystem::path p(o.required_string(key));
  if (p.is_relative()) p = std::filesystem::path(base_dir) / p;
  std::error_code ec;
  if (!std::filesystem::exists(p, ec))
    o.fail(key, "expected an existing " + what + ", \"" + p.string() + "\" is missing");
  return p.string();
}

Eigen::Affine3d read_transform(JsonObject& o) {
  const Vec3 t = o.vec3("translation", Vec3::Zero(), "m");
  const Vec3 r = o.vec3("rotation_deg", Vec3::Zero(), "degrees about x, then y, then z");
  const Vec3 s = o.vec3("scale", Vec3::Ones());
  for (int i = 0; i < 3; ++i)
    if (!(std::abs(s[i]) > 1e-9)) o.fail("scale", "expected non-zero scale factors");
  const double d = M_PI / 180.0;
  Eigen::Affine3d A = Eigen::Affine3d::Identity();
  A.translate(t);
  A.rotate(Eigen::AngleAxisd(r.z() * d, Vec3::UnitZ()) * Eigen::AngleAxisd(r.y() * d, Vec3::UnitY()) *
           Eigen::AngleAxisd(r.x() * d, Vec3::UnitX()));
  A.scale(s);
  return A;
}

}  // namespace

void read_nodes(JsonObject& parent_obj, const std::string& key, int parent, std::vector<SceneNode>& nodes,
                std::map<std::string, int>& by_name) {
  const json& arr = parent_obj.array(key);
  for (size_t i = 0; i < arr.size(); ++i) {
    JsonObject n = parent_obj.element(key, arr, i);
    SceneNode sn;
    sn.name = n.required_string("name");
    if (sn.name.empty() || sn.name == "probe") n.fail("name", "expected a non-empty name other than \"probe\"");
    if (by_name.count(sn.name)) n.fail("name", "expected a unique node name, \"" + sn.name + "\" is used twice");
    sn.parent = parent;
    sn.local = read_transform(n);
    sn.world = parent >= 0 ? nodes[parent].world * sn.local : sn.local;
    const int idx = static_cast<int>(nodes.size());
    by_name[sn.name] = idx;
    nodes.push_back(sn);
    read_nodes(n, "children", idx, nodes, by_name);
    n.finish();
  }
}

namespace {

TetMesh read_body_mesh(JsonObject& m, const std::string& base_dir) {
  const bool has_file = m.has("file"), has_shape = m.has("shape");
  if (has_file && has_shape) m.fail_at(m.ptr(), "expected exactly one of \"file\" or \"shape\", found both");
  if (has_file) {
    const std::string f = existing_file(m, "file", base_dir, "mesh file");
    const double scale = unit_scale(m.string("units", "m", {"m", "cm", "mm"}));
    if (!is_surface_file(f)) {
      TetMesh t = read_mesh(f).mesh;
      t.V *= scale;
      return t;
    }
    // A surface: checked, tetrahedralized by the registered mesher, cached (sim/mesh/surface_mesher.hpp).
    VolumeMeshOptions vo;
    vo.max_edge = m.number("max_edge", 0, 0, 1, "m, the longest edge inside (0: TetGen's own sizing)");
    vo.quality = m.number("quality", vo.quality, 1.1, 10, "radius-edge ratio bound");
    vo.max_tets = m.integer("max_tets", 500000, 1, 20000000);
    vo.max_tets_flag = m.ptr() + "/max_tets";
    try {
      return mesh_surface_file(f, scale, vo, default_mesh_cache()).mesh;
    } catch (const InputError& e) { m.fail_at(m.ptr(), e.what()); }
  }
  ShapeSpec s;
  s.shape = m.string("shape", "sphere", {"sphere", "ellipsoid", "kidney", "box"});
  const Vec3 def = s.shape == "kidney" ? Vec3(1, 1, 1) : Vec3(0.01, 0.01, 0.01);
  s.size = m.vec3("size", def, "m; sphere: radius in x; ellipsoid: radii; box: half extents; kidney: scale in x");
  for (int i = 0; i < 3; ++i)
    if (!(s.size[i] > 0)) m.fail("size", "expected positive sizes");
  s.h = m.number("h", 0.005, 0, 1, "m, lattice spacing", true);
  s.mesher = m.string("mesher", default_mesher(s.shape), {"lattice", "stuffing"});
  const int max_tets = m.integer("max_tets", 500000, 1, 20000000);
  try {
    return mesh_shape(s, std::min<long long>(max_tets, g_mesh_limit));
  } catch (const InputError& e) { m.fail_at(m.ptr(), e.what()); }
}

Material read_material(JsonObject& o) {
  Material d, m;
  m.young_modulus = o.number("young_modulus", d.young_modulus, 0, 1e10, "Pa", true);
  m.poisson_ratio = o.number("poisson_ratio", d.poisson_ratio, 0, 0.49, "");
  m.density = o.number("density", d.density, 0, 1e5, "kg/m³", true);
  m.rayleigh_alpha = o.number("rayleigh_alpha", d.rayleigh_alpha, 0, 1e3, "1/s");
  m.rayleigh_beta = o.number("rayleigh_beta", d.rayleigh_beta, 0, 1, "s");
  m.friction = o.number("friction", d.friction, 0, 1e3, "λ of eq. 2");
  o.finish();
  return m;
}

// Fixed regions in the body's local (mesh) coordinates, before the node transform.
void read_fixed(JsonObject& body, const MatX3& V_local, std::vector<uint8_t>& fixed) {
  const json& arr = body.array("fixed");
  for (size_t i = 0; i < arr.size(); ++i) {
    JsonObject f = body.element("fixed", arr, i);
    const std::string kind = f.string("region", "box", {"box", "plane", "all"});
    int count = 0;
    if (kind == "all") {
      std::fill(fixed.begin(), fixed.end(), 1);
      count = static_cast<int>(fixed.size());
    } else if (kind == "box") {
      for (const char* corner : {"min", "max"})
        if (!f.has(corner)) f.fail(corner, "expected the box's corner [x, y, z] in m (required: a box needs both)");
      const Vec3 lo = f.vec3("min", Vec3::Zero(), "m, local"), hi = f.vec3("max", Vec3::Zero(), "m, local");
      if (!(lo.array() <= hi.array()).all()) f.fail("max", "expected max >= min in every coordinate");
      for (int v = 0; v < V_local.rows(); ++v) {
        const Vec3 p = V_local.row(v).transpose();
        if ((p.array() >= lo.array()).all() && (p.array() <= hi.array()).all()) fixed[v] = 1, ++count;
      }
    } else {
      const Vec3 p0 = f.vec3("point", Vec3::Zero(), "m, local"), n = f.vec3("normal", Vec3::UnitZ());
      if (!(n.norm() > 1e-12)) f.fail("normal", "expected a non-zero normal");
      for (int v = 0; v < V_local.rows(); ++v)
        if ((V_local.row(v).transpose() - p0).dot(n) >= 0) fixed[v] = 1, ++count;
    }
    if (count == 0) f.fail_at(f.ptr(), "expected the region to contain at least one vertex of the body");
    f.finish();
  }
}

// Binds the vertices of `b` that lie inside the target body, or within `within` of its
// surface, to the target's tets (barycentric coordinates).
std::vector<Attachment> bind_attachments(const BodyConfig& target, const BodyConfig& b, double within) {
  const auto faces = boundary_faces(target.mesh.T);
  std::vector<int> verts;
  const Aabb box = bounds(target.mesh.V);
  const double ray = 1.0 + (box.hi - box.lo).norm() * 4;
  for (int v = 0; v < b.mesh.V.rows(); ++v) {
    const Vec3 p = b.mesh.V.row(v).transpose();
    if (((p.array() < box.lo.array() - within) || (p.array() > box.hi.array() + within)).any()) continue;
    const SurfaceSide side = point_vs_surface(p, target.mesh.V, faces, ray);
    if (side.inside || side.dist2 <= within * within) verts.push_back(v);
  }
  return embed_points(target.mesh.V, target.mesh.T, verts, b.mesh.V);
}

}  // namespace

Probe read_probe(JsonObject& o, const std::string& base_dir) {
  Probe p;
  p.radius = o.number("radius", 0.01, 0, 10, "m", true);
  p.friction = o.number("friction", 1.0, 0, 1e3, "λ of eq. 2");
  JsonObject path = o.child("path");
  const std::string interp = path.string("interp", "catmull_rom", {"linear", "catmull_rom"});
  const bool loop = path.boolean("loop", false);
  std::vector<Keyframe> keys;
  const bool has_csv = path.has("csv"), has_keys = path.has("keys");
  if (has_csv == has_keys) path.fail_at(path.ptr(), "expected exactly one of \"keys\" or \"csv\"");
  if (has_csv) {
    keys = read_path_csv(existing_file(path, "csv", base_dir, "CSV file"));
  } else {
    const json& arr = path.array("keys");
    for (size_t i = 0; i < arr.size(); ++i) {
      JsonObject k = path.element("keys", arr, i);
      if (!k.has("t")) k.fail("t", "expected a time in s (required)");
      if (!k.has("p")) k.fail("p", "expected a position [x, y, z] in m (required)");
      Keyframe kf;
      kf.t = k.number("t", 0, -1e9, 1e9, "s");
      kf.p = k.vec3("p", Vec3::Zero(), "m");
      if (!(kf.p.cwiseAbs().maxCoeff() <= kMaxCoordinate))
        k.fail("p", "expected coordinates of magnitude <= 1e9 m, as mesh coordinates are");
      if (!keys.empty() && !(kf.t > keys.back().t)) k.fail("t", "expected key times to increase strictly");
      keys.push_back(kf);
      k.finish();
    }
  }
  if (keys.empty()) path.fail_at(path.ptr(), "expected at least one keyframe");
  try {
    p.path = ProbePath(std::move(keys), interp == "linear" ? Interp::Linear : Interp::CatmullRom, loop);
  } catch (const InputError& e) { path.fail_at(path.ptr(), e.what()); }
  path.finish();
  o.finish();
  return p;
}

namespace {

BodyLook read_look(JsonObject& b) {
  BodyLook look;
  if (b.has("color")) {
    look.has_color = true;
    look.color = b.vec3("color", look.color, "RGB, 0 to 1");
    if (look.color.minCoeff() < 0 || look.color.maxCoeff() > 1) b.fail("color", "expected RGB components between 0 and 1");
  }
  look.opacity = b.number("opacity", 1.0, 0.05, 1, "1 opaque, less is translucent");
  return look;
}

void read_attach(JsonObject& b, const std::map<std::string, int>& body_by_name, const Scene& s, BodyConfig& bc) {
  JsonObject a = b.child("attach");
  const std::string to = a.required_string("to");
  auto it = body_by_name.find(to);
  if (it == body_by_name.end()) a.fail("to", "expected the name of a body listed before this one, found \"" + to + "\"");
  const double within = a.number("within", 0.0, 0, 1, "m beyond the target's surface");
  bc.attach_two_way = a.boolean("two_way", false);
  if (bc.attach_two_way && bc.model != "corotational")
    a.fail("two_way", "expected the corotational model for a two-way attachment (XPBD reports no reactions)");
  bc.attach_to = it->second;
  bc.attachments = bind_attachments(s.bodies[it->second], bc, within);
  if (bc.attachments.empty()) a.fail_at(a.ptr(), "expected some vertices of this body inside or near \"" + to + "\"");
  a.finish();
}

// Body i: its mesh (local, then through its node's transform to world space), material, model,
// fixed regions, attachment and look.
void read_body(JsonObject& b, size_t i, const std::map<std::string, int>& node_by_name,
               const std::map<std::string, int>& body_by_name, const std::string& base_dir, Scene& s) {
  BodyConfig bc;
  bc.name = b.required_string("name");
  if (bc.name.empty() || bc.name == "probe") b.fail("name", "expected a non-empty name other than \"probe\"");
  // Body names head CSV columns (NAME_fx, …) and name files: letters, digits, '_', '-', '.' and
  // spaces only, so that no writer has to quote them and no reader can misread them.
  if (bc.name.size() > 64 || bc.name.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ"
                                                        "0123456789_-. ") != std::string::npos)
    b.fail("name", "expected a name of at most 64 letters, digits, '_', '-', '.' or spaces (it heads CSV "
                   "columns), found " +
                       nlohmann::json(bc.name.substr(0, 40)).dump(-1, ' ', true, nlohmann::json::error_handler_t::replace));
  if (body_by_name.count(bc.name)) b.fail("name", "expected a unique body name, \"" + bc.name + "\" is used twice");
  int node = -1;
  const std::string node_name = b.string("node", "");
  if (!node_name.empty()) {
    auto it = node_by_name.find(node_name);
    if (it == node_by_name.end()) b.fail("node", "expected the name of a node in /nodes, found \"" + node_name + "\"");
    node = it->second;
  }
  JsonObject m = b.child("mesh");
  TetMesh local = read_body_mesh(m, base_dir);
  m.finish();
  JsonObject mat = b.child("material");
  bc.material = read_material(mat);
  bc.model = b.string("model", "corotational", {"corotational", "xpbd"});
  bc.fixed.assign(local.V.rows(), 0);
  read_fixed(b, local.V, bc.fixed);
  bc.mesh = local;
  if (node >= 0) {
    const Eigen::Affine3d& A = s.nodes[node].world;
    for (int v = 0; v < bc.mesh.V.rows(); ++v) bc.mesh.V.row(v) = (A * Vec3(local.V.row(v).transpose())).transpose();
  }
  const std::string where = s.file + ": /bodies/" + std::to_string(i) + "/mesh";
  validate_mesh(bc.mesh, where);
  // Surfaces from segmentation are often in millimetres: a body a kilometre across is more
  // likely a missing "units" than an organ.
  const double size = (bc.mesh.V.colwise().maxCoeff() - bc.mesh.V.colwise().minCoeff()).norm();
  if (size > 1.0 || size < 1e-3) {
    char what[64];
    std::snprintf(what, sizeof what, "%.3g", size);
    s.warnings.push_back(where + ": the body is " + what + " m across; " +
                         (size > 1.0 ? "is it in mm or cm (\"units\")?" : "is it in m while the file is in mm?"));
  }
  if (b.has("attach")) read_attach(b, body_by_name, s, bc);
  s.render.bodies.push_back(read_look(b));
  b.finish();
  s.bodies.push_back(std::move(bc));
  s.body_node.push_back(node);
}

}  // namespace

std::map<std::string, int> read_bodies(JsonObject& root, const std::map<std::string, int>& node_by_name,
                                       const std::string& base_dir, Scene& s) {
  std::map<std::string, int> body_by_name;
  const json& barr = root.array("bodies");
  if (barr.empty()) root.fail("bodies", "expected at least one body");
  for (size_t i = 0; i < barr.size(); ++i) {
    JsonObject b = root.element("bodies", barr, i);
    read_body(b, i, node_by_name, body_by_name, base_dir, s);
    body_by_name[s.bodies.back().name] = static_cast<int>(s.bodies.size()) - 1;
  }
  return body_by_name;
}

void read_pairs(JsonObject& sim, const std::map<std::string, int>& body_by_name, Scene& s) {
  const json& parr = sim.array("pairs");
  json& pout = s.normalized["simulation"]["pairs"];
  for (size_t i = 0; i < parr.size(); ++i) {
    const std::string ptr = sim.at("pairs") + "/" + std::to_string(i);
    const json& pr = parr[i];
    if (!pr.is_array() || pr.size() != 2 || !pr[0].is_string() || !pr[1].is_string())
      sim.fail_at(ptr, "expected a pair of names [\"a\", \"b\"], found " + json_type_name(pr));
    int idx[2];
    for (int k = 0; k < 2; ++k) {
      const std::string nm = pr[k].get<std::string>();
      if (nm == "probe") {
        if (!s.probe) sim.fail_at(ptr + "/" + std::to_string(k), "names the probe, but the scene has no /probe");
        idx[k] = kProbe;
      } else {
        auto it = body_by_name.find(nm);
        if (it == body_by_name.end())
          sim.fail_at(ptr + "/" + std::to_string(k), "expected the name of a body or \"probe\", found \"" + nm + "\"");
        idx[k] = it->second;
      }
    }
    if (idx[0] == kProbe && idx[1] == kProbe)
      sim.fail_at(ptr, "expected at least one body (the probe cannot collide with itself)");
    if (idx[0] == kProbe) std::swap(idx[0], idx[1]);
    s.pairs.emplace_back(idx[0], idx[1]);
    pout.push_back(pr);
  }
}

void set_procedural_mesh_limit(long long max_tets) { g_mesh_limit = std::max(1LL, max_tets); }

}  // namespace sim
