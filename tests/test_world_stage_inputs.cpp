// What World feeds each stage, checked through World::step (not the stage functions alone): two
// worlds in the same state, one input changed in one of them, and the change in the step's
// feedback force (stage 2's sum: stages 3–4 move no force onto the probe) or in its stage-4 list
// compared with what the paper's equations say it must be. Each test names the inputs it guards.
#include <gtest/gtest.h>

#include <algorithm>
#include <deque>
#include <set>

#include "sim/io/scene.hpp"
#include "sim/world.hpp"
#include "world_test_util.hpp"

using namespace sim;
using namespace sim::test;

namespace {

struct Press {
  double body_friction = 0.3, probe_friction = 0.3;
  bool friction = true;
  double depth_steps = 2.0;
  double attenuation = 0.5;
  bool stages34 = true;  // stages 3 and 4 on
};

// A 1 cm ball held below z = −7 mm, pressed from above by a 5 mm probe moving down 5 mm in 0.2 s;
// after 150 steps the probe is 2.25 mm in. The ball is index 0.
World pressed(const Press& p) {
  WorldConfig cfg;
  cfg.response.friction = p.friction;
  cfg.response.depth_steps = p.depth_steps;
  cfg.response.attenuation = p.attenuation;
  cfg.response.stage3_on = cfg.response.stage4_on = p.stages34;
  World w(cfg);
  BodyConfig bc = sphere_body("ball", 0.01, 0.002, Vec3::Zero());
  bc.material.friction = p.body_friction;
  bc.fixed.assign(bc.mesh.V.rows(), 0);
  for (int i = 0; i < bc.mesh.V.rows(); ++i) bc.fixed[i] = bc.mesh.V(i, 2) < -0.007;
  w.add_body(bc);
  Probe pr;
  pr.radius = 0.005;
  pr.friction = p.probe_friction;
  pr.path = ProbePath({{0, Vec3(0, 0, 0.016)}, {0.2, Vec3(0, 0, 0.011)}}, Interp::Linear, false);
  w.set_probe(pr);
  w.add_pair(0, kProbe);
  return w;
}

void step_both(World& a, World& b, int n) {
  for (int k = 0; k < n; ++k) a.step(), b.step();
  ASSERT_EQ(a.state_hash(), b.state_hash());
}

// Where the next step puts the probe, and each vertex's direction out of it (eq. 1's r for a
// point inside the sphere).
Vec3 next_probe_centre(const World& w) { return w.probe().path.position(w.time() + w.config().dt); }
Vec3 radial(const World& w, int i, const Vec3& c) { return (row3(w.bodies()[0]->state.x, i) - c).normalized(); }

// Every vertex's r before the step (the step moves them).
std::vector<Vec3> radials(const World& w, const Vec3& c) {
  std::vector<Vec3> r(w.bodies()[0]->num_vertices());
  for (size_t i = 0; i < r.size(); ++i) r[i] = radial(w, static_cast<int>(i), c);
  return r;
}

double tolerance(const Vec3& expected) { return 1e-9 * expected.norm() + 1e-15; }

}  // namespace

// Eq. (1)'s approach term takes each colliding point's own velocity and its own bare mass m_i:
// moving every vertex by ε along r_i changes the feedback force by Σ m_i·ε/Δt·r_i over the
// colliding points. Guards: the point's velocity (a zero, another vertex's, the sign), its own
// mass (not the body's mean, not the effective mass), Δt.
TEST(WorldStageInputs, Stage2TakesEachPointsOwnVelocityAndMass) {
  World a = pressed({}), b = pressed({});
  step_both(a, b, 150);
  const double dt = a.config().dt, eps = -1e-3;  // m/s, toward the probe: every push grows
  const Vec3 c = next_probe_centre(a);
  const std::vector<Vec3> r = radials(a, c);
  Body& B = b.body(0);
  for (int i = 0; i < B.num_vertices(); ++i) B.state.v.row(i) += eps * r[i].transpose();
  const StepReport ra = a.step(), rb = b.step();
  const std::vector<int>& col = a.contact(0).colliding;
  ASSERT_GE(col.size(), 8u);
  ASSERT_EQ(col, b.contact(0).colliding);
  const Body& A = *a.bodies()[0];
  double m_min = 1e300, m_max = 0;
  Vec3 expected = Vec3::Zero();
  for (int i : col) {
    expected += A.rest.mass[i] * eps / dt * r[i];  // −ΔF_i, summed: the probe's side
    m_min = std::min(m_min, A.rest.mass[i]), m_max = std::max(m_max, A.rest.mass[i]);
  }
  ASSERT_GT(m_max, 1.2 * m_min) << "the colliding points' masses should differ for this test to tell them apart";
  EXPECT_LE((rb.probe_force - ra.probe_force - expected).norm(), tolerance(expected))
      << "got " << (rb.probe_force - ra.probe_force).transpose() << ", expected " << expected.transpose();
}

