// Scene files: every key round-trips, every validation error names file + JSON pointer,
// overrides, attachments, `extends`, and the shipped scenes load.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>

#include "sim/io/scene.hpp"
#include "test_util.hpp"

using namespace sim;
using nlohmann::json;

#ifndef SOFTCONTACT_SOURCE_DIR
#define SOFTCONTACT_SOURCE_DIR "."
#endif

namespace {
const std::string kScenes = std::string(SOFTCONTACT_SOURCE_DIR) + "/scenes/";

// A small scene that sets every key of the format (defaults differ where possible).
json full_scene() {
  return json::parse(R"({
    "name": "all_keys", "description": "every key",
    "nodes": [{"name": "root", "translation": [0.001, 0, 0], "rotation_deg": [0, 0, 10], "scale": [1, 1, 1],
               "children": [{"name": "leaf", "translation": [0.012, 0, 0.005], "rotation_deg": [0, 0, 0], "scale": [1, 1, 1], "children": []}]}],
    "bodies": [
      {"name": "base", "node": "root", "model": "corotational",
       "mesh": {"shape": "box", "size": [0.02, 0.01, 0.005], "h": 0.004, "max_tets": 100000},
       "material": {"young_modulus": 12000, "poisson_ratio": 0.4, "density": 1000, "rayleigh_alpha": 0.2,
                    "rayleigh_beta": 0.002, "friction": 0.8},
       "fixed": [{"region": "box", "min": [-1, -1, -1], "max": [1, 1, -0.004]},
                 {"region": "plane", "point": [0.019, 0, 0], "normal": [1, 0, 0]}]},
      {"name": "bump", "node": "leaf", "model": "xpbd",
       "mesh": {"shape": "sphere", "mesher": "lattice", "size": [0.006, 0.006, 0.006], "h": 0.003, "max_tets": 100000},
       "material": {"young_modulus": 30000, "poisson_ratio": 0.45, "density": 1050, "rayleigh_alpha": 0.5,
                    "rayleigh_beta": 0.005, "friction": 1.0},
       "fixed": [], "attach": {"to": "base", "within": 0.001, "two_way": false}}],
    "probe": {"radius": 0.004, "friction": 0.5,
              "path": {"interp": "linear", "loop": true, "keys": [{"t": 0, "p": [0, 0, 0.02]}, {"t": 1, "p": [0, 0, 0.01]}]}},
    "simulation": {"dt": 0.0005, "duration": 0.01, "method": "exponential",
      "response": {"attenuation": 0.4, "mu": 0.2, "depth_steps": 3, "stiffness": 50, "alpha": 200,
                   "depth": "closest_surface", "mass": "point", "stiffness_share": 0.7, "share_ramp": 0.2,
                   "cancel_elastic": true, "cancel_ramp": 0.25, "torque_correction": true},
      "effects": {"gravity": true, "gravity_vector": [0, 0, -9.8], "damping": false, "friction": false,
                  "stage3": false, "stage4": true, "self_collision": true},
      "solver": {"cg_max_iterations": 40, "cg_tolerance": 1e-6, "rotation_iterations": 4, "rotation_tolerance": 1e-6, "xpbd_iterations": 8,
                 "warm_start_history": 3,
                 "sleep_velocity": 1e-6, "sleep_steps": 10},
      "pairs": [["base", "probe"], ["bump", "probe"], ["base", "bump"]]},
    "render": {"width": 320, "height": 240, "fps": 100, "frames": 2, "hud": false, "point_size": 5,
               "show_colliding": true, "show_stage4": false, "show_border": true, "wireframe": true,
               "force_arrows": true, "force_arrow_scale": 0.05,
               "camera": {"position": [0, -0.2, 0.1], "target": [0, 0, 0], "up": [0, 0, 1], "fov_deg": 40}}
  })");
}

std::string error_of(const json& doc) {
  try {
    parse_scene(doc, "t.json", ".");
  } catch (const InputError& e) { return e.what(); }
  return "";
}

// Keys of a JSON tree as pointers (leaves only).
void leaves(const json& j, const std::string& p, std::set<std::string>& out) {
  if (j.is_object() && !j.empty()) {
    for (auto it = j.begin(); it != j.end(); ++it) leaves(it.value(), p + "/" + it.key(), out);
  } else if (j.is_array() && !j.empty() && (j[0].is_object() || j[0].is_array())) {
    for (size_t i = 0; i < j.size(); ++i) leaves(j[i], p + "/" + std::to_string(i), out);
  } else {
    out.insert(p);
  }
}
}  // namespace

