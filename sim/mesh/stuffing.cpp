#include "sim/mesh/stuffing.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <unordered_map>
#include <vector>

#include "sim/mesh/bcc.hpp"

namespace sim {
namespace {

// The root of f on the segment a→b, where f(a) < 0 < f(b) or the reverse: Illinois regula falsi,
// to 1e-9 of the segment.
Vec3 root_on_edge(const Sdf& f, const Vec3& a, const Vec3& b, double fa, double fb) {
  double ta = 0, tb = 1;
  int side = 0;
  for (int it = 0; it < 60 && tb - ta > 1e-9; ++it) {
    double t = (ta * fb - tb * fa) / (fb - fa);
    if (!(t > ta && t < tb)) t = 0.5 * (ta + tb);
    const double ft = f(a + t * (b - a));
    if (ft == 0) return a + t * (b - a);
    if ((ft < 0) == (fa < 0)) {
      ta = t;
      fa = ft;
      if (side == -1) fb *= 0.5;
      side = -1;
    } else {
      tb = t;
      fb = ft;
      if (side == 1) fa *= 0.5;
      side = 1;
    }
  }
  const double t = (fb - fa) != 0 ? (ta * fb - tb * fa) / (fb - fa) : 0.5 * (ta + tb);
  return a + std::clamp(t, ta, tb) * (b - a);
}

long long edge_key(long long a, long long b, long long n) { return std::min(a, b) * n + std::max(a, b); }

}  // namespace

namespace {

// The stuffing of one lattice: the kept tets, their vertices (lattice ones, then cut points),
// signs and edges with their cuts, the warp, and the output tets filled from each kept tet's stencil.
class Stuffer {
 public:
  Stuffer(const Sdf& sdf, const BccLattice& L, const StuffingOptions& opt) : sdf_(sdf), L(L), opt(opt), N(L.size()) {}

  TetMesh run() {
    keep_tets();
    collect_edges();
    cut_at.assign(edges.size(), Vec3::Zero());
    cut_known.assign(edges.size(), 0);
    warp();
    order.resize(X.size());
    for (size_t v = 0; v < X.size(); ++v) order[v] = lattice_id[v];
    for (const auto& t : tets) fill(t);
    return compact();
  }

 private:
  struct Edge {
    int a, b;
    bool is_long;  // both corners or both centres
  };

  // Lattice vertices in use (those of tets with a vertex inside) get a value, a sign and a position.
  void keep_tets() {
    const Sdf& sdf = sdf_;
    std::vector<double> lattice_value(static_cast<size_t>(N));
    for (long long id = 0; id < N; ++id) lattice_value[id] = sdf(L.pos(id));
    auto vertex = [&](long long id) {
      auto [it, fresh] = vid.emplace(id, static_cast<int>(X.size()));
      if (fresh) {
        X.push_back(L.pos(id));
        value.push_back(lattice_value[id]);
      }
      return it->second;
    };
    L.for_each_tet([&](const std::array<long long, 4>& t) {
      bool any_inside = false;
      for (long long id : t) any_inside |= lattice_value[id] <= 0;
      if (any_inside) tets.push_back({vertex(t[0]), vertex(t[1]), vertex(t[2]), vertex(t[3])});
    });
    nv = static_cast<long long>(X.size());
    sign.resize(X.size());
    for (size_t v = 0; v < X.size(); ++v) sign[v] = value[v] < 0 ? -1 : (value[v] > 0 ? 1 : 0);
    lattice_id.resize(X.size());
    for (const auto& [id, v] : vid) lattice_id[v] = id;
  }

