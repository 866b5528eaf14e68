#include <gtest/gtest.h>

#include <sstream>

#include "sim/io/mesh_io.hpp"
#include "sim/mesh/mesher.hpp"
#include "test_util.hpp"

using namespace sim;

namespace {
const TetMesh& cube() {
  static TetMesh m = grid_box(Vec3(0, 0, 0), Vec3(1, 1, 1), 1, 1, 1);
  return m;
}
std::string coords(int i) {
  std::ostringstream o;
  o.precision(17);
  o << cube().V(i, 0) << ' ' << cube().V(i, 1) << ' ' << cube().V(i, 2);
  return o.str();
}
// Node tags with gaps: 10..13 and 20..23.
long long tag(int i) { return i < 4 ? 10 + i : 16 + i; }

std::string gmsh41() {
  std::ostringstream o;
  o << "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n";
  o << "$Entities\n1 0 0 1\n1 0 0 0 0\n1 0 0 0 1 1 1 1 5 0\n$EndEntities\n";
  o << "$Nodes\n2 8 10 23\n";
  o << "0 1 0 4\n";
  for (int i = 0; i < 4; ++i) o << tag(i) << "\n";
  for (int i = 0; i < 4; ++i) o << coords(i) << "\n";
  o << "2 1 1 4\n";  // parametric surface block: u v after x y z
  for (int i = 4; i < 8; ++i) o << tag(i) << "\n";
  for (int i = 4; i < 8; ++i) o << coords(i) << " 0.5 0.25\n";
  o << "$EndNodes\n$Elements\n3 8 1 8\n";
  o << "0 1 15 1\n1 " << tag(0) << "\n";
  o << "2 1 2 1\n2 " << tag(0) << ' ' << tag(1) << ' ' << tag(2) << "\n";
  o << "3 1 4 6\n";
  for (int t = 0; t < 6; ++t) {
    o << 3 + t;
    for (int a = 0; a < 4; ++a) o << ' ' << tag(cube().T(t, a));
    o << "\n";
  }
  o << "$EndElements\n";
  return o.str();
}
std::string gmsh22() {
  std::ostringstream o;
  o << "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$PhysicalNames\n1\n3 1 \"tissue\"\n$EndPhysicalNames\n";
  o << "$Nodes\n8\n";
  for (int i = 0; i < 8; ++i) o << tag(i) << ' ' << coords(i) << "\n";
  o << "$EndNodes\n$Elements\n7\n1 2 2 0 1 " << tag(0) << ' ' << tag(1) << ' ' << tag(2) << "\n";
  for (int t = 0; t < 6; ++t) {
    o << 2 + t << " 4 2 1 1";
    for (int a = 0; a < 4; ++a) o << ' ' << tag(cube().T(t, a));
    o << "\n";
  }
  o << "$EndElements\n";
  return o.str();
}
std::string gmsh1() {
  std::ostringstream o;
  o << "$NOD\n8\n";
  for (int i = 0; i < 8; ++i) o << tag(i) << ' ' << coords(i) << "\n";
  o << "$ENDNOD\n$ELM\n6\n";
  for (int t = 0; t < 6; ++t) {
    o << 1 + t << " 4 1 1 4";
    for (int a = 0; a < 4; ++a) o << ' ' << tag(cube().T(t, a));
    o << "\n";
  }
  o << "$ENDELM\n";
  return o.str();
}
std::string tetgen_node(int first, bool attrs) {
  std::ostringstream o;
  o << "# comment line\n8 3 " << (attrs ? 2 : 0) << ' ' << (attrs ? 1 : 0) << "\n";
  for (int i = 0; i < 8; ++i) o << i + first << ' ' << coords(i) << (attrs ? " 0.1 7 1" : "") << "  # trailing\n";
  return o.str();
}
std::string tetgen_ele(int first, bool attrs) {
  std::ostringstream o;
  o << "6 4 " << (attrs ? 1 : 0) << "\n";
  for (int t = 0; t < 6; ++t) {
    o << t + first;
    for (int a = 0; a < 4; ++a) o << ' ' << cube().T(t, a) + first;
    o << (attrs ? " 3\n" : "\n");
  }
  return o.str();
}

void expect_cube(const LoadedMesh& lm) {
  EXPECT_EQ(lm.mesh.V.rows(), 8);
  EXPECT_EQ(lm.mesh.T.rows(), 6);
  EXPECT_NEAR(mesh_stats(lm.mesh).volume, 1.0, 1e-12);
}

std::string error_of(const std::string& path) {
  try {
    read_mesh(path);
  } catch (const InputError& e) { return e.what(); }
  return "";
}
}  // namespace

