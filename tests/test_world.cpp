#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iterator>

#include "app/analysis/metrics.hpp"
#include "sim/mesh/mesher.hpp"
#include "sim/io/scene.hpp"
#include "sim/world.hpp"
#include "world_test_util.hpp"

using namespace sim;
using namespace analysis;
using namespace sim::test;

namespace {
// A 1 cm ball (E = 5 kPa) held below z = −7 mm, pressed from above by a 5 mm probe moving down
// from z = 16 mm to z_end over `seconds`. Returns the ball's body index.
int pressed_ball(World& w, double z_end, double seconds) {
  BodyConfig bc = sphere_body("t", 0.01, 0.003, Vec3::Zero());
  bc.fixed.assign(bc.mesh.V.rows(), 0);
  for (int i = 0; i < bc.mesh.V.rows(); ++i) bc.fixed[i] = bc.mesh.V(i, 2) < -0.007;
  const int t = w.add_body(bc);
  Probe p;
  p.radius = 0.005;
  p.path = ProbePath({{0, Vec3(0, 0, 0.016)}, {seconds, Vec3(0, 0, z_end)}}, Interp::Linear, false);
  w.set_probe(p);
  w.add_pair(t, kProbe);
  return t;
}
Vec3 centroid(const Body& b) { return b.state.x.colwise().mean().transpose(); }
// One body of two 1 cm boxes (two components) overlapping by 3 mm; na: the first box's vertices.
BodyConfig two_box_body(int* na = nullptr) {
  TetMesh a = grid_box(Vec3(0, 0, 0), Vec3(0.01, 0.01, 0.01), 4, 4, 4);
  TetMesh b = grid_box(Vec3(0.007, 0.001, 0.0005), Vec3(0.017, 0.011, 0.0105), 4, 4, 4);
  BodyConfig bc;
  bc.name = "folded";
  bc.material.young_modulus = 5e3;
  bc.mesh.V.resize(a.V.rows() + b.V.rows(), 3);
  bc.mesh.V << a.V, b.V;
  bc.mesh.T.resize(a.T.rows() + b.T.rows(), 4);
  bc.mesh.T << a.T, (b.T.array() + int(a.V.rows())).matrix();
  if (na) *na = int(a.V.rows());
  return bc;
}
}  // namespace

TEST(World, TwoTumoursWithLargeInitialPenetrationSeparate) {
  for (Method m : {Method::Paper, Method::Intersected, Method::Linear, Method::Exponential}) {
    WorldConfig cfg;
    cfg.response.method = m;
    // The explicit baselines are stable only for k < 4·m/Δt² ≈ 56 N/m on these 14 mg vertices.
    cfg.response.stiffness = 40;
    World w(cfg);
    int a = w.add_body(sphere_body("a", 0.01, 0.0035, Vec3(-0.005, 0, 0)));
    int b = w.add_body(sphere_body("b", 0.01, 0.0035, Vec3(0.005, 0, 0)));
    w.add_pair(a, b);
    const double d0 = (centroid(w.body(b)) - centroid(w.body(a))).norm();
    StepReport first = w.step();
    EXPECT_GT(first.n_colliding, 0);
    if (m == Method::Paper) EXPECT_GT(first.n_stage4, 0);
    else EXPECT_EQ(first.n_stage4, 0);
    for (int s = 0; s < 400; ++s) {
      StepReport r = w.step();
      ASSERT_TRUE(w.body(a).state.x.allFinite());
      EXPECT_LT(r.conservation_error, 1e-12);
    }
    const double d1 = (centroid(w.body(b)) - centroid(w.body(a))).norm();
    EXPECT_GT(d1, d0 + 0.003) << method_name(m);
    // Separated, not blown apart: each body keeps about its rest size.
    for (int i : {a, b}) {
      const Aabb bb = bounds(w.body(i).state.x);
      EXPECT_LT((bb.hi - bb.lo).norm(), 1.5 * w.body(i).derived.rest_diag) << method_name(m);
    }
  }
}