TEST(Scene, EveryKeyIsReadAndRoundTrips) {
  const json doc = full_scene();
  const Scene s = parse_scene(doc, "t.json", ".");
  // Every key we wrote is in the normalized document with the value we gave.
  std::set<std::string> in, out;
  leaves(doc, "", in);
  leaves(s.normalized, "", out);
  for (const auto& p : in) {
    ASSERT_TRUE(out.count(p)) << p;
    EXPECT_EQ(doc[json::json_pointer(p)], s.normalized[json::json_pointer(p)]) << p;
  }
  // Parsing the normalized document gives the same document (a fixed point) and the same world.
  const Scene s2 = parse_scene(s.normalized, "t.json", ".");
  EXPECT_EQ(s.normalized, s2.normalized);
  EXPECT_EQ(s2.world.dt, 0.0005);
  EXPECT_EQ(s2.world.response.method, Method::Exponential);
  EXPECT_EQ(s2.world.response.depth, DepthMethod::ClosestSurface);
  EXPECT_FALSE(s2.world.response.effective_mass);
  EXPECT_EQ(s2.world.response.share_ramp, 0.2);
  EXPECT_TRUE(s2.world.response.cancel_elastic);
  EXPECT_EQ(s2.world.response.cancel_ramp, 0.25);
  EXPECT_TRUE(s2.world.response.torque_correction);
  EXPECT_FALSE(s2.world.response.stage3());
  EXPECT_FALSE(s2.world.effects.damping);
  EXPECT_TRUE(s2.world.effects.gravity);
  EXPECT_EQ(s2.world.solver.cg_max_iterations, 40);
  EXPECT_EQ(s2.world.solver.warm_start_history, 3);
  EXPECT_EQ(s2.bodies[1].model, "xpbd");
  EXPECT_EQ(s2.bodies[1].attach_to, 0);
  EXPECT_GT(s2.bodies[1].attachments.size(), 0u);
  EXPECT_EQ(s2.pairs.size(), 3u);
  EXPECT_EQ(s2.render.width, 320);
  EXPECT_TRUE(s2.render.camera.has_value());
  EXPECT_EQ(s2.frames(), 2);
  ASSERT_TRUE(s2.probe.has_value());
  EXPECT_TRUE(s2.probe->path.loop());
  // Defaults are filled in: an almost empty scene normalizes to a complete one.
  const Scene d = parse_scene(json::parse(R"({"bodies": [{"name": "b"}]})"), "d.json", ".");
  EXPECT_TRUE(d.normalized["simulation"]["response"].contains("attenuation"));
  EXPECT_EQ(d.normalized["bodies"][0]["mesh"]["shape"], "sphere");
  EXPECT_EQ(parse_scene(d.normalized, "d.json", ".").normalized, d.normalized);
}

TEST(Scene, NodeTransformsPlaceBodies) {
  const Scene s = parse_scene(full_scene(), "t.json", ".");
  // "bump" is a 6 mm sphere at leaf = root ∘ translate(0.012, 0, 0.005): rotated 10° about z, shifted 1 mm.
  const Vec3 c = s.bodies[1].mesh.V.colwise().mean().transpose();
  const double a = 10 * M_PI / 180;
  EXPECT_NEAR(c.x(), 0.001 + 0.012 * std::cos(a), 5e-4);
  EXPECT_NEAR(c.y(), 0.012 * std::sin(a), 5e-4);
  EXPECT_NEAR(c.z(), 0.005, 5e-4);
}

