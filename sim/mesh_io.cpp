#include "mesh_io.hpp"

#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <unordered_map>

#include "atomic_file.hpp"

namespace sim {
namespace {

// Whitespace tokenizer that tracks line numbers. `comment` starts a comment to end of line.
class Tokens {
 public:
  Tokens(const std::string& text, std::string name, char comment = 0)
      : s_(text), name_(std::move(name)), comment_(comment) {}

  [[noreturn]] void fail(std::string what) const {
    for (auto& c : what)  // bytes of a binary file would garble the one-line message
      if (static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) >= 0x7f) c = '?';
    throw InputError(name_ + ":" + std::to_string(line_) + ": expected " + what);
  }
  bool at_end() {
    skip();
    return pos_ >= s_.size();
  }
  int line() const { return line_; }
  // Next token on any line.
  std::string_view next(const char* what) {
    skip();
    if (pos_ >= s_.size()) fail(std::string(what) + ", found end of file");
    size_t b = pos_;
    // (comment_ == 0 means no comment character: a NUL byte is then part of a token, not an
    // empty token forever — found by fuzz_gmsh.)
    while (pos_ < s_.size() && !isspace_(s_[pos_]) && (comment_ == 0 || s_[pos_] != comment_)) ++pos_;
    return std::string_view(s_).substr(b, pos_ - b);
  }
  // True when the rest of the current line holds no token.
  bool line_done() {
    while (pos_ < s_.size() && s_[pos_] != '\n' && isspace_(s_[pos_])) ++pos_;
    return pos_ >= s_.size() || s_[pos_] == '\n' || (comment_ && s_[pos_] == comment_);
  }
  void skip_line() {
    while (pos_ < s_.size() && s_[pos_] != '\n') ++pos_;
  }
  long long integer(const char* what) {
    auto t = next(what);
    long long v = 0;
    auto r = std::from_chars(t.data(), t.data() + t.size(), v);
    if (r.ec != std::errc() || r.ptr != t.data() + t.size())
      fail(std::string(what) + " (an integer), found '" + std::string(t.substr(0, 32)) + "'");
    return v;
  }
  double real(const char* what) {
    auto t = next(what);
    double v = 0;
    auto r = std::from_chars(t.data(), t.data() + t.size(), v);
    if (r.ec != std::errc() || r.ptr != t.data() + t.size())
      fail(std::string(what) + " (a number), found '" + std::string(t.substr(0, 32)) + "'");
    if (!std::isfinite(v) || std::abs(v) > 1e9)
      fail(std::string(what) + " (a finite number of magnitude <= 1e9), found '" +
           std::string(t.substr(0, 32)) + "'");
    return v;
  }
  // A count that must fit in the remaining bytes (each item needs >= min_bytes characters).
  long long count(const char* what, long long min_bytes = 2) {
    long long n = integer(what);
    if (n < 0) fail(std::string(what) + " (a non-negative count)");
    if (n > static_cast<long long>(s_.size() - pos_) / min_bytes + 1)
      fail(std::string(what) + " that fits the file size, found " + std::to_string(n));
    return n;
  }
  void expect(std::string_view word) {
    auto t = next(std::string(word).c_str());
    if (t != word) fail("'" + std::string(word) + "', found '" + std::string(t.substr(0, 32)) + "'");
  }
  const std::string& name() const { return name_; }

 private:
  static bool isspace_(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\f' || c == '\v'; }
  void skip() {
    while (pos_ < s_.size()) {
      char c = s_[pos_];
      if (c == '\n') {
        ++line_;
        ++pos_;
      } else if (isspace_(c)) {
        ++pos_;
      } else if (comment_ && c == comment_) {
        while (pos_ < s_.size() && s_[pos_] != '\n') ++pos_;
      } else {
        break;
      }
    }
  }
  const std::string& s_;
  std::string name_;
  char comment_;
  size_t pos_ = 0;
  int line_ = 1;
};

int to_index(long long v, Tokens& tk, long long lo, long long hi, const char* what) {
  if (v < lo || v > hi)
    tk.fail(std::string(what) + " in [" + std::to_string(lo) + ", " + std::to_string(hi) +
            "], found " + std::to_string(v));
  return static_cast<int>(v);
}

std::string lower_ext(const std::string& p) {
  std::string e = std::filesystem::path(p).extension().string();
  for (auto& c : e) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return e;
}

// Node tag → index, for files whose tags are not contiguous.
struct TagMap {
  std::unordered_map<long long, int> m;
  int add(long long tag, Tokens& tk) {
    auto [it, ok] = m.emplace(tag, static_cast<int>(m.size()));
    if (!ok) tk.fail("a unique node tag, found duplicate " + std::to_string(tag));
    return it->second;
  }
  int get(long long tag, Tokens& tk) const {
    auto it = m.find(tag);
    if (it == m.end()) tk.fail("a defined node tag, found " + std::to_string(tag));
    return it->second;
  }
};

TetMesh build(std::vector<double>& xyz, std::vector<int>& tets) {
  TetMesh m;
  m.V = Eigen::Map<MatX3>(xyz.data(), static_cast<int>(xyz.size() / 3), 3);
  m.T = Eigen::Map<MatX4i>(tets.data(), static_cast<int>(tets.size() / 4), 4);
  return m;
}

}  // namespace

std::string read_text_file(const std::string& path, size_t max_bytes) {
  std::string s = read_binary_file(path, max_bytes);
  if (s.find('\0') != std::string::npos) throw InputError(path + ":1: expected a text file, found binary data");
  return s;
}

std::string read_binary_file(const std::string& path, size_t max_bytes) {
  std::error_code ec;
  auto st = std::filesystem::status(path, ec);
  if (ec || !std::filesystem::exists(st)) throw InputError(path + ": expected an existing file, found none");
  if (std::filesystem::is_directory(st)) throw InputError(path + ": expected a file, found a directory");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": expected a readable file");
  in.seekg(0, std::ios::end);
  auto size = static_cast<long long>(in.tellg());
  if (size < 0) throw InputError(path + ": expected a regular, readable file");
  if (static_cast<size_t>(size) > max_bytes)
    throw InputError(path + ": expected a file of at most " + std::to_string(max_bytes) + " bytes");
  in.seekg(0);
  std::string s(static_cast<size_t>(size), '\0');
  in.read(s.data(), size);
  if (!in) throw InputError(path + ": expected a readable file (read failed)");
  return s;
}

