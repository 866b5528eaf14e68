#include <gtest/gtest.h>

#include <chrono>
#include <functional>
#include <random>

#include "sim/base/parallel.hpp"
#include "sim/mesh/mesher.hpp"
#include "sim/models/fem_kernel.hpp"
#include "sim/models/model_factory.hpp"

#include "model_test_util.hpp"

using namespace sim;
using namespace sim::test;

class Models : public ::testing::TestWithParam<std::string> {};
INSTANTIATE_TEST_SUITE_P(All, Models, ::testing::Values("corotational", "xpbd"));

TEST_P(Models, RigidMotionGivesZeroElasticForce) {
  Fixture f(GetParam(), small_sphere());
  Mat3 R = Eigen::AngleAxisd(1.1, Vec3(1, 2, 3).normalized()).toRotationMatrix();
  MatX3 x = (f.mesh.V * R.transpose()).rowwise() + Eigen::RowVector3d(0.3, -0.2, 0.1);
  MatX3 fe;
  f.model->elastic_forces(x, fe);
  const double scale = f.mat.young_modulus * f.rd.mean_edge * f.rd.mean_edge;  // force scale
  EXPECT_LT(fe.cwiseAbs().maxCoeff(), 1e-8 * scale);
  EXPECT_LT(f.model->elastic_energy(x), 1e-14 * scale * f.rd.mean_edge);
}

TEST_P(Models, ForcesAreNegativeEnergyGradient) {
  Fixture f(GetParam(), small_sphere());
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> U(-1, 1);
  MatX3 x = f.mesh.V;
  Mat3 A = Mat3::Identity() + 0.15 * Mat3::NullaryExpr([&](Eigen::Index, Eigen::Index) { return U(rng); });
  x = x * A.transpose();
  for (int i = 0; i < x.rows(); ++i)
    for (int k = 0; k < 3; ++k) x(i, k) += 0.05 * f.rd.mean_edge * U(rng);
  MatX3 fe;
  f.model->elastic_forces(x, fe);
  const double h = 1e-7 * f.rd.mean_edge;
  double max_err = 0, max_f = fe.cwiseAbs().maxCoeff();
  for (int i = 0; i < x.rows(); i += 3)
    for (int k = 0; k < 3; ++k) {
      MatX3 xp = x, xm = x;
      xp(i, k) += h;
      xm(i, k) -= h;
      double g = (f.model->elastic_energy(xp) - f.model->elastic_energy(xm)) / (2 * h);
      max_err = std::max(max_err, std::abs(-g - fe(i, k)));
    }
  EXPECT_LT(max_err, 1e-5 * max_f) << "max |f| " << max_f;
}

// A stretched, squashed ball, free, no gravity, with Rayleigh damping, stepped 300 times at Δt = 1 ms:
// elastic + kinetic energy after each step (the first entry: before the first).
static std::vector<double> damped_ball_energies(const std::string& kind,
                                                const std::function<void(SolverOptions&)>& set) {
  Fixture f(kind, small_sphere());
  set(f.opt);
  f.model = make_model(kind, f.mesh, f.rd, f.mat, f.opt);
  BodyState s{f.mesh.V * 1.2, MatX3::Zero(f.mesh.V.rows(), 3)};
  s.x.col(2) *= 0.7;
  StepInputs in;
  in.dt = 1e-3;
  std::vector<double> e{f.model->elastic_energy(s.x) + kinetic(s, f.rd)};
  for (int n = 0; n < 300; ++n) {
    f.model->step(s, in);
    e.push_back(f.model->elastic_energy(s.x) + kinetic(s, f.rd));
  }
  return e;
}

// At the model's defaults the energy falls to a ten-thousandth and no step adds more than a
// billionth of the initial energy. Not "no step adds any": a co-rotational solve stops inside its
// tolerance (1e-3), and near rest that error is larger than what a step dissipates — measured,
// with the stiffness rebuilt every step (stiffness_reuse 0), 12 of the 300 steps rose, by up to
// 5e-8 of their energy (2e-15 of the initial); with the 1e-2 rad lag one step rose, by 1.2e-5 of its
// energy (1.8e-12 of the initial). That the step itself never adds energy is the converged test below.
TEST_P(Models, EnergyDecreasesWithDamping) {
  const std::vector<double> e = damped_ball_energies(GetParam(), [](SolverOptions&) {});
  for (size_t n = 1; n < e.size(); ++n) EXPECT_LE(e[n], e[n - 1] + 1e-9 * e[0]) << "step " << n;
  EXPECT_LT(e.back(), 1e-4 * e[0]);
}

// The implicit step with its damping never adds energy, with the stiffness exact (rebuilt every
// step) or lagged (the rotation it was built with up to 1e-3, 1e-2 or 0.1 rad old; the elastic force
// always uses the current one): with CG converged (1e-9), every step of the damped ball loses energy
// (measured: at least 0.1 % a step, for each lag).
TEST(Corotational, ConvergedStepNeverAddsEnergyWithOrWithoutLaggedStiffness) {
  for (double reuse : {0.0, 1e-3, 1e-2, 0.1}) {
    const std::vector<double> e = damped_ball_energies("corotational", [&](SolverOptions& o) {
      o.cg_tolerance = 1e-9;
      o.cg_max_iterations = 2000;
      o.stiffness_reuse = reuse;
    });
    for (size_t n = 1; n < e.size(); ++n) EXPECT_LT(e[n], e[n - 1]) << "reuse " << reuse << ", step " << n;
    EXPECT_LT(e.back(), 1e-4 * e[0]) << "reuse " << reuse;
  }
}

