#include "sim/snapshot.hpp"

namespace sim {

FrameSnapshot make_snapshot(const World& w, const StepReport& r) {
  FrameSnapshot s;
  s.t = w.time();
  s.step = w.steps();
  for (auto& b : w.bodies()) {
    BodySnapshot bs;
    bs.name = b->cfg.name;
    bs.x = b->state.x;
    bs.faces = b->faces;
    bs.colliding = b->contact.colliding;
    bs.border = b->contact.border;
    bs.stage4 = b->contact.stage4;
    bs.force = b->contact.response;
    s.bodies.push_back(std::move(bs));
  }
  s.has_probe = w.has_probe();
  if (s.has_probe) {
    s.probe_center = w.probe_position();
    s.probe_radius = w.probe().radius;
  }
  s.probe_force = r.probe_force;
  s.n_colliding = r.n_colliding;
  s.n_border = r.n_border;
  s.n_stage4 = r.n_stage4;
  return s;
}

}  // namespace sim
