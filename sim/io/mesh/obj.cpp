// Wavefront OBJ: `v x y z` (extra numbers, as vertex colours, ignored) and `f` with 1-based or
// negative (relative) indices in any of the forms i, i/t, i//n, i/t/n; polygons fan-split from
// their first corner. Texture coordinates, normals, groups, materials and lines are skipped.
#include <charconv>

#include "sim/io/mesh/tokens.hpp"
#include "sim/io/surface.hpp"
#include "sim/io/surface_build.hpp"

namespace sim {

using namespace mesh_io;

SurfaceMesh parse_obj(const std::string& text, const std::string& name) {
  Tokens tk(text, name, '#');
  SurfaceBuilder sb;
  std::vector<int> poly;
  while (!tk.at_end()) {
    const std::string_view w = tk.next("a keyword");
    if (w == "v") {
      Vec3 p;
      for (int d = 0; d < 3; ++d) p[d] = tk.real("a vertex coordinate");
      while (!tk.line_done()) tk.real("a number after the vertex");
      sb.add_vertex(p);
    } else if (w == "f") {
      poly.clear();
      while (!tk.line_done()) {
        const std::string_view t = tk.next("a face corner");
        const std::string_view head = t.substr(0, t.find('/'));
        long long i = 0;
        auto r = std::from_chars(head.data(), head.data() + head.size(), i);
        if (r.ec != std::errc() || r.ptr != head.data() + head.size() || i == 0)
          tk.fail("a vertex index (1-based, or negative from the last), found '" + std::string(t.substr(0, 32)) + "'");
        const long long n = sb.vertices();
        const long long v = i > 0 ? i - 1 : n + i;
        if (v < 0 || v >= n)
          tk.fail("a vertex index defined above (1 to " + std::to_string(n) + "), found " + std::to_string(i));
        poly.push_back(static_cast<int>(v));
      }
      if (poly.size() < 3) tk.fail("a face of at least 3 corners, found " + std::to_string(poly.size()));
      for (size_t k = 1; k + 1 < poly.size(); ++k) sb.triangle(poly[0], poly[k], poly[k + 1]);
    } else {
      tk.skip_line();  // vt, vn, vp, g, o, s, usemtl, mtllib, l, p, …
    }
  }
  return sb.finish(name);
}

}  // namespace sim
