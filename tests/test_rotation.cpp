// sim/rotation: the warm-started polar rotation against the SVD's, its convergence rate, and the
// hard cases (inverted, flattened, zero, huge rotations from a cold start).
#include <gtest/gtest.h>

#include <Eigen/SVD>
#include <random>

#include "rotation_test_util.hpp"
#include "sim/models/rotation.hpp"

using namespace sim;
using namespace sim::test;

namespace {

// Polar rotation from the SVD (A = UΣVᵀ, R = UVᵀ), for det A > 0.
Mat3 polar_svd(const Mat3& A) {
  Eigen::JacobiSVD<Mat3> svd(A, Eigen::ComputeFullU | Eigen::ComputeFullV);
  return svd.matrixU() * svd.matrixV().transpose();
}

double angle_between(const Mat3& A, const Mat3& B) { return Eigen::AngleAxisd(A.transpose() * B).angle(); }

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
  cases.push_back(-Mat3::Identity());                                                // inverted through the centre
  cases.push_back(Vec3(1, 1, -1).asDiagonal());                                      // reflected
  cases.push_back(Vec3(1, 1, 0).asDiagonal());                                       // flattened to a plane
  cases.push_back(Vec3(1, 0, 0).asDiagonal());                                       // collapsed to a line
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