TEST(MeshIO, ReadsEveryFormatVariant) {
  auto d = testutil::temp_dir("io");
  expect_cube(read_mesh(testutil::write(d / "a41.msh", gmsh41())));
  expect_cube(read_mesh(testutil::write(d / "a22.msh", gmsh22())));
  expect_cube(read_mesh(testutil::write(d / "a1.msh", gmsh1())));
  for (int first : {0, 1})
    for (bool attrs : {false, true}) {
      std::string base = "tg" + std::to_string(first) + (attrs ? "a" : "");
      testutil::write(d / (base + ".node"), tetgen_node(first, attrs));
      testutil::write(d / (base + ".ele"), tetgen_ele(first, attrs));
      expect_cube(read_mesh((d / (base + ".node")).string()));
      expect_cube(read_mesh((d / (base + ".ele")).string()));
    }
  expect_cube(read_mesh(testutil::write(d / "c.vtk", to_vtk(cube()))));
  // VTK with a mixed cell list: a triangle (type 5) among the tets is skipped.
  std::string vtk = to_vtk(cube());
  auto pos = vtk.find("CELLS");
  std::string mixed = vtk.substr(0, pos) + "CELLS 7 34\n3 0 1 2\n" + vtk.substr(vtk.find('\n', pos) + 1);
  auto ct = mixed.find("CELL_TYPES");
  mixed = mixed.substr(0, ct) + "CELL_TYPES 7\n5\n" + mixed.substr(mixed.find('\n', ct) + 1);
  expect_cube(read_mesh(testutil::write(d / "mixed.vtk", mixed)));
  // Writers round-trip.
  write_tetgen((d / "rt").string(), cube(), 1);
  expect_cube(read_mesh((d / "rt.node").string()));
}

TEST(MeshIO, ReorientedTetsAreCounted) {
  auto d = testutil::temp_dir("io_orient");
  TetMesh m = cube();
  std::swap(m.T(0, 1), m.T(0, 2));
  auto lm = read_mesh(testutil::write(d / "flip.vtk", to_vtk(m)));
  EXPECT_EQ(lm.report.reoriented_tets, 1);
}