// The probe's velocity is eq. (1)'s V(c): driving it δu faster (same position) changes the
// feedback force by −Σ m_i·(δu·r_i)/Δt·r_i (friction off: δu also slides). Guards: the probe
// velocity World passes (a zero, the previous step's, the sign).
TEST(WorldStageInputs, Stage2TakesTheProbesVelocity) {
  Press p;
  p.friction = false;
  World a = pressed(p), b = pressed(p);
  step_both(a, b, 150);
  const double dt = a.config().dt;
  const Vec3 c = next_probe_centre(a), u = a.probe().path.velocity(a.time() + dt), du(0, 0, -2e-3);
  const std::vector<Vec3> r = radials(a, c);
  a.drive_probe(c, u);
  b.drive_probe(c, u + du);
  const StepReport ra = a.step(), rb = b.step();
  const std::vector<int>& col = a.contact(0).colliding;
  ASSERT_GE(col.size(), 8u);
  ASSERT_EQ(col, b.contact(0).colliding);
  const Body& A = *a.bodies()[0];
  Vec3 expected = Vec3::Zero();
  for (int i : col) expected -= A.rest.mass[i] * du.dot(r[i]) / dt * r[i];
  EXPECT_LE((rb.probe_force - ra.probe_force - expected).norm(), tolerance(expected))
      << "got " << (rb.probe_force - ra.probe_force).transpose() << ", expected " << expected.transpose();
}

// Eq. (2)'s friction takes the scene's coefficients λ_i (the body's material) and λ_j (the
// probe's): below the cap (λ_iλ_j < m_i/Δt) a tangential change δv_i of the points' velocities
// changes the feedback force by Σ λ_iλ_j·δv_i. Guards: both coefficients as the scene sets them
// (not a default, not 1), the tangential part only.
TEST(WorldStageInputs, Stage2TakesTheScenesFrictionCoefficients) {
  // λ_iλ_j a tenth of the smallest m_i/Δt of the ball, so that the cap never binds.
  double m_min = 1e300;
  {
    const World probe_only = pressed({});
    for (double m : probe_only.bodies()[0]->rest.mass) m_min = std::min(m_min, m);
  }
  Press p;
  p.body_friction = 0.25;
  p.probe_friction = 0.4 * (m_min / 1e-3) / p.body_friction;  // λ_iλ_j = 0.1·m_min/Δt
  World a = pressed(p), b = pressed(p);
  ASSERT_DOUBLE_EQ(a.config().dt, 1e-3);
  step_both(a, b, 150);
  const double eps = 1e-3, coeff = p.body_friction * p.probe_friction;
  const Vec3 c = next_probe_centre(a);
  Body& B = b.body(0);
  std::vector<Vec3> tangent(B.num_vertices());
  const std::vector<Vec3> r = radials(a, c);
  for (int i = 0; i < B.num_vertices(); ++i) {
    tangent[i] = (Vec3::UnitX() - Vec3::UnitX().dot(r[i]) * r[i]).normalized();  // along +x, in the tangent plane
    B.state.v.row(i) += eps * tangent[i].transpose();
  }
  const StepReport ra = a.step(), rb = b.step();
  const std::vector<int>& col = a.contact(0).colliding;
  ASSERT_GE(col.size(), 8u);
  ASSERT_EQ(col, b.contact(0).colliding);
  Vec3 expected = Vec3::Zero();
  for (int i : col) expected += coeff * eps * tangent[i];  // −ΔF_i = λ_iλ_j·δv_i
  EXPECT_LE((rb.probe_force - ra.probe_force - expected).norm(), tolerance(expected))
      << "got " << (rb.probe_force - ra.probe_force).transpose() << ", expected " << expected.transpose();
}

