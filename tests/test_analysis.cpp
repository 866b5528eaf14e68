// Validation and accuracy metrics: Hertz contact against the shipped indentation scene, the
// resampled relative L2 error and the Pareto front of the accuracy/time study.
#include <gtest/gtest.h>

#include <cmath>

#include "app/analysis/indentation.hpp"
#include "app/analysis/metrics.hpp"

using namespace sim;
using namespace analysis;

TEST(Validation, HertzForceByHand) {
  // 4/3 · 20000/(1 − 0.09) · √0.01 · 0.002^1.5 = 0.26210 N.
  EXPECT_NEAR(hertz_force(20000, 0.3, 0.01, 0.002), 4.0 / 3.0 * 20000 / 0.91 * 0.1 * 8.94427191e-5, 1e-9);
  EXPECT_EQ(hertz_force(20000, 0.3, 0.01, 0.0), 0.0);
  EXPECT_EQ(hertz_force(20000, 0.3, 0.01, -1e-3), 0.0);
}

TEST(Validation, RelativeL2ResamplesOntoTheReferenceTimes) {
  std::vector<double> tr, t2;
  std::vector<Vec3> Fr, F2, Fs;
  for (int k = 1; k <= 100; ++k) tr.push_back(k * 1e-3), Fr.push_back(Vec3(0, 0, 3.0 * k * 1e-3 + 1));
  for (int k = 1; k <= 25; ++k) t2.push_back(k * 4e-3), F2.push_back(Vec3(0, 0, 3.0 * k * 4e-3 + 1));
  // A linear signal on a 4× coarser grid interpolates exactly (the first 3 reference samples sit
  // before t2.front() and are held, so they carry a small error).
  const double e = relative_l2_resampled(tr, Fr, t2, F2);
  EXPECT_LT(e, 1e-3);
  EXPECT_GT(e, 0.0);
  EXPECT_EQ(relative_l2_resampled(tr, Fr, tr, Fr), 0.0);
  for (const auto& f : Fr) Fs.push_back(1.1 * f);
  EXPECT_NEAR(relative_l2_resampled(tr, Fr, tr, Fs), 0.1, 1e-12);
  EXPECT_EQ(relative_l2_resampled(tr, std::vector<Vec3>(100, Vec3::Zero()), tr, Fs), 0.0);  // no signal
}

TEST(Validation, MedianAndForceContinuityByHand) {
  EXPECT_EQ(median({}), 0.0);
  EXPECT_EQ(median({3.0}), 3.0);
  EXPECT_EQ(median({5.0, 1.0, 4.0}), 4.0);
  EXPECT_EQ(median({4.0, 1.0, 3.0, 2.0}), 3.0);  // the upper median
  // |F| = 0, 5, 5, 0 (a 3-4-5 triangle, then back): jumps 5, 0, 5.
  const std::vector<Vec3> f{Vec3(0, 0, 0), Vec3(3, 4, 0), Vec3(3, 4, 0), Vec3(0, 0, 0)};
  const Continuity c = force_continuity(f);
  EXPECT_EQ(c.samples, 4);
  EXPECT_DOUBLE_EQ(c.max_jump, 5.0);
  EXPECT_DOUBLE_EQ(c.rms_jump, std::sqrt(50.0 / 3.0));
  EXPECT_DOUBLE_EQ(c.mean_force, 2.5);
  EXPECT_DOUBLE_EQ(c.max_force, 5.0);
  EXPECT_EQ(force_continuity(std::vector<Vec3>{Vec3(1, 0, 0)}).rms_jump, 0.0);
}

// Nearest-rank percentiles of 1000 steps of 1..1000 ms against a 990 ms deadline, by hand.
TEST(Validation, StepTimeStatsByHand) {
  std::vector<double> ms;
  for (int k = 1000; k >= 1; --k) ms.push_back(k);  // any order
  const analysis::StepTimeStats s = analysis::step_time_stats(ms, 990);
  EXPECT_EQ(s.steps, 1000);
  EXPECT_EQ(s.p50, 500);
  EXPECT_EQ(s.p90, 900);
  EXPECT_EQ(s.p99, 990);
  EXPECT_EQ(s.p999, 999);
  EXPECT_EQ(s.max, 1000);
  EXPECT_DOUBLE_EQ(s.mean, 500.5);
  EXPECT_EQ(s.over_deadline, 10);  // 991..1000
  EXPECT_DOUBLE_EQ(s.realtime_factor, 990.0 / 500.5);
  const analysis::StepTimeStats one = analysis::step_time_stats({2.5}, 1);
  EXPECT_EQ(one.p50, 2.5);
  EXPECT_EQ(one.p999, 2.5);
  EXPECT_EQ(one.over_deadline, 1);
  EXPECT_EQ(analysis::step_time_stats({}, 1).steps, 0);
}

TEST(Validation, ParetoFront) {
  //                 cost: 1    2    3    4     5
  const std::vector<double> c{1, 2, 3, 4, 5}, e{0.5, 0.6, 0.2, 0.2, NAN};
  const auto f = pareto_front(c, e);
  EXPECT_TRUE(f[0]);   // cheapest
  EXPECT_FALSE(f[1]);  // dearer and worse than 0
  EXPECT_TRUE(f[2]);   // most accurate, cheapest among the most accurate
  EXPECT_FALSE(f[3]);  // as accurate as 2, dearer
  EXPECT_FALSE(f[4]);  // NaN error
}

// The shipped Hertz scene (sphere R = 10 mm pressed 2 mm into a 40×40×20 mm block, E = 20 kPa,
// ν = 0.3) at two mesh spacings: the force at the approach nears Hertz as the mesh refines
// (docs/validation.md has the numbers). The paper's method leaves 0.85–0.93 mm of the 2 mm approach as residual
// penetration and stage 4 spreads the load over μN points, so only the body's response converges.
TEST(Validation, HertzIndentationTrendAndLooseBound) {
  auto run = [](double h) {
    return run_indentation(load_scene(std::string(SOFTCONTACT_SOURCE_DIR) + "/scenes/hertz_indentation.json",
                                      {"/bodies/0/mesh/h=" + std::to_string(h)}));
  };
  const IndentationResult coarse = run(0.005), fine = run(0.0032);
  EXPECT_GT(fine.tets, 2 * coarse.tets);
  for (const auto* r : {&coarse, &fine}) {
    EXPECT_GT(r->hold_force, 0.0);
    EXPECT_NEAR(r->hold_approach, 0.002, 2e-4);                     // the scene presses 2 mm
    EXPECT_LT(std::abs(r->rel_error), 0.35) << r->tets << " tets";  // loose bound at the approach
    EXPECT_GT(r->hold_depth, 0.0);
  }
  // The body's own response moves toward Hertz as the mesh refines (stiffer than Hertz: a finite
  // block on a fixed base, linear tets, and the distributed stage-4 load).
  EXPECT_GT(coarse.rel_error_elastic, 0.0);
  EXPECT_LT(fine.rel_error_elastic, coarse.rel_error_elastic - 0.3);
}
