#include "sim/snapshot.hpp"

namespace sim {

FrameSnapshot make_snapshot(const World& w, const StepReport& r) {
  FrameSnapshot s;
  s.t = w.time();
  s.step = w.steps();
  for (size_t i = 0; i < w.bodies().size(); ++i) {
    const auto& b = w.bodies()[i];
    const BodyContact& c = w.contact(i);
    BodySnapshot bs;
    bs.name = b->cfg.name;
    bs.x = b->state.x;
    bs.faces = b->faces;
    bs.colliding = c.colliding;
    bs.border = c.border;
    bs.stage4 = c.stage4;
    bs.force = c.response;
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
