#include "sim/io/surface.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <sstream>
#include <unordered_map>

#include "sim/io/read_file.hpp"

namespace sim {

namespace {

uint64_t edge_key(int a, int b) {
  if (a > b) std::swap(a, b);
  return (static_cast<uint64_t>(static_cast<uint32_t>(a)) << 32) | static_cast<uint32_t>(b);
}

// Does segment p–q meet triangle abc, its ends and the triangle's edges included (Möller–Trumbore,
// parallel segments skipped)? Closed, within 1e-9 of the barycentric range: two copies of one
// symmetric mesh cross edge on edge, which an open test misses. Callers pass triangles that share
// no corner, and such triangles of a valid surface do not touch at all.
bool segment_crosses(const Vec3& p, const Vec3& q, const Vec3& a, const Vec3& b, const Vec3& c) {
  constexpr double eps = 1e-9;
  const Vec3 d = q - p, e1 = b - a, e2 = c - a;
  const Vec3 h = d.cross(e2);
  const double det = e1.dot(h);
  if (std::abs(det) <= 1e-12 * d.norm() * e1.norm() * e2.norm()) return false;
  const double f = 1.0 / det;
  const Vec3 s = p - a;
  const double u = f * s.dot(h);
  if (u < -eps || u > 1 + eps) return false;
  const Vec3 qv = s.cross(e1);
  const double v = f * d.dot(qv);
  if (v < -eps || u + v > 1 + eps) return false;
  const double t = f * e2.dot(qv);
  return t >= -eps && t <= 1 + eps;
}

}  // namespace

bool is_surface_file(const std::string& path) {
  const std::string e = lower_extension(path);
  return e == ".stl" || e == ".obj" || e == ".ply";
}

SurfaceMesh parse_surface(const std::string& bytes, const std::string& path) {
  const std::string e = lower_extension(path);
  if (e == ".stl") return parse_stl(bytes, path);
  if (e == ".ply") return parse_ply(bytes, path);
  if (e == ".obj") {
    expect_text(bytes, path);
    return parse_obj(bytes, path);
  }
  throw InputError(path + ": expected a surface file ending in .stl, .obj or .ply");
}

SurfaceMesh read_surface(const std::string& path) { return parse_surface(read_binary_file(path), path); }

double enclosed_volume(const SurfaceMesh& s) {
  double v = 0;
  for (int f = 0; f < s.F.rows(); ++f)
    v += row3(s.V, s.F(f, 0)).dot(row3(s.V, s.F(f, 1)).cross(row3(s.V, s.F(f, 2)))) / 6.0;
  return v;
}

namespace {

// The surface being repaired: its welded, compacted vertices and its triangles, each with the
// file's number for errors.
struct Repair {
  const std::string& name;
  Vec3 lo;
  double diag;
  SurfaceReport& rep;
  std::vector<Vec3> pts;
  std::vector<std::array<int, 3>> tri;
  std::vector<int> orig;  // file triangle of each kept one
  std::unordered_map<uint64_t, std::vector<int>> edges;
  const Vec3& P(size_t k, int c) const { return pts[tri[k][c]]; }
  std::string where(size_t k) const { return name + ": triangle " + std::to_string(orig[k]); }
};

// Weld: each vertex onto the first earlier one within tol (a grid of cell tol, 27 cells).
std::vector<int> weld(const MatX3& V, const Vec3& lo, double tol, SurfaceReport& rep) {
  const int nv = static_cast<int>(V.rows());
  std::vector<int> rep_of(nv);
  std::unordered_map<uint64_t, std::vector<int>> grid;
  auto cell = [&](const Vec3& p, int dx, int dy, int dz) {
    const int64_t x = static_cast<int64_t>(std::floor((p.x() - lo.x()) / tol)) + dx,
                  y = static_cast<int64_t>(std::floor((p.y() - lo.y()) / tol)) + dy,
                  z = static_cast<int64_t>(std::floor((p.z() - lo.z()) / tol)) + dz;
    return static_cast<uint64_t>(x) * 73856093u ^ static_cast<uint64_t>(y) * 19349663u ^
           static_cast<uint64_t>(z) * 83492791u;
  };
  for (int i = 0; i < nv; ++i) {
    const Vec3 p = row3(V, i);
    int found = -1;
    for (int dx = -1; dx <= 1 && found < 0; ++dx)
      for (int dy = -1; dy <= 1 && found < 0; ++dy)
        for (int dz = -1; dz <= 1 && found < 0; ++dz) {
          auto it = grid.find(cell(p, dx, dy, dz));
          if (it == grid.end()) continue;
          for (int j : it->second)
            if ((row3(V, j) - p).norm() <= tol) {
              found = j;
              break;
            }
        }
    if (found >= 0) {
      rep_of[i] = found;
      ++rep.welded;
    } else {
      rep_of[i] = i;
      grid[cell(p, 0, 0, 0)].push_back(i);
    }
  }
  return rep_of;
}

// Remap the triangles, drop those left with two equal corners, compact the vertices to those used.
void remap_and_compact(const SurfaceMesh& s, const std::vector<int>& rep_of, Repair& r) {
  const int nv = static_cast<int>(s.V.rows());
  SurfaceReport& rep = r.rep;
  std::vector<std::array<int, 3>>& tri = r.tri;
  std::vector<int>& orig = r.orig;
  for (int f = 0; f < s.F.rows(); ++f) {
    const std::array<int, 3> t = {rep_of[s.F(f, 0)], rep_of[s.F(f, 1)], rep_of[s.F(f, 2)]};
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) {
      ++rep.dropped;
      continue;
    }
    tri.push_back(t);
    orig.push_back(f);
  }
  if (tri.empty()) throw InputError(r.name + ": expected triangles of three distinct corners, found none");
  std::vector<int> newidx(nv, -1);
  std::vector<Vec3>& pts = r.pts;
  for (auto& t : tri)
    for (int& v : t) {
      if (newidx[v] < 0) newidx[v] = static_cast<int>(pts.size()), pts.push_back(row3(s.V, v));
      v = newidx[v];
    }
}

// Non-zero areas, and every edge used by exactly two triangles.
void check_manifold(Repair& r) {
  const size_t nt = r.tri.size();
  const std::vector<std::array<int, 3>>& tri = r.tri;
  for (size_t k = 0; k < nt; ++k)
    if ((r.P(k, 1) - r.P(k, 0)).cross(r.P(k, 2) - r.P(k, 0)).norm() <= 1e-14 * r.diag * r.diag)
      throw InputError(r.where(k) + ": expected a triangle of non-zero area (its corners are collinear)");
  auto& edges = r.edges;
  edges.reserve(3 * nt);
  for (size_t k = 0; k < nt; ++k)
    for (int c = 0; c < 3; ++c) edges[edge_key(tri[k][c], tri[k][(c + 1) % 3])].push_back(static_cast<int>(k));
  for (size_t k = 0; k < nt; ++k)
    for (int c = 0; c < 3; ++c) {
      const auto& users = edges[edge_key(tri[k][c], tri[k][(c + 1) % 3])];
      if (users.size() == 1)
        throw InputError(r.where(k) + ": expected a closed surface, found an edge no other triangle shares (a hole)");
      if (users.size() > 2)
        throw InputError(r.where(k) + ": expected a manifold surface, found an edge shared by " +
                         std::to_string(users.size()) + " triangles");
    }
}

// Orientation: breadth-first over each shell, a neighbour must run the shared edge the other way;
// returns each triangle's shell.
std::vector<int> orient_shells(Repair& r) {
  const size_t nt = r.tri.size();
  std::vector<std::array<int, 3>>& tri = r.tri;
  SurfaceReport& rep = r.rep;
  const std::string& name = r.name;
  auto& edges = r.edges;
  const std::vector<int>& orig = r.orig;
  auto runs = [&](size_t k, int a, int b) {  // does triangle k go a → b?
    for (int c = 0; c < 3; ++c)
      if (tri[k][c] == a && tri[k][(c + 1) % 3] == b) return true;
    return false;
  };
  std::vector<int> shell(nt, -1);
  std::vector<size_t> queue;
  std::vector<char> flipped(nt, 0);
  for (size_t seed = 0; seed < nt; ++seed) {
    if (shell[seed] >= 0) continue;
    const int id = rep.components++;
    shell[seed] = id;
    queue.assign(1, seed);
    for (size_t qi = 0; qi < queue.size(); ++qi) {
      const size_t k = queue[qi];
      for (int c = 0; c < 3; ++c) {
        const int a = tri[k][c], b = tri[k][(c + 1) % 3];
        for (int g : edges[edge_key(a, b)]) {
          if (static_cast<size_t>(g) == k) continue;
          const bool same = runs(g, a, b);
          if (shell[g] < 0) {
            shell[g] = id;
            if (same) std::swap(tri[g][1], tri[g][2]), flipped[g] = 1;
            queue.push_back(g);
          } else if (same) {
            throw InputError(name + ": triangle " + std::to_string(orig[g]) +
                             ": expected an orientable surface, found no consistent orientation (a Möbius-like shell)");
          }
        }
      }
    }
  }
  for (char f : flipped) rep.flipped += f;
  return shell;
}

// Self-intersection: triangle pairs in a grid of the mean edge (coarsened, below), not sharing a
// corner, whose boxes overlap, tested edge against triangle both ways.
void check_self_intersections(const Repair& r, const std::vector<int>& shell) {
  const size_t nt = r.tri.size();
  const std::vector<std::array<int, 3>>& tri = r.tri;
  const std::vector<int>& orig = r.orig;
  const std::string& name = r.name;
  const Vec3& lo = r.lo;
  const double diag = r.diag;
  auto P = [&](size_t k, int c) -> const Vec3& { return r.P(k, c); };
  double edge_sum = 0;
  for (size_t k = 0; k < nt; ++k) edge_sum += (P(k, 1) - P(k, 0)).norm();
  double h = std::max(edge_sum / double(nt), 1e-9 * diag);
  std::unordered_map<uint64_t, std::vector<int>> grid;
  auto key = [&](int64_t x, int64_t y, int64_t z) {
    return static_cast<uint64_t>(x) * 73856093u ^ static_cast<uint64_t>(y) * 19349663u ^
           static_cast<uint64_t>(z) * 83492791u;
  };
  std::vector<Vec3> blo(nt), bhi(nt);
  for (size_t k = 0; k < nt; ++k) {
    blo[k] = P(k, 0).cwiseMin(P(k, 1)).cwiseMin(P(k, 2));
    bhi[k] = P(k, 0).cwiseMax(P(k, 1)).cwiseMax(P(k, 2));
  }
  // The cells the boxes cover at cell size h; h doubles until they are at most 8 a triangle on
  // average, so that long slivers among short edges cannot ask for 1e12 cells. It ends: once h
  // exceeds the diagonal every box covers at most 2 × 2 × 2 cells.
  auto cells_at = [&](double hh) {
    double n = 0;
    for (size_t k = 0; k < nt; ++k)
      n += (((bhi[k] - lo) / hh).array().floor() - ((blo[k] - lo) / hh).array().floor() + 1).prod();
    return n;
  };
  while (cells_at(h) > 8.0 * double(nt)) h *= 2;
  std::vector<int> cand;
  std::vector<int> seen(nt, -1);
  for (size_t k = 0; k < nt; ++k) {
    const auto c0 = ((blo[k] - lo) / h).array().floor().cast<int64_t>().eval();
    const auto c1 = ((bhi[k] - lo) / h).array().floor().cast<int64_t>().eval();
    cand.clear();
    for (int64_t x = c0[0]; x <= c1[0]; ++x)
      for (int64_t y = c0[1]; y <= c1[1]; ++y)
        for (int64_t z = c0[2]; z <= c1[2]; ++z) {
          auto& cell = grid[key(x, y, z)];
          for (int g : cell)
            if (seen[g] != static_cast<int>(k)) seen[g] = static_cast<int>(k), cand.push_back(g);
          cell.push_back(static_cast<int>(k));
        }
    for (int g : cand) {
      bool shares = false;
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) shares |= tri[k][a] == tri[g][b];
      if (shares || (blo[k].array() > bhi[g].array()).any() || (blo[g].array() > bhi[k].array()).any()) continue;
      bool cross = false;
      for (int c = 0; c < 3 && !cross; ++c) {
        cross |= segment_crosses(P(k, c), P(k, (c + 1) % 3), P(g, 0), P(g, 1), P(g, 2));
        cross |= segment_crosses(P(g, c), P(g, (c + 1) % 3), P(k, 0), P(k, 1), P(k, 2));
      }
      if (cross && shell[k] != shell[g])  // shells numbered from 1, in the file's order
        throw InputError(name + ": triangle " + std::to_string(std::min(orig[k], orig[g])) +
                         ": expected closed shells apart from each other, found shell " +
                         std::to_string(std::min(shell[k], shell[g]) + 1) + " crossing shell " +
                         std::to_string(std::max(shell[k], shell[g]) + 1) + " at triangle " +
                         std::to_string(std::max(orig[k], orig[g])) +
                         " (overlapping bodies go in files of their own, one body each)");
      if (cross)
        throw InputError(name + ": triangle " + std::to_string(std::min(orig[k], orig[g])) +
                         ": expected a surface that does not intersect itself, found it crossing triangle " +
                         std::to_string(std::max(orig[k], orig[g])));
    }
  }
}

}  // namespace

