// Hard cases stay numerically stable (issue: no NaN/Inf, bounded energy, the method's
// invariants hold). Floating-point exceptions trap here (test_main), so a NaN or Inf fails at
// the operation that makes it. Each case runs to its end; "sane" checks run after every step.
#include <gtest/gtest.h>

#include "sim/mesh/mesher.hpp"
#include "sim/io/scene.hpp"

using namespace sim;

namespace {
const std::string kScenes = std::string(SOFTCONTACT_SOURCE_DIR) + "/scenes/";

double kinetic_energy(const World& w) {
  double e = 0;
  for (auto& b : w.bodies())
    for (int i = 0; i < b->num_vertices(); ++i) e += 0.5 * b->rest.mass[i] * b->state.v.row(i).squaredNorm();
  return e;
}
double elastic_energy(const World& w) {
  double e = 0;
  for (auto& b : w.bodies()) e += b->model->elastic_energy(b->state.x);
  return e;
}

struct Watch {
  double max_energy = 0, max_speed = 0, max_growth = 0, max_conservation = 0;
  int tunnelling = 0, fallbacks = 0, steps = 0;
};
// Steps `n` times; after each step everything must be finite and the redistribution must
// conserve each body's total force.
Watch run(World& w, int n) {
  Watch s;
  for (int k = 0; k < n; ++k) {
    const StepReport r = w.step();
    EXPECT_TRUE(r.probe_force.allFinite());
    for (size_t i = 0; i < w.bodies().size(); ++i) {
      const auto& b = w.bodies()[i];
      EXPECT_TRUE(b->state.x.allFinite() && b->state.v.allFinite() && w.contact(i).response.allFinite()) << b->cfg.name;
      const Aabb bb = bounds(b->state.x);
      s.max_growth = std::max(s.max_growth, (bb.hi - bb.lo).norm() / b->derived.rest_diag);
      s.max_speed = std::max(s.max_speed, b->state.v.rowwise().norm().maxCoeff());
    }
    if (::testing::Test::HasFailure()) break;
    s.max_energy = std::max(s.max_energy, kinetic_energy(w) + elastic_energy(w));
    s.max_conservation = std::max(s.max_conservation, r.conservation_error);
    s.tunnelling += r.probe_tunnelling;
    s.fallbacks += r.depth_fallbacks;
    ++s.steps;
  }
  EXPECT_LT(s.max_conservation, 1e-9);
  return s;
}

BodyConfig sphere(const std::string& name, double r, double h, const Vec3& at, double E = 5e3) {
  BodyConfig b;
  b.name = name;
  b.mesh = mesh_shape(ShapeSpec{"sphere", Vec3(r, r, r), h});
  b.mesh.V.rowwise() += at.transpose();
  b.material.young_modulus = E;
  return b;
}
BodyConfig block(const std::string& name, const Vec3& lo, const Vec3& hi, int nx, int ny, int nz, double E = 5e3) {
  BodyConfig b;
  b.name = name;
  b.mesh = grid_box(lo, hi, nx, ny, nz);
  b.material.young_modulus = E;
  b.fixed.assign(b.mesh.V.rows(), 0);
  for (int i = 0; i < b.mesh.V.rows(); ++i) b.fixed[i] = b.mesh.V(i, 2) < lo.z() + 1e-9;  // base held
  return b;
}
Probe probe_path(double radius, std::vector<Keyframe> keys) {
  Probe p;
  p.radius = radius;
  p.friction = 0.1;
  p.path = ProbePath(std::move(keys), Interp::Linear, false);
  return p;
}
Vec3 centroid(const Body& b) { return b.state.x.colwise().mean().transpose(); }
}  // namespace

// A small tumour wholly inside a larger body: its colliding points have no border points, so
// stage 4 has no roots and close-feature depths find no crossing. Documented outcome
// (sim/METHOD.md): those depths fall back to the closest surface (counted in depth_fallbacks),
// and the small body is pushed out towards the nearest surface.
TEST(HardCases, TotalContainmentPushesOutWithoutNaN) {
  World w{WorldConfig{}};
  const int big = w.add_body(sphere("big", 0.015, 0.004, Vec3::Zero()));
  const int small = w.add_body(sphere("small", 0.003, 0.0015, Vec3(0.006, 0, 0)));
  w.add_pair(big, small);
  const StepReport first = w.step();
  const Body& S = w.body(small);
  EXPECT_EQ(static_cast<int>(w.contact(small).colliding.size()), S.num_vertices());  // wholly inside
  EXPECT_TRUE(w.contact(small).border.empty());
  EXPECT_TRUE(w.contact(small).stage4.empty());
  EXPECT_GT(first.depth_fallbacks, 0);
  const double r0 = centroid(S).norm();
  const Watch s = run(w, 600);
  EXPECT_GT(centroid(w.body(small)).norm(), r0 + 0.001);  // moving out, not stuck or reversed
  EXPECT_LT(s.max_growth, 2.0);
}

// Two bodies with vertices at exactly the same positions (B's face layer on A's interior layer),
// so ω = 1/d² and the depth weights meet d = 0.
TEST(HardCases, CoincidentVerticesInTwoBodies) {
  World w{WorldConfig{}};
  const int a = w.add_body(block("a", Vec3(0, 0, 0), Vec3(0.012, 0.012, 0.012), 4, 4, 4));
  BodyConfig b = block("b", Vec3(0.006, 0, 0), Vec3(0.018, 0.012, 0.012), 4, 4, 4);
  b.fixed.assign(b.mesh.V.rows(), 0);
  const int ib = w.add_body(b);
  w.add_pair(a, ib);
  const Watch s = run(w, 300);
  EXPECT_LT(s.max_growth, 2.0);
  EXPECT_LT(s.max_speed, 20.0);
}

