// sim/models/block_matrix: the sweep order's colouring, the block-CSR pattern and its mirrors, and
// the block product (scalar and AVX2) against a dense product.
#include <gtest/gtest.h>

#include <random>

#include "sim/base/simd_available.hpp"
#include "sim/mesh/mesher.hpp"
#include "sim/models/block_matrix.hpp"

using namespace sim;

namespace {

RestData ball_rest() {
  TetMesh m = mesh_shape(ShapeSpec{"sphere", Vec3(0.01, 0, 0), 0.003});
  validate_mesh(m, "ball");
  return compute_rest_data(m, 1000);
}

// A symmetric matrix on A's pattern: random upper blocks, the lower ones mirrored.
void fill_symmetric(BlockMatrix& A, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1, 1);
  for (int r = 0; r < A.size(); ++r)
    for (int k = A.diag[r]; k < A.row[r + 1]; ++k) {
      Mat3 B;
      for (int i = 0; i < 9; ++i) B(i / 3, i % 3) = u(rng);
      if (k == A.diag[r]) B = 0.5 * (B + B.transpose()).eval();
      A.blocks[k] = B;
    }
  A.mirror_lower(std::vector<char>(A.size(), 1), 0, A.size());
}

}  // namespace

TEST(BlockMatrix, ColoursSeparateNeighboursAndThePatternIsTheEdgeGraph) {
  const RestData rd = ball_rest();
  const BlockMatrix A(rd.adj);
  const int n = A.size();
  ASSERT_EQ(n, rd.adj.num_vertices());
  ASSERT_GT(A.colour_start.size(), 2u);
  std::vector<int> colour(n);
  for (size_t c = 0; c + 1 < A.colour_start.size(); ++c)
    for (int r = A.colour_start[c]; r < A.colour_start[c + 1]; ++r) colour[r] = static_cast<int>(c);
  for (int r = 0; r < n; ++r) {
    EXPECT_EQ(A.rank[A.order[r]], r);
    const int i = A.order[r];
    ASSERT_EQ(A.row[r + 1] - A.row[r], 1 + static_cast<int>(rd.adj.of(i).size())) << r;
    EXPECT_EQ(A.col[A.diag[r]], r);
    for (int k = A.row[r]; k < A.row[r + 1]; ++k) {
      if (k > A.row[r]) { EXPECT_LT(A.col[k - 1], A.col[k]) << "row " << r << " not ascending"; }
      const int c = A.col[k];
      EXPECT_EQ(A.col[A.mirror[k]], r);
      EXPECT_EQ(A.mirror[A.mirror[k]], k);
      if (c != r) { EXPECT_NE(colour[c], colour[r]) << "rows " << r << " and " << c << " share a colour and couple"; }
    }
  }
  for (int r = 0; r < n; ++r)
    for (int k = A.row[r]; k < A.row[r + 1]; ++k) EXPECT_EQ(A.slot(r, A.col[k]), k);
}

TEST(BlockMatrix, ProductEqualsTheDenseProductAndAvx2IsBitwiseScalar) {
  const RestData rd = ball_rest();
  BlockMatrix A(rd.adj);
  std::mt19937 rng(5);
  fill_symmetric(A, rng);
  const int n = A.size();
  Eigen::MatrixXd D = Eigen::MatrixXd::Zero(3 * n, 3 * n);
  for (int r = 0; r < n; ++r)
    for (int k = A.row[r]; k < A.row[r + 1]; ++k) D.block<3, 3>(3 * r, 3 * A.col[k]) = A.blocks[k];
  EXPECT_LT((D - D.transpose()).norm(), 1e-15 * D.norm()) << "mirror_lower leaves the matrix symmetric";
  Eigen::VectorXd p = Eigen::VectorXd::Random(3 * n), out(3 * n), out_avx(3 * n);
  A.multiply(p.data(), out.data(), 0, n, false);
  EXPECT_LT((out - D * p).norm(), 1e-12 * (D * p).norm());
  if (!simd_available()) GTEST_SKIP() << "no AVX2 on this CPU";
  A.multiply(p.data(), out_avx.data(), 0, n, true);
  for (int i = 0; i < 3 * n; ++i) ASSERT_EQ(out_avx[i], out[i]) << i;
}