SurfaceReport check_and_repair_surface(SurfaceMesh& s, const std::string& name, double weld_rel) {
  SurfaceReport rep;
  const int nv = static_cast<int>(s.V.rows());
  if (nv == 0 || s.F.rows() == 0) throw InputError(name + ": expected at least one triangle, found none");
  const Vec3 lo = s.V.colwise().minCoeff().transpose(), hi = s.V.colwise().maxCoeff().transpose();
  const double diag = (hi - lo).norm();
  if (!(diag > 0)) throw InputError(name + ": expected a surface of non-zero size, found all vertices at one point");
  Repair r{name, lo, diag, rep, {}, {}, {}, {}};
  remap_and_compact(s, weld(s.V, lo, weld_rel * diag, rep), r);
  check_manifold(r);
  const std::vector<int> shell = orient_shells(r);
  const size_t nt = r.tri.size();
  std::vector<std::array<int, 3>>& tri = r.tri;
  auto P = [&](size_t k, int c) -> const Vec3& { return r.P(k, c); };
  // Outward: a shell whose enclosed volume is negative is turned inside out.
  std::vector<double> vol(rep.components, 0.0);
  for (size_t k = 0; k < nt; ++k) vol[shell[k]] += P(k, 0).dot(P(k, 1).cross(P(k, 2))) / 6.0;
  for (size_t k = 0; k < nt; ++k)
    if (vol[shell[k]] < 0) std::swap(tri[k][1], tri[k][2]);
  for (double v : vol) rep.reversed += v < 0, rep.volume += std::abs(v);
  check_self_intersections(r, shell);
  for (size_t k = 0; k < nt; ++k) rep.area += 0.5 * (P(k, 1) - P(k, 0)).cross(P(k, 2) - P(k, 0)).norm();
  const std::vector<Vec3>& pts = r.pts;
  s.V.resize(static_cast<int>(pts.size()), 3);
  for (size_t i = 0; i < pts.size(); ++i) s.V.row(static_cast<int>(i)) = pts[i].transpose();
  s.F.resize(static_cast<int>(nt), 3);
  for (size_t k = 0; k < nt; ++k) s.F.row(static_cast<int>(k)) << tri[k][0], tri[k][1], tri[k][2];
  rep.vertices = static_cast<int>(pts.size());
  rep.triangles = static_cast<int>(nt);
  return rep;
}