TEST(World, ADivergingBaselineStopsWithAClearErrorNotNaNOrAHang) {
  // With 2 threads the two bodies step side by side: the error thrown on the worker must reach
  // the caller, and be the same one (the first in body order) as with 1 thread.
  std::string msg[2];
  for (int threads : {1, 2}) {
    WorldConfig cfg;
    cfg.response.method = Method::Linear;
    cfg.response.stiffness = 5000;  // far above 4·m/Δt²: the explicit penalty must blow up
    cfg.solver.threads = threads;
    World w(cfg);
    int a = w.add_body(sphere_body("a", 0.01, 0.0035, Vec3(-0.005, 0, 0)));
    int b = w.add_body(sphere_body("b", 0.01, 0.0035, Vec3(0.005, 0, 0)));
    w.add_pair(a, b);
    bool threw = false;
    try {
      for (int s = 0; s < 200; ++s) {
        w.step();
        ASSERT_TRUE(w.body(a).state.x.allFinite());
      }
    } catch (const NumericalError& e) {
      threw = true;
      msg[threads - 1] = e.what();
      EXPECT_NE(msg[threads - 1].find("diverged"), std::string::npos);
    }
    EXPECT_TRUE(threw) << threads << " threads";
  }
  EXPECT_EQ(msg[1], msg[0]);
}

TEST(World, ForcesOverAllBodiesAndTheProbeSumToZero) {
  WorldConfig cfg;
  World w(cfg);
  int a = w.add_body(sphere_body("a", 0.01, 0.0035, Vec3(-0.006, 0, 0)));
  int b = w.add_body(sphere_body("b", 0.01, 0.0035, Vec3(0.006, 0, 0)));
  Probe p;
  p.radius = 0.006;
  p.path = ProbePath({{0, Vec3(0, 0, 0.012)}, {1, Vec3(0, 0, 0.0)}}, Interp::Linear, false);
  w.set_probe(p);
  w.add_pair(a, b);
  w.add_pair(a, kProbe);
  w.add_pair(b, kProbe);
  bool probed = false;
  for (int s = 0; s < 200; ++s) {
    StepReport r = w.step();
    Vec3 sum = r.probe_force;
    double mag = r.probe_force.norm();
    for (size_t i = 0; i < w.bodies().size(); ++i) {
      sum += w.contact(i).response.colwise().sum().transpose();
      mag += w.contact(i).response.rowwise().norm().sum();
    }
    if (r.probe_force.norm() > 0) probed = true;
    EXPECT_LE(sum.norm(), 1e-12 * std::max(mag, 1e-300)) << "step " << s;
  }
  EXPECT_TRUE(probed);
}

TEST(World, ProbePushesAndFeelsTheReaction) {
  WorldConfig cfg;
  World w(cfg);
  const int t = pressed_ball(w, 0.011, 0.2);
  StepReport r;
  for (int s = 0; s < 300; ++s) r = w.step();
  EXPECT_GT(r.probe_force.z(), 0);  // the tissue pushes the probe back up
  EXPECT_GT(r.n_colliding, 0);
  // The residual penetration stays well below the 4 mm of indentation (the bare-mass approach
  // term keeps the press free of chatter — sim/METHOD.md).
  EXPECT_LT(r.max_depth, 0.0015);
  EXPECT_FALSE(w.contact(t).stage4.empty());
}

// The step's integrate time split by the model's phases: summed over the integrated bodies, and,
// with the bodies stepped one after another, inside integrate's wall time.
TEST(World, StepReportsIntegratePhasesWithinIntegrate) {
  WorldConfig cfg;
  World w(cfg);
  pressed_ball(w, 0.012, 0.1);
  StageTimes sum;
  int integrated = 0;
  for (int s = 0; s < 100; ++s) {
    const StepReport r = w.step();
    const PhaseTimes& m = r.ms.model;
    EXPECT_LE(m.rotate + m.assemble + m.solve, r.ms.integrate) << "step " << s;
    integrated += r.bodies_integrated;
    sum += r.ms;
  }
  ASSERT_GT(integrated, 0);  // the probe reached the ball
  EXPECT_GT(sum.model.rotate, 0);
  EXPECT_GT(sum.model.assemble, 0);
  EXPECT_GT(sum.model.solve, 0);
}

