#include "sim/mesh/mesh.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace sim {

double tet_signed_volume(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d) {
  return (b - a).dot((c - a).cross(d - a)) / 6.0;
}

uint64_t mesh_hash(const TetMesh& m) {
  const uint64_t h = fnv1a(m.V.data(), sizeof(double) * static_cast<size_t>(m.V.size()));
  return fnv1a(m.T.data(), sizeof(int) * static_cast<size_t>(m.T.size()), h);
}

double mean_edge_length(const MatX3& V, const MatX4i& T) {
  static constexpr int E[6][2] = {{0, 1}, {0, 2}, {0, 3}, {1, 2}, {1, 3}, {2, 3}};
  double sum = 0;
  for (int t = 0; t < T.rows(); ++t)
    for (auto& e : E) sum += (V.row(T(t, e[0])) - V.row(T(t, e[1]))).norm();
  return T.rows() ? sum / (6.0 * static_cast<double>(T.rows())) : 0.0;
}

ValidationReport validate_mesh(TetMesh& m, const std::string& src, double vol_rel) {
  ValidationReport rep;
  const int nv = static_cast<int>(m.V.rows());
  if (m.T.rows() == 0) throw InputError(src + ": expected at least one tetrahedron, found none");
  for (int i = 0; i < nv; ++i)
    for (int k = 0; k < 3; ++k)
      if (!std::isfinite(m.V(i, k)) || std::abs(m.V(i, k)) > 1e9)
        throw InputError(src + ": vertex " + std::to_string(i) + ": expected a finite coordinate of magnitude <= 1e9");
  for (int t = 0; t < m.T.rows(); ++t) {
    for (int a = 0; a < 4; ++a) {
      if (m.T(t, a) < 0 || m.T(t, a) >= nv)
        throw InputError(src + ": tet " + std::to_string(t) + ": vertex index " + std::to_string(m.T(t, a)) +
                         " out of range [0, " + std::to_string(nv) + ")");
      for (int b = 0; b < a; ++b)
        if (m.T(t, a) == m.T(t, b))
          throw InputError(src + ": tet " + std::to_string(t) + ": repeated vertex index " + std::to_string(m.T(t, a)));
    }
  }
  // Drop vertices that no tet references (Gmsh files carry surface-only nodes).
  std::vector<int> remap(nv, -1);
  for (int t = 0; t < m.T.rows(); ++t)
    for (int a = 0; a < 4; ++a) remap[m.T(t, a)] = 0;
  int next = 0;
  for (int i = 0; i < nv; ++i)
    if (remap[i] == 0) remap[i] = next++;
  if (next != nv) {
    rep.removed_unreferenced_vertices = nv - next;
    MatX3 V2(next, 3);
    for (int i = 0; i < nv; ++i)
      if (remap[i] >= 0) V2.row(remap[i]) = m.V.row(i);
    m.V = std::move(V2);
    for (int t = 0; t < m.T.rows(); ++t)
      for (int a = 0; a < 4; ++a) m.T(t, a) = remap[m.T(t, a)];
  }
  const double l = mean_edge_length(m.V, m.T);
  const double eps = vol_rel * l * l * l;
  for (int t = 0; t < m.T.rows(); ++t) {
    double vol =
        tet_signed_volume(row3(m.V, m.T(t, 0)), row3(m.V, m.T(t, 1)), row3(m.V, m.T(t, 2)), row3(m.V, m.T(t, 3)));
    if (!(std::abs(vol) > eps))
      throw InputError(src + ": tet " + std::to_string(t) + ": expected a non-degenerate tetrahedron (|volume| " +
                       std::to_string(vol) + " m^3 <= " + std::to_string(eps) + ")");
    if (vol < 0) {
      std::swap(m.T(t, 2), m.T(t, 3));
      ++rep.reoriented_tets;
    }
  }
  return rep;
}

MatX3i boundary_faces(const MatX4i& T) {
  // Outward faces of a positively oriented tet (0,1,2,3).
  static constexpr int FL[4][3] = {{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}};
  struct Key {
    std::array<int, 3> s;
    int tet, local;
  };
  std::vector<Key> keys;
  keys.reserve(static_cast<size_t>(T.rows()) * 4);
  for (int t = 0; t < T.rows(); ++t)
    for (int f = 0; f < 4; ++f) {
      std::array<int, 3> s = {T(t, FL[f][0]), T(t, FL[f][1]), T(t, FL[f][2])};
      std::sort(s.begin(), s.end());
      keys.push_back({s, t, f});
    }
  std::sort(keys.begin(), keys.end(),
            [](const Key& a, const Key& b) { return a.s != b.s ? a.s < b.s : a.tet < b.tet; });
  std::vector<std::array<int, 3>> out;
  for (size_t i = 0; i < keys.size();) {
    size_t j = i + 1;
    while (j < keys.size() && keys[j].s == keys[i].s) ++j;
    if (j - i == 1) {
      const auto& k = keys[i];
      out.push_back({T(k.tet, FL[k.local][0]), T(k.tet, FL[k.local][1]), T(k.tet, FL[k.local][2])});
    }
    i = j;
  }
  MatX3i F(static_cast<int>(out.size()), 3);
  for (size_t i = 0; i < out.size(); ++i)
    for (int k = 0; k < 3; ++k) F(static_cast<int>(i), k) = out[i][k];
  return F;
}