// Stage 4 (Listing 2) visits breadth-first from the border and gives each point one parent:
// every stage-4 point appears once, has a neighbour among the border and the points visited
// before it, and when the farthest one is D hops from the border every point nearer than D
// (colliding points aside) was visited. Guards: the queue's order (a stack visits deep points
// first), marking when queued (marked when popped, a point is queued by two parents), the
// border as the start.
TEST(WorldStageInputs, Stage4VisitsBreadthFirstOncePerPoint) {
  World w = pressed({});
  const Body& A = *w.bodies()[0];
  int checked = 0, deep = 0;
  for (int k = 0; k < 200; ++k) {
    w.step();
    const BodyContact& out = w.contact(0);
    if (out.stage4.empty()) continue;
    const std::set<int> colliding(out.colliding.begin(), out.colliding.end());
    std::set<int> seen(out.border.begin(), out.border.end());
    std::set<int> once;
    for (int j : out.stage4) {
      EXPECT_TRUE(once.insert(j).second) << "step " << k << ": point " << j << " visited twice";
      EXPECT_EQ(colliding.count(j), 0u) << "step " << k << ": colliding point " << j << " in stage 4";
      bool parent = false;
      for (int q : A.rest.adj.of(j)) parent |= seen.count(q) > 0;
      EXPECT_TRUE(parent) << "step " << k << ": point " << j << " has no visited neighbour before it";
      seen.insert(j);
    }
    // Hops from the border over the non-colliding points.
    std::vector<int> hops(A.num_vertices(), -1);
    std::deque<int> q;
    for (int v : out.border) hops[v] = 0, q.push_back(v);
    while (!q.empty()) {
      const int v = q.front();
      q.pop_front();
      for (int j : A.rest.adj.of(v))
        if (hops[j] < 0 && !colliding.count(j)) hops[j] = hops[v] + 1, q.push_back(j);
    }
    int far = 0;
    for (int j : out.stage4) far = std::max(far, hops[j]);
    for (int v = 0; v < A.num_vertices(); ++v)
      if (hops[v] > 0 && hops[v] < far)
        EXPECT_EQ(once.count(v), 1u) << "step " << k << ": point " << v << " at " << hops[v]
                                     << " hops not visited, while one at " << far << " was";
    deep += far >= 3;
    ++checked;
  }
  EXPECT_GT(checked, 30);
  EXPECT_GT(deep, 10) << "stage 4 should reach 3 hops from the border in some steps for the order to show";
}

// Stages 3–4 take the scene's attenuation λ: at λ = 1 a visited point keeps all its force, so
// nothing is passed on (no stage-4 point, the response force only on colliding points); at λ =
// 0.5 stage 4 reaches points. Guards: λ as the scene sets it, not a default.
TEST(WorldStageInputs, Stages3And4TakeTheScenesAttenuation) {
  Press keep;
  keep.attenuation = 1.0;
  World a = pressed(keep), b = pressed({});
  int touched = 0;
  for (int k = 0; k < 160; ++k) {
    a.step(), b.step();
    const BodyContact& out = a.contact(0);
    if (out.colliding.empty()) continue;
    ++touched;
    EXPECT_TRUE(out.stage4.empty()) << "step " << k;
    const std::set<int> colliding(out.colliding.begin(), out.colliding.end());
    for (int v = 0; v < out.response.rows(); ++v)
      if (!colliding.count(v)) EXPECT_EQ(row3(out.response, v).norm(), 0.0) << "step " << k << ", vertex " << v;
    EXPECT_FALSE(b.contact(0).stage4.empty()) << "step " << k;
  }
  EXPECT_GT(touched, 30);
}

// Stage 2 sees velocities only relative to each other (eq. 1's V(p_i) − V(c), V(c) interpolated
// at the point inside the other body's tet): one rigid motion (a translation and a rotation)
// added to every vertex of every body changes no response force of fig4's two tumours pressed
// into each other. Guards: the other body's barycentric velocity at the contact point (a zero,
// one corner's, another tet's, the sign), the point's own, and nothing absolute entering stage 2.
TEST(WorldStageInputs, Stage2SeesOnlyRelativeVelocitiesBetweenBodies) {
  const Scene s = load_scene(std::string(SOFTCONTACT_SOURCE_DIR) + "/scenes/fig4_two_tumours.json");
  World a = build_world(s), b = build_world(s);
  step_both(a, b, 20);
  const Vec3 U(0.01, -0.02, 0.005), w(3.0, -1.0, 2.0);  // m/s, rad/s
  for (size_t i = 0; i < b.bodies().size(); ++i) {
    Body& B = b.body(static_cast<int>(i));
    for (int v = 0; v < B.num_vertices(); ++v) B.state.v.row(v) += (U + w.cross(row3(B.state.x, v))).transpose();
  }
  a.step(), b.step();
  int touched = 0;
  for (size_t i = 0; i < a.bodies().size(); ++i) {
    const BodyContact &ca = a.contact(static_cast<int>(i)), &cb = b.contact(static_cast<int>(i));
    ASSERT_EQ(ca.colliding, cb.colliding) << "body " << i;
    if (ca.colliding.empty()) continue;
    ++touched;
    ASSERT_EQ(ca.response.rows(), cb.response.rows());
    const double scale = ca.response.rowwise().norm().maxCoeff();
    ASSERT_GT(scale, 0);
    EXPECT_LE((ca.response - cb.response).rowwise().norm().maxCoeff(), 1e-9 * scale) << "body " << i;
  }
  EXPECT_EQ(touched, 2) << "both tumours should collide";
}