// fig4's two tumours come to rest pressed together: the same colliding points every step, the
// bodies at rest and CG warm-starting from the settled state. (With the approach momentum at the
// effective mass a point per tumour would join and leave the colliding set on alternate steps;
// sim/METHOD.md.)
TEST(World, Fig4RestingBodyContactSettles) {
  const Scene sc = load_scene(std::string(SOFTCONTACT_SOURCE_DIR) + "/scenes/fig4_two_tumours.json", {});
  World w = build_world(sc);
  std::vector<int> counts;
  double vmax = 0;
  long iterations = 0;
  for (int s = 1; s <= 600; ++s) {
    const StepReport r = w.step();
    if (s > 560) {
      counts.push_back(r.n_colliding);
      iterations += r.solver_iterations;
      for (auto& b : w.bodies()) vmax = std::max(vmax, b->state.v.rowwise().norm().maxCoeff());
    }
  }
  EXPECT_GT(counts.front(), 0);                         // still in contact
  for (int c : counts) EXPECT_EQ(c, counts.front());    // the same colliding points every step
  EXPECT_LT(vmax, 1e-3);                                // at rest: < 1 mm/s
  EXPECT_LT(double(iterations) / counts.size(), 10.0);  // CG warm-starts from a settled state
}

// fig5 with the eq. 2 friction at λ = 1 (λ_iλ_j = 1 N·s/m: the friction cap binds). With the cap
// at the bare mass it is as smooth as at the scene's λ = 0.1 (sim/METHOD.md, eq. 2); at the
// effective mass it would chatter.
TEST(World, Fig5ForceSmoothWithFrictionOne) {
  const Scene sc = load_scene(std::string(SOFTCONTACT_SOURCE_DIR) + "/scenes/fig5_force_continuity.json",
                              {"/bodies/0/material/friction=1", "/probe/friction=1"});
  World w = build_world(sc);
  std::vector<Vec3> f;
  for (int s = 0; s < sc.steps(); ++s) f.push_back(w.step().probe_force);
  const Continuity c = force_continuity(f);  // the metric compare writes (vector jumps)
  std::printf("fig5, friction 1: RMS jump / mean %.4f, mean |F| %.4f N\n", c.rms_jump / c.mean_force, c.mean_force);
  EXPECT_GT(c.mean_force, 0.01);  // in contact for most of the run
  EXPECT_LT(c.rms_jump / c.mean_force, 0.05) << "RMS jump / mean";
}

// Stage 3's share ramp (response.share_ramp): on fig5 as printed, grazing points join and leave
// the colliding set every few steps, each time moving a share of the contact force with them.
// Ramped in over 0.1 of the mean edge, far fewer set changes and a smoother feedback force.
TEST(World, Fig5ShareRampCalmsTheCollidingSetAndTheForce) {
  struct Out {
    long changes = 0;
    double rms_over_mean = 0, mean = 0;
  };
  auto run = [](const char* ramp) {
    const Scene sc = load_scene(std::string(SOFTCONTACT_SOURCE_DIR) + "/scenes/fig5_force_continuity.json",
                                {std::string("/simulation/response/share_ramp=") + ramp});
    World w = build_world(sc);
    std::vector<Vec3> f;
    std::vector<int> last, diff;
    Out o;
    for (int s = 0; s < sc.steps(); ++s) {
      f.push_back(w.step().probe_force);
      const std::vector<int>& now = w.contact(0).colliding;
      diff.clear();
      std::set_symmetric_difference(last.begin(), last.end(), now.begin(), now.end(), std::back_inserter(diff));
      o.changes += static_cast<long>(diff.size());
      last = now;
    }
    const Continuity c = force_continuity(f);
    o.rms_over_mean = c.rms_jump / c.mean_force;
    o.mean = c.mean_force;
    return o;
  };
  const Out printed = run("0"), ramped = run("0.1");
  std::printf("fig5 set changes %ld -> %ld, RMS jump / mean %.4f -> %.4f, mean |F| %.4f -> %.4f N\n", printed.changes,
              ramped.changes, printed.rms_over_mean, ramped.rms_over_mean, printed.mean, ramped.mean);
  EXPECT_LT(2 * ramped.changes, printed.changes);
  EXPECT_LT(ramped.rms_over_mean, 0.85 * printed.rms_over_mean);
  EXPECT_NEAR(ramped.mean, printed.mean, 0.05 * printed.mean);  // the same contact, pressed as hard
}

TEST(World, OnlyDeclaredPairsCollide) {
  WorldConfig cfg;
  World w(cfg);
  w.add_body(sphere_body("a", 0.01, 0.004, Vec3(-0.005, 0, 0)));
  w.add_body(sphere_body("b", 0.01, 0.004, Vec3(0.005, 0, 0)));
  StepReport r = w.step();
  EXPECT_EQ(r.n_colliding, 0);
  EXPECT_EQ(r.bodies_integrated, 0);  // nothing touches them, no gravity: nothing to integrate
  EXPECT_THROW(w.add_pair(0, 7), InputError);
  EXPECT_THROW(w.add_pair(-3, 0), InputError);
  EXPECT_THROW(w.add_pair(0, kProbe), InputError);  // no probe defined
}

