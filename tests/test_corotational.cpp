// The co-rotational FEM: the patch test, the warped-stiffness system its step solves with either
// preconditioner, the lagged and incremental stiffness, fixed-vertex loads, the four-lane path in
// the model, the warm start, and convergence to Euler–Bernoulli.
#include <gtest/gtest.h>

#include <cstdio>
#include <functional>
#include <random>

#include "model_test_util.hpp"
#include "sim/base/parallel.hpp"
#include "sim/models/fem_kernel.hpp"

using namespace sim;
using namespace sim::test;

TEST(Corotational, PatchTestAffineDeformationGivesUniformStress) {
  Fixture f("corotational", grid_box(Vec3(0, 0, 0), Vec3(0.02, 0.02, 0.02), 4, 4, 4));
  Mat3 A;
  A << 1.05, 0.02, 0.0, -0.01, 0.97, 0.03, 0.0, 0.01, 1.02;
  MatX3 x = (f.mesh.V * A.transpose()).rowwise() + Eigen::RowVector3d(0.001, 0, 0);
  MatX3 fe;
  f.model->elastic_forces(x, fe);
  // Interior vertices are in equilibrium under uniform stress; boundary ones carry the traction.
  std::vector<char> surf(x.rows(), 0);
  for (int v : f.rd.surface_verts) surf[v] = 1;
  double max_int = 0, max_bnd = 0;
  for (int i = 0; i < x.rows(); ++i)
    (surf[i] ? max_bnd : max_int) = std::max(surf[i] ? max_bnd : max_int, fe.row(i).norm());
  EXPECT_GT(max_bnd, 0);
  EXPECT_LT(max_int, 1e-9 * max_bnd);
}

// One implicit step from a rigidly rotated rest shape solves
// (M(1 + hα) + (hβ + h²)K) v⁺ = M v with K the warped stiffness. At zero stress K is the exact
// Jacobian of −f_e, so K·v⁺ is checked by central differences of the elastic forces: this pins
// the assembled matrix (every block, the mirrored lower ones included) against the force code.
class Solves : public ::testing::TestWithParam<Preconditioner> {};
INSTANTIATE_TEST_SUITE_P(Corotational, Solves, ::testing::Values(Preconditioner::Ssor, Preconditioner::BlockJacobi),
                         [](const auto& p) { return p.param == Preconditioner::Ssor ? "ssor" : "block_jacobi"; });
TEST_P(Solves, StepSolvesTheWarpedStiffnessSystem) {
  Material mat;
  mat.young_modulus = 2e5;
  Fixture f("corotational", small_sphere(), mat);
  f.opt.preconditioner = GetParam();
  f.opt.cg_max_iterations = 5000;
  f.opt.cg_tolerance = 1e-12;
  f.opt.rotation_iterations = 100;
  f.opt.rotation_tolerance = 1e-14;
  f.model = make_model("corotational", f.mesh, f.rd, f.mat, f.opt);
  const int n = static_cast<int>(f.mesh.V.rows());
  const Mat3 R = Eigen::AngleAxisd(0.8, Vec3(1, -2, 0.5).normalized()).toRotationMatrix();
  const MatX3 x0 = f.mesh.V * R.transpose();
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> U(-1, 1);
  BodyState s{x0, MatX3::NullaryExpr(n, 3, [&](Eigen::Index, Eigen::Index) { return 0.01 * U(rng); })};
  const MatX3 v0 = s.v;
  StepInputs in;
  in.dt = 1e-2;
  f.model->step(s, in);
  const MatX3 v1 = s.v;
  const double eps = 1e-4 * f.rd.mean_edge / v1.cwiseAbs().maxCoeff();
  MatX3 fp, fm;
  f.model->elastic_forces(x0 + eps * v1, fp);
  f.model->elastic_forces(x0 - eps * v1, fm);
  const MatX3 Kv = -(fp - fm) / (2 * eps);
  const double h = in.dt, cK = h * mat.rayleigh_beta + h * h;
  MatX3 Mv1(n, 3), Mv0(n, 3);
  for (int i = 0; i < n; ++i) {
    Mv1.row(i) = f.rd.mass[i] * (1 + h * mat.rayleigh_alpha) * v1.row(i);
    Mv0.row(i) = f.rd.mass[i] * v0.row(i);
  }
  const MatX3 r = Mv1 + cK * Kv - Mv0;
  std::printf("implicit step: |M v| %.3e, |cK K v+| %.3e, |residual| %.3e\n", Mv0.norm(), (cK * Kv).norm(), r.norm());
  // The stiffness term must matter for the check to mean anything.
  EXPECT_GT((cK * Kv).norm(), 0.3 * Mv0.norm());
  EXPECT_LT(r.norm(), 1e-6 * Mv0.norm()) << "stiffness term " << (cK * Kv).norm() << ", M v " << Mv0.norm();
}

