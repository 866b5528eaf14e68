// World with threads: independent bodies side by side and every parallel loop of a body give
// bitwise the state of one thread.
#include <gtest/gtest.h>

#include "sim/io/scene.hpp"
#include "sim/world.hpp"

using namespace sim;

// Several bodies: fig4's two tumours step side by side with 2 threads; fig6's kidney (set
// vibrating, so that it and the tumours it carries are integrated from the first step) steps
// alone on both threads, then its two attached tumours side by side.
// fig6 also with both tumours attached two way: they step side by side and each hands its load
// to the kidney, summed serially after the levels.
TEST(World, SideBySideBodiesGiveBitwiseTheSameStateAsOneThread) {
  struct Case {
    const char* scene;
    int steps;
    bool two_way;
  };
  std::vector<uint64_t> hashes;
  for (const Case& c : {Case{"fig4_two_tumours.json", 200, false}, Case{"fig6_kidney_probe.json", 60, false},
                        Case{"fig6_kidney_probe.json", 60, true}}) {
    // Named members, not a structured binding: Clang 14 cannot capture one in the lambda.
    const char* scene = c.scene;
    const int steps = c.steps;
    const bool two_way = c.two_way;
    auto run = [&](int threads) {
      std::vector<std::string> sets = {"/simulation/solver/threads=" + std::to_string(threads)};
      if (two_way) sets.insert(sets.end(), {"/bodies/1/attach/two_way=true", "/bodies/2/attach/two_way=true"});
      World w = build_world(load_scene(std::string(SOFTCONTACT_SOURCE_DIR) + "/scenes/" + scene, sets));
      if (w.bodies().size() == 3) {
        Body& kidney = w.body(0);
        for (int i = 0; i < kidney.num_vertices(); ++i)
          kidney.state.v(i, 2) = 0.02 * std::sin(300.0 * kidney.state.x(i, 0));
        kidney.sleep.asleep = false;
      }
      int stepped = 0;
      for (int k = 0; k < steps; ++k) stepped += w.step().bodies_integrated;
      EXPECT_GE(stepped, static_cast<int>(w.bodies().size()) * steps)
          << scene << ": the bodies were not all integrated";
      return w.state_hash();
    };
    const uint64_t one = run(1);
    EXPECT_EQ(run(2), one) << scene << (two_way ? " (two-way)" : "");
    hashes.push_back(one);
  }
  EXPECT_NE(hashes[2], hashes[1]) << "the two-way hand-over changed nothing";
}

TEST(World, TwoThreadsGiveBitwiseTheSameStateAsOne) {
  // The Hertz block (3072 tets, ~800 vertices: the rotation phase and every CG row loop split in
  // two) pressed by the probe for 400 steps.
  // Both preconditioners: block Jacobi's matrix-vector products split across the threads too.
  for (const char* pc : {"ssor", "block_jacobi"}) {
    auto run = [pc](int threads) {
      World w =
          build_world(load_scene(std::string(SOFTCONTACT_SOURCE_DIR) + "/scenes/hertz_indentation.json",
                                 {"/bodies/0/mesh/h=0.005", "/simulation/solver/threads=" + std::to_string(threads),
                                  std::string("/simulation/solver/preconditioner=") + pc}));
      double f = 0;
      for (int k = 0; k < 400; ++k) f = std::max(f, w.step().probe_force.norm());
      EXPECT_GT(f, 0.0);
      return w.state_hash();
    };
    const uint64_t one = run(1);
    EXPECT_EQ(run(2), one) << pc;
    EXPECT_EQ(run(3), one) << pc;
  }
}