TEST(World, GravityOffRestBodyStaysPutToTheLastBit) {
  WorldConfig cfg;
  cfg.effects.gravity = false;
  World w(cfg);
  int a = w.add_body(sphere_body("a", 0.01, 0.004, Vec3::Zero()));
  const MatX3 x0 = w.body(a).state.x;
  for (int s = 0; s < 50; ++s) w.step();
  EXPECT_TRUE((w.body(a).state.x.array() == x0.array()).all());
}

TEST(World, MomentumConservedWithoutDampingFixedVerticesOrGravity) {
  WorldConfig cfg;
  cfg.effects.damping = false;
  cfg.effects.friction = true;
  cfg.solver.cg_tolerance = 1e-12;
  cfg.solver.cg_max_iterations = 500;
  World w(cfg);
  int a = w.add_body(sphere_body("a", 0.01, 0.0035, Vec3(-0.006, 0, 0)));
  int b = w.add_body(sphere_body("b", 0.01, 0.0035, Vec3(0.006, 0.002, 0)));
  w.add_pair(a, b);
  double pmax = 0, drift = 0;
  for (int s = 0; s < 100; ++s) {
    w.step();
    for (auto& body : w.bodies())
      for (int i = 0; i < body->num_vertices(); ++i)
        pmax = std::max(pmax, body->rest.mass[i] * body->state.v.row(i).norm());
    drift = std::max(drift, momentum(w).norm());
  }
  EXPECT_GT(pmax, 0);
  EXPECT_LT(drift, 1e-9 * pmax * (w.body(a).num_vertices() + w.body(b).num_vertices()));
}

TEST(World, DeterministicStateHash) {
  auto run = [] {
    WorldConfig cfg;
    World w(cfg);
    int a = w.add_body(sphere_body("a", 0.01, 0.0035, Vec3(-0.005, 0, 0)));
    int b = w.add_body(sphere_body("b", 0.01, 0.0035, Vec3(0.005, 0, 0)));
    w.add_pair(a, b);
    for (int s = 0; s < 50; ++s) w.step();
    return w.state_hash();
  };
  EXPECT_EQ(run(), run());
}

TEST(World, SelfCollisionPushesTwoPartsOfOneBodyApartAndConservesForce) {
  // One body of two boxes (two components) overlapping by 3 mm: only a self pair can see it.
  int na = 0;
  const BodyConfig bc = two_box_body(&na);
  auto gap = [&](const World& w) {  // centroid distance of the two parts along x
    const MatX3& X = w.bodies()[0]->state.x;
    return X.bottomRows(X.rows() - na).col(0).mean() - X.topRows(na).col(0).mean();
  };
  for (bool self : {false, true}) {
    World w{WorldConfig{}};
    w.add_body(bc);
    if (self) w.add_pair(0, 0);
    const double g0 = gap(w);
    int contacts = 0, late = 0;
    // The two free parts leave at the velocity that removes the overlap in depth_steps steps
    // (≈ 1 m/s each here) and nothing slows them, so the run stops once they are clear.
    for (int s = 0; s < 40; ++s) {
      StepReport r = w.step();
      contacts += r.n_self;
      if (s >= 20) late += r.n_self;
      const MatX3& F = w.contact(0).response;
      ASSERT_TRUE(w.bodies()[0]->state.x.allFinite());
      EXPECT_LE(F.colwise().sum().norm(), 1e-12 * std::max(F.rowwise().norm().sum(), 1e-300));
      EXPECT_LT(r.conservation_error, 1e-12);
    }
    if (!self) {
      EXPECT_EQ(contacts, 0);
      EXPECT_EQ(gap(w), g0);  // nothing declared, nothing happens
    } else {
      EXPECT_GT(contacts, 0);
      EXPECT_EQ(late, 0);             // clear of each other
      EXPECT_GT(gap(w), g0 + 0.003);  // pushed more than the 3 mm overlap apart
    }
  }
}