// Lagged stiffness (SolverOptions::stiffness_reuse): a tet's R·K·Rᵀ blocks are rebuilt once its
// rotation has turned more than the angle since they were built, and all of them when Δt changes.
TEST(Corotational, LaggedStiffnessRebuildsTurningTetsAndStaysCloseWhenSlow) {
  Material mat;
  mat.young_modulus = 2e4;
  auto run = [&](double reuse, const MatX3& v0, const std::vector<double>& dts) {
    Fixture f("corotational", small_sphere(), mat);
    f.opt.stiffness_reuse = reuse;
    f.opt.cg_tolerance = 1e-8;
    f.model = make_model("corotational", f.mesh, f.rd, f.mat, f.opt);
    BodyState s{f.mesh.V, v0};
    StepInputs in;
    for (double dt : dts) {
      in.dt = dt;
      f.model->step(s, in);
    }
    return s;
  };
  const TetMesh m = small_sphere();
  const int n = static_cast<int>(m.V.rows());
  // 1. Spinning at 10 rad/s with Δt = 1 ms: every tet turns 0.01 rad per step, more than the
  //    1e-3 allowed, so every step rebuilds everything — bitwise the same as rebuilding always.
  MatX3 spin(n, 3);
  for (int i = 0; i < n; ++i) spin.row(i) = (10.0 * Vec3::UnitZ().cross(row3(m.V, i))).transpose();
  const std::vector<double> steps20(20, 1e-3);
  EXPECT_EQ(run(1e-3, spin, steps20).x, run(0, spin, steps20).x);
  // 2. A Δt change rebuilds everything, even with a lag far larger than any turn here.
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> U(-1, 1);
  const MatX3 slow = MatX3::NullaryExpr(n, 3, [&](Eigen::Index, Eigen::Index) { return 1e-3 * U(rng); });
  EXPECT_EQ(run(0.1, slow, {1e-3, 2e-3}).x, run(0, slow, {1e-3, 2e-3}).x);
  // 3. Slow deformation (1 mm/s): the lag engages (not bitwise the same) and the positions stay
  //    within a small fraction of the displacement of the run that rebuilds every step. CG to
  //    1e-8, so the solver's own error does not mask the lag's: at the default 1e-3 this slow ball
  //    moves 9.77 µm against 9.00 µm converged, and two runs' solver errors differ by up to 1e-3
  //    of that once the warm start is extrapolated (measured).
  const std::vector<double> steps100(100, 1e-3);
  const BodyState lag = run(1e-3, slow, steps100), exact = run(0, slow, steps100);
  const double moved = (exact.x - m.V).rowwise().norm().maxCoeff();
  const double diff = (lag.x - exact.x).rowwise().norm().maxCoeff();
  std::printf("lagged stiffness: moved %.3e m, difference %.3e m (%.2e of it)\n", moved, diff, diff / moved);
  EXPECT_GT(diff, 0.0);
  EXPECT_LT(diff, 1e-3 * moved);
}