TEST_P(Models, InvertedConfigurationRecovers) {
  Fixture f(GetParam(), small_sphere());
  BodyState s{f.mesh.V, MatX3::Zero(f.mesh.V.rows(), 3)};
  s.x.col(2) *= -0.05;  // crushed flat and inverted: every tet negative
  StepInputs in;
  in.dt = 1e-3;
  for (int n = 0; n < 1500; ++n) f.model->step(s, in);
  ASSERT_TRUE(s.x.allFinite());
  int inverted = 0;
  for (int t = 0; t < f.mesh.T.rows(); ++t)
    inverted += tet_signed_volume(row3(s.x, f.mesh.T(t, 0)), row3(s.x, f.mesh.T(t, 1)), row3(s.x, f.mesh.T(t, 2)),
                                  row3(s.x, f.mesh.T(t, 3))) <= 0;
  EXPECT_EQ(inverted, 0);
  double vol = 0;
  for (int t = 0; t < f.mesh.T.rows(); ++t)
    vol += std::abs(tet_signed_volume(row3(s.x, f.mesh.T(t, 0)), row3(s.x, f.mesh.T(t, 1)), row3(s.x, f.mesh.T(t, 2)),
                                      row3(s.x, f.mesh.T(t, 3))));
  EXPECT_NEAR(vol, f.rd.total_volume, 0.1 * f.rd.total_volume);
}

// The step reports its largest speed and displacement (the World bounds its probe candidates and
// puts bodies to sleep by them): checked against the state before and after, with fixed vertices
// moving at a prescribed velocity and gravity on.
TEST_P(Models, StepReportsItsLargestSpeedAndDisplacement) {
  Fixture f(GetParam(), small_sphere());
  const int n = static_cast<int>(f.mesh.V.rows());
  BodyState s{f.mesh.V * 1.1, MatX3::Zero(n, 3)};
  std::vector<uint8_t> fixed(n, 0);
  MatX3 v_fixed = MatX3::Zero(n, 3);
  for (int i = 0; i < n; i += 7) fixed[i] = 1, v_fixed(i, 0) = 0.05;
  StepInputs in;
  in.dt = 1e-3;
  in.fixed = &fixed;
  in.v_fixed = &v_fixed;
  in.gravity = Vec3(0, 0, -9.81);
  in.gravity_on = true;
  for (int k = 0; k < 5; ++k) {
    const MatX3 x0 = s.x;
    const StepStats st = f.model->step(s, in);
    const double dmax = (s.x - x0).rowwise().norm().maxCoeff(), vmax = s.v.rowwise().norm().maxCoeff();
    ASSERT_GT(dmax, 0);
    EXPECT_GE(st.max_displacement, dmax * (1 - 1e-12)) << "step " << k;
    EXPECT_LE(st.max_displacement, dmax * (1 + 1e-12)) << "step " << k;
    EXPECT_NEAR(st.max_speed, vmax, 1e-12 * vmax) << "step " << k;
  }
}

// The step's phase times (PhaseTimes): non-negative, inside the step's own wall time, and the
// phases the model has are measured (the co-rotational FEM has all three; XPBD is all solve).
TEST_P(Models, StepReportsItsPhaseTimesWithinItsWallTime) {
  Fixture f(GetParam(), small_sphere());
  BodyState s{f.mesh.V * 1.1, MatX3::Zero(f.mesh.V.rows(), 3)};
  StepInputs in;
  in.dt = 1e-3;
  PhaseTimes sum;
  for (int k = 0; k < 5; ++k) {
    const auto t0 = Clock::now();
    const StepStats st = f.model->step(s, in);
    const double wall = ms_between(t0);
    EXPECT_GE(st.ms.rotate, 0);
    EXPECT_GE(st.ms.assemble, 0);
    EXPECT_GE(st.ms.solve, 0);
    EXPECT_LE(st.ms.rotate + st.ms.assemble + st.ms.solve, wall) << "step " << k;
    sum += st.ms;
  }
  EXPECT_GT(sum.solve, 0);
  if (GetParam() == "corotational") {
    EXPECT_GT(sum.rotate, 0);
    EXPECT_GT(sum.assemble, 0);
  } else {
    EXPECT_EQ(sum.rotate, 0);
    EXPECT_EQ(sum.assemble, 0);
  }
}

// Bitwise stillness is the World's job (it does not integrate a body at rest touching nothing);
// the model alone may only drift by round-off.
TEST_P(Models, GravityOffKeepsRestBodyStillToRoundoff) {
  Fixture f(GetParam(), small_sphere());
  BodyState s{f.mesh.V, MatX3::Zero(f.mesh.V.rows(), 3)};
  StepInputs in;
  in.gravity = Vec3(0, 0, -9.81);
  in.gravity_on = false;
  for (int n = 0; n < 20; ++n) f.model->step(s, in);
  EXPECT_LT((s.x - f.mesh.V).cwiseAbs().maxCoeff(), 1e-12 * f.rd.mean_edge);
}
