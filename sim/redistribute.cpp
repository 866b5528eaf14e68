#include "redistribute.hpp"

#include <algorithm>
#include <cmath>

namespace sim {
namespace {

// Splits (1−λ)·F_p over `kids` by ω = 1/‖p_j − p‖² (clamped at (1e-6·ℓ)⁻²), eq. (3)–(4);
// p keeps the rest exactly, so the sum is conserved.
void pass_on(const MatX3& X, int p, const std::vector<int>& kids, double lambda, double ell, MatX3& F,
             std::vector<double>& w) {
  const double eps2 = (1e-6 * ell) * (1e-6 * ell);
  w.resize(kids.size());
  double wsum = 0;
  for (size_t k = 0; k < kids.size(); ++k) {
    w[k] = 1.0 / std::max((X.row(kids[k]) - X.row(p)).squaredNorm(), eps2);
    wsum += w[k];
  }
  const Eigen::RowVector3d pass = (1.0 - lambda) * F.row(p);
  Eigen::RowVector3d given = Eigen::RowVector3d::Zero();
  for (size_t k = 0; k < kids.size(); ++k) {
    Eigen::RowVector3d share = pass * (w[k] / wsum);
    F.row(kids[k]) += share;
    given += share;
  }
  F.row(p) -= given;
}

}  // namespace

void border_points(const Adjacency& adj, const std::vector<int>& colliding, RedistScratch& s, std::vector<int>& border) {
  s.colliding.reset(adj.num_vertices());
  for (int v : colliding) s.colliding.set(v);
  border.clear();
  for (int v : colliding)
    for (int u : adj.of(v))
      if (!s.colliding.get(u)) { border.push_back(v); break; }
}

void stage3(const MatX3& X, const Adjacency& adj, const std::vector<int>& colliding, const std::vector<double>& depth,
            double lambda, double ell, MatX3& F, RedistScratch& s, std::vector<int>& roots) {
  roots.clear();
  const int n = adj.num_vertices();
  s.colliding.reset(n);
  for (int v : colliding) s.colliding.set(v);
  // Regions: flood fill over colliding points; the root of each is its deepest point.
  Marks& region = s.mark;
  region.reset(n);
  std::vector<int>& q = s.queue;
  std::vector<std::vector<int>> regions;
  for (size_t ci = 0; ci < colliding.size(); ++ci) {
    int v0 = colliding[ci];
    if (region.get(v0)) continue;
    q.assign(1, v0);
    region.set(v0);
    for (size_t k = 0; k < q.size(); ++k)
      for (int u : adj.of(q[k]))
        if (s.colliding.get(u) && !region.get(u)) { region.set(u); q.push_back(u); }
    regions.push_back(q);
  }
  // depth is indexed like `colliding`; look up by vertex.
  auto depth_of = [&](int v) {
    auto it = std::lower_bound(colliding.begin(), colliding.end(), v);
    return depth[static_cast<size_t>(it - colliding.begin())];
  };
  Marks& mark = s.mark;
  mark.reset(n);
  for (auto& reg : regions) {
    int root = reg[0];
    double best = depth_of(root);
    for (int v : reg) {
      double d = depth_of(v);
      if (d > best || (d == best && v < root)) { best = d; root = v; }
    }
    roots.push_back(root);
    if (lambda >= 1.0) continue;
    // The listing's Qroot/Qbuffer: process a ring, collect the next ring, swap (mark at push).
    std::vector<int>& ring = s.queue;
    std::vector<int>& next = s.next;
    ring.assign(1, root);
    mark.set(root);
    while (!ring.empty()) {
      next.clear();
      for (int p : ring) {
        s.kids.clear();
        for (int j : adj.of(p))
          if (s.colliding.get(j) && !mark.get(j)) {
            mark.set(j);
            s.kids.push_back(j);
            next.push_back(j);
          }
        if (!s.kids.empty()) pass_on(X, p, s.kids, lambda, ell, F, s.w);
      }
      ring.swap(next);
    }
  }
}

void stage4(const MatX3& X, const Adjacency& adj, const std::vector<int>& colliding, const std::vector<int>& border,
            double lambda, long long budget, double ell, MatX3& F, RedistScratch& s, std::vector<int>& reached) {
  reached.clear();
  if (budget <= 0 || border.empty() || lambda >= 1.0) return;
  const int n = adj.num_vertices();
  Marks& mark = s.mark;
  mark.reset(n);
  for (int v : colliding) mark.set(v);  // colliding points never receive in stage 4
  std::vector<int>& q = s.queue;
  q.assign(border.begin(), border.end());
  long long admitted = 0;
  for (size_t head = 0; head < q.size() && admitted < budget; ++head) {
    const int p = q[head];
    s.kids.clear();
    for (int j : adj.of(p)) {
      if (mark.get(j)) continue;
      if (admitted >= budget) break;
      mark.set(j);
      s.kids.push_back(j);
      q.push_back(j);
      reached.push_back(j);
      ++admitted;
    }
    if (!s.kids.empty()) pass_on(X, p, s.kids, lambda, ell, F, s.w);
  }
}

}  // namespace sim