// The two CG preconditioners solve the same system: a turned, stretched ball with its bottom
// fixed at prescribed velocities (as an attachment gives), an external force and random
// velocities. To a 1e-12 tolerance the velocities agree, the fixed rows keep their prescribed
// velocities exactly, and at the default tolerance SSOR needs fewer iterations than block Jacobi.
TEST(Corotational, SsorAndBlockJacobiSolveTheSameSystem) {
  const TetMesh m = mesh_shape(ShapeSpec{"sphere", Vec3(0.02, 0.02, 0.02), 0.004});
  const int n = static_cast<int>(m.V.rows());
  const Mat3 R = Eigen::AngleAxisd(0.6, Vec3(1, 2, -1).normalized()).toRotationMatrix();
  const MatX3 x0 = (m.V * Vec3(1.1, 1.0, 0.95).asDiagonal()) * R.transpose();
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> U(-1, 1);
  auto rnd = [&](double a) {
    return MatX3(MatX3::NullaryExpr(n, 3, [&](Eigen::Index, Eigen::Index) { return a * U(rng); }));
  };
  const MatX3 v0 = rnd(0.02), vfix = rnd(0.01), fext = rnd(1e-3);
  std::vector<uint8_t> fixed(n, 0);
  int nfixed = 0;
  for (int i = 0; i < n; ++i) nfixed += fixed[i] = m.V(i, 2) < -0.012;
  ASSERT_GT(nfixed, 10);
  auto solve = [&](Preconditioner pc, double tol) {
    Fixture f("corotational", m);
    f.opt.preconditioner = pc;
    f.opt.cg_tolerance = tol;
    f.opt.cg_max_iterations = 5000;
    f.model = make_model("corotational", f.mesh, f.rd, f.mat, f.opt);
    BodyState s{x0, v0};
    StepInputs in;
    in.dt = 1e-3;
    in.fixed = &fixed;
    in.v_fixed = &vfix;
    in.f_ext = &fext;
    const StepStats st = f.model->step(s, in);
    EXPECT_LE(st.residual, tol);
    return std::make_pair(s.v, st.iterations);
  };
  const auto [vs, its] = solve(Preconditioner::Ssor, 1e-12);
  const auto [vj, itj] = solve(Preconditioner::BlockJacobi, 1e-12);
  const double diff = (vs - vj).cwiseAbs().maxCoeff(), size = vj.cwiseAbs().maxCoeff();
  std::printf("SSOR vs block Jacobi at 1e-12: %d / %d iterations, max |Δv| %.3e of max |v| %.3e\n", its, itj, diff,
              size);
  EXPECT_LT(diff, 1e-9 * size);
  for (int i = 0; i < n; ++i)
    if (fixed[i]) {
      EXPECT_EQ(vs.row(i), vfix.row(i));
      EXPECT_EQ(vj.row(i), vfix.row(i));
    }
  const int ssor_default = solve(Preconditioner::Ssor, 1e-3).second,
            jacobi_default = solve(Preconditioner::BlockJacobi, 1e-3).second;
  std::printf("at 1e-3: SSOR %d, block Jacobi %d iterations\n", ssor_default, jacobi_default);
  EXPECT_GT(ssor_default, 0);
  EXPECT_LT(ssor_default, jacobi_default);
}

// The incremental stiffness update (a row with a few turned tets adds their blocks at the new
// rotation and takes off the old ones) against summing those rows afresh: a ball fixed at its
// base, its top cap turned at 2 rad/s (prescribed velocities), so the tets between turn at
// different rates and many rows hold both kinds. To a 1e-12 CG tolerance the two runs agree to
// round-off — and are not bitwise equal, so the incremental path did run.
TEST(Corotational, IncrementalStiffnessUpdateEqualsSummingAfresh) {
  const MatX3 V0 = twisted_ball_mesh().V;
  auto run = [&](bool incremental) {
    return twisted_ball(2.0, 40,
                        [&](SolverOptions& o) {
                          o.stiffness_incremental = incremental;
                          o.cg_tolerance = 1e-12;
                          o.cg_max_iterations = 5000;
                        })
        .x;
  };
  const MatX3 inc = run(true), afresh = run(false);
  const double moved = (afresh - V0).rowwise().norm().maxCoeff();
  const double diff = (inc - afresh).rowwise().norm().maxCoeff();
  std::printf("incremental stiffness: moved %.3e m, difference from afresh %.3e m\n", moved, diff);
  EXPECT_GT(moved, 1e-3);
  EXPECT_NE(inc, afresh);
  EXPECT_LT(diff, 1e-9 * moved);
}

