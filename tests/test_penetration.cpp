#include <gtest/gtest.h>

#include "sim/contact/penetration.hpp"
#include "sim/mesh/mesher.hpp"

using namespace sim;

TEST(ProbeDepth, ExactOnAnalyticCases) {
  MatX3 X(4, 3);
  X << 0.0, 0, 0.007, 0.003, 0.004, 0, 0.02, 0, 0, 0, 0, 0;
  std::vector<SphereHit> hits;
  probe_contacts(X, Vec3::Zero(), 0.01, Vec3(0, 0, -1), hits);
  ASSERT_EQ(hits.size(), 3u);
  EXPECT_DOUBLE_EQ(hits[0].d.depth, 0.003);
  EXPECT_TRUE(hits[0].d.dir.isApprox(Vec3(0, 0, 1)));
  EXPECT_DOUBLE_EQ(hits[1].d.depth, 0.005);
  EXPECT_TRUE(hits[1].d.dir.isApprox(Vec3(0.6, 0.8, 0)));
  EXPECT_EQ(hits[2].vertex, 3);  // at the centre: the fallback direction, normalised
  EXPECT_DOUBLE_EQ(hits[2].d.depth, 0.01);
  EXPECT_TRUE(hits[2].d.dir.isApprox(Vec3(0, 0, -1)));
}

namespace {
// A block whose lower part is pushed into a wide slab whose top face is z = 0.
struct SlabCase {
  TetMesh A, B;
  RestData ra, rb;
  MatX3 NB;
  std::vector<PointInTet> hits;
  SlabCase(double h_off) {
    A = grid_box(Vec3(0, 0, -h_off), Vec3(0.02, 0.02, 0.02 - h_off), 10, 10, 10);
    B = grid_box(Vec3(-0.05, -0.05, -0.05), Vec3(0.07, 0.07, 0.0), 12, 12, 5);
    ra = compute_rest_data(A, 1000);
    rb = compute_rest_data(B, 1000);
    NB = vertex_normals(B.V, rb.faces);
    detect_points_in_tets_brute(A.V, B.V, B.T, 1e-15, hits);
  }
};
}  // namespace

TEST(CloseFeatureDepth, BlockPressedIntoSlabGetsTrueDepth) {
  SlabCase c(0.0071);  // levels at z = -0.0071, -0.0051, -0.0031, -0.0011 are inside
  ASSERT_EQ(c.hits.size(), 11u * 11u * 4u);
  SpatialHash th;
  std::vector<DepthResult> d;
  SurfaceView sv{&c.B.V, &c.rb.faces, &c.NB};
  close_feature_depths({c.A.V, c.ra.adj, c.ra.mean_edge, c.hits, sv, bounds(c.A.V).intersect(bounds(c.B.V))}, th, d);
  double worst = 0;
  for (size_t k = 0; k < c.hits.size(); ++k) {
    const double truth = -c.A.V(c.hits[k].vertex, 2);
    worst = std::max(worst, std::abs(d[k].depth - truth));
    EXPECT_FALSE(d[k].fallback);
    EXPECT_GT(d[k].dir.z(), 0.999999);
  }
  EXPECT_LT(worst, 1e-9);
  // Closest surface agrees on this smooth, shallow contact.
  for (size_t k = 0; k < c.hits.size(); k += 7) {
    DepthResult r = closest_surface_depth(row3(c.A.V, c.hits[k].vertex), sv, c.ra.mean_edge);
    EXPECT_NEAR(r.depth, d[k].depth, 1e-9);
    EXPECT_TRUE(r.dir.isApprox(d[k].dir, 1e-6));
  }
}

TEST(CloseFeatureDepth, TotalContainmentFallsBackToClosestSurface) {
  // A small sphere entirely inside a big one: no intersection edges at all.
  TetMesh A = mesh_shape(ShapeSpec{"sphere", Vec3(0.004, 0, 0), 0.002});
  TetMesh B = mesh_shape(ShapeSpec{"sphere", Vec3(0.02, 0, 0), 0.004});
  RestData ra = compute_rest_data(A, 1000), rb = compute_rest_data(B, 1000);
  MatX3 NB = vertex_normals(B.V, rb.faces);
  std::vector<PointInTet> hits;
  detect_points_in_tets_brute(A.V, B.V, B.T, 1e-18, hits);
  ASSERT_EQ(static_cast<int>(hits.size()), A.V.rows());
  SpatialHash th;
  std::vector<DepthResult> d;
  SurfaceView sv{&B.V, &rb.faces, &NB};
  close_feature_depths({A.V, ra.adj, ra.mean_edge, hits, sv, bounds(A.V)}, th, d);
  for (size_t k = 0; k < hits.size(); ++k) {
    EXPECT_TRUE(d[k].fallback);
    EXPECT_TRUE(std::isfinite(d[k].depth));
    EXPECT_NEAR(d[k].dir.norm(), 1.0, 1e-12);
    // The nearest surface of the big sphere is about 2 cm − |p| away.
    EXPECT_NEAR(d[k].depth, 0.02 - row3(A.V, hits[k].vertex).norm(), 0.002);
  }
}
