// sim/models/fem_kernel: the per-tet co-rotational kernel, four tets at a time against its scalar
// path and both against the formulas.
#include <gtest/gtest.h>

#include <random>
#include <tuple>

#include "rotation_test_util.hpp"
#include "sim/models/fem_kernel.hpp"

using namespace sim;
using namespace sim::test;

// corotate_tets four tets at a time (AVX2) against its scalar path, tet by tet, to the bit: q, R
// and V·P over a mix that puts lanes of different kinds side by side — warm starts that stop after
// one iteration, cold starts far from the answer (many iterations, the sin/cos branch), inverted,
// flattened and collapsed tets (a zero F: the lane that iterates on the identity), huge and tiny
// ones; and both paths against the formulas (R the matrix of q, PV = V·R·σ(sym(RᵀF) − I)).
TEST(FemKernel, FourLaneTetKernelIsBitwiseTheScalarOne) {
  std::mt19937 rng(13);
  std::uniform_real_distribution<double> u(-1, 1);
  const int nt = 403;  // not a multiple of four: the last tets take the scalar path
  MatX3 x(4 * nt, 3);
  MatX4i T(nt, 4);
  std::vector<Mat3> Dm_inv(nt);
  std::vector<double> vol(nt);
  std::vector<Eigen::Quaterniond> q0(nt);
  for (int t = 0; t < nt; ++t) {
    Mat3 Dm;
    do Dm = Mat3::Random() * 0.01;
    while (std::abs(Dm.determinant()) < 1e-7);
    Dm_inv[t] = Dm.inverse();
    vol[t] = std::abs(Dm.determinant()) / 6;
    Mat3 F;
    switch (t % 7) {
      case 0:
      case 1: F = stretched(rng, random_rotation(rng, 3.1), 0.2); break;                 // warm below
      case 2: F = stretched(rng, random_rotation(rng, 3.1), 0.4); break;                 // cold start
      case 3: F = random_rotation(rng, 3.1) * Vec3(1.1, 0.9, -0.4).asDiagonal(); break;  // inverted
      case 4: F = random_rotation(rng, 3.1) * Vec3(1, 1, 0).asDiagonal(); break;         // flattened
      case 5: F = t % 2 ? Mat3::Zero() : Mat3(Mat3::Random() * 1e4); break;              // collapsed / huge
      default: F = Mat3::Random() * 1e-6;
    }
    q0[t] = Eigen::Quaterniond::Identity();
    if (t % 7 <= 1) {  // warm: the converged rotation, turned a little
      extract_rotation(F, q0[t], 200, 1e-14);
      q0[t] = q0[t] * Eigen::Quaterniond(Eigen::AngleAxisd(1e-3 * (t % 3), Vec3(u(rng), u(rng), 1).normalized()));
    }
    const Mat3 Ds = F * Dm;
    const Vec3 o(u(rng), u(rng), u(rng));
    x.row(4 * t) = o.transpose();
    for (int k = 0; k < 3; ++k) x.row(4 * t + k + 1) = (o + Ds.col(k)).transpose();
    for (int k = 0; k < 4; ++k) T(t, k) = 4 * t + k;
  }
  const double mu = 5e3, lambda = 4e4;
  const TetKernel k{x, T, Dm_inv, vol, mu, lambda, 8, 1e-7};
  auto run = [&](bool simd) {
    std::vector<Eigen::Quaterniond> q = q0;
    std::vector<Mat3> R(nt), PV(nt);
    corotate_tets(k, 0, nt, q.data(), R.data(), PV.data(), simd);
    return std::make_tuple(q, R, PV);
  };
  const auto [qs, Rs, PVs] = run(false);
  for (int t = 0; t < nt; ++t) {
    ASSERT_TRUE(qs[t].coeffs().allFinite() && PVs[t].allFinite()) << t;
    EXPECT_LT((Rs[t] - qs[t].toRotationMatrix()).norm(), 1e-14) << t;
    Mat3 Ds;
    for (int c = 0; c < 3; ++c) Ds.col(c) = (x.row(4 * t + c + 1) - x.row(4 * t)).transpose();
    const Mat3 F = Ds * Dm_inv[t], S = Rs[t].transpose() * F;
    const Mat3 eps = 0.5 * (S + S.transpose()) - Mat3::Identity();
    const Mat3 PV = vol[t] * Rs[t] * (2 * mu * eps + lambda * eps.trace() * Mat3::Identity());
    EXPECT_LE((PVs[t] - PV).norm(), 1e-12 * (PV.norm() + vol[t] * lambda)) << t;
  }
  if (!simd_available()) GTEST_SKIP() << "no AVX2 on this CPU: the four-lane path does not run here";
  const auto [qv, Rv, PVv] = run(true);
  for (int t = 0; t < nt; ++t) {
    EXPECT_EQ(qv[t].coeffs(), qs[t].coeffs()) << t;
    EXPECT_EQ(Rv[t], Rs[t]) << t;
    EXPECT_EQ(PVv[t], PVs[t]) << t;
  }
}