// StepInputs::fixed_load. A ball held at its base (z < −12 mm), heavily damped, stepped to rest
// under gravity: the loads on the held vertices add up to the free vertices' weight, and free
// rows stay 0. Without damping or gravity, with the ball's top cap turned by prescribed velocities,
// every step's loads balance the free vertices' change of momentum: Σ_free m Δv/Δt + Σ loads = 0
// (the step's forces sum to zero over the body; a tet with all four vertices held is left out of
// both). XPBD reports no loads: it refuses.
TEST(Corotational, FixedLoadsCarryTheFreeWeightAndBalanceTheFreeMomentum) {
  const TetMesh m = twisted_ball_mesh();
  const int n = static_cast<int>(m.V.rows());
  std::vector<uint8_t> fixed(n, 0);
  for (int i = 0; i < n; ++i) fixed[i] = m.V(i, 2) < -0.012;
  {
    Material mat;
    mat.rayleigh_alpha = 30;
    Fixture f("corotational", m, mat);
    f.opt.cg_tolerance = 1e-10;
    f.opt.cg_max_iterations = 500;
    f.model = make_model("corotational", f.mesh, f.rd, f.mat, f.opt);
    BodyState s{m.V, MatX3::Zero(n, 3)};
    MatX3 load;
    StepInputs in;
    in.dt = 1e-3;
    in.gravity_on = true;
    in.gravity = Vec3(0, 0, -9.81);
    in.fixed = &fixed;
    in.fixed_load = &load;
    double vmax = 0;
    for (int k = 0; k < 1500; ++k) vmax = f.model->step(s, in).max_speed;
    EXPECT_LT(vmax, 1e-8);  // at rest
    Vec3 weight = Vec3::Zero(), held = Vec3::Zero();
    for (int i = 0; i < n; ++i) {
      if (fixed[i]) {
        held += row3(load, i);
      } else {
        weight += f.rd.mass[i] * in.gravity;
        EXPECT_EQ(row3(load, i), Vec3::Zero()) << i;
      }
    }
    std::printf("fixed loads at rest: %.9g N against the free weight %.9g N\n", held.z(), weight.z());
    EXPECT_LT((held - weight).norm(), 1e-6 * weight.norm());
  }
  {
    Material mat;
    mat.rayleigh_alpha = mat.rayleigh_beta = 0;
    Fixture f("corotational", m, mat);
    f.opt.cg_tolerance = 1e-12;
    f.opt.cg_max_iterations = 500;
    f.model = make_model("corotational", f.mesh, f.rd, f.mat, f.opt);
    std::vector<uint8_t> held = fixed;
    MatX3 vfix = MatX3::Zero(n, 3);
    for (int i = 0; i < n; ++i)
      if (m.V(i, 2) > 0.012) held[i] = 1, vfix.row(i) = (40.0 * Vec3::UnitZ().cross(row3(m.V, i))).transpose();
    BodyState s{m.V, MatX3::Zero(n, 3)};
    MatX3 load;
    StepInputs in;
    in.dt = 1e-3;
    in.fixed = &held;
    in.v_fixed = &vfix;
    in.fixed_load = &load;
    double worst = 0, scale = 0;
    for (int k = 0; k < 40; ++k) {
      const MatX3 v0 = s.v;
      f.model->step(s, in);
      Vec3 sum = Vec3::Zero();
      for (int i = 0; i < n; ++i) {
        if (held[i]) {
          sum += row3(load, i);
          scale = std::max(scale, row3(load, i).norm());
        } else {
          sum += f.rd.mass[i] * (row3(s.v, i) - row3(v0, i)) / in.dt;
        }
      }
      worst = std::max(worst, sum.norm());
    }
    std::printf("free momentum change + fixed loads: worst %.3g N (largest load %.3g N)\n", worst, scale);
    EXPECT_GT(scale, 1e-4);  // the twist loads the held vertices
    EXPECT_LT(worst, 1e-8 * scale * n);
  }
  Fixture x("xpbd", m);
  BodyState s{m.V, MatX3::Zero(n, 3)};
  MatX3 load;
  StepInputs in;
  in.fixed = &fixed;
  in.fixed_load = &load;
  EXPECT_THROW(x.model->step(s, in), InputError);
}

// The AVX2 code (the per-tet phase four tets at a time, the solve's block products a column to a
// register) against the scalar code, through a whole step: a ball twisted at one end and held at
// the other for 60 steps (rotations up to ~0.1 rad a step, lanes converging after different
// numbers of iterations, SSOR-preconditioned CG), the same state to the bit.
TEST(Corotational, FourLaneKernelGivesBitwiseTheScalarState) {
  if (!simd_available()) GTEST_SKIP() << "no AVX2 on this CPU: the four-lane path does not run here";
  const MatX3 V0 = twisted_ball_mesh().V;
  auto run = [](bool simd) { return twisted_ball(40.0, 60, [&](SolverOptions& o) { o.simd = simd; }); };
  const BodyState lanes = run(true), scalar = run(false);
  EXPECT_GT((scalar.x - V0).rowwise().norm().maxCoeff(), 1e-3);
  EXPECT_EQ(lanes.x, scalar.x);
  EXPECT_EQ(lanes.v, scalar.v);
}

