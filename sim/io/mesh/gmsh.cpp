// Gmsh ASCII .msh 1, 2.2 and 4.1: 4-node tetrahedra taken, other elements skipped.
#include <filesystem>
#include <sstream>

#include "sim/io/atomic_file.hpp"
#include "sim/io/read_file.hpp"
#include "sim/io/mesh/tokens.hpp"
#include "sim/io/mesh_io.hpp"

namespace sim {

using namespace mesh_io;

namespace {

// Skips tokens up to and including `end_tag` (an unknown section).
void skip_section(Tokens& tk, const std::string& end_tag) {
  while (true) {
    auto t = tk.next(("'" + end_tag + "'").c_str());
    if (t == end_tag) return;
  }
}

TetMesh gmsh_v1(Tokens& tk) {
  // $NOD already consumed.
  TagMap tags;
  std::vector<double> xyz;
  std::vector<int> tets;
  long long n = tk.count("the number of nodes");
  xyz.reserve(static_cast<size_t>(n) * 3);
  for (long long i = 0; i < n; ++i) {
    tags.add(tk.integer("a node number"), tk);
    for (int k = 0; k < 3; ++k) xyz.push_back(tk.real("a coordinate"));
  }
  tk.expect("$ENDNOD");
  while (!tk.at_end()) {
    auto t = tk.next("a section");
    if (t == "$ELM") {
      long long ne = tk.count("the number of elements");
      for (long long i = 0; i < ne; ++i) {
        tk.integer("an element number");
        long long type = tk.integer("an element type");
        tk.integer("a physical region");
        tk.integer("an elementary region");
        long long nn = tk.integer("the number of nodes");
        if (nn < 1 || nn > 64) tk.fail("a node count in [1, 64], found " + std::to_string(nn));
        if (type == 4 && nn != 4) tk.fail("4 nodes for a tetrahedron, found " + std::to_string(nn));
        for (long long k = 0; k < nn; ++k) {
          int idx = tags.get(tk.integer("a node number"), tk);
          if (type == 4) tets.push_back(idx);
        }
      }
      tk.expect("$ENDELM");
    } else if (!t.empty() && t[0] == '$') {
      std::string end = "$END" + std::string(t.substr(1));
      skip_section(tk, end);
    } else {
      tk.fail("a section header, found '" + std::string(t.substr(0, 32)) + "'");
    }
  }
  return build(xyz, tets);
}

// $Nodes of format 2.x: count, then tag x y z per node.
void nodes_v2(Tokens& tk, TagMap& tags, std::vector<double>& xyz) {
  long long n = tk.count("the number of nodes");
  xyz.reserve(static_cast<size_t>(n) * 3);
  for (long long i = 0; i < n; ++i) {
    tags.add(tk.integer("a node tag"), tk);
    for (int k = 0; k < 3; ++k) xyz.push_back(tk.real("a coordinate"));
  }
}

// $Nodes of format 4.1: entity blocks, each its tags then its coordinates.
void nodes_v4(Tokens& tk, TagMap& tags, std::vector<double>& xyz) {
  long long blocks = tk.count("the number of entity blocks");
  long long n = tk.count("the number of nodes");
  tk.integer("the minimum node tag");
  tk.integer("the maximum node tag");
  xyz.reserve(static_cast<size_t>(n) * 3);
  long long seen = 0;
  for (long long b = 0; b < blocks; ++b) {
    long long edim = tk.integer("an entity dimension");
    if (edim < 0 || edim > 3) tk.fail("an entity dimension in [0, 3]");
    tk.integer("an entity tag");
    long long param = tk.integer("the parametric flag (0 or 1)");
    if (param != 0 && param != 1) tk.fail("the parametric flag 0 or 1");
    long long nb = tk.count("the number of nodes in the block");
    if (seen + nb > n) tk.fail("at most " + std::to_string(n) + " nodes over all blocks");
    seen += nb;
    for (long long i = 0; i < nb; ++i) tags.add(tk.integer("a node tag"), tk);
    const long long extra = param ? edim : 0;
    for (long long i = 0; i < nb; ++i) {
      for (int k = 0; k < 3; ++k) xyz.push_back(tk.real("a coordinate"));
      for (long long k = 0; k < extra; ++k) tk.real("a parametric coordinate");
    }
  }
  if (seen != n) tk.fail(std::to_string(n) + " nodes over all blocks, found " + std::to_string(seen));
}

// $Elements of format 2.x or 4.1: the tetrahedra's nodes, other elements skipped.
// quadratic: the second-order tetrahedra seen (type 11, 10 nodes), which are skipped.
void elements(Tokens& tk, bool v4, const TagMap& tags, std::vector<int>& tets, long long& quadratic) {
  // Node counts of the common Gmsh element types (index = type).
  static constexpr int NN[] = {0, 2, 3, 4, 4, 8, 6, 5, 3, 6, 9, 10, 27, 18, 14, 1, 8, 20, 15, 13};
  auto nodes_of = [&](long long type) -> long long {
    if (type < 1 || type >= static_cast<long long>(std::size(NN)))
      tk.fail("a supported element type in [1, 19], found " + std::to_string(type));
    return NN[type];
  };
  if (!v4) {
    long long ne = tk.count("the number of elements");
    for (long long i = 0; i < ne; ++i) {
      tk.integer("an element tag");
      long long type = tk.integer("an element type");
      long long ntags = tk.integer("the number of tags");
      if (ntags < 0 || ntags > 64) tk.fail("a tag count in [0, 64]");
      for (long long k = 0; k < ntags; ++k) tk.integer("an element tag value");
      long long nn = nodes_of(type);
      quadratic += type == 11;
      for (long long k = 0; k < nn; ++k) {
        int idx = tags.get(tk.integer("a node tag"), tk);
        if (type == 4) tets.push_back(idx);
      }
    }
  } else {
    long long blocks = tk.count("the number of entity blocks");
    long long ne = tk.count("the number of elements");
    tk.integer("the minimum element tag");
    tk.integer("the maximum element tag");
    long long seen = 0;
    for (long long b = 0; b < blocks; ++b) {
      tk.integer("an entity dimension");
      tk.integer("an entity tag");
      long long type = tk.integer("an element type");
      long long nb = tk.count("the number of elements in the block");
      if (seen + nb > ne) tk.fail("at most " + std::to_string(ne) + " elements over all blocks");
      seen += nb;
      long long nn = nodes_of(type);
      if (type == 11) quadratic += nb;
      for (long long i = 0; i < nb; ++i) {
        tk.integer("an element tag");
        for (long long k = 0; k < nn; ++k) {
          int idx = tags.get(tk.integer("a node tag"), tk);
          if (type == 4) tets.push_back(idx);
        }
      }
    }
  }
}

}  // namespace

TetMesh parse_gmsh(const std::string& text, const std::string& name) {
  Tokens tk(text, name);
  auto first = tk.next("$MeshFormat or $NOD");
  if (first == "$NOD") return gmsh_v1(tk);
  if (first != "$MeshFormat")
    tk.fail("'$MeshFormat' or '$NOD' (a Gmsh .msh file), found '" + std::string(first.substr(0, 32)) + "'");
  double version = tk.real("the format version");
  long long ftype = tk.integer("the file type");
  tk.integer("the data size");
  if (ftype != 0) tk.fail("an ASCII file (file type 0); binary .msh is not supported");
  const bool v4 = version >= 4.0;
  if (!(std::abs(version - 2.2) < 1e-9 || std::abs(version - 2.0) < 1e-9 || std::abs(version - 2.1) < 1e-9 ||
        std::abs(version - 4.1) < 1e-9))
    tk.fail("format version 2.x or 4.1, found " + std::to_string(version));
  tk.expect("$EndMeshFormat");
  TagMap tags;
  std::vector<double> xyz;
  std::vector<int> tets;
  bool have_nodes = false, have_elems = false;
  long long quadratic = 0;
  while (!tk.at_end()) {
    auto t = tk.next("a section");
    if (t == "$Nodes") {
      if (have_nodes) tk.fail("one $Nodes section");
      have_nodes = true;
      if (!v4) nodes_v2(tk, tags, xyz);
      else nodes_v4(tk, tags, xyz);
      tk.expect("$EndNodes");
    } else if (t == "$Elements") {
      if (!have_nodes) tk.fail("$Nodes before $Elements");
      have_elems = true;
      elements(tk, v4, tags, tets, quadratic);
      tk.expect("$EndElements");
    } else if (!t.empty() && t[0] == '$') {
      skip_section(tk, "$End" + std::string(t.substr(1)));
    } else {
      tk.fail("a section header, found '" + std::string(t.substr(0, 32)) + "'");
    }
  }
  if (!have_nodes || !have_elems) tk.fail("$Nodes and $Elements sections");
  if (tets.empty() && quadratic > 0)
    throw InputError(name + ": expected linear tetrahedra (element type 4), found " + std::to_string(quadratic) +
                     " second-order ones (type 11) only: only linear tets are read (Gmsh: -order 1)");
  return build(xyz, tets);
}

TetMesh read_gmsh(const std::string& path) { return parse_gmsh(read_text_file(path), path); }

std::string to_gmsh41(const TetMesh& m) {
  std::ostringstream o;
  o.precision(17);
  const long long n = m.V.rows(), t = m.T.rows();
  o << "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$Nodes\n1 " << n << " 1 " << n << "\n3 1 0 " << n << "\n";
  for (long long i = 1; i <= n; ++i) o << i << "\n";
  for (long long i = 0; i < n; ++i) o << m.V(i, 0) << " " << m.V(i, 1) << " " << m.V(i, 2) << "\n";
  o << "$EndNodes\n$Elements\n1 " << t << " 1 " << t << "\n3 1 4 " << t << "\n";
  for (long long k = 0; k < t; ++k)
    o << k + 1 << " " << m.T(k, 0) + 1 << " " << m.T(k, 1) + 1 << " " << m.T(k, 2) + 1 << " " << m.T(k, 3) + 1 << "\n";
  o << "$EndElements\n";
  return o.str();
}

}  // namespace sim
