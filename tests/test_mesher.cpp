#include <gtest/gtest.h>

#include <map>

#include "sim/mesh/mesher.hpp"
#include "sim/io/surface.hpp"

using namespace sim;

namespace {
void expect_quality(const TetMesh& m, double expect_volume, double vol_tol, double min_dihedral) {
  TetMesh copy = m;
  auto rep = validate_mesh(copy, "procedural");
  EXPECT_EQ(rep.reoriented_tets, 0);  // no inverted tets come out of the mesher
  auto st = mesh_stats(m);
  EXPECT_GE(st.min_dihedral_deg, min_dihedral);
  EXPECT_NEAR(st.volume, expect_volume, vol_tol * expect_volume);
}
}  // namespace

TEST(Mesher, SphereHasVolumeAndQuality) {
  ShapeSpec s{"sphere", Vec3(0.01, 0, 0), 0.002};
  TetMesh m = mesh_shape(s);
  expect_quality(m, 4.0 / 3.0 * M_PI * 1e-6, 0.08, 12.0);
  // Boundary vertices lie close to the sphere after snapping.
  RestData rd = compute_rest_data(m, 1000);
  double worst = 0;
  for (int v : rd.surface_verts) worst = std::max(worst, std::abs(row3(m.V, v).norm() - 0.01));
  EXPECT_LT(worst, 0.5 * s.h);
}

TEST(Mesher, EllipsoidAndKidneyMeshWithoutInversions) {
  ShapeSpec e{"ellipsoid", Vec3(0.03, 0.02, 0.01), 0.003};
  expect_quality(mesh_shape(e), 4.0 / 3.0 * M_PI * 0.03 * 0.02 * 0.01, 0.1, 12.0);
  ShapeSpec k{"kidney", Vec3(1, 1, 1), 0.005};
  TetMesh km = mesh_shape(k);
  auto st = mesh_stats(km);
  EXPECT_GE(st.min_dihedral_deg, 12.0);
  Vec3 ext = st.bbox_max - st.bbox_min;
  // About 11 × 6 × 3 cm.
  EXPECT_NEAR(ext.x(), 0.11, 0.012);
  EXPECT_NEAR(ext.y(), 0.065, 0.012);
  EXPECT_NEAR(ext.z(), 0.03, 0.008);
  EXPECT_GT(st.tets, 6000);
  EXPECT_LT(st.tets, 16000);
  // Hilum notch: the point at the middle of the concave side is outside.
  EXPECT_GT(sdf_kidney(Vec3(0, -0.026, 0)), 0);
  EXPECT_LT(sdf_kidney(Vec3(0.04, -0.02, 0)), 0);
}

TEST(Mesher, RejectsUnknownShapesAndHugeCounts) {
  EXPECT_THROW(mesh_shape(ShapeSpec{"torus", Vec3(1, 1, 1), 0.01}), InputError);
  EXPECT_THROW(mesh_shape(ShapeSpec{"sphere", Vec3(1, 1, 1), 1e-5}), InputError);
  EXPECT_THROW(mesh_shape(ShapeSpec{"sphere", Vec3(1, 1, 1), -1}), InputError);
  // Counts beyond any integer type (a huge box; a spacing whose cube underflows; huge over huge; a
  // thin axis that would hide a huge one from a volume estimate): each the same one-line error, and
  // no floating-point exception on the way (the test main traps overflow and invalid).
  for (const ShapeSpec& s :
       {ShapeSpec{"box", Vec3(1e300, 1e300, 1e300), 0.01}, ShapeSpec{"sphere", Vec3(1, 1, 1), 1e-300},
        ShapeSpec{"box", Vec3(1e300, 1e300, 1e300), 1e-300}, ShapeSpec{"box", Vec3(1e12, 1e-12, 1e-12), 0.01}}) {
    try {
      mesh_shape(s);
      ADD_FAILURE() << "no error for h = " << s.h;
    } catch (const InputError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("tets before cutting; expected at most 2000000"), std::string::npos) << what;
      EXPECT_EQ(what.find('\n'), std::string::npos) << what;
    }
  }
}

