// Legacy VTK ASCII unstructured grids: read (tetrahedra, cell type 10) and write.
#include <filesystem>
#include <sstream>

#include "sim/io/atomic_file.hpp"
#include "sim/io/read_file.hpp"
#include "sim/io/mesh/tokens.hpp"
#include "sim/io/mesh_io.hpp"

namespace sim {

using namespace mesh_io;

namespace {
// VTK's XML formats (VTK 9 and ParaView write them, sometimes under a .vtk name): named as such.
void refuse_vtk_xml(const std::string& text, const std::string& name) {
  const size_t first = text.find_first_not_of(" \t\r\n\xEF\xBB\xBF");
  if (first != std::string::npos && text.compare(first, 1, "<") == 0)
    throw InputError(name + ":1: expected legacy VTK ('# vtk DataFile Version x.x'), found VTK XML (" +
                     (text.find("<VTKFile") != std::string::npos ? "<VTKFile …>" : "an XML document") +
                     "), which this version does not read: save it as legacy ASCII VTK (ParaView: File › Save Data, "
                     "'VTK Legacy', ASCII), or as Gmsh .msh");
}
}  // namespace

// Header: version line, title line, ASCII, DATASET UNSTRUCTURED_GRID.
TetMesh parse_vtk(const std::string& text, const std::string& name) {
  Tokens tk(text, name);
  refuse_vtk_xml(text, name);
  if (text.rfind("# vtk DataFile", 0) != 0) tk.fail("'# vtk DataFile Version x.x' on the first line");
  size_t l1 = text.find('\n');
  size_t l2 = l1 == std::string::npos ? l1 : text.find('\n', l1 + 1);
  if (l2 == std::string::npos) tk.fail("a title line after the version line");
  std::string rest = text.substr(l2 + 1);
  Tokens body(rest, name);
  // Line numbers in `body` start at 3.
  auto fail = [&](const std::string& what, int line) -> void {
    throw InputError(name + ":" + std::to_string(line + 2) + ": expected " + what);
  };
  auto w = body.next("ASCII");
  if (w != "ASCII") fail("ASCII (binary VTK is not supported)", body.line());
  body.expect("DATASET");
  auto ds = body.next("UNSTRUCTURED_GRID");
  if (ds != "UNSTRUCTURED_GRID") fail("DATASET UNSTRUCTURED_GRID", body.line());
  std::vector<double> xyz;
  std::vector<long long> cells, offsets;
  std::vector<int> tets;
  long long npts = -1, ncells = -1;
  std::vector<long long> types;
  try {
    while (!body.at_end()) {
      auto t = body.next("a section keyword");
      if (t == "POINTS") {
        npts = body.count("the number of points");
        auto ty = body.next("a data type");
        (void)ty;
        xyz.reserve(static_cast<size_t>(npts) * 3);
        for (long long i = 0; i < 3 * npts; ++i) xyz.push_back(body.real("a coordinate"));
      } else if (t == "CELLS") {
        ncells = body.count("the number of cells");
        long long size = body.count("the cell list size");
        cells.reserve(static_cast<size_t>(size));
        for (long long i = 0; i < ncells; ++i) {
          long long nn = body.integer("a cell's node count");
          if (nn < 1 || nn > 64) body.fail("a cell node count in [1, 64], found " + std::to_string(nn));
          offsets.push_back(static_cast<long long>(cells.size()));
          cells.push_back(nn);
          for (long long k = 0; k < nn; ++k) cells.push_back(body.integer("a point index"));
        }
        if (static_cast<long long>(cells.size()) != size)
          body.fail("a cell list of size " + std::to_string(size) + ", found " + std::to_string(cells.size()));
      } else if (t == "CELL_TYPES") {
        long long n = body.count("the number of cell types");
        if (n != ncells) body.fail(std::to_string(ncells) + " cell types (one per cell), found " + std::to_string(n));
        for (long long i = 0; i < n; ++i) types.push_back(body.integer("a cell type"));
      } else if (t == "POINT_DATA" || t == "CELL_DATA" || t == "FIELD" || t == "METADATA") {
        break;  // attribute data: not needed
      } else {
        body.fail("POINTS, CELLS or CELL_TYPES, found '" + std::string(t.substr(0, 32)) + "'");
      }
    }
  } catch (const InputError& e) {
    // Re-base the line number of the body tokenizer onto the file's.
    std::string msg = e.what();
    size_t c1 = msg.find(':', name.size());
    size_t c2 = msg.find(':', c1 + 1);
    int line = std::stoi(msg.substr(c1 + 1, c2 - c1 - 1));
    throw InputError(name + ":" + std::to_string(line + 2) + msg.substr(c2));
  }
  if (npts < 0) fail("a POINTS section", body.line());
  if (ncells < 0 || static_cast<long long>(types.size()) != ncells) fail("CELLS and CELL_TYPES sections", body.line());
  for (long long c = 0; c < ncells; ++c) {
    if (types[c] != 10) continue;
    long long o = offsets[c];
    if (cells[o] != 4) fail("4 points for a tetrahedron (cell type 10) in cell " + std::to_string(c), body.line());
    for (int k = 0; k < 4; ++k) {
      long long v = cells[o + 1 + k];
      if (v < 0 || v >= npts)
        fail("point index in [0, " + std::to_string(npts) + ") in cell " + std::to_string(c) + ", found " +
                 std::to_string(v),
             body.line());
      tets.push_back(static_cast<int>(v));
    }
  }
  return build(xyz, tets);
}

TetMesh read_vtk(const std::string& path) { return parse_vtk(read_text_file(path), path); }

std::string to_vtk(const TetMesh& m) {
  std::ostringstream o;
  o.precision(17);
  o << "# vtk DataFile Version 3.0\nsoftcontact mesh\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS " << m.V.rows()
    << " double\n";
  for (int i = 0; i < m.V.rows(); ++i) o << m.V(i, 0) << ' ' << m.V(i, 1) << ' ' << m.V(i, 2) << '\n';
  o << "CELLS " << m.T.rows() << ' ' << m.T.rows() * 5 << '\n';
  for (int t = 0; t < m.T.rows(); ++t)
    o << "4 " << m.T(t, 0) << ' ' << m.T(t, 1) << ' ' << m.T(t, 2) << ' ' << m.T(t, 3) << '\n';
  o << "CELL_TYPES " << m.T.rows() << '\n';
  for (int t = 0; t < m.T.rows(); ++t) o << "10\n";
  return o.str();
}

}  // namespace sim
