#include <gtest/gtest.h>

#include "sim/mesh/mesher.hpp"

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
