// World two-way attachments: the target carries the attached body's weight, feels its forces a
// step later, conserves momentum with the load in transit, and refuses what it cannot do.
#include <gtest/gtest.h>

#include <cmath>

#include "sim/mesh/mesher.hpp"
#include "sim/world.hpp"
#include "world_test_util.hpp"

using namespace sim;
using namespace sim::test;

namespace {
// A 2 × 2 × 1 cm block (E = 5 kPa, its base held if asked) with a 4 mm ball sunk halfway into the
// middle of its top; the ball's vertices inside the block are attached to it, one way or two way.
// Solved to `tol` (500 iterations at most): the conservation tests' solver.
WorldConfig tight(double tol) {
  WorldConfig cfg;
  cfg.solver.cg_tolerance = tol;
  cfg.solver.cg_max_iterations = 500;
  return cfg;
}
struct BlockAndBump {
  int block = -1, bump = -1;
  double attached_mass = 0, free_mass = 0;
};
BlockAndBump block_and_bump(World& w, bool two_way, bool hold_base, double alpha, double bump_e = 5e3) {
  BlockAndBump r;
  BodyConfig blk;
  blk.name = "block";
  blk.mesh = grid_box(Vec3(-0.01, -0.01, -0.005), Vec3(0.01, 0.01, 0.005), 8, 8, 4);
  blk.material.young_modulus = 5e3;
  blk.material.rayleigh_alpha = alpha;
  if (hold_base) {
    blk.fixed.assign(blk.mesh.V.rows(), 0);
    for (int i = 0; i < blk.mesh.V.rows(); ++i) blk.fixed[i] = blk.mesh.V(i, 2) < -0.0049;
  }
  r.block = w.add_body(blk);
  BodyConfig bump = sphere_body("bump", 0.004, 0.0015, Vec3(0, 0, 0.005));
  bump.material.rayleigh_alpha = alpha;
  bump.material.young_modulus = bump_e;
  std::vector<int> inside;
  for (int i = 0; i < bump.mesh.V.rows(); ++i)
    if (bump.mesh.V(i, 2) <= 0.005) inside.push_back(i);
  const Body& B = *w.bodies()[r.block];
  bump.attachments = embed_points(B.state.x, B.cfg.mesh.T, inside, bump.mesh.V);
  bump.attach_to = r.block;
  bump.attach_two_way = two_way;
  r.bump = w.add_body(bump);
  const Body& U = *w.bodies()[r.bump];
  for (int i = 0; i < U.num_vertices(); ++i) (U.cfg.fixed[i] ? r.attached_mass : r.free_mass) += U.rest.mass[i];
  return r;
}
}  // namespace

// A two-way attachment hands the attached body's weight to its target: at rest under gravity the
// block's attachment load adds up to the weight of the ball's free vertices, the block carries the
// attached vertices' mass, and its top sinks further than when it carries nothing (one way).
TEST(World, TwoWayAttachmentCarriesTheAttachedBodysWeight) {
  double top_z[2] = {0, 0};
  for (bool two_way : {false, true}) {
    WorldConfig cfg = tight(1e-10);
    cfg.effects.gravity = true;
    World w(cfg);
    const BlockAndBump bb = block_and_bump(w, two_way, true, 30);
    const double own_mass = compute_rest_data(w.bodies()[bb.block]->cfg.mesh, Material{}.density).mass.sum();
    for (int k = 0; k < 1500; ++k) w.step();
    const Body& blk = *w.bodies()[bb.block];
    EXPECT_LT(blk.state.v.rowwise().norm().maxCoeff(), 1e-7) << "not at rest";
    int top = 0;  // the block's vertex at the middle of its top, under the ball
    for (int i = 0; i < blk.num_vertices(); ++i)
      if ((row3(blk.cfg.mesh.V, i) - Vec3(0, 0, 0.005)).norm() < (row3(blk.cfg.mesh.V, top) - Vec3(0, 0, 0.005)).norm())
        top = i;
    top_z[two_way] = blk.state.x(top, 2);
    if (!two_way) {
      EXPECT_EQ(blk.attach.load.size(), 0);
      EXPECT_NEAR(blk.derived.total_mass, own_mass, 1e-12 * own_mass);
      continue;
    }
    const Vec3 load = blk.attach.load.colwise().sum().transpose();
    const Vec3 weight = bb.free_mass * cfg.effects.g;
    std::printf("two-way: load on the block %.9g N, weight of the ball's free part %.9g N\n", load.z(), weight.z());
    EXPECT_LT((load - weight).norm(), 1e-6 * weight.norm());
    EXPECT_NEAR(blk.derived.total_mass, own_mass + bb.attached_mass, 1e-12 * own_mass);
    EXPECT_NEAR(blk.rest.mass.sum(), own_mass + bb.attached_mass, 1e-12 * own_mass);  // spread over its vertices
  }
  std::printf("the block's top under the ball: z = %.6f mm one way, %.6f mm two way\n", 1e3 * top_z[0], 1e3 * top_z[1]);
  EXPECT_LT(top_z[1], top_z[0] - 1e-5);
}

