// TetGen .node/.ele: read (0- or 1-based, attributes and markers skipped) and write.
#include <filesystem>
#include <sstream>

#include "sim/io/atomic_file.hpp"
#include "sim/io/read_file.hpp"
#include "sim/io/mesh/tokens.hpp"
#include "sim/io/mesh_io.hpp"

namespace sim {

using namespace mesh_io;

TetMesh parse_tetgen(const std::string& node_text, const std::string& ele_text, const std::string& node_name,
                     const std::string& ele_name) {
  Tokens nt(node_text, node_name, '#');
  long long n = nt.count("the number of points");
  long long dim = nt.integer("the dimension");
  if (dim != 3) nt.fail("dimension 3, found " + std::to_string(dim));
  long long nattr = nt.count("the number of attributes");
  long long nmark = nt.integer("the boundary-marker flag (0 or 1)");
  if (nmark != 0 && nmark != 1) nt.fail("the boundary-marker flag 0 or 1");
  std::vector<double> xyz;
  xyz.reserve(static_cast<size_t>(n) * 3);
  long long first = 0;
  for (long long i = 0; i < n; ++i) {
    long long id = nt.integer("a point index");
    if (i == 0) {
      if (id != 0 && id != 1) nt.fail("the first point index to be 0 or 1, found " + std::to_string(id));
      first = id;
    } else if (id != first + i) {
      nt.fail("point index " + std::to_string(first + i) + ", found " + std::to_string(id));
    }
    for (int k = 0; k < 3; ++k) xyz.push_back(nt.real("a coordinate"));
    for (long long a = 0; a < nattr; ++a) nt.real("a point attribute");
    if (nmark) nt.integer("a boundary marker");
    if (!nt.line_done()) nt.fail("end of line after point " + std::to_string(id));
  }
  Tokens et(ele_text, ele_name, '#');
  long long ne = et.count("the number of tetrahedra");
  long long npt = et.integer("the nodes per tetrahedron (4 or 10)");
  if (npt != 4 && npt != 10) et.fail("4 or 10 nodes per tetrahedron, found " + std::to_string(npt));
  long long eattr = et.count("the number of region attributes");
  std::vector<int> tets;
  tets.reserve(static_cast<size_t>(ne) * 4);
  long long efirst = 0;
  for (long long i = 0; i < ne; ++i) {
    long long id = et.integer("a tetrahedron index");
    if (i == 0) efirst = id;
    else if (id != efirst + i)
      et.fail("tetrahedron index " + std::to_string(efirst + i) + ", found " + std::to_string(id));
    for (long long k = 0; k < npt; ++k) {
      long long v = et.integer("a node index");
      int idx = to_index(v, et, first, first + n - 1, "a node index");
      if (k < 4) tets.push_back(idx - static_cast<int>(first));
    }
    for (long long a = 0; a < eattr; ++a) et.real("a region attribute");
    if (!et.line_done()) et.fail("end of line after tetrahedron " + std::to_string(id));
  }
  return build(xyz, tets);
}

TetMesh read_tetgen(const std::string& path) {
  std::filesystem::path p(path);
  std::string base = (p.parent_path() / p.stem()).string();
  std::string node = base + ".node", ele = base + ".ele";
  return parse_tetgen(read_text_file(node), read_text_file(ele), node, ele);
}

void write_tetgen(const std::string& base, const TetMesh& m, int first) {
  std::ostringstream n, e;
  n.precision(17);
  n << m.V.rows() << " 3 0 0\n";
  for (int i = 0; i < m.V.rows(); ++i)
    n << i + first << ' ' << m.V(i, 0) << ' ' << m.V(i, 1) << ' ' << m.V(i, 2) << '\n';
  e << m.T.rows() << " 4 0\n";
  for (int t = 0; t < m.T.rows(); ++t)
    e << t + first << ' ' << m.T(t, 0) + first << ' ' << m.T(t, 1) + first << ' ' << m.T(t, 2) + first << ' '
      << m.T(t, 3) + first << '\n';
  write_file_atomic(base + ".node", n.str());
  write_file_atomic(base + ".ele", e.str());
}

}  // namespace sim
