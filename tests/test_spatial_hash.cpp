#include <gtest/gtest.h>

#include <random>

#include "sim/contact/spatial_hash.hpp"
#include "sim/mesh/mesher.hpp"

using namespace sim;

namespace {
void expect_same(const MatX3& XA, const MatX3& XB, const MatX4i& TB, double cell) {
  const double ell = mean_edge_length(XB, TB);
  const double eps = 1e-12 * ell * ell * ell;
  Aabb region = bounds(XA).intersect(bounds(XB));
  SpatialHash h;
  sim::PointsInTetsScratch scratch;
  std::vector<PointInTet> fast, slow;
  detect_points_in_tets({XA, XB, TB, region, cell, eps}, h, scratch, fast);
  detect_points_in_tets_brute(XA, XB, TB, eps, slow);
  ASSERT_EQ(fast.size(), slow.size());
  for (size_t k = 0; k < fast.size(); ++k) {
    EXPECT_EQ(fast[k].vertex, slow[k].vertex);
    EXPECT_EQ(fast[k].tet, slow[k].tet);
    EXPECT_TRUE((fast[k].bary.array() == slow[k].bary.array()).all());
  }
  // Reusing the table (new time stamp, no clearing) gives the same answer.
  detect_points_in_tets({XA, XB, TB, region, cell, eps}, h, scratch, fast);
  EXPECT_EQ(fast.size(), slow.size());
}
}  // namespace

TEST(SpatialHash, MatchesBruteForceOnRandomPoints) {
  TetMesh B = mesh_shape(ShapeSpec{"sphere", Vec3(0.01, 0, 0), 0.003});
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> U(-0.012, 0.012);
  for (int trial = 0; trial < 3; ++trial) {
    MatX3 XA(3000, 3);
    for (int i = 0; i < XA.rows(); ++i) XA.row(i) << U(rng), U(rng), U(rng);
    for (double cell : {0.001, 0.003, 0.01}) expect_same(XA, B.V, B.T, cell);
  }
}

TEST(SpatialHash, MatchesBruteForceOnStructuredOverlap) {
  TetMesh A = grid_box(Vec3(0, 0, 0), Vec3(0.02, 0.02, 0.02), 6, 6, 6);
  TetMesh B = grid_box(Vec3(0.0101, -0.003, 0.0049), Vec3(0.04, 0.03, 0.03), 7, 5, 6);
  ASSERT_NO_FATAL_FAILURE(expect_same(A.V, B.V, B.T, 0.0035));
  ASSERT_NO_FATAL_FAILURE(expect_same(B.V, A.V, A.T, 0.0035));
  // Negative coordinates exercise the real floor.
  MatX3 shifted = A.V.rowwise() - Eigen::RowVector3d(0.015, 0.015, 0.015);
  MatX3 shiftedB = B.V.rowwise() - Eigen::RowVector3d(0.015, 0.015, 0.015);
  ASSERT_NO_FATAL_FAILURE(expect_same(shifted, shiftedB, B.T, 0.0035));
}

TEST(SpatialHash, PrimeTableAndNoHitsOutsideRegion) {
  EXPECT_EQ(next_prime(100), 101u);
  EXPECT_EQ(next_prime(97), 97u);
  SpatialHash h;
  h.begin(0.01, 1000);
  EXPECT_EQ(h.table_size(), next_prime(2000));
  TetMesh B = grid_box(Vec3(0, 0, 0), Vec3(1, 1, 1), 2, 2, 2);
  MatX3 XA(1, 3);
  XA << 0.5, 0.5, 0.5;
  sim::PointsInTetsScratch scratch;
  std::vector<PointInTet> out;
  Aabb far{Vec3(2, 2, 2), Vec3(3, 3, 3)};
  detect_points_in_tets({XA, B.V, B.T, far, 0.5, 1e-12}, h, scratch, out);
  EXPECT_TRUE(out.empty());
}

namespace {
// One body made of two boxes (two components) that overlap by `overlap` along x.
TetMesh two_boxes(double overlap) {
  TetMesh a = grid_box(Vec3(0, 0, 0), Vec3(0.01, 0.01, 0.01), 4, 4, 4);
  TetMesh b = grid_box(Vec3(0.01 - overlap, 0.001, 0.0005), Vec3(0.02 - overlap, 0.011, 0.0105), 4, 4, 4);
  TetMesh m;
  m.V.resize(a.V.rows() + b.V.rows(), 3);
  m.V << a.V, b.V;
  m.T.resize(a.T.rows() + b.T.rows(), 4);
  m.T << a.T, (b.T.array() + int(a.V.rows())).matrix();
  return m;
}
void expect_self_same(const MatX3& X, const MatX4i& T, const Adjacency& adj, double cell, size_t* count = nullptr) {
  const double ell = mean_edge_length(X, T);
  const double eps = 1e-12 * ell * ell * ell;
  SpatialHash h;
  sim::PointsInTetsScratch scratch;
  std::vector<PointInTet> fast, slow;
  detect_points_in_tets({X, X, T, bounds(X), cell, eps, &adj}, h, scratch, fast);
  detect_points_in_tets_brute(X, X, T, eps, slow, &adj);
  ASSERT_EQ(fast.size(), slow.size());
  for (size_t k = 0; k < fast.size(); ++k) {
    EXPECT_EQ(fast[k].vertex, slow[k].vertex);
    EXPECT_EQ(fast[k].tet, slow[k].tet);
    EXPECT_FALSE(tet_touches_ring(T, fast[k].tet, fast[k].vertex, adj));
  }
  if (count) *count = fast.size();
}
}  // namespace

TEST(SpatialHash, SelfCollisionMatchesBruteForceAndIgnoresTheOneRing) {
  // At rest a conforming mesh has no self-contacts at all.
  TetMesh box = grid_box(Vec3(0, 0, 0), Vec3(0.01, 0.01, 0.01), 5, 5, 5);
  const Adjacency adj = edge_adjacency(int(box.V.rows()), box.T);
  size_t n = 99;
  ASSERT_NO_FATAL_FAILURE(expect_self_same(box.V, box.T, adj, 0.002, &n));
  EXPECT_EQ(n, 0u);
  // Jittered by 40 % of an edge: many tets invert locally; the fast query still equals brute force.
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> U(-0.0008, 0.0008);
  MatX3 X = box.V;
  for (int i = 0; i < X.rows(); ++i) X.row(i) += Eigen::RowVector3d(U(rng), U(rng), U(rng));
  ASSERT_NO_FATAL_FAILURE(expect_self_same(X, box.T, adj, 0.002));
  // Two overlapping parts of one body: the overlap is found from both sides.
  TetMesh m = two_boxes(0.003);
  const Adjacency adj2 = edge_adjacency(int(m.V.rows()), m.T);
  ASSERT_NO_FATAL_FAILURE(expect_self_same(m.V, m.T, adj2, 0.0025, &n));
  EXPECT_GT(n, 20u);
}
