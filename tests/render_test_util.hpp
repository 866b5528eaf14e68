#pragma once
// Shared by the render tests: a frame worth drawing.
#include <string>

#include "sim/io/scene.hpp"
#include "sim/snapshot.hpp"

namespace testutil {
// fig4's two tumours after `steps` steps (pressed together by 150), as a frame snapshot.
inline sim::FrameSnapshot fig4_snapshot(const std::string& source_dir, int steps = 150) {
  const sim::Scene sc = sim::load_scene(source_dir + "/scenes/fig4_two_tumours.json");
  sim::World w = sim::build_world(sc);
  sim::StepReport r;
  for (int k = 0; k < steps; ++k) r = w.step();
  return sim::make_snapshot(w, r);
}
}  // namespace testutil