  // Edges of the kept tets, long or short, each once, and the edges at each vertex.
  void collect_edges() {
    vedges.resize(X.size());
    for (const auto& t : tets)
      for (int i = 0; i < 4; ++i)
        for (int j = i + 1; j < 4; ++j) {
          auto [it, fresh] = edge_of.emplace(edge_key(t[i], t[j], nv), static_cast<int>(edges.size()));
          if (!fresh) continue;
          edges.push_back({t[i], t[j], L.is_centre(lattice_id[t[i]]) == L.is_centre(lattice_id[t[j]])});
          vedges[t[i]].push_back(it->second);
          vedges[t[j]].push_back(it->second);
        }
  }

  // An edge's cut is fixed while both its ends keep their signs, so it is found once.
  Vec3 cut(int e) {
    if (!cut_known[e]) {
      cut_at[e] = root_on_edge(sdf_, X[edges[e].a], X[edges[e].b], value[edges[e].a], value[edges[e].b]);
      cut_known[e] = 1;
    }
    return cut_at[e];
  }

  void warp() {
    // Warp: a vertex with a cut closer than α of an incident edge moves onto the nearest such cut.
    // Cuts on edges to a vertex already warped (now on the surface, sign 0) no longer exist.
    for (int v = 0; v < static_cast<int>(X.size()); ++v) {
      if (sign[v] == 0) continue;
      double best = 2;
      Vec3 to = X[v];
      for (int e : vedges[v]) {
        const int w = edges[e].a == v ? edges[e].b : edges[e].a;
        if (sign[w] != -sign[v]) continue;
        const Vec3 c = cut(e);
        const double frac = (c - X[v]).norm() / (X[w] - X[v]).norm();
        if (frac < (edges[e].is_long ? opt.alpha_long : opt.alpha_short) && frac < best) {
          best = frac;
          to = c;
        }
      }
      if (best < 2) {
        X[v] = to;
        sign[v] = 0;
      }
    }

  }

  // Cut points that remain, as new vertices numbered after the lattice's (the quad rule's order).
  int cut_between(int a, int b) {
    const int e = edge_of.at(edge_key(a, b, nv));
    auto [it, fresh] = cut_vertex.emplace(e, static_cast<int>(X.size()));
    if (fresh) {
      const Vec3 c = cut(e);
      X.push_back(c);
      order.push_back(N + e);
    }
    return it->second;
  }

  void emit(int a, int b, int c, int d) { out.push_back({a, b, c, d}); }
  // Pyramid with base quad q (cyclic) and apex z: split along the diagonal through the lowest vertex.
  void pyramid(int z, std::array<int, 4> q) {
    const int m = static_cast<int>(
        std::min_element(q.begin(), q.end(), [&](int x, int y) { return order[x] < order[y]; }) - q.begin());
    const int s = m % 2;  // the diagonal q[s]–q[s+2]
    emit(z, q[s], q[s + 1], q[s + 2]);
    emit(z, q[s], q[s + 2], q[(s + 3) % 4]);
  }
  // Prism (v0 v1 v2) over (v3 v4 v5), vi above vi+3: three tets (Dompierre's table).
  void prism(std::array<int, 6> p) {
    int k = static_cast<int>(std::min_element(p.begin(), p.end(), [&](int x, int y) { return order[x] < order[y]; }) -
                             p.begin());
    if (k >= 3) {
      for (int i = 0; i < 3; ++i) std::swap(p[i], p[i + 3]);
      k -= 3;
    }
    const std::array<int, 6> r = {p[k],     p[(k + 1) % 3],     p[(k + 2) % 3],
                                  p[3 + k], p[3 + (k + 1) % 3], p[3 + (k + 2) % 3]};
    if (std::min(order[r[1]], order[r[5]]) < std::min(order[r[2]], order[r[4]])) {
      emit(r[0], r[1], r[2], r[5]);
      emit(r[0], r[1], r[5], r[4]);
    } else {
      emit(r[0], r[1], r[2], r[4]);
      emit(r[0], r[4], r[2], r[5]);
    }
    emit(r[0], r[4], r[5], r[3]);
  }