// Every tet a sliver: a 10 µm sheet of 1 cm tets (dihedral angles near 0° and 180°), pressed.
TEST(HardCases, SliverTetsPressedByTheProbe) {
  World w{WorldConfig{}};
  BodyConfig b = block("sheet", Vec3(-0.01, -0.01, -1e-5), Vec3(0.01, 0.01, 0), 6, 6, 1);
  const int id = w.add_body(b);
  w.set_probe(probe_path(0.004, {{0, Vec3(0, 0, 0.0045)}, {0.2, Vec3(0, 0, 0.0032)}}));
  w.add_pair(id, kProbe);
  const Watch s = run(w, 300);
  EXPECT_LT(s.max_growth, 2.0);
}

// Tets inverted by a violent press: the probe drives 60 % into a soft block in 20 ms, and on
// down until the block is crushed flat against its fixed base (0.5 mm left).
TEST(HardCases, ViolentCompressionAndCrushingAgainstAFixedBase) {
  World w{WorldConfig{}};
  const int id = w.add_body(block("block", Vec3(-0.01, -0.01, 0), Vec3(0.01, 0.01, 0.01), 6, 6, 3, 2e3));
  w.set_probe(probe_path(0.02, {{0, Vec3(0, 0, 0.0305)},
                                {0.02, Vec3(0, 0, 0.0265)},
                                {0.2, Vec3(0, 0, 0.0205)},
                                {0.4, Vec3(0, 0, 0.0205)},
                                {0.6, Vec3(0, 0, 0.04)}}));
  w.add_pair(id, kProbe);
  const Watch s = run(w, 700);
  EXPECT_LT(s.max_growth, 3.0);
  // Released, the block comes back up (it was not left inverted or exploded).
  const double top = w.body(id).state.x.col(2).maxCoeff();
  EXPECT_GT(top, 0.005);
  EXPECT_LT(top, 0.02);
}

// The probe moving five radii per step: reported as tunnelling, never NaN.
TEST(HardCases, ProbeTunnellingIsReported) {
  World w{WorldConfig{}};
  const int id = w.add_body(block("block", Vec3(-0.01, -0.01, 0), Vec3(0.01, 0.01, 0.01), 6, 6, 3));
  w.set_probe(probe_path(0.002, {{0, Vec3(-0.03, 0, 0.008)}, {0.006, Vec3(0.03, 0, 0.008)}}));
  w.add_pair(id, kProbe);
  const Watch s = run(w, 50);
  EXPECT_GE(s.tunnelling, 5);
}

// Parameter extremes on the fig5 scene (probe presses a tumour and slides): every one runs to
// its end without NaN and without the body blowing up.
class HardParams : public testing::TestWithParam<std::vector<std::string>> {};
TEST_P(HardParams, Fig5RunsToTheEnd) {
  std::vector<std::string> sets = GetParam();
  sets.push_back("/simulation/duration=0.6");
  const Scene sc = load_scene(kScenes + "fig5_force_continuity.json", sets);
  World w = build_world(sc);
  const Watch s = run(w, sc.steps());
  EXPECT_EQ(s.steps, sc.steps());
  EXPECT_LT(s.max_growth, 2.0);
  EXPECT_LT(s.max_speed, 50.0);
}
INSTANTIATE_TEST_SUITE_P(Extremes, HardParams,
                         testing::Values(std::vector<std::string>{"/simulation/dt=0.01"},  // 10× the scene's step
                                         std::vector<std::string>{"/bodies/0/material/young_modulus=1e7"},
                                         std::vector<std::string>{"/bodies/0/material/young_modulus=100"},
                                         std::vector<std::string>{"/bodies/0/material/friction=0", "/probe/friction=0"},
                                         std::vector<std::string>{"/bodies/0/material/friction=30",
                                                                  "/probe/friction=30"},
                                         std::vector<std::string>{"/simulation/response/mu=0"},
                                         std::vector<std::string>{"/simulation/response/mu=1"},
                                         std::vector<std::string>{"/simulation/response/attenuation=0"},
                                         std::vector<std::string>{"/simulation/response/attenuation=1"}));

// The paper's large initial penetration (fig4) at several depths, up to half a tumour.
class HardDepth : public testing::TestWithParam<double> {};
TEST_P(HardDepth, TwoTumoursSeparate) {
  const double r = 0.01, depth = GetParam() * 2 * r;  // fraction of the diameter
  World w{WorldConfig{}};
  const int a = w.add_body(sphere("a", r, 0.0035, Vec3(-(r - depth / 2), 0, 0)));
  const int b = w.add_body(sphere("b", r, 0.0035, Vec3(r - depth / 2, 0, 0)));
  w.add_pair(a, b);
  const double d0 = (centroid(w.body(b)) - centroid(w.body(a))).norm();
  const Watch s = run(w, 400);
  EXPECT_GT((centroid(w.body(b)) - centroid(w.body(a))).norm(), d0 + 0.25 * depth);
  EXPECT_LT(s.max_growth, 2.0);
}
INSTANTIATE_TEST_SUITE_P(Depths, HardDepth, testing::Values(0.1, 0.25, 0.5));

// Determinism: the state after 200 steps of fig4 is pinned. A change of this hash means the
// simulation's arithmetic changed — intended changes update it, with the reason in the commit.
TEST(HardCases, Fig4StateHashIsPinned) {
  const Scene sc = load_scene(kScenes + "fig4_two_tumours.json");
  World w1 = build_world(sc), w2 = build_world(sc);
  for (int i = 0; i < 200; ++i) w1.step(), w2.step();
  EXPECT_EQ(w1.state_hash(), w2.state_hash());
  char hex[24];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(w1.state_hash()));
  EXPECT_STREQ(hex, "62c9b8dbe8a2927d");
}