std::string to_stl_binary(const SurfaceMesh& s) {
  std::string b(80, '\0');
  std::memcpy(b.data(), "binary STL written by softcontact", 33);
  const uint32_t n = static_cast<uint32_t>(s.F.rows());
  b.append(reinterpret_cast<const char*>(&n), 4);
  for (int f = 0; f < s.F.rows(); ++f) {
    const Vec3 a = row3(s.V, s.F(f, 0)), c1 = row3(s.V, s.F(f, 1)), c2 = row3(s.V, s.F(f, 2));
    const Vec3 nrm = (c1 - a).cross(c2 - a).normalized();
    float v[12];
    for (int d = 0; d < 3; ++d)
      v[d] = static_cast<float>(nrm[d]), v[3 + d] = static_cast<float>(a[d]), v[6 + d] = static_cast<float>(c1[d]),
      v[9 + d] = static_cast<float>(c2[d]);
    b.append(reinterpret_cast<const char*>(v), sizeof v);
    b.append(2, '\0');
  }
  return b;
}

std::string to_stl_ascii(const SurfaceMesh& s) {
  std::ostringstream o;
  o.precision(17);
  o << "solid softcontact\n";
  for (int f = 0; f < s.F.rows(); ++f) {
    const Vec3 a = row3(s.V, s.F(f, 0)), b = row3(s.V, s.F(f, 1)), c = row3(s.V, s.F(f, 2));
    const Vec3 n = (b - a).cross(c - a).normalized();
    o << "  facet normal " << n.x() << " " << n.y() << " " << n.z() << "\n    outer loop\n";
    for (const Vec3* p : {&a, &b, &c}) o << "      vertex " << p->x() << " " << p->y() << " " << p->z() << "\n";
    o << "    endloop\n  endfacet\n";
  }
  o << "endsolid softcontact\n";
  return o.str();
}

std::string to_smesh(const SurfaceMesh& s) {
  std::ostringstream o;
  o.precision(17);
  o << "# nodes\n" << s.V.rows() << " 3 0 0\n";
  for (int i = 0; i < s.V.rows(); ++i) o << i << " " << s.V(i, 0) << " " << s.V(i, 1) << " " << s.V(i, 2) << "\n";
  o << "# facets\n" << s.F.rows() << " 0\n";
  for (int f = 0; f < s.F.rows(); ++f) o << "3 " << s.F(f, 0) << " " << s.F(f, 1) << " " << s.F(f, 2) << "\n";
  o << "# holes\n0\n# regions\n0\n";
  return o.str();
}

}  // namespace sim
