// sim/rotation: the warm-started polar rotation against the SVD's, its convergence rate, and the
// hard cases (inverted, flattened, zero, huge rotations from a cold start).
#include <gtest/gtest.h>

#include <Eigen/SVD>
#include <random>

#include "sim/models/fem_kernel.hpp"

using namespace sim;

namespace {

// Polar rotation from the SVD (A = UΣVᵀ, R = UVᵀ), for det A > 0.
Mat3 polar_svd(const Mat3& A) {
  Eigen::JacobiSVD<Mat3> svd(A, Eigen::ComputeFullU | Eigen::ComputeFullV);
  return svd.matrixU() * svd.matrixV().transpose();
}

Mat3 random_rotation(std::mt19937& rng, double max_angle) {
  std::uniform_real_distribution<double> u(-1, 1);
  Vec3 axis(u(rng), u(rng), u(rng));
  return Eigen::AngleAxisd(max_angle * std::abs(u(rng)), axis.normalized()).toRotationMatrix();
}

// A = R·S with S symmetric positive definite, principal stretches within 1 ± strain.
Mat3 stretched(std::mt19937& rng, const Mat3& R, double strain) {
  std::uniform_real_distribution<double> u(-1, 1);
  const Mat3 Q = random_rotation(rng, 3.14159);
  const Vec3 s(1 + strain * u(rng), 1 + strain * u(rng), 1 + strain * u(rng));
  return R * Q * s.asDiagonal() * Q.transpose();
}

double angle_between(const Mat3& A, const Mat3& B) {
  return Eigen::AngleAxisd(A.transpose() * B).angle();
}

}  // namespace

TEST(Rotation, MatchesTheSvdPolarRotationFromAColdStart) {
  std::mt19937 rng(7);
  for (int k = 0; k < 500; ++k) {
    const Mat3 R = random_rotation(rng, 3.1);
    const Mat3 A = stretched(rng, R, 0.4);
    Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
    const int it = extract_rotation(A, q, 200, 1e-13);
    ASSERT_LT(it, 200) << "no convergence, case " << k;
    EXPECT_LT(angle_between(q.toRotationMatrix(), polar_svd(A)), 1e-10) << "case " << k;
    EXPECT_NEAR(q.norm(), 1.0, 1e-14);
  }
}

// What the solver relies on: warm started from the last step's rotation, a per-step change of
// 1e-3 rad at 20 % strain converges to 1e-7 rad in at most 2 iterations (measured worst 2 of
// 500). Müller's scalar step alone (factor 1/3 per iteration) misses 1e-7 in 8.
TEST(Rotation, WarmStartConvergesInAFewNewtonIterations) {
  std::mt19937 rng(11);
  int worst = 0;
  for (int k = 0; k < 500; ++k) {
    const Mat3 R = random_rotation(rng, 3.1);
    const Mat3 A = stretched(rng, R, 0.2);
    Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
    extract_rotation(A, q, 200, 1e-14);
    const Mat3 A2 = random_rotation(rng, 1e-3) * A;
    const int it = extract_rotation(A2, q, 8, 1e-7);
    worst = std::max(worst, it);
    EXPECT_LT(angle_between(q.toRotationMatrix(), polar_svd(A2)), 1e-7) << "case " << k;
  }
  EXPECT_LE(worst, 2);
}

// The early stop after a Newton step with |d|³ < tol (no confirming step): the rotation it leaves
// is within tol of the SVD's, over per-step changes of 1e-6 … 3e-2 rad (rotation and strain) and
// strains up to 40 %. (A rule twice as loose in |d| fails here.)
TEST(Rotation, EarlyStopLeavesLessThanTheTolerance) {
  std::mt19937 rng(5);
  int single = 0, n = 0;
  for (double change : {1e-6, 1e-5, 1e-4, 1e-3, 3e-3, 1e-2, 2e-2, 3e-2})
    for (int k = 0; k < 300; ++k) {
      const Mat3 A = stretched(rng, random_rotation(rng, 3.1), 0.4);
      Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
      extract_rotation(A, q, 200, 1e-14);
      Mat3 E = Mat3::Random() * change;  // the strain changes too, not only the rotation
      const Mat3 A2 = random_rotation(rng, change) * A * (Mat3::Identity() + 0.5 * (E + E.transpose()));
      const int it = extract_rotation(A2, q, 8, 1e-7);
      single += it == 1;
      ++n;
      EXPECT_LT(angle_between(q.toRotationMatrix(), polar_svd(A2)), 1e-7) << "change " << change << " case " << k;
    }
  EXPECT_GT(single, n / 2);  // changes up to ~3e-3 rad take one iteration
}

