// Frame snapshot: the one-way hand-off from sim/ to render/ (no GL in here).
// In: a World after a step and that step's report. Out: a self-contained copy of what a frame
// shows: current positions, boundary faces, the red/blue/border sets, response forces, the probe.
#pragma once
#include <memory>

#include "sim/world.hpp"

namespace sim {

struct BodySnapshot {
  std::string name;
  MatX3 x;                              // #V×3 current positions
  std::shared_ptr<const MatX3i> faces;  // boundary triangles (shared, immutable)
  std::vector<int> colliding, border, stage4;
  MatX3 force;  // #V×3 response forces (N)
};

struct FrameSnapshot {
  double t = 0;
  int step = 0;
  std::vector<BodySnapshot> bodies;
  bool has_probe = false;
  Vec3 probe_center = Vec3::Zero();
  double probe_radius = 0;
  Vec3 probe_force = Vec3::Zero();
  int n_colliding = 0, n_border = 0, n_stage4 = 0;
};

FrameSnapshot make_snapshot(const World& w, const StepReport& last);

}  // namespace sim