namespace {
// Every face of a tet mesh is shared by at most two tets, and the faces used once form a closed,
// consistently oriented, self-intersection-free surface that encloses the mesh's volume.
SurfaceReport expect_conforming(const TetMesh& m) {
  std::map<std::array<int, 3>, int> uses;
  for (int t = 0; t < m.T.rows(); ++t)
    for (int f = 0; f < 4; ++f) {
      std::array<int, 3> k{m.T(t, (f + 1) % 4), m.T(t, (f + 2) % 4), m.T(t, (f + 3) % 4)};
      std::sort(k.begin(), k.end());
      ++uses[k];
    }
  int over = 0;
  for (const auto& [k, n] : uses) over += n > 2;
  EXPECT_EQ(over, 0);
  SurfaceMesh s{m.V, boundary_faces(m.T)};
  SurfaceReport r = check_and_repair_surface(s, "boundary");
  EXPECT_EQ(r.welded + r.dropped + r.flipped + r.reversed, 0);
  EXPECT_NEAR(r.volume, mesh_stats(m).volume, 1e-9 * r.volume);
  return r;
}

// RMS angle (degrees) between the boundary triangles' normals and the shape's normal at their
// centroids: a staircase shows as faces turned away from the surface.
double normal_error_deg(const TetMesh& m, const Sdf& f, double h) {
  MatX3i F = boundary_faces(m.T);
  double s2 = 0;
  for (int i = 0; i < F.rows(); ++i) {
    const Vec3 a = row3(m.V, F(i, 0)), b = row3(m.V, F(i, 1)), c = row3(m.V, F(i, 2));
    const Vec3 n = (b - a).cross(c - a).normalized(), p = (a + b + c) / 3.0;
    Vec3 g;
    for (int k = 0; k < 3; ++k) {
      Vec3 e = Vec3::Zero();
      e[k] = 1e-3 * h;
      g[k] = f(p + e) - f(p - e);
    }
    const double ang = std::acos(std::clamp(n.dot(g.normalized()), -1.0, 1.0)) * 180 / M_PI;
    s2 += ang * ang;
  }
  return std::sqrt(s2 / F.rows());
}
}  // namespace

TEST(Stuffing, SphereBoundaryLiesOnTheSphereAndConforms) {
  ShapeSpec s{"sphere", Vec3(0.01, 0, 0), 0.002, "stuffing"};
  TetMesh m = mesh_shape(s);
  // The stuffing paper bounds dihedrals to 10.7–164.8° with its own quad parities; this mesh splits
  // quads by vertex order instead, so the bound is checked, not inherited.
  expect_quality(m, 4.0 / 3.0 * M_PI * 1e-6, 0.02, 10.7);
  EXPECT_EQ(expect_conforming(m).components, 1);
  RestData rd = compute_rest_data(m, 1000);
  double worst = 0;
  for (int v : rd.surface_verts) worst = std::max(worst, std::abs(row3(m.V, v).norm() - 0.01));
  EXPECT_LT(worst, 1e-6 * s.h);  // every boundary vertex is a root of the SDF
}

TEST(Stuffing, KidneyAndEllipsoidConformWithASmoothSilhouette) {
  for (double h : {0.0025, 0.005, 0.0075}) {
    ShapeSpec k{"kidney", Vec3(1, 1, 1), h, "stuffing"};
    ShapeSpec lattice = k;
    lattice.mesher = "lattice";
    const TetMesh ms = mesh_shape(k), ml = mesh_shape(lattice);
    SCOPED_TRACE("h = " + std::to_string(h));
    expect_conforming(ms);
    EXPECT_GE(mesh_stats(ms).min_dihedral_deg, 10.7);
    EXPECT_NEAR(mesh_stats(ms).volume, mesh_stats(ml).volume, 0.03 * mesh_stats(ml).volume);
    // The lattice's boundary keeps faces of its staircase turned away from the kidney's normal;
    // the stuffed one follows it.
    const Sdf f = [](const Vec3& p) { return sdf_kidney(p); };
    const double err_s = normal_error_deg(ms, f, h), err_l = normal_error_deg(ml, f, h);
    EXPECT_LT(err_s, 0.5 * err_l) << err_s << " against " << err_l;
  }
  ShapeSpec e{"ellipsoid", Vec3(0.03, 0.02, 0.01), 0.003, "stuffing"};
  const TetMesh me = mesh_shape(e);
  expect_conforming(me);
  expect_quality(me, 4.0 / 3.0 * M_PI * 0.03 * 0.02 * 0.01, 0.02, 10.7);
}

// Over a sweep of spacings, from fine to coarser than the ellipsoid's 8 mm thickness: no inverted or
// degenerate tet, and the min dihedral above the paper's 10.7° (measured 10.95° at worst).
TEST(Stuffing, EverySpacingGivesValidTetsAboveThePapersDihedralBound) {
  int meshes = 0;
  for (const char* shape : {"sphere", "ellipsoid", "kidney"})
    for (double h = 0.0015; h < 0.012; h *= 1.25) {
      SCOPED_TRACE(std::string(shape) + " h = " + std::to_string(h));
      const Vec3 size = std::string(shape) == "kidney" ? Vec3(1, 1, 1) : Vec3(0.01, 0.007, 0.004);
      TetMesh m = mesh_shape(ShapeSpec{shape, size, h, "stuffing"});
      ASSERT_GT(m.T.rows(), 0);
      TetMesh copy = m;
      EXPECT_EQ(validate_mesh(copy, shape).reoriented_tets, 0);
      EXPECT_GE(mesh_stats(m).min_dihedral_deg, 10.7);
      ++meshes;
    }
  EXPECT_EQ(meshes, 30);
}

TEST(Stuffing, UnknownMesherIsRefused) {
  EXPECT_THROW(mesh_shape(ShapeSpec{"sphere", Vec3(0.01, 0, 0), 0.003, "marching"}), InputError);
}
