// Surface readers (STL ASCII and binary, OBJ, PLY ASCII and binary), the surface check and its
// repairs, (with the TetGen component) the sphere meshed from its surface, and STL written by Gmsh.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <sstream>

#include "sim/io/process.hpp"
#include "sim/io/mesh_io.hpp"
#include "sim/io/surface.hpp"
#include "sim/io/surface_mesher.hpp"
#include "test_util.hpp"
#ifdef SOFTCONTACT_HAVE_TETGEN
#include "sim/copyleft/tetgen.hpp"
#endif

using namespace sim;
using testutil::error_of;

namespace {

// A cube of side 2 centred at the origin, outward.
SurfaceMesh cube() {
  SurfaceMesh s;
  s.V.resize(8, 3);
  for (int i = 0; i < 8; ++i) s.V.row(i) << (i & 1 ? 1 : -1), (i & 2 ? 1 : -1), (i & 4 ? 1 : -1);
  s.F.resize(12, 3);
  s.F << 0, 2, 1, 1, 2, 3, 4, 5, 6, 5, 7, 6, 0, 1, 4, 1, 5, 4, 2, 6, 3, 3, 6, 7, 0, 4, 2, 2, 4, 6, 1, 3, 5, 3, 7, 5;
  return s;
}

// The icosahedron subdivided `levels` times, on a sphere of radius r.
SurfaceMesh icosphere(int levels, double r) {
  const double t = (1 + std::sqrt(5.0)) / 2;
  std::vector<Vec3> V = {{-1, t, 0},  {1, t, 0},  {-1, -t, 0}, {1, -t, 0}, {0, -1, t},  {0, 1, t},
                         {0, -1, -t}, {0, 1, -t}, {t, 0, -1},  {t, 0, 1},  {-t, 0, -1}, {-t, 0, 1}};
  std::vector<std::array<int, 3>> F = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                                       {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                                       {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                                       {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  for (auto& v : V) v.normalize();
  for (int l = 0; l < levels; ++l) {
    std::map<std::pair<int, int>, int> mid;
    auto m = [&](int a, int b) {
      auto k = std::minmax(a, b);
      auto it = mid.find(k);
      if (it != mid.end()) return it->second;
      V.push_back((V[a] + V[b]).normalized());
      return mid[k] = static_cast<int>(V.size()) - 1;
    };
    std::vector<std::array<int, 3>> G;
    for (auto [a, b, c] : F) {
      const int ab = m(a, b), bc = m(b, c), ca = m(c, a);
      G.insert(G.end(), {{a, ab, ca}, {b, bc, ab}, {c, ca, bc}, {ab, bc, ca}});
    }
    F = G;
  }
  SurfaceMesh s;
  s.V.resize(static_cast<int>(V.size()), 3);
  for (size_t i = 0; i < V.size(); ++i) s.V.row(static_cast<int>(i)) = r * V[i].transpose();
  s.F.resize(static_cast<int>(F.size()), 3);
  for (size_t i = 0; i < F.size(); ++i) s.F.row(static_cast<int>(i)) << F[i][0], F[i][1], F[i][2];
  return s;
}

std::string to_obj(const SurfaceMesh& s) {
  std::ostringstream o;
  o.precision(17);
  o << "# written by the test\no cube\n";
  for (int i = 0; i < s.V.rows(); ++i) o << "v " << s.V(i, 0) << " " << s.V(i, 1) << " " << s.V(i, 2) << "\n";
  for (int f = 0; f < s.F.rows(); ++f)
    o << "f " << s.F(f, 0) + 1 << " " << s.F(f, 1) + 1 << " " << s.F(f, 2) + 1 << "\n";
  return o.str();
}

std::string to_ply(const SurfaceMesh& s, bool binary) {
  std::ostringstream o;
  o << "ply\nformat " << (binary ? "binary_little_endian" : "ascii") << " 1.0\ncomment by the test\n"
    << "element vertex " << s.V.rows() << "\nproperty float x\nproperty float y\nproperty float z\n"
    << "property uchar red\nelement face " << s.F.rows() << "\nproperty list uchar int vertex_indices\n"
    << "element edge 0\nproperty int vertex1\nend_header\n";
  std::string b = o.str();
  for (int i = 0; i < s.V.rows(); ++i) {
    if (binary) {
      float v[3] = {float(s.V(i, 0)), float(s.V(i, 1)), float(s.V(i, 2))};
      b.append(reinterpret_cast<char*>(v), 12);
      b.push_back(char(200));
    } else {
      b += std::to_string(s.V(i, 0)) + " " + std::to_string(s.V(i, 1)) + " " + std::to_string(s.V(i, 2)) + " 200\n";
    }
  }
  for (int f = 0; f < s.F.rows(); ++f) {
    if (binary) {
      b.push_back(3);
      int32_t c[3] = {s.F(f, 0), s.F(f, 1), s.F(f, 2)};
      b.append(reinterpret_cast<char*>(c), 12);
    } else {
      b += "3 " + std::to_string(s.F(f, 0)) + " " + std::to_string(s.F(f, 1)) + " " + std::to_string(s.F(f, 2)) + "\n";
    }
  }
  return b;
}

}  // namespace

std::string end_solid(std::string t) {
  const size_t at = t.rfind("endsolid");
  return t.replace(at, 8, "end solid");
}

TEST(Surface, EachFormatReadsTheCubeAndItsVolume) {
  const SurfaceMesh c = cube();
  const std::vector<std::pair<std::string, SurfaceMesh>> read = {{"stl binary", parse_stl(to_stl_binary(c), "c.stl")},
                                                                 {"stl ascii", parse_stl(to_stl_ascii(c), "c.stl")},
                                                                 // "end solid", as some writers end it
                                                                 {"stl ascii, end solid", parse_stl(end_solid(to_stl_ascii(c)), "c.stl")},
                                                                 {"obj", parse_obj(to_obj(c), "c.obj")},
                                                                 {"ply ascii", parse_ply(to_ply(c, false), "c.ply")},
                                                                 {"ply binary", parse_ply(to_ply(c, true), "c.ply")}};
  for (auto [what, s] : read) {
    const SurfaceReport r = check_and_repair_surface(s, what);
    EXPECT_EQ(r.vertices, 8) << what;  // STL's per-facet vertices merged
    EXPECT_EQ(r.triangles, 12) << what;
    EXPECT_EQ(r.components, 1) << what;
    EXPECT_NEAR(r.volume, 8.0, 1e-6) << what;
    EXPECT_NEAR(r.area, 24.0, 1e-6) << what;
    EXPECT_NEAR(enclosed_volume(s), 8.0, 1e-6) << what;
  }
}

TEST(Surface, ObjPolygonsAreFanSplitAndNegativeIndicesRelative) {
  const std::string quads =
      "v -1 -1 -1\nv 1 -1 -1\nv -1 1 -1\nv 1 1 -1\nv -1 -1 1\nv 1 -1 1\nv -1 1 1\nv 1 1 1\n"
      "vn 0 0 1\nvt 0 0\ng box\nusemtl m\n"
      "f 1/1/1 3/1/1 4/1/1 2/1/1\nf 5 6 8 7\nf 1//1 2//1 6//1 5//1\nf -6 -2 -1 -5\nf 1 5 7 3\nf 2 4 8 6\n";
  SurfaceMesh s = parse_obj(quads, "q.obj");
  EXPECT_EQ(s.F.rows(), 12);
  const SurfaceReport r = check_and_repair_surface(s, "q.obj");
  EXPECT_NEAR(r.volume, 8.0, 1e-12);
  EXPECT_EQ(r.reversed + r.flipped, 0);
}

TEST(Surface, RepairsWeldNearVerticesAndOrientEachShellOutward) {
  SurfaceMesh s = cube();
  // Triangle 3 turned over, and the whole surface given inside out.
  std::swap(s.F(3, 1), s.F(3, 2));
  for (int f = 0; f < s.F.rows(); ++f) std::swap(s.F(f, 0), s.F(f, 1));
  // Every triangle with its own copy of its corners, nudged by 1e-12 of the size (a mesh from a
  // segmentation tool that does not share vertices).
  SurfaceMesh u;
  u.V.resize(36, 3);
  u.F.resize(12, 3);
  for (int f = 0; f < 12; ++f)
    for (int k = 0; k < 3; ++k) {
      u.V.row(3 * f + k) = s.V.row(s.F(f, k)) + Eigen::RowVector3d::Constant(1e-12 * ((f + k) % 3));
      u.F(f, k) = 3 * f + k;
    }
  const SurfaceReport r = check_and_repair_surface(u, "u.stl");
  EXPECT_EQ(r.welded, 28);
  EXPECT_EQ(r.vertices, 8);
  EXPECT_EQ(r.flipped, 1);
  EXPECT_EQ(r.reversed, 1);
  EXPECT_NEAR(enclosed_volume(u), 8.0, 1e-9);
}

TEST(Surface, MalformedFilesAreOneLineEach) {
  const SurfaceMesh c = cube();
  struct Case {
    std::string what, expect;
    std::function<void()> f;
  };
  std::vector<Case> cases;
  cases.push_back({"open", "c.stl: triangle 3: expected a closed surface", [&] {
                     SurfaceMesh s = c;
                     s.F.conservativeResize(11, 3);
                     check_and_repair_surface(s, "c.stl");
                   }});
  cases.push_back({"truncated binary", "c.stl: byte 80: expected a binary STL of 84 + 50 × 12 = 684 bytes", [&] {
                     std::string b = to_stl_binary(c);
                     b.resize(b.size() - 7);
                     parse_stl(b, "c.stl");
                   }});
  cases.push_back(
      {"NaN", "c.stl:4: expected a vertex coordinate (a finite number of magnitude <= 1e9), found 'nan'", [&] {
         parse_stl(
             "solid x\nfacet normal 0 0 1\nouter loop\nvertex nan 0 0\nvertex 1 0 0\n"
             "vertex 0 1 0\nendloop\nendfacet\nendsolid x\n",
             "c.stl");
       }});
  cases.push_back({"NaN binary", "c.stl: byte 96: expected a finite coordinate", [&] {
                     std::string b = to_stl_binary(c);
                     const float nan = std::nanf("");
                     std::memcpy(b.data() + 96, &nan, 4);
                     parse_stl(b, "c.stl");
                   }});
  cases.push_back({"0 triangles", "c.stl: expected at least one triangle, found none", [&] {
                     std::string b(84, '\0');
                     parse_stl(b, "c.stl");
                   }});
  cases.push_back(
      {"non-manifold edge", "c.stl: triangle 0: expected a manifold surface, found an edge shared by 3 triangles", [&] {
         SurfaceMesh s = c;
         s.F.conservativeResize(13, 3);
         s.F.row(12) << 0, 1, 7;  // a third triangle on edge 0–1
         check_and_repair_surface(s, "c.stl");
       }});
  cases.push_back({"two shells crossing", "expected closed shells apart from each other, found shell 1 crossing shell 2", [&] {
                     SurfaceMesh a = c, s;  // two cubes overlapping, as one file
                     s.V.resize(16, 3);
                     s.V << a.V, (a.V.rowwise() + Eigen::RowVector3d(0.5, 0.3, 0.2));
                     s.F.resize(24, 3);
                     s.F << a.F, (a.F.array() + 8).matrix();
                     check_and_repair_surface(s, "c.stl");
                   }});
  cases.push_back({"degenerate", "c.obj: triangle 1: expected a triangle of non-zero area", [&] {
                     SurfaceMesh s = parse_obj("v 0 0 0\nv 1 0 0\nv 2 0 0\nv 0 1 0\nf 1 2 4\nf 1 2 3\n", "c.obj");
                     check_and_repair_surface(s, "c.obj");
                   }});
  cases.push_back({"obj named .stl", "c.stl: byte 80: expected a binary STL of", [&] { parse_stl(to_obj(c), "c.stl"); }});
  cases.push_back({"obj named .stl, said", "(it looks like a Wavefront OBJ: rename it .obj)",
                   [&] { parse_stl(to_obj(c), "c.stl"); }});
  cases.push_back({"ply named .stl", "(it looks like a PLY file: rename it .ply)",
                   [&] { parse_stl(to_ply(c, false), "c.stl"); }});
  cases.push_back({"obj index", "c.obj:2: expected a vertex index defined above (1 to 1), found 2",
                   [&] { parse_obj("v 0 0 0\nf 1 2 5\n", "c.obj"); }});
  cases.push_back({"ply big endian", "c.ply:2: expected format ascii or binary_little_endian",
                   [&] { parse_ply("ply\nformat binary_big_endian 1.0\nend_header\n", "c.ply"); }});
  cases.push_back({"ply truncated", "c.ply: byte", [&] {
                     std::string b = to_ply(c, true);
                     b.resize(b.size() - 5);
                     parse_ply(b, "c.ply");
                   }});
  for (const Case& k : cases) {
    const std::string e = error_of(k.f);
    EXPECT_NE(e.find(k.expect), std::string::npos) << k.what << ": " << e;
    EXPECT_EQ(e.find('\n'), std::string::npos) << k.what << ": one line";
  }
}

// Two far-apart pairs of close vertices make a tetrahedron of four long slivers whose first edges
// are short: the self-intersection grid, sized by those edges, would ask for ~1e12 cells (the
// fuzzer's out-of-memory); it is coarsened until the boxes cover a few cells each.
TEST(Surface, SliversOfShortFirstEdgesAreCheckedInBoundedCells) {
  SurfaceMesh s;
  s.V.resize(4, 3);
  s.V << 0, 0, 0, 1e-6, 0, 0, 0, 1, 1, 0, 1, 1 + 1e-6;
  s.F.resize(4, 3);
  s.F << 1, 0, 2, 0, 1, 3, 3, 2, 0, 2, 3, 1;  // outward, each from the short edge 0–1 or 2–3
  const SurfaceReport rep = check_and_repair_surface(s, "sliver.stl", 1e-9);
  EXPECT_EQ(rep.triangles, 4);
  EXPECT_EQ(rep.components, 1);
  EXPECT_EQ(rep.flipped + rep.reversed, 0);  // as written, so the short edges stay first
  EXPECT_NEAR(rep.volume, 1e-12 / 6, 1e-16);
}

// Two closed spheres that overlap (centres 1.2 radii apart), in one file: each shell is closed and
// manifold, but they cross each other, which TetGen cannot mesh (it aborted).
TEST(Surface, TwoOverlappingShellsAreRefusedAsCrossing) {
  SurfaceMesh a = icosphere(2, 0.01), s;
  const int n = static_cast<int>(a.V.rows()), m = static_cast<int>(a.F.rows());
  s.V.resize(2 * n, 3);
  s.F.resize(2 * m, 3);
  s.V << a.V, a.V.rowwise() + Eigen::RowVector3d(0.012, 0, 0);
  s.F << a.F, a.F.array() + n;
  const std::string e = error_of([&] { check_and_repair_surface(s, "two.stl"); });
  EXPECT_NE(e.find("two.stl: triangle "), std::string::npos) << e;
  EXPECT_NE(e.find("found shell 1 crossing shell 2"), std::string::npos) << e;
}

// The TetGen component on a sphere's surface (642 vertices, 1280 triangles, radius 1 cm): the
// tets fill the surface's volume, which is 0.86 % under the sphere's, and none is a sliver.
TEST(Surface, TetGenMeshesTheSphereWithinTwoPercentOfItsVolume) {
#ifndef SOFTCONTACT_HAVE_TETGEN
  // A build without the component meshes nothing from a surface, and says why in one line.
  SurfaceMesh s = icosphere(1, 0.01);
  check_and_repair_surface(s, "sphere");
  const std::string e = error_of([&] { mesh_surface(s, VolumeMeshOptions{}, "sphere"); });
  EXPECT_NE(e.find("sphere: meshing a surface needs TetGen"), std::string::npos) << e;
#else
  ASSERT_FALSE(find_on_path("tetgen").empty()) << "the tetgen executable (apt-get install tetgen)";
  copyleft::register_tetgen();
  SurfaceMesh s = icosphere(3, 0.01);
  const SurfaceReport r = check_and_repair_surface(s, "sphere");
  VolumeMeshOptions o;
  o.max_edge = 0.002;
  TetMesh m = mesh_surface(s, o, "sphere");
  validate_mesh(m, "sphere");
  const MeshStats st = mesh_stats(m);
  const double sphere = 4.0 / 3.0 * M_PI * 1e-6;
  std::printf("sphere: %d tets, volume %.5g (surface %.5g, sphere %.5g), dihedral %.2f–%.2f°\n", st.tets, st.volume,
              r.volume, sphere, st.min_dihedral_deg, st.max_dihedral_deg);
  EXPECT_NEAR(st.volume, r.volume, 1e-9 * r.volume);  // the tets fill the surface exactly
  EXPECT_LT(std::abs(st.volume - sphere) / sphere, 0.02);
  EXPECT_GT(st.min_dihedral_deg, 5.0);  // measured 7.2–7.4° (TetGen -q1.4/10)
  EXPECT_GT(st.tets, 5000);             // max_edge 2 mm refined the 2 cm sphere
#endif
}

// A surface written by a real tool: Gmsh (Debian's `gmsh`, GPL-2+, run as a tool by the test only)
// meshes a sphere's surface and saves it as ASCII and binary STL, which repeat every vertex per
// triangle. Both read to the same welded, closed surface within 2 % of the sphere's volume.
TEST(Surface, GmshWrittenStlReadsWeldsAndEnclosesTheSphere) {
  const std::string gmsh = find_on_path("gmsh");
  ASSERT_FALSE(gmsh.empty()) << "the gmsh executable (apt-get install gmsh; make deps installs it)";
  const auto dir = testutil::temp_dir("gmsh");
  testutil::write(dir / "sphere.geo",
                  "SetFactory(\"OpenCASCADE\");\nSphere(1) = {0, 0, 0, 0.01};\n"
                  "Mesh.MeshSizeMax = 0.002;\n");
  const double sphere = 4.0 / 3.0 * M_PI * 1e-6;
  std::vector<SurfaceMesh> read;
  for (const char* binary : {"0", "1"}) {
    const std::string out = (dir / (std::string("sphere") + binary + ".stl")).string();
    const int rc = run_process(
        {gmsh, "-2", (dir / "sphere.geo").string(), "-format", "stl", "-setnumber", "Mesh.Binary", binary, "-o", out},
        dir.string(), (dir / "gmsh.log").string());
    ASSERT_EQ(rc, 0) << "gmsh failed; see " << (dir / "gmsh.log").string();
    SurfaceMesh s = read_surface(out);
    const int corners = static_cast<int>(s.V.rows());
    const SurfaceReport r = check_and_repair_surface(s, out);
    std::printf("gmsh %s STL: %d triangles, %d vertices read, %d after the check, volume %.5g (sphere %.5g)\n",
                binary[0] == '1' ? "binary" : "ASCII", r.triangles, corners, r.vertices, r.volume, sphere);
    EXPECT_EQ(r.components, 1);
    EXPECT_EQ(r.vertices, r.triangles / 2 + 2);  // a closed genus-0 surface: V = F/2 + 2
    EXPECT_LT(std::abs(r.volume - sphere) / sphere, 0.02);
    read.push_back(s);
  }
  ASSERT_EQ(read[0].F.rows(), read[1].F.rows());
  EXPECT_LT((read[0].V - read[1].V).cwiseAbs().maxCoeff(), 1e-6 * 0.01);  // ASCII prints fewer digits
}