TEST(Scene, EachValidationErrorNamesFileAndPointer) {
  struct Case {
    std::string pointer, value, expect;
  };
  const std::vector<Case> cases = {
      {"/bodies/0/material/young_modulus", "-5", "t.json: /bodies/0/material/young_modulus: expected a number in (0"},
      {"/bodies/0/material/young_modulus", "\"soft\"", "/bodies/0/material/young_modulus: expected a number"},
      {"/bodies/0/material/poisson_ratio", "0.5", "/bodies/0/material/poisson_ratio: expected a number in [0, 0.49]"},
      {"/bodies/0/material/hardness", "1", "/bodies/0/material/hardness: unknown key"},
      // Every key a body takes is listed, the optional ones too, and the nearest named.
      {"/bodies/0/colr", "[1, 0, 0]", "/bodies/0/colr: unknown key (did you mean \"color\"?); expected one of: attach, color,"},
      {"/render/camra", "{}", "/render/camra: unknown key (did you mean \"camera\"?)"},
      {"/simulation/dt", "0", "/simulation/dt: expected a number in (0"},
      {"/bodies/1/mesh/mesher", "\"marching\"", "/bodies/1/mesh/mesher: expected one of"},
      {"/simulation/method", "\"magic\"", "/simulation/method: expected one of"},
      {"/simulation/pairs/0/1", "\"kidnee\"", "/simulation/pairs/0/1: expected the name of a body or \"probe\""},
      {"/simulation/pairs/2", "[\"probe\", \"probe\"]", "/simulation/pairs/2: expected at least one body"},
      {"/simulation/response/share_ramp", "1.5", "/simulation/response/share_ramp: expected a number in [0, 1]"},
      {"/simulation/response/cancel_ramp", "-0.1", "/simulation/response/cancel_ramp: expected a number in [0, 1]"},
      {"/simulation/response/cancel_elastic", "1", "/simulation/response/cancel_elastic: expected true or false"},
      {"/simulation/effects/self_collision", "1", "/simulation/effects/self_collision: expected true or false"},
      {"/simulation/solver/warm_start_history", "9",
       "/simulation/solver/warm_start_history: expected an integer in [0, 8]"},
      {"/bodies/0/mesh/file", "\"missing.msh\"",
       "/bodies/0/mesh: expected exactly one of \"file\" or \"shape\", found both"},
      {"/bodies/1/attach/to", "\"nobody\"", "/bodies/1/attach/to: expected the name of a body listed before"},
      {"/bodies/1/attach/two_way", "true", "/bodies/1/attach/two_way: expected the corotational model"},
      {"/bodies/1/attach/two_way", "1", "/bodies/1/attach/two_way: expected true or false"},
      {"/bodies/0/fixed/0/max", "[-2, -2, -2]", "/bodies/0/fixed/0/max: expected max >= min"},
      {"/bodies/0/node", "\"nowhere\"", "/bodies/0/node: expected the name of a node"},
      {"/probe/path/keys/1/t", "-1", "/probe/path/keys/1/t: expected key times to increase strictly"},
      {"/probe/radius", "[1]", "/probe/radius: expected a number"},
      {"/render/width", "1.5", "/render/width: expected an integer"},
      {"/render/fps", "5000", "/render/fps: expected at most one frame per time step"},
      {"/render/fps", "1e-12", "/render/fps: expected at least one frame per 5e7 time steps"},
      {"/render/frames", "10000000", "/render/frames: expected at most 5e7 time steps in all"},  // 20 steps a frame
      {"/render/camera/up", "[0, -2, 1]", "/render/camera/up: expected an up vector not parallel"},
      {"/nodes/0/scale", "[0, 1, 1]", "/nodes/0/scale: expected non-zero scale factors"},
      {"/bodies/1/name", "\"base\"", "/bodies/1/name: expected a unique body name"},
  };
  for (const auto& c : cases) {
    json doc = full_scene();
    doc[json::json_pointer(c.pointer)] = json::parse(c.value);
    const std::string e = error_of(doc);
    EXPECT_NE(e.find(c.expect), std::string::npos) << c.pointer << " → " << e;
    EXPECT_EQ(e.find('\n'), std::string::npos) << "one line: " << e;
  }
  // A missing mesh file (relative to the scene's folder).
  json doc = full_scene();
  doc["bodies"][0]["mesh"] = {{"file", "no_such_mesh.msh"}};
  EXPECT_NE(error_of(doc).find("/bodies/0/mesh/file: expected an existing mesh file"), std::string::npos)
      << error_of(doc);
  // A missing CSV path.
  doc = full_scene();
  doc["probe"]["path"] = {{"csv", "nope.csv"}};
  EXPECT_NE(error_of(doc).find("/probe/path/csv: expected an existing CSV file"), std::string::npos) << error_of(doc);
  // Pairs naming the probe when there is none.
  doc = full_scene();
  doc.erase("probe");
  EXPECT_NE(error_of(doc).find("/simulation/pairs/0/1: names the probe"), std::string::npos) << error_of(doc);
  // No bodies at all.
  EXPECT_NE(error_of(json::parse(R"({"bodies": []})")).find("/bodies: expected at least one body"), std::string::npos);
  EXPECT_NE(error_of(json::parse("[1]")).find("t.json: /: expected an object"), std::string::npos);
}