// The extrapolated warm start (the default history of two velocity changes) changes where CG
// starts, not what it converges to: the twisted ball of the incremental-stiffness test under
// gravity, 40 steps, solved to 1e-12 with and without it (the same velocities to ~1e-12 of the
// largest), and at the default tolerance in fewer iterations. (Fails with the A-orthogonalisation
// of the second direction at 0.99×: 1.8e-6 m/s apart; checked.)
TEST(Corotational, ExtrapolatedWarmStartSolvesTheSameSystemInFewerIterations) {
  auto run = [](bool extrapolate, double tol, long& iterations) {
    return twisted_ball(
               2.0, 40,
               [&](SolverOptions& o) {
                 o.warm_start_history = extrapolate ? SolverOptions{}.warm_start_history : 0;
                 o.cg_tolerance = tol;
                 o.cg_max_iterations = 5000;
               },
               true, &iterations)
        .v;
  };
  long it_on = 0, it_off = 0;
  const MatX3 on = run(true, 1e-12, it_on), off = run(false, 1e-12, it_off);
  const double vmax = off.rowwise().norm().maxCoeff();
  EXPECT_GT(vmax, 0.01);
  EXPECT_LT((on - off).rowwise().norm().maxCoeff(), 1e-10 * vmax);
  run(true, 1e-3, it_on);
  run(false, 1e-3, it_off);
  std::printf("extrapolated warm start: %ld against %ld CG iterations over 40 steps at 1e-3\n", it_on, it_off);
  EXPECT_LT(it_on, it_off);
  // Other history lengths (up to the scene maximum, 8) run and solve the same system too.
  for (int K : {1, 3, 8}) {
    long it = 0;
    const MatX3 v = twisted_ball(
                        2.0, 40,
                        [&](SolverOptions& o) {
                          o.warm_start_history = K;
                          o.cg_tolerance = 1e-12;
                          o.cg_max_iterations = 5000;
                        },
                        true, &it)
                        .v;
    EXPECT_LT((v - off).rowwise().norm().maxCoeff(), 1e-10 * vmax) << "history " << K;
  }
}

// Euler–Bernoulli cantilever under its own weight: tip deflection q L^4 / (8 E I).
// Static equilibrium by implicit steps with a very large time step (h²K dominates M).
static double cantilever_error(int n_thick) {
  const double L = 0.1, b = 0.01;
  Material mat;
  mat.young_modulus = 1e7;
  mat.poisson_ratio = 0.3;
  mat.density = 1000;
  mat.rayleigh_alpha = mat.rayleigh_beta = 0;
  Fixture f("corotational", grid_box(Vec3(0, -b / 2, -b / 2), Vec3(L, b / 2, b / 2), 10 * n_thick, n_thick, n_thick),
            mat);
  f.opt.cg_max_iterations = 20000;
  f.opt.cg_tolerance = 1e-10;
  f.opt.rotation_iterations = 20;
  f.model = make_model("corotational", f.mesh, f.rd, f.mat, f.opt);
  std::vector<uint8_t> fixed(f.mesh.V.rows(), 0);
  for (int i = 0; i < f.mesh.V.rows(); ++i) fixed[i] = f.mesh.V(i, 0) < 1e-9;
  BodyState s{f.mesh.V, MatX3::Zero(f.mesh.V.rows(), 3)};
  StepInputs in;
  in.dt = 1e3;
  in.fixed = &fixed;
  in.gravity = Vec3(0, 0, -9.81);
  in.gravity_on = true;
  for (int k = 0; k < 4; ++k) {
    f.model->step(s, in);
    s.v.setZero();
  }
  double tip = 0;
  int cnt = 0;
  for (int i = 0; i < f.mesh.V.rows(); ++i)
    if (f.mesh.V(i, 0) > L - 1e-9) {
      tip += s.x(i, 2) - f.mesh.V(i, 2);
      ++cnt;
    }
  tip /= cnt;
  const double q = mat.density * 9.81 * b * b, I = b * b * b * b / 12.0;
  const double exact = q * L * L * L * L / (8 * mat.young_modulus * I);
  return std::abs(-tip - exact) / exact;
}

TEST(Corotational, CantileverConvergesToEulerBernoulli) {
  double prev = 1e9;
  for (int n : {1, 2, 4, 6}) {
    double err = cantilever_error(n);
    std::printf("cantilever: %d elements through the thickness: relative tip error %.4f\n", n, err);
    EXPECT_LT(err, prev);
    prev = err;
  }
  EXPECT_LT(prev, 0.15);
}
