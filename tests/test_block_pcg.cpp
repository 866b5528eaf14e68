// sim/models/block_pcg: the preconditioned CG on a block matrix against a dense solve, with fixed
// rows, both preconditioners, the warm start's history and any thread count.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <random>

#include "sim/mesh/mesher.hpp"
#include "sim/models/block_pcg.hpp"

using namespace sim;

namespace {

// An SPD system on a ball's edge graph: per edge an SPD 3×3 block K_e (+K_e on both diagonals,
// −K_e off them), plus a mass m·I on every diagonal; as a stiffness matrix is.
struct System {
  RestData rd;
  BlockMatrix A;
  Eigen::MatrixXd D;  // the same matrix, dense, by position
  explicit System(unsigned seed) {
    TetMesh m = mesh_shape(ShapeSpec{"sphere", Vec3(0.01, 0, 0), 0.003});
    validate_mesh(m, "ball");
    rd = compute_rest_data(m, 1000);
    A = BlockMatrix(rd.adj);
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(-1, 1);
    for (auto& B : A.blocks) B.setZero();
    const int n = A.size();
    for (int r = 0; r < n; ++r) A.blocks[A.diag[r]] += 0.05 * Mat3::Identity();
    for (int r = 0; r < n; ++r)
      for (int k = A.diag[r] + 1; k < A.row[r + 1]; ++k) {
        Mat3 G;
        for (int i = 0; i < 9; ++i) G(i / 3, i % 3) = u(rng);
        const Mat3 K = G * G.transpose() + 0.1 * Mat3::Identity();
        A.blocks[k] = -K;
        A.blocks[A.diag[r]] += K;
        A.blocks[A.diag[A.col[k]]] += K;
      }
    A.mirror_lower(std::vector<char>(n, 1), 0, n);
    D = Eigen::MatrixXd::Zero(3 * n, 3 * n);
    for (int r = 0; r < n; ++r)
      for (int k = A.row[r]; k < A.row[r + 1]; ++k) D.block<3, 3>(3 * r, 3 * A.col[k]) = A.blocks[k];
  }
};

Eigen::VectorXd flat(const MatX3& x) { return Eigen::Map<const Eigen::VectorXd>(x.data(), x.size()); }

// The dense solution with the fixed rows held at x0's values.
Eigen::VectorXd dense_solve(const System& s, const MatX3& rhs, const MatX3& x0, const std::vector<char>& fixed) {
  const int n = s.A.size();
  std::vector<int> free_i, fix_i;
  for (int r = 0; r < n; ++r)
    for (int c = 0; c < 3; ++c) (fixed[r] ? fix_i : free_i).push_back(3 * r + c);
  const Eigen::VectorXd b = flat(rhs), xv = flat(x0);
  Eigen::MatrixXd Aff(free_i.size(), free_i.size());
  Eigen::VectorXd bf(free_i.size());
  for (size_t i = 0; i < free_i.size(); ++i) {
    bf[i] = b[free_i[i]];
    for (int j : fix_i) bf[i] -= s.D(free_i[i], j) * xv[j];
    for (size_t j = 0; j < free_i.size(); ++j) Aff(i, j) = s.D(free_i[i], free_i[j]);
  }
  const Eigen::VectorXd xf = Aff.ldlt().solve(bf);
  Eigen::VectorXd x = xv;
  for (size_t i = 0; i < free_i.size(); ++i) x[free_i[i]] = xf[i];
  return x;
}

SolverOptions tight(Preconditioner p) {
  SolverOptions o;
  o.preconditioner = p;
  o.cg_tolerance = 1e-12;
  o.cg_max_iterations = 2000;
  o.warm_start_history = 0;
  return o;
}

}  // namespace

class Pcg : public ::testing::TestWithParam<Preconditioner> {};
INSTANTIATE_TEST_SUITE_P(Preconditioners, Pcg, ::testing::Values(Preconditioner::Ssor, Preconditioner::BlockJacobi));

TEST_P(Pcg, SolvesTheSystemAsADenseSolveDoesAndKeepsFixedRows) {
  const System s(3);
  const int n = s.A.size();
  BlockPcg cg(s.A, tight(GetParam()), nullptr);
  const MatX3 rhs = MatX3::Random(n, 3);
  MatX3 x0 = MatX3::Random(n, 3);
  std::vector<char> fixed(n, 0);
  for (int r = 0; r < n; r += 7) fixed[r] = 1;
  cg.x() = x0;
  cg.fixed() = fixed;
  const CgStats st = cg.solve(rhs, std::vector<char>(n, 1), flat(rhs).norm(), true);
  EXPECT_GT(st.iterations, 0);
  EXPECT_LT(st.residual, 1e-12);
  const Eigen::VectorXd ref = dense_solve(s, rhs, x0, fixed);
  EXPECT_LT((flat(cg.x()) - ref).norm(), 1e-9 * ref.norm());
  for (int r = 0; r < n; ++r)
    if (fixed[r]) { EXPECT_EQ(cg.x().row(r), x0.row(r)) << r; }
}

TEST_P(Pcg, AnyThreadCountGivesBitwiseTheSameSolution) {
  const System s(4);
  const int n = s.A.size();
  const MatX3 rhs = MatX3::Random(n, 3);
  auto solve = [&](ThreadPool* pool) {
    SolverOptions o = tight(GetParam());
    o.cg_tolerance = 1e-6;
    BlockPcg cg(s.A, o, pool);
    cg.x() = MatX3::Zero(n, 3);
    cg.fixed() = std::vector<char>(n, 0);
    cg.solve(rhs, std::vector<char>(n, 1), flat(rhs).norm(), true);
    return MatX3(cg.x());
  };
  ThreadPool two(2), three(3);
  const MatX3 serial = solve(nullptr);
  EXPECT_TRUE(solve(&two) == serial);
  EXPECT_TRUE(solve(&three) == serial);
}

// A slowly changing system's solutions: with the warm start moved along the last two changes, the
// same tolerance takes fewer iterations than from the last solution alone.
TEST(Pcg, WarmStartHistoryTakesFewerIterationsOnASmoothSequence) {
  const System s(5);
  const int n = s.A.size();
  const MatX3 b0 = MatX3::Random(n, 3), b1 = MatX3::Random(n, 3);
  auto total = [&](int history) {
    SolverOptions o;
    o.warm_start_history = history;
    o.cg_tolerance = 1e-8;
    o.cg_max_iterations = 2000;
    BlockPcg cg(s.A, o, nullptr);
    cg.x() = MatX3::Zero(n, 3);
    cg.fixed() = std::vector<char>(n, 0);
    long it = 0;
    for (int k = 0; k < 20; ++k) {
      const MatX3 rhs = std::cos(0.05 * k) * b0 + std::sin(0.05 * k) * b1;
      it += cg.solve(rhs, std::vector<char>(n, k == 0), b0.norm(), true).iterations;
    }
    return it;
  };
  const long plain = total(0), extrapolated = total(2);
  EXPECT_LT(extrapolated, plain);
}