TEST(World, TwoWayAttachmentNeedsAttachmentsAndTheCorotationalModel) {
  World w(WorldConfig{});
  BodyConfig lone = sphere_body("lone", 0.004, 0.0015, Vec3::Zero());
  lone.attach_two_way = true;
  EXPECT_THROW(w.add_body(lone), InputError);
  World w2(WorldConfig{});
  BodyConfig blk;
  blk.name = "block";
  blk.mesh = grid_box(Vec3(-0.01, -0.01, -0.005), Vec3(0.01, 0.01, 0.005), 4, 4, 2);
  const int block = w2.add_body(blk);
  BodyConfig bump = sphere_body("bump", 0.004, 0.0015, Vec3(0, 0, 0.005));
  bump.model = "xpbd";
  const Body& B = *w2.bodies()[block];
  bump.attachments = embed_points(B.state.x, B.cfg.mesh.T, {0}, bump.mesh.V);
  bump.attach_to = block;
  bump.attach_two_way = true;
  EXPECT_THROW(w2.add_body(bump), InputError);
}

// The hand-over a step late is explicit: a very stiff attached body on a soft target's light
// vertices is beyond its stability limit at Δt = 1 ms. That ends with the divergence guard's one
// clear error naming the two-way attachment — never a NaN in the state — while a smaller Δt or a
// one-way attachment runs.
TEST(World, TooStiffTwoWayAttachmentStopsWithAClearError) {
  auto run = [](bool two_way, double dt, double e, std::string& error) {
    WorldConfig cfg;
    cfg.dt = dt;
    cfg.effects.gravity = true;
    World w(cfg);
    block_and_bump(w, two_way, true, 0.5, e);
    for (int k = 0; k < static_cast<int>(0.2 / dt); ++k) {
      try {
        w.step();
      } catch (const NumericalError& err) {
        error = err.what();
        return false;
      }
      for (auto& b : w.bodies()) EXPECT_TRUE(b->state.x.allFinite() && b->state.v.allFinite());
    }
    return true;
  };
  // The ball 40× stiffer than the block (200 against 5 kPa); at 10× (50 kPa) all three run.
  std::string err;
  EXPECT_FALSE(run(true, 1e-3, 2e5, err));
  EXPECT_NE(err.find("diverged"), std::string::npos) << err;
  EXPECT_NE(err.find("two-way attachment"), std::string::npos) << err;
  EXPECT_EQ(err.find('\n'), std::string::npos) << err;
  EXPECT_TRUE(run(true, 2.5e-4, 2e5, err)) << err;
  EXPECT_TRUE(run(false, 1e-3, 2e5, err)) << err;
  EXPECT_TRUE(run(true, 1e-3, 5e4, err)) << err;
}

// Momentum through a two-way attachment: a free block (nothing held, no gravity, no damping) with
// the ball attached, the ball pressed by the probe. The target feels the attached body's forces one
// step later, so what is conserved is the two bodies' momentum (each vertex with its own mass; the
// attached ones move with the block, which carries their mass) plus the load in transit (Δt · the
// block's next load), less the impulse the probe gave: 0 from the start, to the solver's tolerance.
TEST(World, TwoWayAttachmentConservesMomentumWithTheLoadInTransit) {
  WorldConfig cfg = tight(1e-12);
  cfg.effects.damping = false;
  World w(cfg);
  const BlockAndBump bb = block_and_bump(w, true, false, 0);
  Probe p;
  p.radius = 0.003;
  p.path = ProbePath({{0, Vec3(0.001, 0, 0.0115)}, {0.05, Vec3(0.001, 0, 0.0075)}}, Interp::Linear, false);
  w.set_probe(p);
  w.add_pair(bb.bump, kProbe);
  const double h = cfg.dt;
  const Eigen::VectorXd own = compute_rest_data(w.bodies()[bb.block]->cfg.mesh, Material{}.density).mass;
  Vec3 impulse = Vec3::Zero();
  double pmax = 0, worst = 0;
  for (int k = 0; k < 80; ++k) {
    w.step();
    const Body& blk = *w.bodies()[bb.block];
    const Body& bump = *w.bodies()[bb.bump];
    impulse += h * w.contact(bb.bump).response.colwise().sum().transpose();
    Vec3 P = Vec3::Zero();
    for (int i = 0; i < blk.num_vertices(); ++i) P += own[i] * row3(blk.state.v, i);
    for (int i = 0; i < bump.num_vertices(); ++i) P += bump.rest.mass[i] * row3(bump.state.v, i);
    pmax = std::max(pmax, P.norm());
    worst = std::max(worst, (P + h * Vec3(blk.attach.load.colwise().sum().transpose()) - impulse).norm());
  }
  std::printf(
      "momentum with the load in transit, less the probe's impulse: worst %.3g (largest momentum %.3g kg m/s)\n", worst,
      pmax);
  EXPECT_GT(pmax, 1e-7);  // the probe did push
  EXPECT_LT(worst, 1e-8 * pmax);
}