TetMesh parse_tetgen(const std::string& node_text, const std::string& ele_text,
                     const std::string& node_name, const std::string& ele_name) {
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
    else if (id != efirst + i) et.fail("tetrahedron index " + std::to_string(efirst + i) + ", found " + std::to_string(id));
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

}  // namespace

TetMesh parse_gmsh(const std::string& text, const std::string& name) {
  Tokens tk(text, name);
  auto first = tk.next("$MeshFormat or $NOD");
  if (first == "$NOD") return gmsh_v1(tk);
  if (first != "$MeshFormat") tk.fail("'$MeshFormat' or '$NOD' (a Gmsh .msh file), found '" + std::string(first.substr(0, 32)) + "'");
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
  while (!tk.at_end()) {
    auto t = tk.next("a section");
    if (t == "$Nodes") {
      if (have_nodes) tk.fail("one $Nodes section");
      have_nodes = true;
      if (!v4) {
        long long n = tk.count("the number of nodes");
        xyz.reserve(static_cast<size_t>(n) * 3);
        for (long long i = 0; i < n; ++i) {
          tags.add(tk.integer("a node tag"), tk);
          for (int k = 0; k < 3; ++k) xyz.push_back(tk.real("a coordinate"));
        }
      } else {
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
      tk.expect("$EndNodes");
    } else if (t == "$Elements") {
      if (!have_nodes) tk.fail("$Nodes before $Elements");
      have_elems = true;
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
          for (long long i = 0; i < nb; ++i) {
            tk.integer("an element tag");
            for (long long k = 0; k < nn; ++k) {
              int idx = tags.get(tk.integer("a node tag"), tk);
              if (type == 4) tets.push_back(idx);
            }
          }
        }
      }
      tk.expect("$EndElements");
    } else if (!t.empty() && t[0] == '$') {
      skip_section(tk, "$End" + std::string(t.substr(1)));
    } else {
      tk.fail("a section header, found '" + std::string(t.substr(0, 32)) + "'");
    }
  }
  if (!have_nodes || !have_elems) tk.fail("$Nodes and $Elements sections");
  return build(xyz, tets);
}

TetMesh read_gmsh(const std::string& path) { return parse_gmsh(read_text_file(path), path); }

TetMesh parse_vtk(const std::string& text, const std::string& name) {
  Tokens tk(text, name);
  // Header: version line, title line, ASCII, DATASET UNSTRUCTURED_GRID.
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
        fail("point index in [0, " + std::to_string(npts) + ") in cell " + std::to_string(c) + ", found " + std::to_string(v), body.line());
      tets.push_back(static_cast<int>(v));
    }
  }
  return build(xyz, tets);
}

TetMesh read_vtk(const std::string& path) { return parse_vtk(read_text_file(path), path); }

LoadedMesh read_mesh(const std::string& path) {
  std::string ext = lower_ext(path);
  LoadedMesh out;
  if (ext == ".node" || ext == ".ele") out.mesh = read_tetgen(path);
  else if (ext == ".msh") out.mesh = read_gmsh(path);
  else if (ext == ".vtk") out.mesh = read_vtk(path);
  else throw InputError(path + ": expected a mesh file ending in .node, .ele, .msh or .vtk");
  out.report = validate_mesh(out.mesh, path);
  return out;
}

void write_tetgen(const std::string& base, const TetMesh& m, int first) {
  std::ostringstream n, e;
  n.precision(17);
  n << m.V.rows() << " 3 0 0\n";
  for (int i = 0; i < m.V.rows(); ++i) n << i + first << ' ' << m.V(i, 0) << ' ' << m.V(i, 1) << ' ' << m.V(i, 2) << '\n';
  e << m.T.rows() << " 4 0\n";
  for (int t = 0; t < m.T.rows(); ++t)
    e << t + first << ' ' << m.T(t, 0) + first << ' ' << m.T(t, 1) + first << ' ' << m.T(t, 2) + first << ' ' << m.T(t, 3) + first << '\n';
  write_file_atomic(base + ".node", n.str());
  write_file_atomic(base + ".ele", e.str());
}

std::string to_vtk(const TetMesh& m) {
  std::ostringstream o;
  o.precision(17);
  o << "# vtk DataFile Version 3.0\nsoftcontact mesh\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS " << m.V.rows() << " double\n";
  for (int i = 0; i < m.V.rows(); ++i) o << m.V(i, 0) << ' ' << m.V(i, 1) << ' ' << m.V(i, 2) << '\n';
  o << "CELLS " << m.T.rows() << ' ' << m.T.rows() * 5 << '\n';
  for (int t = 0; t < m.T.rows(); ++t) o << "4 " << m.T(t, 0) << ' ' << m.T(t, 1) << ' ' << m.T(t, 2) << ' ' << m.T(t, 3) << '\n';
  o << "CELL_TYPES " << m.T.rows() << '\n';
  for (int t = 0; t < m.T.rows(); ++t) o << "10\n";
  return o.str();
}

}  // namespace sim