Adjacency edge_adjacency(int nv, const MatX4i& T) {
  std::vector<std::pair<int, int>> e;
  e.reserve(static_cast<size_t>(T.rows()) * 12);
  for (int t = 0; t < T.rows(); ++t)
    for (int a = 0; a < 4; ++a)
      for (int b = 0; b < 4; ++b)
        if (a != b) e.emplace_back(T(t, a), T(t, b));
  std::sort(e.begin(), e.end());
  e.erase(std::unique(e.begin(), e.end()), e.end());
  Adjacency adj;
  adj.offsets.assign(static_cast<size_t>(nv) + 1, 0);
  for (auto& p : e) ++adj.offsets[static_cast<size_t>(p.first) + 1];
  for (int i = 0; i < nv; ++i) adj.offsets[i + 1] += adj.offsets[i];
  adj.nbrs.resize(e.size());
  for (size_t k = 0; k < e.size(); ++k) adj.nbrs[k] = e[k].second;  // sorted by (first, second)
  return adj;
}

MatX3 vertex_normals(const MatX3& V, const MatX3i& F) {
  MatX3 N;
  vertex_normals(V, F, N);
  return N;
}

void vertex_normals(const MatX3& V, const MatX3i& F, MatX3& N) {
  N.setZero(V.rows(), 3);
  for (int f = 0; f < F.rows(); ++f) {
    Vec3 a = row3(V, F(f, 0)), b = row3(V, F(f, 1)), c = row3(V, F(f, 2));
    Eigen::RowVector3d n = (b - a).cross(c - a).transpose();  // |n| = 2·area: area weighting
    for (int k = 0; k < 3; ++k) N.row(F(f, k)) += n;
  }
  for (int i = 0; i < N.rows(); ++i) {
    double len = N.row(i).norm();
    if (len > 0) N.row(i) /= len;
  }
}

std::array<double, 6> dihedral_angles(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d) {
  const Vec3 p[4] = {a, b, c, d};
  static constexpr int FL[4][3] = {{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}};
  Vec3 n[4];
  for (int f = 0; f < 4; ++f) {
    n[f] = (p[FL[f][1]] - p[FL[f][0]]).cross(p[FL[f][2]] - p[FL[f][0]]);
    double l = n[f].norm();
    n[f] = l > 0 ? Vec3(n[f] / l) : Vec3::Zero();
  }
  // The edge (i,j) lies between the faces opposite the two other vertices.
  static constexpr int PAIRS[6][2] = {{2, 3}, {1, 3}, {1, 2}, {0, 3}, {0, 2}, {0, 1}};
  std::array<double, 6> out{};
  for (int e = 0; e < 6; ++e) {
    double c2 = std::clamp(n[PAIRS[e][0]].dot(n[PAIRS[e][1]]), -1.0, 1.0);
    out[e] = M_PI - std::acos(c2);
  }
  return out;
}

RestData compute_rest_data(const TetMesh& m, double density) {
  RestData r;
  const int nv = static_cast<int>(m.V.rows()), nt = static_cast<int>(m.T.rows());
  r.faces = boundary_faces(m.T);
  std::vector<char> on(nv, 0);
  for (int f = 0; f < r.faces.rows(); ++f)
    for (int k = 0; k < 3; ++k) on[r.faces(f, k)] = 1;
  for (int i = 0; i < nv; ++i)
    if (on[i]) r.surface_verts.push_back(i);
  r.adj = edge_adjacency(nv, m.T);
  r.volume.resize(nt);
  r.Dm_inv.resize(nt);
  r.grads.resize(nt);
  r.mass = Eigen::VectorXd::Zero(nv);
  for (int t = 0; t < nt; ++t) {
    Vec3 x0 = row3(m.V, m.T(t, 0));
    Mat3 Dm;
    for (int k = 0; k < 3; ++k) Dm.col(k) = row3(m.V, m.T(t, k + 1)) - x0;
    r.volume[t] = Dm.determinant() / 6.0;  // > 0 after validate_mesh
    r.Dm_inv[t] = Dm.inverse();
    for (int a = 1; a < 4; ++a) r.grads[t][a] = r.Dm_inv[t].row(a - 1).transpose();
    r.grads[t][0] = -(r.grads[t][1] + r.grads[t][2] + r.grads[t][3]);
    r.total_volume += r.volume[t];
    for (int a = 0; a < 4; ++a) r.mass[m.T(t, a)] += density * r.volume[t] / 4.0;
  }
  r.mean_edge = mean_edge_length(m.V, m.T);
  return r;
}

MeshStats mesh_stats(const TetMesh& m) {
  MeshStats s;
  s.vertices = static_cast<int>(m.V.rows());
  s.tets = static_cast<int>(m.T.rows());
  s.boundary_faces = static_cast<int>(boundary_faces(m.T).rows());
  if (s.vertices) {
    s.bbox_min = m.V.colwise().minCoeff().transpose();
    s.bbox_max = m.V.colwise().maxCoeff().transpose();
  }
  double mn = 1e300, mx = 0;
  for (int t = 0; t < s.tets; ++t) {
    Vec3 p[4];
    for (int a = 0; a < 4; ++a) p[a] = row3(m.V, m.T(t, a));
    s.volume += std::abs(tet_signed_volume(p[0], p[1], p[2], p[3]));
    for (double d : dihedral_angles(p[0], p[1], p[2], p[3])) {
      mn = std::min(mn, d);
      mx = std::max(mx, d);
    }
  }
  s.min_dihedral_deg = s.tets ? mn * 180.0 / M_PI : 0;
  s.max_dihedral_deg = mx * 180.0 / M_PI;
  s.mean_edge_length = mean_edge_length(m.V, m.T);
  return s;
}

}  // namespace sim