TEST(World, SelfCollisionReportsNothingForABodyPressedHardByTheProbe) {
  // No false positives: a block indented by a third of its height under the probe.
  WorldConfig cfg;
  World w(cfg);
  BodyConfig b;
  b.name = "block";
  b.mesh = grid_box(Vec3(-0.02, -0.02, -0.02), Vec3(0.02, 0.02, 0.0), 10, 10, 5);
  b.material.young_modulus = 5e3;
  b.fixed.assign(b.mesh.V.rows(), 0);
  for (int i = 0; i < b.mesh.V.rows(); ++i) b.fixed[i] = b.mesh.V(i, 2) < -0.0199;
  const int id = w.add_body(b);
  Probe p;
  p.radius = 0.008;
  p.path = ProbePath({{0, Vec3(0, 0, 0.008)}, {0.3, Vec3(0, 0, -0.006)}}, Interp::Linear, false);
  w.set_probe(p);
  w.add_pair(id, kProbe);
  w.add_pair(id, id);
  int self = 0, probe = 0;
  for (int s = 0; s < 400; ++s) {
    StepReport r = w.step();
    self += r.n_self;
    probe += r.n_colliding;
  }
  EXPECT_GT(probe, 0);
  EXPECT_EQ(self, 0);
  EXPECT_LT(w.bodies()[0]->state.x.col(2).minCoeff(), 0.0);
}

TEST(World, HapticFeedbackEqualsTheStepsProbeForceAndChangesNothing) {
  // fig5: one tumour and the probe. Before each step, the haptic evaluation at the step's end time
  // sees the same state and probe position as the step's stage 2; stages 3–4 conserve the total,
  // so the two forces agree to round-off. It must not change the state (same hash as a run without it).
  const Scene s = load_scene(std::string(SOFTCONTACT_SOURCE_DIR) + "/scenes/fig5_force_continuity.json");
  World w = build_world(s), plain = build_world(s);
  int in_contact = 0;
  for (int k = 0; k < 400; ++k) {
    const HapticSample mid = w.probe_feedback(w.time() + 0.5 * s.world.dt);  // between steps
    EXPECT_TRUE(mid.force.allFinite());
    const HapticSample hs = w.probe_feedback(w.time() + s.world.dt);
    const StepReport r = w.step();
    plain.step();
    EXPECT_EQ(hs.n_contacts, r.n_colliding) << "step " << k;
    EXPECT_LE((hs.force - r.probe_force).norm(), 1e-12 * (r.probe_force.norm() + 1e-12)) << "step " << k;
    in_contact += r.n_colliding > 0;
  }
  EXPECT_GT(in_contact, 100);
  EXPECT_EQ(w.state_hash(), plain.state_hash());
  World none = build_world(load_scene(std::string(SOFTCONTACT_SOURCE_DIR) + "/scenes/fig4_two_tumours.json"));
  EXPECT_EQ(none.probe_feedback(0.1).n_contacts, 0);  // no probe: nothing
}

TEST(World, ProbeCandidatesGiveTheSameContactsAsAFullPass) {
  // fig5: the probe presses into the tumour and slides across its top, so the candidate set is
  // rebuilt as it travels. Against a world that scans every vertex every step: the same contacts,
  // bitwise the same force (step and haptic), the same final state.
  Scene s = load_scene(std::string(SOFTCONTACT_SOURCE_DIR) + "/scenes/fig5_force_continuity.json");
  Scene full_scene = s;
  full_scene.world.probe_candidates = false;
  World w = build_world(s), full = build_world(full_scene);
  const int nv = w.bodies()[0]->num_vertices();
  int in_contact = 0, narrowed = 0;
  for (int k = 0; k < 1200; ++k) {
    const double th = w.time() + 0.5 * s.world.dt;
    const HapticSample hw = w.probe_feedback(th), hf = full.probe_feedback(th);
    ASSERT_EQ(hw.n_contacts, hf.n_contacts) << "step " << k;
    ASSERT_EQ(hw.force, hf.force) << "step " << k;
    const StepReport a = w.step(), b = full.step();
    ASSERT_EQ(a.n_colliding, b.n_colliding) << "step " << k;
    ASSERT_EQ(a.probe_force, b.probe_force) << "step " << k;
    in_contact += a.n_colliding > 0;
    const auto& pc = w.probe_candidates(0);
    narrowed += pc.valid && static_cast<int>(pc.verts.size()) < nv / 4;
  }
  EXPECT_GT(in_contact, 300);
  EXPECT_GT(narrowed, 1000);  // the candidates were in use, and far fewer than the body's vertices
  EXPECT_EQ(w.state_hash(), full.state_hash());
  // Moving vertices from outside (mutable body()) drops the candidates: a vertex put into the
  // probe is found in both worlds.
  const Vec3 c = w.probe_position();
  int far = 0;
  for (int i = 0; i < nv; ++i)
    if ((row3(w.bodies()[0]->state.x, i) - c).norm() > (row3(w.bodies()[0]->state.x, far) - c).norm()) far = i;
  for (World* x : {&w, &full}) x->body(0).state.x.row(far) = (c + Vec3(0, 0, 0.5 * s.probe->radius)).transpose();
  EXPECT_FALSE(w.probe_candidates(0).valid);
  const HapticSample hw = w.probe_feedback(w.time()), hf = full.probe_feedback(full.time());
  EXPECT_EQ(hw.n_contacts, hf.n_contacts);
  EXPECT_EQ(hw.force, hf.force);
  const StepReport a = w.step(), b = full.step();
  EXPECT_EQ(a.n_colliding, b.n_colliding);
  EXPECT_EQ(a.probe_force, b.probe_force);
  EXPECT_EQ(w.state_hash(), full.state_hash());
}

