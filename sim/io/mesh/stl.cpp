// STL: binary (told by its size, 84 + 50·n bytes) and ASCII ("solid … endsolid", several solids
// in one file allowed). Vertices come per facet; exact repeats are merged here, near ones by
// check_and_repair_surface.
#include <cstdint>
#include <cstring>
#include <sstream>
#include <unordered_map>

#include "sim/io/mesh/tokens.hpp"
#include "sim/io/surface.hpp"
#include "sim/io/surface_build.hpp"

namespace sim {

using namespace mesh_io;

namespace {

SurfaceMesh parse_stl_binary(const std::string& b, const std::string& name, uint32_t n) {
  SurfaceBuilder sb;
  sb.reserve(n);
  for (uint32_t t = 0; t < n; ++t) {
    const size_t at = 84 + 50 * static_cast<size_t>(t) + 12;  // past the facet normal
    int idx[3];
    for (int k = 0; k < 3; ++k) {
      float c[3];
      std::memcpy(c, b.data() + at + 12 * k, sizeof c);
      for (int d = 0; d < 3; ++d)
        if (!std::isfinite(c[d]) || std::abs(c[d]) > kMaxCoordinate)
          throw InputError(name + ": byte " + std::to_string(at + 12 * k + 4 * d) +
                           ": expected a finite coordinate of magnitude <= 1e9 (triangle " + std::to_string(t) + ")");
      idx[k] = sb.vertex(Vec3(c[0], c[1], c[2]));
    }
    sb.triangle(idx[0], idx[1], idx[2]);
  }
  return sb.finish(name);
}

SurfaceMesh parse_stl_ascii(const std::string& text, const std::string& name) {
  Tokens tk(text, name);
  SurfaceBuilder sb;
  tk.expect("solid");
  tk.skip_line();  // the solid's name, any words
  while (true) {
    std::string_view w = tk.next("'facet' or 'endsolid'");
    if (w == "end") {  // "end solid", as some writers spell it (other readers take it too)
      tk.expect("solid");
      w = "endsolid";
    }
    if (w == "endsolid") {
      tk.skip_line();
      if (tk.at_end()) break;
      tk.expect("solid");  // another solid follows
      tk.skip_line();
      continue;
    }
    if (w != "facet") tk.fail("'facet' or 'endsolid', found '" + std::string(w.substr(0, 32)) + "'");
    tk.expect("normal");
    for (int d = 0; d < 3; ++d) tk.real("a normal component");
    tk.expect("outer");
    tk.expect("loop");
    int idx[3];
    for (int k = 0; k < 3; ++k) {
      tk.expect("vertex");
      Vec3 p;
      for (int d = 0; d < 3; ++d) p[d] = tk.real("a vertex coordinate");
      idx[k] = sb.vertex(p);
    }
    tk.expect("endloop");
    tk.expect("endfacet");
    sb.triangle(idx[0], idx[1], idx[2]);
  }
  return sb.finish(name);
}

}  // namespace

namespace {
// What a file that is not an STL looks like, from its first bytes ("" when nothing is recognised).
std::string looks_like(const std::string& b) {
  const std::string head = b.substr(0, 4096);
  if (head.find('\0') != std::string::npos) return "";
  if (head.rfind("ply", 0) == 0) return " (it looks like a PLY file: rename it .ply)";
  if (head.rfind("$MeshFormat", 0) == 0) return " (it looks like a Gmsh .msh file)";
  if (head.rfind("# vtk", 0) == 0) return " (it looks like a legacy VTK file)";
  std::istringstream in(head);
  for (std::string line; std::getline(in, line);)
    if (line.rfind("v ", 0) == 0 || line.rfind("f ", 0) == 0) return " (it looks like a Wavefront OBJ: rename it .obj)";
  return " (it is text, not an STL)";
}
}  // namespace

SurfaceMesh parse_stl(const std::string& b, const std::string& name) {
  if (b.size() >= 84) {
    uint32_t n = 0;
    std::memcpy(&n, b.data() + 80, 4);
    if (84 + 50 * static_cast<uint64_t>(n) == b.size()) return parse_stl_binary(b, name, n);
  }
  size_t i = 0;
  while (i < b.size() && std::isspace(static_cast<unsigned char>(b[i]))) ++i;
  if (b.compare(i, 5, "solid") == 0 && b.find("facet", i) != std::string::npos) return parse_stl_ascii(b, name);
  if (b.size() < 84)
    throw InputError(name +
                     ": expected an ASCII STL ('solid … endsolid') or a binary STL of at least 84 bytes, found " +
                     std::to_string(b.size()) + " bytes" + looks_like(b));
  uint32_t n = 0;
  std::memcpy(&n, b.data() + 80, 4);
  throw InputError(name + ": byte 80: expected a binary STL of 84 + 50 × " + std::to_string(n) + " = " +
                   std::to_string(84 + 50 * static_cast<uint64_t>(n)) + " bytes (the header's triangle count), found " +
                   std::to_string(b.size()) + " (truncated or not an STL)" + looks_like(b));
}

}  // namespace sim
