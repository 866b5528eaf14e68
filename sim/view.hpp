// How a frame is drawn, as plain data (sim/ has no GL): the scene's "render" block reads into these,
// and render/'s options extend them, so each setting is described once.
#pragma once
#include <vector>

#include "sim/base/types.hpp"

namespace sim {

struct Camera {
  Vec3 position = Vec3(0, -0.3, 0.2);  // m
  Vec3 target = Vec3::Zero();          // m
  Vec3 up = Vec3::UnitZ();
  double fov_deg = 35;  // vertical field of view
};

// A body's look, from its scene entry ("color", "opacity").
struct BodyLook {
  bool has_color = false;  // false: a default by name (render::default_body_color)
  Vec3 color = Vec3::Zero();  // linear RGB, 0–1
  double opacity = 1;         // 1 opaque; below 1 drawn translucent (body–body contact behind it shows)
};

struct DrawOptions {
  int width = 1280, height = 720;  // px
  bool hud = true;
  double point_size = 7;       // px
  bool show_colliding = true;  // red
  bool show_stage4 = true;     // blue
  bool show_border = false;    // green
  bool wireframe = false;      // boundary edges over the surface
  bool force_arrows = false;
  double force_arrow_scale = 0.02;  // m per N
  // Without a fixed camera: the frame-all camera's direction (from the target toward the eye).
  Vec3 view_dir = Vec3(0.35, -1.0, 0.75);
  double probe_opacity = 0.45;      // the probe drawn translucent: the contact under it shows
  // Point sets hidden behind a surface are drawn too, smaller and outlined (they read as behind).
  bool show_hidden_points = true;
  std::vector<BodyLook> bodies;  // per body, in scene order (missing entries: defaults)
};

}  // namespace sim