// Stage 4's N is the pressed body's own point count (the paper's "total number of points" of
// the object), not the scene's: a large second body elsewhere does not raise the budget.
TEST(World, Stage4BudgetUsesTheBodysOwnPointCount) {
  WorldConfig cfg;
  cfg.response.mu = 0.1;
  World w(cfg);
  const int ball = pressed_ball(w, 0.011, 0.1);
  w.add_body(sphere_body("far", 0.02, 0.003, Vec3(1, 0, 0)));
  const int n_ball = w.bodies()[ball]->num_vertices();
  ASSERT_GT(w.bodies()[1]->num_vertices(), 2 * n_ball);
  int checked = 0;
  for (int k = 0; k < 120; ++k) {
    const StepReport r = w.step();
    if (r.n_colliding == 0) continue;
    const long long budget = stage4_budget(cfg.response.mu, n_ball, r.n_colliding);
    EXPECT_EQ(r.n_stage4, budget) << "step " << k;
    ++checked;
  }
  EXPECT_GT(checked, 10);
}

// A probe driven from outside with its path's own position and derivative is the scripted run,
// bit for bit; without a new position it rests; bad drives are refused.
TEST(World, ADrivenProbeReproducesTheScriptedPathAndRestsWhenNotMoved) {
  const Scene sc = load_scene(std::string(SOFTCONTACT_SOURCE_DIR) + "/scenes/fig6_kidney_probe.json", {});
  World scripted = build_world(sc), driven = build_world(sc);
  const ProbePath& path = sc.probe->path;
  int contact = 0;
  for (int k = 0; k < 420; ++k) {
    const double t1 = driven.time() + driven.config().dt;
    driven.drive_probe(path.position(t1), path.velocity(t1));
    const StepReport a = scripted.step(), b = driven.step();
    ASSERT_EQ(a.probe_force, b.probe_force) << "step " << k;
    contact = std::max(contact, a.n_colliding);
  }
  EXPECT_GT(contact, 0);
  EXPECT_EQ(scripted.state_hash(), driven.state_hash());
  EXPECT_TRUE(driven.probe_driven());

  const Vec3 p = driven.probe_position();
  driven.step();
  EXPECT_EQ(driven.probe_position(), p);  // no new position: it stays
  EXPECT_THROW(driven.drive_probe(Vec3(NAN, 0, 0), Vec3::Zero()), InputError);
  EXPECT_THROW(driven.drive_probe(p, Vec3(0, INFINITY, 0)), InputError);
  driven.set_probe(*sc.probe);  // back on its path, at the current time
  EXPECT_FALSE(driven.probe_driven());
  EXPECT_EQ(driven.probe_position(), path.position(driven.time()));

  World no_probe = build_world(load_scene(std::string(SOFTCONTACT_SOURCE_DIR) + "/scenes/fig4_two_tumours.json", {}));
  EXPECT_THROW(no_probe.drive_probe(Vec3::Zero(), Vec3::Zero()), InputError);
}

