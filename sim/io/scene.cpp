#include "sim/io/scene.hpp"
#include "sim/io/scene_sections.hpp"

#include "sim/io/surface_mesher.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>

#include "sim/io/read_file.hpp"
#include "sim/mesh/embedding.hpp"
#include "sim/mesh/geometry.hpp"
#include "sim/io/mesh_io.hpp"
#include "sim/mesh/mesher.hpp"

namespace sim {

int Scene::frames() const {
  if (render.frames > 0) return render.frames;
  const int spf = steps_per_frame();
  return (steps() + spf - 1) / spf;
}

int Scene::run_steps() const { return render.frames > 0 ? render.frames * steps_per_frame() : steps(); }

int Scene::steps_per_frame() const {
  return std::max(1, static_cast<int>(std::llround(1.0 / (render.fps * world.dt))));
}

namespace {

void read_response(JsonObject& sim, ResponseParams& rp) {
  JsonObject r = sim.child("response");
  rp.attenuation = r.number("attenuation", rp.attenuation, 0, 1, "λ of eq. 4");
  rp.mu = r.number("mu", rp.mu, 0, 1, "μ of stage 4");
  rp.depth_steps = r.number("depth_steps", rp.depth_steps, 1, 1e4, "n_s, steps to remove a penetration");
  rp.stiffness = r.number("stiffness", rp.stiffness, 0, 1e9, "N/m, linear/exponential baselines", true);
  rp.alpha = r.number("alpha", rp.alpha, 0, 1e6, "1/m, exponential baseline", true);
  const std::string depth = r.string("depth", "close_features", {"close_features", "closest_surface"});
  rp.depth = depth == "close_features" ? DepthMethod::CloseFeatures : DepthMethod::ClosestSurface;
  rp.effective_mass = r.string("mass", "effective", {"effective", "point"}) == "effective";
  rp.stiffness_share = r.number("stiffness_share", rp.stiffness_share, 0, 1, "θ of the effective mass m + θΔt²k");
  rp.share_ramp = r.number("share_ramp", rp.share_ramp, 0, 1, "stage 3's share ramp, a fraction of the mean edge");
  rp.cancel_elastic = r.boolean("cancel_elastic", rp.cancel_elastic);
  rp.friction_cap = r.boolean("friction_cap", rp.friction_cap);
  rp.cancel_ramp = r.number("cancel_ramp", rp.cancel_ramp, 0, 1, "cancel_elastic's ramp, a fraction of the mean edge");
  rp.torque_correction = r.boolean("torque_correction", rp.torque_correction);
  r.finish();
}

void read_effects(JsonObject& sim, WorldConfig& wc) {
  JsonObject e = sim.child("effects");
  wc.effects.gravity = e.boolean("gravity", false);
  wc.effects.g = e.vec3("gravity_vector", wc.effects.g, "m/s²");
  wc.effects.damping = e.boolean("damping", true);
  wc.effects.friction = e.boolean("friction", true);
  wc.response.friction = wc.effects.friction;
  wc.response.stage3_on = e.boolean("stage3", true);
  wc.response.stage4_on = e.boolean("stage4", true);
  wc.effects.self_collision = e.boolean("self_collision", false);
  e.finish();
}

void read_solver(JsonObject& sim, WorldConfig& wc) {
  JsonObject so = sim.child("solver");
  wc.solver.preconditioner = so.string("preconditioner", "ssor", {"ssor", "block_jacobi"}) == "ssor"
                                 ? Preconditioner::Ssor
                                 : Preconditioner::BlockJacobi;
  wc.solver.cg_max_iterations = so.integer("cg_max_iterations", wc.solver.cg_max_iterations, 1, 10000);
  wc.solver.cg_tolerance = so.number("cg_tolerance", wc.solver.cg_tolerance, 0, 1, "relative residual", true);
  wc.solver.rotation_iterations = so.integer("rotation_iterations", wc.solver.rotation_iterations, 1, 100);
  wc.solver.rotation_tolerance = so.number("rotation_tolerance", wc.solver.rotation_tolerance, 0, 1, "rad");
  wc.solver.stiffness_reuse = so.number("stiffness_reuse", wc.solver.stiffness_reuse, 0, 0.1, "rad");
  wc.solver.warm_start_history = so.integer("warm_start_history", wc.solver.warm_start_history, 0, 8);
  wc.solver.xpbd_iterations = so.integer("xpbd_iterations", wc.solver.xpbd_iterations, 1, 1000);
  wc.solver.threads = so.integer("threads", wc.solver.threads, 1, 64);
  wc.sleep_velocity = so.number("sleep_velocity", wc.sleep_velocity, 0, 1e3, "m/s");
  wc.sleep_steps = so.integer("sleep_steps", wc.sleep_steps, 1, 1000000);
  so.finish();
}

// /simulation up to its pairs (read once the bodies are known): time, method, response,
// effects (they shape how bodies are built) and solver.
void read_simulation(JsonObject& sim, Scene& s) {
  WorldConfig& wc = s.world;
  wc.dt = sim.number("dt", 1e-3, 0, 0.1, "s", true);
  s.duration = sim.number("duration", 1.0, 0, 1e5, "s", true);
  if (s.duration / wc.dt > 5e7) sim.fail("duration", "expected at most 5e7 steps (duration / dt)");
  wc.response.method = parse_method(sim.string("method", "paper", {"paper", "intersected", "linear", "exponential"}));
  read_response(sim, wc.response);
  read_effects(sim, wc);
  read_solver(sim, wc);
}

void read_camera(JsonObject& r, RenderSpec& rs) {
  JsonObject c = r.child("camera");
  Camera cam;
  cam.position = c.vec3("position", cam.position, "m");
  cam.target = c.vec3("target", cam.target, "m");
  cam.up = c.vec3("up", cam.up);
  cam.fov_deg = c.number("fov_deg", cam.fov_deg, 1, 170, "degrees");
  if (!((cam.position - cam.target).norm() > 1e-9)) c.fail("target", "expected a target away from the position");
  if (!(cam.up.cross(cam.position - cam.target).norm() > 1e-12))
    c.fail("up", "expected an up vector not parallel to the view direction");
  rs.camera = cam;
  c.finish();
}

void read_render(JsonObject& root, Scene& s) {
  JsonObject r = root.child("render");
  RenderSpec& rs = s.render;
  const double dt = s.world.dt;
  rs.width = r.integer("width", rs.width, 16, 8192);
  rs.height = r.integer("height", rs.height, 16, 8192);
  rs.fps = r.number("fps", rs.fps, 0, 10000, "frames per simulated second", true);
  if (rs.fps * dt > 1.0 + 1e-9) r.fail("fps", "expected at most one frame per time step (fps <= 1/dt)");
  rs.frames = r.integer("frames", 0, 0, 10000000);
  // A rendered run with a frame count is frames · steps_per_frame() steps: bounded like
  // duration / dt, so a tiny fps or a large frame count cannot ask for an endless run (or
  // overflow the step count). fps · dt may underflow to 0 here, which the first test catches
  // before any division; then 1 / (fps · dt) ≤ 5e7 fits an int.
  if (!(rs.fps * dt >= 2e-8)) r.fail("fps", "expected at least one frame per 5e7 time steps (fps >= 2e-8 / dt)");
  if (rs.frames > 0 && static_cast<double>(rs.frames) * s.steps_per_frame() > 5e7)
    r.fail("frames", "expected at most 5e7 time steps in all (frames · steps per frame)");
  rs.hud = r.boolean("hud", rs.hud);
  rs.point_size = r.number("point_size", rs.point_size, 0, 64, "px", true);
  rs.show_colliding = r.boolean("show_colliding", rs.show_colliding);
  rs.show_stage4 = r.boolean("show_stage4", rs.show_stage4);
  rs.show_border = r.boolean("show_border", rs.show_border);
  rs.wireframe = r.boolean("wireframe", rs.wireframe);
  rs.force_arrows = r.boolean("force_arrows", rs.force_arrows);
  rs.force_arrow_scale = r.number("force_arrow_scale", rs.force_arrow_scale, 0, 1e3, "m per N", true);
  rs.view_dir = r.vec3("view_dir", rs.view_dir, "toward the eye");
  if (!(rs.view_dir.cross(Vec3::UnitZ()).norm() > 1e-6 * rs.view_dir.norm()))
    r.fail("view_dir", "expected a direction that is not vertical (the camera's up is +z)");
  rs.probe_opacity = r.number("probe_opacity", rs.probe_opacity, 0.05, 1, "1 opaque, less is translucent");
  rs.show_hidden_points = r.boolean("show_hidden_points", rs.show_hidden_points);
  if (r.has("camera")) read_camera(r, rs);
  r.finish();
}

}  // namespace

// The sections in the order their keys are validated: nodes, simulation (effects shape how
// bodies are built), bodies, probe, pairs (they name bodies and the probe), render.
Scene parse_scene(const json& doc, const std::string& file, const std::string& base_dir) {
  Scene s;
  s.file = file;
  JsonObject root(&doc, "", &s.normalized, &s.file);
  s.name = root.string("name", std::filesystem::path(file).stem().string());
  s.description = root.string("description", "");
  std::map<std::string, int> node_by_name;
  read_nodes(root, "nodes", -1, s.nodes, node_by_name);
  JsonObject sim = root.child("simulation");
  read_simulation(sim, s);
  const std::map<std::string, int> body_by_name = read_bodies(root, node_by_name, base_dir, s);
  if (root.has("probe")) {
    JsonObject p = root.child("probe");
    s.probe = read_probe(p, base_dir);
  }
  read_pairs(sim, body_by_name, s);
  sim.finish();
  read_render(root, s);
  root.finish();
  return s;
}

Scene load_scene(const std::string& path, const std::vector<std::string>& overrides) {
  return parse_scene_text(read_text_file(path, size_t(64) << 20), path, overrides);
}

namespace {
json resolve_extends(json doc, const std::string& path, int depth) {
  if (!doc.is_object() || !doc.contains("extends")) return doc;
  const json& e = doc["extends"];
  if (!e.is_string() || e.get<std::string>().empty())
    throw InputError(path + ": /extends: expected the file name of the scene this one changes (a string)");
  if (depth >= 8) throw InputError(path + ": /extends: expected at most 8 scenes extending each other (a cycle?)");
  std::filesystem::path base = e.get<std::string>();
  if (base.is_relative()) base = std::filesystem::path(path).parent_path() / base;
  json parent;
  try {
    parent = parse_json_text(read_text_file(base.string(), size_t(64) << 20), base.string());
  } catch (const InputError& err) {
    throw InputError(path + ": /extends: " + err.what());
  }
  if (!parent.is_object())
    throw InputError(base.string() + ": expected the scene to be a JSON object, found " + json_type_name(parent));
  parent = resolve_extends(std::move(parent), base.string(), depth + 1);
  doc.erase("extends");
  parent.merge_patch(doc);
  return parent;
}
}  // namespace

json scene_document(const std::string& text, const std::string& path) {
  return resolve_extends(parse_json_text(text, path), path, 0);
}

Scene parse_scene_text(const std::string& text, const std::string& path, const std::vector<std::string>& overrides) {
  json doc = scene_document(text, path);
  if (!doc.is_object())
    throw InputError(path + ": expected the scene to be a JSON object, found " + json_type_name(doc));
  std::string base = std::filesystem::path(path).parent_path().string();
  if (base.empty()) base = ".";
  // A run.json: the run re-made from the scene it recorded, its meshes checked against the record.
  json meshes;
  if (doc.contains("format") && doc["format"] == kRunFormat) {
    if (!doc.contains("scene_document") || !doc["scene_document"].is_object())
      throw InputError(path + ": /scene_document: expected the run's scene (a run.json of this version)");
    if (doc.contains("scene_dir")) {
      if (!doc["scene_dir"].is_string()) throw InputError(path + ": /scene_dir: expected a folder name (a string)");
      base = doc["scene_dir"].get<std::string>();
    }
    if (doc.contains("meshes")) {
      meshes = doc["meshes"];
      if (!meshes.is_array()) throw InputError(path + ": /meshes: expected an array (one entry a body)");
      for (size_t i = 0; i < meshes.size(); ++i)
        if (!meshes[i].is_object() || !meshes[i].contains("hash") || !meshes[i]["hash"].is_string())
          throw InputError(path + ": /meshes/" + std::to_string(i) + ": expected an object with a \"hash\" string");
    }
    json scene = std::move(doc["scene_document"]);
    doc = std::move(scene);
  }
  for (const auto& o : overrides) apply_override(doc, o);
  Scene s = parse_scene(doc, path, base);
  if (overrides.empty())
    for (size_t i = 0; i < meshes.size() && i < s.bodies.size(); ++i) {
      const std::string want = meshes[i]["hash"].get<std::string>(), have = hash_hex(mesh_hash(s.bodies[i].mesh));
      if (want != have)
        throw InputError(path + ": /meshes/" + std::to_string(i) + "/hash: body '" + s.bodies[i].name +
                         "' now meshes to " + have + ", not the run's " + want +
                         " (its mesh file or the mesher changed)");
    }
  return s;
}

std::string hash_hex(uint64_t h) {
  char b[17];
  std::snprintf(b, sizeof b, "%016llx", static_cast<unsigned long long>(h));
  return b;
}

World build_world(const Scene& s, std::optional<Method> method) {
  WorldConfig wc = s.world;
  if (method) wc.response.method = *method;
  World w(wc);
  for (const auto& b : s.bodies) w.add_body(b);
  if (s.probe) w.set_probe(*s.probe);
  for (const auto& [a, b] : s.pairs) w.add_pair(a, b);  // the World adds the self pairs (effects.self_collision)
  return w;
}

}  // namespace sim
