// Scene files: JSON → a validated Scene (world config, bodies in world space, probe, pairs,
// render settings) → a sim::World. In: a scene file and `--set /pointer=value` overrides.
// Out: a Scene whose `normalized` document holds every key with its default filled in (it
// round-trips: parsing it gives the same Scene). Invariants: nothing runs before the whole file
// validates; every error is one line "file: /json/pointer: expected …" thrown as InputError.
#pragma once
#include <nlohmann/json.hpp>
#include <optional>

#include "sim/io/json_reader.hpp"
#include "sim/view.hpp"
#include "sim/world.hpp"

namespace sim {

// The scene's render settings: how frames are drawn, how many, and from where.
struct RenderSpec : DrawOptions {
  double fps = 30;               // frames per simulated second
  int frames = 0;                // 0 = duration · fps
  std::optional<Camera> camera;  // none: frame all bodies and the probe
};

struct SceneNode {
  std::string name;
  int parent = -1;
  Eigen::Affine3d local = Eigen::Affine3d::Identity(), world = Eigen::Affine3d::Identity();
};

struct Scene {
  std::string file, name, description;
  nlohmann::json normalized;  // the validated document with every default filled in
  WorldConfig world;
  std::vector<BodyConfig> bodies;  // meshes in world space, fixed flags and attachments resolved
  std::vector<int> body_node;      // node of each body (-1: none)
  std::vector<SceneNode> nodes;
  std::vector<std::pair<int, int>> pairs;  // body indices; kProbe for the probe
  std::optional<Probe> probe;
  double duration = 1.0;  // s
  RenderSpec render;
  // Things worth a look that are not errors ("file: /pointer: …", e.g. a body a kilometre across:
  // a missing "units"); the library prints nothing, its caller shows them.
  std::vector<std::string> warnings;
  int steps() const { return std::max(1, static_cast<int>(std::llround(duration / world.dt))); }
  // render.frames, or enough frames to cover the duration: ⌈steps() / steps_per_frame()⌉, the
  // last one after what remains of the duration (a run steps to its end).
  int frames() const;
  // The steps of a rendered run: frames() · steps_per_frame() when render.frames is given (it
  // overrides the duration), else steps().
  int run_steps() const;
  // Simulation steps between two frames: round(1 / (fps · dt)), at least 1. The parser bounds
  // frames() · steps_per_frame() at 5e7, so the product fits an int.
  int steps_per_frame() const;
};

// Parses a scene document. `file` names it in errors; relative paths resolve against base_dir.
Scene parse_scene(const nlohmann::json& doc, const std::string& file, const std::string& base_dir);
// Reads, overrides and parses a scene file (errors carry the file and line for JSON syntax).
// A run.json ("format": kRunFormat) loads as the scene it recorded (scene_document, resolved
// against scene_dir), and, without overrides, each body's mesh must hash as the run's did.
Scene load_scene(const std::string& path, const std::vector<std::string>& overrides = {});
inline constexpr const char* kRunFormat = "softcontact-run";
std::string hash_hex(uint64_t h);  // 16 hex digits
// A scene file's JSON with the scene it "extends" merged under it: the base file (relative to this
// one; a chain of at most 8) patched by this file's keys as RFC 7386 merges (objects merge key by
// key, any other value replaces, null deletes). No "extends": the file's JSON as it is.
nlohmann::json scene_document(const std::string& text, const std::string& path);
// The same from the file's text (the fuzz target's entry): `path` names it and anchors relative paths.
Scene parse_scene_text(const std::string& text, const std::string& path,
                       const std::vector<std::string>& overrides = {});

// Caps every procedural mesh of later parses at max_tets (on top of the scene's own `max_tets`):
// an embedding application's or the fuzz target's bound on memory. Default 20 000 000.
void set_procedural_mesh_limit(long long max_tets);

// Builds the world of a scene, optionally with another response method (comparisons).
World build_world(const Scene& s, std::optional<Method> method = std::nullopt);

}  // namespace sim
