#include <gtest/gtest.h>

#include "sim/mesh/mesh.hpp"
#include "sim/mesh/mesher.hpp"

using namespace sim;

static TetMesh single_tet() {
  TetMesh m;
  m.V.resize(4, 3);
  m.V << 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1;
  m.T.resize(1, 4);
  m.T << 0, 1, 2, 3;
  return m;
}

TEST(Mesh, ReorientsNegativeTetsAndCountsThem) {
  TetMesh m = single_tet();
  m.T << 0, 2, 1, 3;  // negative
  auto rep = validate_mesh(m, "t");
  EXPECT_EQ(rep.reoriented_tets, 1);
  EXPECT_GT(tet_signed_volume(row3(m.V, m.T(0, 0)), row3(m.V, m.T(0, 1)), row3(m.V, m.T(0, 2)), row3(m.V, m.T(0, 3))),
            0);
}

TEST(Mesh, RejectsBadIndicesRepeatsAndDegenerateTets) {
  TetMesh m = single_tet();
  m.T << 0, 1, 2, 4;
  EXPECT_THROW(validate_mesh(m, "t"), InputError);
  m = single_tet();
  m.T << 0, 1, 1, 3;
  EXPECT_THROW(validate_mesh(m, "t"), InputError);
  m = single_tet();
  m.V.row(3) << 0.5, 0.5, 0.0;  // coplanar: zero volume
  try {
    validate_mesh(m, "file.vtk");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("file.vtk: tet 0"), std::string::npos) << e.what();
  }
}

TEST(Mesh, DropsUnreferencedVertices) {
  TetMesh m = single_tet();
  m.V.conservativeResize(5, 3);
  m.V.row(4) << 5, 5, 5;
  auto rep = validate_mesh(m, "t");
  EXPECT_EQ(rep.removed_unreferenced_vertices, 1);
  EXPECT_EQ(m.V.rows(), 4);
}

TEST(Mesh, BoundaryFacesOutwardAndClosed) {
  TetMesh m = grid_box(Vec3(0, 0, 0), Vec3(1, 2, 3), 3, 4, 5);
  MatX3i F = boundary_faces(m.T);
  // Surface area and enclosed volume from the divergence theorem.
  double vol = 0, area = 0;
  for (int f = 0; f < F.rows(); ++f) {
    Vec3 a = row3(m.V, F(f, 0)), b = row3(m.V, F(f, 1)), c = row3(m.V, F(f, 2));
    vol += a.dot(b.cross(c)) / 6.0;
    area += 0.5 * (b - a).cross(c - a).norm();
  }
  EXPECT_NEAR(vol, 6.0, 1e-12);  // positive only if all faces point outward
  EXPECT_NEAR(area, 2 * (2 + 3 + 6), 1e-12);
  EXPECT_EQ(F.rows(), 2 * (2 * (3 * 4 + 4 * 5 + 3 * 5)));
}

TEST(Mesh, AdjacencySymmetricSortedAndRestData) {
  TetMesh m = grid_box(Vec3(0, 0, 0), Vec3(1, 1, 1), 2, 2, 2);
  RestData rd = compute_rest_data(m, 1000.0);
  for (int i = 0; i < rd.adj.num_vertices(); ++i) {
    auto n = rd.adj.of(i);
    EXPECT_TRUE(std::is_sorted(n.begin(), n.end()));
    for (int j : n) {
      auto nj = rd.adj.of(j);
      EXPECT_TRUE(std::binary_search(nj.begin(), nj.end(), i));
    }
  }
  EXPECT_NEAR(rd.total_volume, 1.0, 1e-12);
  EXPECT_NEAR(rd.mass.sum(), 1000.0, 1e-9);
  for (int t = 0; t < m.T.rows(); ++t) EXPECT_GT(rd.volume[t], 0);
}

TEST(Mesh, DihedralAnglesOfRegularTet) {
  Vec3 a(1, 1, 1), b(1, -1, -1), c(-1, 1, -1), d(-1, -1, 1);
  for (double x : dihedral_angles(a, b, c, d)) EXPECT_NEAR(x, std::acos(1.0 / 3.0), 1e-12);
}

TEST(Mesh, StatsOfUnitCube) {
  TetMesh m = grid_box(Vec3(0, 0, 0), Vec3(1, 1, 1), 1, 1, 1);
  auto s = mesh_stats(m);
  EXPECT_EQ(s.tets, 6);
  EXPECT_EQ(s.vertices, 8);
  EXPECT_EQ(s.boundary_faces, 12);
  EXPECT_NEAR(s.volume, 1.0, 1e-12);
  EXPECT_NEAR(s.min_dihedral_deg, 45.0, 1e-9);
  EXPECT_NEAR(s.max_dihedral_deg, 90.0, 1e-9);
}
