// sim/snapshot.hpp: a frame's snapshot is what the World had after the step (positions, the red,
// border and blue sets, forces, the probe), a copy that later steps do not change, with the sets
// the renderer colours kept apart (blue stage-4 points are never colliding, border ⊆ colliding).
#include <gtest/gtest.h>

#include <algorithm>
#include <set>

#include "sim/io/scene.hpp"
#include "sim/snapshot.hpp"

using namespace sim;

TEST(Snapshot, CopiesTheStepsStateAndSetsAndKeepsThemThroughLaterSteps) {
  const Scene sc = load_scene(std::string(SOFTCONTACT_SOURCE_DIR) + "/scenes/fig6_kidney_probe.json");
  World w = build_world(sc);
  StepReport r;
  int k = 0;
  for (; k < 1000 && !(r.n_colliding > 0 && r.n_stage4 > 0); ++k) r = w.step();
  ASSERT_GT(r.n_colliding, 0) << "the probe never touched in 1000 steps";
  ASSERT_GT(r.n_stage4, 0);
  const FrameSnapshot s = make_snapshot(w, r);
  EXPECT_EQ(s.step, k);
  EXPECT_EQ(s.t, w.time());
  ASSERT_EQ(s.bodies.size(), w.bodies().size());
  ASSERT_TRUE(s.has_probe);
  EXPECT_EQ(s.probe_center, w.probe_position());
  EXPECT_EQ(s.probe_radius, w.probe().radius);
  EXPECT_EQ(s.probe_force, r.probe_force);
  int n_col = 0, n_border = 0, n_blue = 0;
  for (size_t b = 0; b < s.bodies.size(); ++b) {
    const BodySnapshot& bs = s.bodies[b];
    const Body& B = *w.bodies()[b];
    EXPECT_EQ(bs.name, B.cfg.name);
    EXPECT_TRUE(bs.x == B.state.x);
    EXPECT_TRUE(bs.x.allFinite());
    EXPECT_TRUE(bs.force == w.contact(b).response);
    EXPECT_EQ(bs.faces.get(), B.faces.get());  // shared, immutable
    EXPECT_EQ(bs.colliding, w.contact(b).colliding);
    EXPECT_EQ(bs.border, w.contact(b).border);
    EXPECT_EQ(bs.stage4, w.contact(b).stage4);
    const std::set<int> red(bs.colliding.begin(), bs.colliding.end());
    for (int v : bs.stage4) EXPECT_EQ(red.count(v), 0u) << bs.name << ": vertex " << v << " is red and blue";
    for (int v : bs.border) EXPECT_EQ(red.count(v), 1u) << bs.name << ": border vertex " << v << " is not colliding";
    for (const auto* set : {&bs.colliding, &bs.border, &bs.stage4})
      for (int v : *set) ASSERT_TRUE(v >= 0 && v < bs.x.rows()) << bs.name;
    n_col += static_cast<int>(bs.colliding.size());
    n_border += static_cast<int>(bs.border.size());
    n_blue += static_cast<int>(bs.stage4.size());
  }
  EXPECT_EQ(n_col, s.n_colliding);
  EXPECT_EQ(n_border, s.n_border);
  EXPECT_EQ(n_blue, s.n_stage4);
  // A copy: the world moves on, the snapshot does not.
  const FrameSnapshot kept = s;
  for (int i = 0; i < 20; ++i) w.step();
  bool moved = false;
  for (size_t b = 0; b < s.bodies.size(); ++b) moved |= !(w.bodies()[b]->state.x == kept.bodies[b].x);
  ASSERT_TRUE(moved) << "no body moved in 20 steps";
  for (size_t b = 0; b < s.bodies.size(); ++b) {
    EXPECT_TRUE(s.bodies[b].x == kept.bodies[b].x);
    EXPECT_EQ(s.bodies[b].stage4, kept.bodies[b].stage4);
    EXPECT_EQ(s.bodies[b].colliding, kept.bodies[b].colliding);
  }
}