TEST(Rotation, HardCasesStayFiniteUnitRotations) {
  std::mt19937 rng(3);
  std::vector<Mat3> cases;
  cases.push_back(Mat3::Zero());
  cases.push_back(Mat3::Identity() * 1e-30);
  cases.push_back(-Mat3::Identity());                                         // inverted through the centre
  cases.push_back(Vec3(1, 1, -1).asDiagonal());                               // reflected
  cases.push_back(Vec3(1, 1, 0).asDiagonal());                                // flattened to a plane
  cases.push_back(Vec3(1, 0, 0).asDiagonal());                                // collapsed to a line
  cases.push_back(Eigen::AngleAxisd(3.14159265, Vec3::UnitZ()).toRotationMatrix());  // half turn
  cases.push_back(Vec3(1e6, 1e-6, 1).asDiagonal());
  for (int k = 0; k < 200; ++k) cases.push_back(Mat3::Random() * 1e3);  // anything, inverted half the time
  for (const Mat3& A : cases) {
    for (const Eigen::Quaterniond& q0 :
         {Eigen::Quaterniond::Identity(), Eigen::Quaterniond(random_rotation(rng, 3.1))}) {
      Eigen::Quaterniond q = q0;
      extract_rotation(A, q, 8, 1e-7);
      ASSERT_TRUE(q.coeffs().allFinite()) << A;
      EXPECT_NEAR(q.norm(), 1.0, 1e-12);
    }
  }
}

// An inverted tet (det A < 0) has no proper polar rotation; the iteration must still land on a
// rotation that makes RᵀA's skew part vanish or stay bounded — here: the same rotation the
// solver's energy sees from either start, to the tolerance.
TEST(Rotation, InvertedTetConvergesFromAnyStart) {
  const Mat3 A = Vec3(1.2, 0.9, -0.3).asDiagonal();  // one axis pushed through
  const Mat3 R = Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized()).toRotationMatrix();
  Eigen::Quaterniond q1 = Eigen::Quaterniond::Identity(), q2(Eigen::AngleAxisd(0.4, Vec3::UnitX()));
  extract_rotation(R * A, q1, 200, 1e-13);
  extract_rotation(R * A, q2, 200, 1e-13);
  const Mat3 S1 = q1.toRotationMatrix().transpose() * R * A;
  EXPECT_LT((S1 - S1.transpose()).norm(), 1e-9);
  EXPECT_LT(angle_between(q1.toRotationMatrix(), q2.toRotationMatrix()), 1e-8);
}

// corotate_tets four tets at a time (AVX2) against its scalar path, tet by tet, to the bit: q, R
// and V·P over a mix that puts lanes of different kinds side by side — warm starts that stop after
// one iteration, cold starts far from the answer (many iterations, the sin/cos branch), inverted,
// flattened and collapsed tets (a zero F: the lane that iterates on the identity), huge and tiny
// ones; and both paths against the formulas (R the matrix of q, PV = V·R·σ(sym(RᵀF) − I)).
TEST(Rotation, FourLaneTetKernelIsBitwiseTheScalarOne) {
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
    do Dm = Mat3::Random() * 0.01; while (std::abs(Dm.determinant()) < 1e-7);
    Dm_inv[t] = Dm.inverse();
    vol[t] = std::abs(Dm.determinant()) / 6;
    Mat3 F;
    switch (t % 7) {
      case 0: case 1: F = stretched(rng, random_rotation(rng, 3.1), 0.2); break;  // warm below
      case 2: F = stretched(rng, random_rotation(rng, 3.1), 0.4); break;           // cold start
      case 3: F = random_rotation(rng, 3.1) * Vec3(1.1, 0.9, -0.4).asDiagonal(); break;  // inverted
      case 4: F = random_rotation(rng, 3.1) * Vec3(1, 1, 0).asDiagonal(); break;         // flattened
      case 5: F = t % 2 ? Mat3::Zero() : Mat3(Mat3::Random() * 1e4); break;  // collapsed / huge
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