TEST(Scene, OverridesByPointerOrDottedPath) {
  json doc = full_scene();
  apply_override(doc, "/bodies/0/material/young_modulus=5000");
  apply_override(doc, "simulation.method=paper");  // bare word → string
  apply_override(doc, "/render/hud=true");
  const Scene s = parse_scene(doc, "t.json", ".");
  EXPECT_EQ(s.bodies[0].material.young_modulus, 5000);
  EXPECT_EQ(s.world.response.method, Method::Paper);
  EXPECT_TRUE(s.render.hud);
  EXPECT_THROW(apply_override(doc, "no_equals_sign"), InputError);
  EXPECT_THROW(apply_override(doc, "/bodies/7/name=x"), InputError);  // index out of range
  apply_override(doc, "/simulation/typo_key=1");                      // created, then rejected:
  EXPECT_NE(error_of(doc).find("/simulation/typo_key: unknown key"), std::string::npos);
}

// attach.two_way: read into the body (default false), and the world it builds steps.
TEST(Scene, TwoWayAttachmentIsReadAndSteps) {
  json doc = full_scene();
  EXPECT_FALSE(parse_scene(doc, "t.json", ".").bodies[1].attach_two_way);
  doc["bodies"][1]["model"] = "corotational";
  doc["bodies"][1]["attach"]["two_way"] = true;
  const Scene s = parse_scene(doc, "t.json", ".");
  EXPECT_TRUE(s.bodies[1].attach_two_way);
  World w = build_world(s);
  for (int k = 0; k < 10; ++k) w.step();
  EXPECT_EQ(w.bodies()[0]->attach.load.rows(), w.bodies()[0]->num_vertices());
  EXPECT_TRUE(w.bodies()[0]->state.x.allFinite());
}

TEST(Scene, AttachedTumourBaseStaysOnTheDeformingKidney) {
  // Push the base body with the probe: the attached bump's bound vertices follow it exactly.
  json doc = full_scene();
  doc["simulation"]["method"] = "paper";
  doc["simulation"]["effects"]["gravity"] = false;
  doc["simulation"]["effects"]["damping"] = true;
  doc["bodies"][0]["fixed"] = json::array({json{{"region", "box"}, {"min", {-1, -1, -1}}, {"max", {-0.015, 1, 1}}}});
  doc["probe"]["path"] =
      json{{"interp", "linear"},
           {"loop", false},
           {"keys", json::array({json{{"t", 0}, {"p", {0.01, 0, 0.01}}}, json{{"t", 0.1}, {"p", {0.01, 0, 0.004}}}})}};
  doc["simulation"]["pairs"] = json::array({json::array({"base", "probe"})});
  const Scene s = parse_scene(doc, "t.json", ".");
  World w = build_world(s);
  double moved = 0;
  for (int k = 0; k < 100; ++k) w.step();
  const Body& base = w.body(0);
  const Body& bump = w.body(1);
  for (const auto& a : bump.cfg.attachments) {
    Vec3 target = Vec3::Zero();
    for (int c = 0; c < 4; ++c) target += a.bary[c] * row3(base.state.x, base.cfg.mesh.T(a.tet, c));
    EXPECT_LT((row3(bump.state.x, a.vertex) - target).norm(), 1e-12);
    moved = std::max(moved, (row3(bump.state.x, a.vertex) - row3(bump.cfg.mesh.V, a.vertex)).norm());
  }
  EXPECT_GT(moved, 1e-4);  // the base did deform under the probe and carried the bump with it
}

TEST(Scene, ShippedScenesLoadWithTheirDocumentedSizes) {
  const Scene f4 = load_scene(kScenes + "fig4_two_tumours.json");
  ASSERT_EQ(f4.bodies.size(), 2u);
  for (const auto& b : f4.bodies) EXPECT_NEAR(double(b.mesh.T.rows()), 583, 60) << b.name;
  const Scene f6 = load_scene(kScenes + "fig6_kidney_probe.json");
  EXPECT_NEAR(double(f6.bodies[0].mesh.T.rows()), 10000, 1000);
  EXPECT_GT(f6.bodies[1].attachments.size(), 20u);
  EXPECT_GT(f6.bodies[2].attachments.size(), 20u);
  const Scene f5 = load_scene(kScenes + "fig5_force_continuity.json");
  EXPECT_TRUE(f5.probe.has_value());
  for (const char* f : {"fig4_two_tumours.json", "fig5_force_continuity.json", "fig6_kidney_probe.json"}) {
    const Scene s = load_scene(kScenes + f);
    EXPECT_EQ(parse_scene(s.normalized, s.file, kScenes).normalized, s.normalized) << f;
  }
}