// Stage 3 (Listing 1) takes the scene's λ too: at λ = 1 every colliding point keeps its stage-2
// force, so the response is the one with stages 3 and 4 switched off. Guards: stage 3's λ.
TEST(WorldStageInputs, Stage3TakesTheScenesAttenuation) {
  Press keep;
  keep.attenuation = 1.0;
  Press off = keep;
  off.stages34 = false;
  World a = pressed(keep), b = pressed(off);
  int touched = 0;
  for (int k = 0; k < 160; ++k) {
    a.step(), b.step();
    const BodyContact &ca = a.contact(0), &cb = b.contact(0);
    ASSERT_EQ(ca.colliding, cb.colliding) << "step " << k;
    if (ca.colliding.empty()) continue;
    ++touched;
    const double scale = ca.response.rowwise().norm().maxCoeff();
    EXPECT_LE((ca.response - cb.response).rowwise().norm().maxCoeff(), 1e-12 * scale) << "step " << k;
  }
  EXPECT_GT(touched, 30);
}

// Eq. (2)'s coefficient between two bodies is λ_iλ_j, each body's own: with either tumour's λ at
// 0 the run is bit for bit the run without friction, while both at 0.3 it is not. The tumours
// slide across each other (one moves at 5 cm/s along x from the start). Guards: the other body's
// λ (not the point's own, not a default), the product.
TEST(WorldStageInputs, Stage2TakesEachBodysOwnFrictionBetweenBodies) {
  Scene s = load_scene(std::string(SOFTCONTACT_SOURCE_DIR) + "/scenes/fig4_two_tumours.json");
  ASSERT_EQ(s.bodies.size(), 2u);
  auto run = [&](double l0, double l1, bool friction) {
    Scene c = s;
    c.bodies[0].material.friction = l0, c.bodies[1].material.friction = l1;
    c.world.response.friction = friction;
    World w = build_world(c);
    w.body(1).state.v.col(0).array() += 0.05;
    for (int k = 0; k < 40; ++k) w.step();
    return w.state_hash();
  };
  const uint64_t none = run(0.3, 0.3, false);
  EXPECT_EQ(run(0.3, 0.0, true), none) << "the second body's λ = 0 should leave no friction";
  EXPECT_EQ(run(0.0, 0.3, true), none) << "the first body's λ = 0 should leave no friction";
  EXPECT_NE(run(0.3, 0.3, true), none) << "friction between the tumours should change the run";
}

// Stage 3 (Listing 1) starts breadth-first from the deepest point: each connected region of
// colliding points has one root, the region's deepest by the depths World computed (ties to the
// lowest index), on the pressed ball and on fig4's two tumours, which start deep in each other.
// Guards: the depths World passes (per point, in the colliding list's order), the regions
// (adjacency among colliding points).
TEST(WorldStageInputs, Stage3RootsEachRegionAtItsDeepestPoint) {
  const Scene s = load_scene(std::string(SOFTCONTACT_SOURCE_DIR) + "/scenes/fig4_two_tumours.json");
  World ball = pressed({}), tumours = build_world(s);
  int checked = 0, several = 0;
  for (int k = 0; k < 200; ++k) {
    World& w = k < 40 ? tumours : ball;
    w.step();
    for (size_t b = 0; b < w.bodies().size(); ++b) {
      const BodyContact& out = w.contact(static_cast<int>(b));
      if (out.colliding.empty()) continue;
      const Adjacency& adj = w.bodies()[b]->rest.adj;
      std::vector<int> region(w.bodies()[b]->num_vertices(), -1);
      std::vector<double> depth(region.size(), 0);
      for (size_t i = 0; i < out.colliding.size(); ++i) depth[out.colliding[i]] = out.depth[i];
      int regions = 0;
      std::vector<int> deepest;
      for (int v0 : out.colliding) {
        if (region[v0] >= 0) continue;
        std::deque<int> q{v0};
        region[v0] = regions;
        int best = v0;
        while (!q.empty()) {
          const int v = q.front();
          q.pop_front();
          if (depth[v] > depth[best] || (depth[v] == depth[best] && v < best)) best = v;
          for (int u : adj.of(v))
            if (region[u] < 0 && std::binary_search(out.colliding.begin(), out.colliding.end(), u))
              region[u] = regions, q.push_back(u);
        }
        deepest.push_back(best);
        ++regions;
      }
      std::vector<int> roots = out.roots;
      std::sort(roots.begin(), roots.end());
      std::sort(deepest.begin(), deepest.end());
      EXPECT_EQ(roots, deepest) << "step " << k << ", body " << b;
      ++checked;
      several += regions > 1 || out.colliding.size() > 4;
    }
  }
  EXPECT_GT(checked, 100);
  EXPECT_GT(several, 50);
}