  // A kept tet's stencil by the signs of its corners: 1 tet, a pyramid of 2, or a prism of 3.
  void fill(const std::array<int, 4>& t) {
    const Sdf& sdf = sdf_;
    std::vector<int> neg, zero, pos;
    for (int v : t) (sign[v] < 0 ? neg : sign[v] == 0 ? zero : pos).push_back(v);
    if (pos.empty()) {
      if (!neg.empty()) emit(t[0], t[1], t[2], t[3]);
      else if (sdf(0.25 * (X[t[0]] + X[t[1]] + X[t[2]] + X[t[3]])) < 0) emit(t[0], t[1], t[2], t[3]);
      return;
    }
    if (neg.empty()) return;
    if (neg.size() == 1) {  // the corner at the one inside vertex
      std::array<int, 4> c{neg[0], 0, 0, 0};
      int i = 1;
      for (int v : zero) c[i++] = v;
      for (int v : pos) c[i++] = cut_between(neg[0], v);
      emit(c[0], c[1], c[2], c[3]);
    } else if (neg.size() == 2 && pos.size() == 1) {
      const int a = neg[0], b = neg[1], p = pos[0];
      pyramid(zero[0], {a, b, cut_between(b, p), cut_between(a, p)});
    } else if (neg.size() == 2) {
      const int a = neg[0], b = neg[1], p = pos[0], q = pos[1];
      prism({a, cut_between(a, p), cut_between(a, q), b, cut_between(b, p), cut_between(b, q)});
    } else {
      const int p = pos[0];
      prism({neg[0], neg[1], neg[2], cut_between(neg[0], p), cut_between(neg[1], p), cut_between(neg[2], p)});
    }
  }

  // Compact to the vertices used, oriented positively.
  TetMesh compact() const {
    TetMesh m;
    std::vector<int> remap(X.size(), -1);
    int used = 0;
    for (const auto& t : out)
      for (int v : t)
        if (remap[v] < 0) remap[v] = used++;
    m.V.resize(used, 3);
    for (size_t v = 0; v < X.size(); ++v)
      if (remap[v] >= 0) m.V.row(remap[v]) = X[v].transpose();
    m.T.resize(static_cast<int>(out.size()), 4);
    for (size_t t = 0; t < out.size(); ++t) {
      for (int a = 0; a < 4; ++a) m.T(static_cast<int>(t), a) = remap[out[t][a]];
      if (tet_signed_volume(row3(m.V, m.T(t, 0)), row3(m.V, m.T(t, 1)), row3(m.V, m.T(t, 2)), row3(m.V, m.T(t, 3))) < 0)
        std::swap(m.T(t, 2), m.T(t, 3));
    }
    return m;
  }

  const Sdf& sdf_;
  const BccLattice& L;
  const StuffingOptions& opt;
  const long long N;
  long long nv = 0;                         // lattice vertices in use
  std::unordered_map<long long, int> vid;  // lattice id -> vertex
  std::vector<Vec3> X;
  std::vector<double> value;
  std::vector<int> sign;
  std::vector<long long> lattice_id;
  std::vector<std::array<int, 4>> tets;  // the kept lattice tets
  std::unordered_map<long long, int> edge_of;
  std::vector<Edge> edges;
  std::vector<std::vector<int>> vedges;
  std::vector<Vec3> cut_at;
  std::vector<char> cut_known;
  std::unordered_map<int, int> cut_vertex;  // edge -> vertex
  std::vector<long long> order;             // each vertex's rank for the quad rule
  std::vector<std::array<int, 4>> out;
};

}  // namespace

TetMesh mesh_sdf_stuffed(const Sdf& sdf, const Vec3& lo_in, const Vec3& hi_in, const StuffingOptions& opt) {
  const double h = opt.h;
  const BccLattice L(lo_in - Vec3::Constant(h), hi_in + Vec3::Constant(h), h);
  return Stuffer(sdf, L, opt).run();
}
}  // namespace sim