TEST(MeshIO, MalformedInputGivesFileLineAndExpectation) {
  auto d = testutil::temp_dir("io_bad");
  struct Case {
    std::string name, text, expect;
  };
  std::string g = gmsh22();
  std::string v = to_vtk(cube());
  std::vector<Case> cases = {
      {"trunc.msh", g.substr(0, g.size() / 2), "trunc.msh:"},
      {"count.msh", "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n9\n1 0 0 0\n$EndNodes\n",
       "count.msh:7: expected a node tag"},
      // One 10-node (second-order) tet and nothing linear: said so, not "no tetrahedron".
      {"quad.msh",
       "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n10\n1 0 0 0\n2 1 0 0\n3 0 1 0\n4 0 0 1\n5 .5 0 0\n"
       "6 .5 .5 0\n7 0 .5 0\n8 0 0 .5\n9 0 .5 .5\n10 .5 0 .5\n$EndNodes\n$Elements\n1\n"
       "1 11 0 1 2 3 4 5 6 7 8 9 10\n$EndElements\n",
       "quad.msh: expected linear tetrahedra (element type 4), found 1 second-order ones (type 11) only"},
      {"huge.msh", "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n1000000000000\n1 0 0 0\n",
       "huge.msh:5: expected the number of nodes that fits the file size"},
      {"range.msh",
       [&] {
         auto s = g;
         auto p = s.rfind(" 20");
         s.replace(p, 3, " 99");
         return s;
       }(),
       "expected a defined node tag, found 99"},
      {"nonnum.vtk",
       [&] {
         auto s = v;
         auto p = s.find("POINTS 8 double\n") + 16;
         s.replace(p, 1, "x");
         return s;
       }(),
       "nonnum.vtk:6: expected a coordinate (a number), found 'x"},
      {"nan.vtk",
       [&] {
         auto s = v;
         auto p = s.find("POINTS 8 double\n") + 16;
         s.replace(p, 1, "nan");
         return s;
       }(),
       "nan.vtk:6: expected a coordinate (a finite number"},
      {"big.vtk",
       [&] {
         auto s = v;
         auto p = s.find("POINTS 8 double\n") + 16;
         s.replace(p, 1, "1e308");
         return s;
       }(),
       "big.vtk:6: expected a coordinate (a finite number"},
      {"idx.vtk",
       [&] {
         auto s = v;
         auto p = s.find("\n4 ", s.find("CELLS"));
         s.replace(p + 3, 1, "42");
         return s;
       }(),
       "expected point index in [0, 8) in cell 0, found 42"},
      {"empty.vtk", "", "empty.vtk:1: expected '# vtk DataFile"},
      // VTK XML under a .vtk name (as the Bunny.vtk of some data sets): said what it is.
      {"xml.vtk",
       "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\">\n</VTKFile>\n",
       "xml.vtk:1: expected legacy VTK ('# vtk DataFile Version x.x'), found VTK XML (<VTKFile …>)"},
      {"binary.msh", std::string("$MeshFormat\n\0\x01\x02", 16), "binary.msh:1: expected a text file"},
      {"bin41.msh", "$MeshFormat\n4.1 1 8\n", "bin41.msh:2: expected an ASCII file"},
      {"notet.msh",
       "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n3\n1 0 0 0\n2 1 0 0\n3 0 1 0\n$EndNodes\n$Elements\n1\n1 2 0 1 2 3\n$EndElements\n",
       "notet.msh: expected at least one tetrahedron"},
      {"x.node", "8 3 0 0\n0 0 0 0\n", "x.node:3: expected a point index, found end of file"},
      {"wrong.stl", "solid", "wrong.stl: expected a mesh file ending in"},
  };
  testutil::write(d / "x.ele", tetgen_ele(0, false));
  for (auto& c : cases) {
    std::string path = testutil::write(d / c.name, c.text);
    std::string err = error_of(path);
    EXPECT_NE(err.find(c.expect), std::string::npos) << c.name << ": got '" << err << "'";
    EXPECT_EQ(err.find('\n'), std::string::npos) << "one line: " << err;
  }
  EXPECT_NE(error_of((d / "missing.vtk").string()).find("expected an existing file"), std::string::npos);
  std::filesystem::create_directories(d / "dir.vtk");
  EXPECT_NE(error_of((d / "dir.vtk").string()).find("found a directory"), std::string::npos);
}

TEST(MeshIO, NulBytesInAnUnknownSectionEndWithAnErrorNotAHang) {
  // Found by fuzz_gmsh: a NUL byte made the tokenizer return empty tokens forever.
  const std::string text = std::string("$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Elem\x80\0\0 1 2 3\n", 47);
  try {
    sim::parse_gmsh(text, "nul.msh");
    FAIL() << "expected an InputError";
  } catch (const sim::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("nul.msh:"), std::string::npos) << e.what();
  }
  EXPECT_THROW(sim::parse_vtk(std::string("# vtk DataFile Version 3.0\n\0\0", 30), "nul.vtk"), sim::InputError);
  EXPECT_THROW(sim::parse_tetgen(std::string("\0\0 3", 4), "", "nul.node", "nul.ele"), sim::InputError);
}
