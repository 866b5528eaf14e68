// Long run (issue: hard cases): 100 000 steps of the fig6 scene with the probe pressed into
// tumour A and resting there. Energy stays bounded, the kidney does not drift, the feedback
// force settles. Its own ctest entry (LongRun.*), excluded from the sanitizer run, which would
// take hours; numbers are printed for the README.
#include <gtest/gtest.h>

#include <cstdio>

#include "sim/io/scene.hpp"

using namespace sim;

TEST(LongRun, Fig6ProbeRestingInContactFor100kSteps) {
  const int steps = 100000;
  const Scene sc = load_scene(
      std::string(SOFTCONTACT_SOURCE_DIR) + "/scenes/fig6_kidney_probe.json",
      {"/probe/path/keys=[{\"t\": 0, \"p\": [-0.025, -0.002, 0.04]}, {\"t\": 0.5, \"p\": [-0.025, -0.002, 0.0235]}]",
       "/probe/path/interp=\"linear\"", "/simulation/duration=100"});
  ASSERT_EQ(sc.steps(), steps);
  World w = build_world(sc);
  auto energy = [&] {
    double e = 0;
    for (auto& b : w.bodies()) {
      e += b->model->elastic_energy(b->state.x);
      for (int i = 0; i < b->num_vertices(); ++i) e += 0.5 * b->rest.mass[i] * b->state.v.row(i).squaredNorm();
    }
    return e;
  };
  auto kidney_centroid = [&] { return Vec3(w.bodies()[0]->state.x.colwise().mean().transpose()); };
  // Tumour A is the body in contact (integrated every step); the kidney is untouched (the
  // attachment is one-way) and sleeps, so its drift is 0 by construction — both are checked.
  auto tumour_centroid = [&] { return Vec3(w.bodies()[1]->state.x.colwise().mean().transpose()); };
  double e_settled = 0, e_max_late = 0, f_sum_a = 0, f_sum_b = 0, f_min_b = 1e300, f_max_b = 0;
  Vec3 c_settled = Vec3::Zero(), t_settled = Vec3::Zero();
  for (int k = 1; k <= steps; ++k) {
    const StepReport r = w.step();
    ASSERT_TRUE(r.probe_force.allFinite()) << "step " << k;
    const double f = r.probe_force.norm();
    if (k == 10000) {
      e_settled = energy();
      c_settled = kidney_centroid();
      t_settled = tumour_centroid();
    }
    if (k > 10000 && k % 1000 == 0) e_max_late = std::max(e_max_late, energy());
    if (k > 50000 && k <= 60000) f_sum_a += f;
    if (k > 90000) {
      f_sum_b += f;
      f_min_b = std::min(f_min_b, f);
      f_max_b = std::max(f_max_b, f);
    }
  }
  for (auto& b : w.bodies()) ASSERT_TRUE(b->state.x.allFinite() && b->state.v.allFinite());
  const double drift = (kidney_centroid() - c_settled).norm();
  const double tdrift = (tumour_centroid() - t_settled).norm();
  const double fa = f_sum_a / 10000, fb = f_sum_b / 10000;
  std::printf(
      "long run: energy at 10k steps %.6g J, max after %.6g J; kidney drift 10k->100k %.3g m, tumour A drift %.3g m; "
      "|F| mean 50-60k %.6g N, 90-100k %.6g N (min %.6g, max %.6g)\n",
      e_settled, e_max_late, drift, tdrift, fa, fb, f_min_b, f_max_b);
  EXPECT_GT(e_settled, 0);
  EXPECT_LT(e_max_late, 1.05 * e_settled);  // no energy creeping in
  EXPECT_LT(drift, 1e-4);                   // < 0.1 mm over 90 000 steps
  EXPECT_LT(tdrift, 1e-5);                  // the pressed tumour: < 10 µm
  EXPECT_GT(fb, 0.01);                      // still in contact, pressing
  EXPECT_LT(std::abs(fb - fa), 0.01 * fa);  // settled: the mean no longer moves
  EXPECT_LT(f_max_b - f_min_b, 0.05 * fb);  // and the force no longer chatters
}