TEST(Scene, SelfCollisionIsAPairOrAnEffect) {
  json doc = full_scene();  // effects.self_collision = true
  Scene s = parse_scene(doc, "t.json", ".");
  auto tp = build_world(s).tested_pairs();
  EXPECT_EQ(s.pairs.size(), 3u);
  ASSERT_EQ(tp.size(), 5u);
  EXPECT_EQ(tp[3], std::make_pair(0, 0));
  EXPECT_EQ(tp[4], std::make_pair(1, 1));
  // Off: only a declared [a, a] pair self-collides.
  doc["simulation"]["effects"]["self_collision"] = false;
  doc["simulation"]["pairs"].push_back(json::array({"bump", "bump"}));
  s = parse_scene(doc, "t.json", ".");
  World w = build_world(s);
  tp = w.tested_pairs();
  ASSERT_EQ(tp.size(), 4u);
  EXPECT_EQ(tp[3], std::make_pair(1, 1));
  EXPECT_NO_THROW(w.step());
}

// "extends": the base's document with the file's keys merged over it (RFC 7386), chains, and
// each way it can be wrong as one line naming the file.
TEST(Scene, ExtendsMergesTheFileOverItsBase) {
  const Scene rt = load_scene(kScenes + "fig6_kidney_probe_realtime.json");
  const Scene f6 = load_scene(kScenes + "fig6_kidney_probe.json");
  EXPECT_EQ(rt.name, "fig6_kidney_probe_realtime");
  EXPECT_DOUBLE_EQ(rt.world.dt, 0.004);
  EXPECT_DOUBLE_EQ(rt.world.solver.cg_tolerance, 0.01);
  EXPECT_EQ(rt.world.solver.rotation_iterations, f6.world.solver.rotation_iterations);  // the base's, kept
  ASSERT_EQ(rt.bodies.size(), f6.bodies.size());
  EXPECT_EQ(rt.bodies[0].mesh.T.rows(), f6.bodies[0].mesh.T.rows());
  EXPECT_EQ(rt.normalized.count("extends"), 0u);  // run.json's scene_document stands alone
  const auto dir = testutil::temp_dir("extends");
  const std::string fig4 = kScenes + "fig4_two_tumours.json";
  // A chain of two, and null deleting a key (the probe-less fig4 gains none; its description goes).
  testutil::write(dir / "a.json", R"({"extends": ")" + fig4 + R"(", "description": null, "simulation": {"dt": 0.002}})");
  testutil::write(dir / "b.json", R"({"extends": "a.json", "name": "b"})");
  const Scene b = load_scene((dir / "b.json").string());
  EXPECT_EQ(b.name, "b");
  EXPECT_DOUBLE_EQ(b.world.dt, 0.002);
  EXPECT_EQ(b.description, "");
  EXPECT_EQ(b.bodies.size(), 2u);
  testutil::write(dir / "loop1.json", R"({"extends": "loop2.json"})");
  testutil::write(dir / "loop2.json", R"({"extends": "loop1.json"})");
  testutil::write(dir / "missing.json", R"({"extends": "nowhere.json"})");
  testutil::write(dir / "number.json", R"({"extends": 3})");
  testutil::write(dir / "array.json", R"({"extends": "list.json"})");
  testutil::write(dir / "list.json", "[1, 2]");
  for (const auto& c : std::vector<std::pair<std::string, std::string>>{
           {"loop1.json", "/extends: expected at most 8 scenes extending each other (a cycle?)"},
           {"missing.json", "missing.json: /extends: " + (dir / "nowhere.json").string() + ": expected an existing file"},
           {"number.json", "number.json: /extends: expected the file name of the scene this one changes"},
           {"array.json", "list.json: expected the scene to be a JSON object, found an array"}}) {
    const std::string &file = c.first, &expect = c.second;  // not a structured binding: clang 14 cannot capture one
    const std::string e = testutil::error_of([&] { load_scene((dir / file).string()); });
    EXPECT_NE(e.find(expect), std::string::npos) << file << ": " << e;
    EXPECT_EQ(e.find('\n'), std::string::npos) << e;
  }
  std::filesystem::remove_all(dir);
}
