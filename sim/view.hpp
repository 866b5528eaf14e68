// How a frame is drawn, as plain data (sim/ has no GL): the scene's "render" block reads into these,
// and render/'s options extend them, so each setting is described once.
#pragma once
#include "sim/base/types.hpp"

namespace sim {

struct Camera {
  Vec3 position = Vec3(0, -0.3, 0.2);  // m
  Vec3 target = Vec3::Zero();          // m
  Vec3 up = Vec3::UnitZ();
  double fov_deg = 35;  // vertical field of view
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
};

}  // namespace sim