// cancel_elastic (sim/METHOD.md, "Which mass"): fig4's resting contact keeps less than 0.3 mm of
// its depth (printed: 0.45 mm intersected, 0.62 mm paper; cancelled 0.19 and 0.24) and settles.
TEST(World, CancelElasticLeavesFig4sRestingDepthBelowAThirdOfAMillimetre) {
  const std::string file = std::string(SOFTCONTACT_SOURCE_DIR) + "/scenes/fig4_two_tumours.json";
  for (const char* m : {"intersected", "paper"}) {
    double printed = 0, cancelled = 0, vmax = 0;
    for (bool cancel : {false, true}) {
      const Scene sc =
          load_scene(file, {std::string("/simulation/method=\"") + m + "\"",
                            std::string("/simulation/response/cancel_elastic=") + (cancel ? "true" : "false")});
      World w = build_world(sc);
      double depth = 0;
      for (int s = 1; s <= 600; ++s) {
        const StepReport r = w.step();
        depth = r.max_depth;
        if (cancel && s > 560)
          for (auto& b : w.bodies()) vmax = std::max(vmax, b->state.v.rowwise().norm().maxCoeff());
      }
      (cancel ? cancelled : printed) = depth;
    }
    std::printf("fig4 %s: resting depth %.3f mm printed, %.3f mm cancelled, fastest vertex %.2f mm/s\n", m,
                printed * 1e3, cancelled * 1e3, vmax * 1e3);
    EXPECT_GT(printed, 0.4e-3) << m;
    EXPECT_GT(cancelled, 0) << m;  // still in contact
    EXPECT_LT(cancelled, 0.3e-3) << m;
    // Intersected comes to rest (< 1 mm/s, 0.57 measured); the paper's method keeps a small cycle
    // (1.46 mm/s measured, the same at 600, 1200 and 2400 steps: stages 3–4 move the rest of the
    // push, cause not isolated), bounded here at 5 mm/s.
    EXPECT_LT(vmax, std::string(m) == "paper" ? 5e-3 : 1e-3) << m;
  }
}

// torque_correction: stages 3–4 keep stage 2's moment and sum on fig5 (without it they move the
// moment by up to 0.6 Σ|F|·ℓ).
TEST(World, TorqueCorrectionKeepsTheMomentAndTheSum) {
  const std::string file = std::string(SOFTCONTACT_SOURCE_DIR) + "/scenes/fig5_force_continuity.json";
  for (bool on : {false, true}) {
    const Scene sc = load_scene(file, {std::string("/simulation/response/torque_correction=") + (on ? "true" : "false"),
                                       "/simulation/duration=0.4"});
    World w = build_world(sc);
    double torque = 0, sum = 0;
    int contact = 0;
    for (int s = 0; s < sc.steps(); ++s) {
      const StepReport r = w.step();
      torque = std::max(torque, r.torque_error);
      sum = std::max(sum, r.conservation_error);
      contact += r.n_colliding > 0;
    }
    EXPECT_GT(contact, 100);
    EXPECT_LT(sum, 1e-9) << on;
    if (on) {
      EXPECT_LT(torque, 1e-9);
    } else {
      EXPECT_GT(torque, 0.05);
    }
  }
}

// effects.self_collision is the World's own: a World built in C++ tests each body that is not
// wholly fixed against itself, after the declared pairs, and finds a body's own overlap with no
// pair declared.
TEST(World, SelfCollisionEffectAddsEachMovableBodysSelfPair) {
  WorldConfig cfg;
  cfg.effects.self_collision = true;
  {
    World w(cfg);
    const int a = w.add_body(sphere_body("a", 0.01, 0.004, Vec3::Zero()));
    BodyConfig fixed = sphere_body("fixed", 0.01, 0.004, Vec3(0.05, 0, 0));
    fixed.fixed.assign(fixed.mesh.V.rows(), 1);
    const int f = w.add_body(fixed);
    w.add_pair(a, f);
    const std::vector<std::pair<int, int>> want = {{a, f}, {a, a}};
    EXPECT_EQ(w.tested_pairs(), want);
  }
  // One body of two boxes overlapping by 3 mm (as in SelfCollisionPushesTwoParts…), no pair declared.
  const BodyConfig bc = two_box_body();  World w(cfg);
  w.add_body(bc);
  EXPECT_GT(w.step().n_self, 0);
  World off{WorldConfig{}};
  off.add_body(bc);
  EXPECT_TRUE(off.tested_pairs().empty());
  EXPECT_EQ(off.step().n_self, 0);
}
