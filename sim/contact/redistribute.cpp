#include "sim/contact/redistribute.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

namespace sim {
namespace {

// Splits (1−λ)·F_p over `kids` by ω = 1/‖p_j − p‖² (clamped at (1e-6·ℓ)⁻²), eq. (3)–(4);
// p keeps the rest exactly, so the sum is conserved. With `ramp` (one s_j ∈ [0, 1] per kid, the
// share ramp of sim/METHOD.md): the weights are ω_j·s_j and the part passed is (1−λ)·max_j s_j,
// so a kid at s = 0 changes nothing and s = 1 for every kid is eq. (3)–(4) to the bit.
// in: the positions X, λ and ℓ of stage 3's inputs; w: scratch for the weights.
void pass_on(const Stage3Inputs& in, int p, const std::vector<int>& kids, MatX3& F, std::vector<double>& w,
             const std::vector<double>* ramp = nullptr) {
  const MatX3& X = in.X;
  const double lambda = in.lambda, ell = in.ell;
  const double eps2 = (1e-6 * ell) * (1e-6 * ell);
  w.resize(kids.size());
  double wsum = 0, smax = 1;
  if (ramp) {
    smax = 0;
    for (double r : *ramp) smax = std::max(smax, r);
    if (smax == 0) return;  // no kid is in yet: p keeps its force, as with no kid at all
  }
  for (size_t k = 0; k < kids.size(); ++k) {
    w[k] = 1.0 / std::max((X.row(kids[k]) - X.row(p)).squaredNorm(), eps2);
    if (ramp) w[k] *= (*ramp)[k];
    wsum += w[k];
  }
  const Eigen::RowVector3d pass = ((1.0 - lambda) * smax) * F.row(p);
  Eigen::RowVector3d given = Eigen::RowVector3d::Zero();
  for (size_t k = 0; k < kids.size(); ++k) {
    Eigen::RowVector3d share = pass * (w[k] / wsum);
    F.row(kids[k]) += share;
    given += share;
  }
  F.row(p) -= given;
}

}  // namespace

void border_points(const Adjacency& adj, const std::vector<int>& colliding, RedistScratch& s,
                   std::vector<int>& border) {
  s.colliding.reset(adj.num_vertices());
  for (int v : colliding) s.colliding.set(v);
  border.clear();
  for (int v : colliding)
    for (int u : adj.of(v))
      if (!s.colliding.get(u)) {
        border.push_back(v);
        break;
      }
}

void stage3(const Stage3Inputs& in, MatX3& F, RedistScratch& s, std::vector<int>& roots) {
  const Adjacency& adj = in.adj;
  const std::vector<int>& colliding = in.colliding;
  const std::vector<double>& depth = in.depth;
  const double lambda = in.lambda, ramp_depth = in.ramp_depth;
  roots.clear();
  const int n = adj.num_vertices();
  s.colliding.reset(n);
  for (int v : colliding) s.colliding.set(v);
  // Regions: flood fill over colliding points; the root of each is its deepest point.
  Marks& region = s.mark;
  region.reset(n);
  // Regions flattened: members in s.members, region r = kids[starts[r] .. starts[r+1]).
  std::vector<int>& members = s.members;
  std::vector<int>& starts = s.starts;
  members.clear();
  starts.assign(1, 0);
  for (size_t ci = 0; ci < colliding.size(); ++ci) {
    int v0 = colliding[ci];
    if (region.get(v0)) continue;
    const size_t first = members.size();
    members.push_back(v0);
    region.set(v0);
    for (size_t k = first; k < members.size(); ++k)
      for (int u : adj.of(members[k]))
        if (s.colliding.get(u) && !region.get(u)) {
          region.set(u);
          members.push_back(u);
        }
    starts.push_back(static_cast<int>(members.size()));
  }
  // depth is indexed like `colliding`; look up by vertex.
  auto depth_of = [&](int v) {
    auto it = std::lower_bound(colliding.begin(), colliding.end(), v);
    return depth[static_cast<size_t>(it - colliding.begin())];
  };
  Marks& mark = s.mark;
  mark.reset(n);
  for (size_t r = 0; r + 1 < starts.size(); ++r) {
    const std::span<const int> reg(members.data() + starts[r], static_cast<size_t>(starts[r + 1] - starts[r]));
    int root = reg[0];
    double best = depth_of(root);
    for (int v : reg) {
      double d = depth_of(v);
      if (d > best || (d == best && v < root)) {
        best = d;
        root = v;
      }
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
        s.ramp.clear();
        for (int j : adj.of(p))
          if (s.colliding.get(j) && !mark.get(j)) {
            mark.set(j);
            s.kids.push_back(j);
            next.push_back(j);
            if (ramp_depth > 0) s.ramp.push_back(std::min(1.0, std::max(0.0, depth_of(j)) / ramp_depth));
          }
        if (!s.kids.empty()) pass_on(in, p, s.kids, F, s.w, ramp_depth > 0 ? &s.ramp : nullptr);
      }
      ring.swap(next);
    }
  }
}

void stage4(const Stage4Inputs& in, MatX3& F, RedistScratch& s, std::vector<int>& reached) {
  const MatX3& X = in.X;
  const Adjacency& adj = in.adj;
  const std::vector<int>& colliding = in.colliding;
  const std::vector<int>& border = in.border;
  const double lambda = in.lambda, ell = in.ell;
  const long long budget = in.budget;
  reached.clear();
  if (budget <= 0 || border.empty() || lambda >= 1.0) return;
  const int n = adj.num_vertices();
  Marks& mark = s.mark;
  mark.reset(n);
  for (int v : colliding) mark.set(v);  // colliding points never receive in stage 4
  std::vector<int>& q = s.queue;
  q.assign(border.begin(), border.end());
  reached.reserve(static_cast<size_t>(std::min<long long>(budget, n)));
  const double eps2 = (1e-6 * ell) * (1e-6 * ell);
  const double* x = X.data();  // row-major #V×3
  double* f = F.data();
  long long admitted = 0;
  // Same arithmetic as pass_on (eq. 3–4), fused with the breadth-first admission: the kids'
  // weights are computed as they are admitted, then (1−λ)·F_p is split over them.
  for (size_t head = 0; head < q.size() && admitted < budget; ++head) {
    const int p = q[head];
    const size_t first = q.size();
    s.w.clear();
    double wsum = 0;
    for (int j : adj.of(p)) {
      if (mark.get(j)) continue;
      if (admitted >= budget) break;
      mark.set(j);
      q.push_back(j);
      const double dx = x[3 * j] - x[3 * p], dy = x[3 * j + 1] - x[3 * p + 1], dz = x[3 * j + 2] - x[3 * p + 2];
      const double w = 1.0 / std::max(dx * dx + dy * dy + dz * dz, eps2);
      s.w.push_back(w);
      wsum += w;
      ++admitted;
    }
    const size_t nk = q.size() - first;
    if (!nk) continue;
    const double px = (1.0 - lambda) * f[3 * p], py = (1.0 - lambda) * f[3 * p + 1], pz = (1.0 - lambda) * f[3 * p + 2];
    double gx = 0, gy = 0, gz = 0;
    for (size_t k = 0; k < nk; ++k) {
      const int j = q[first + k];
      const double c = s.w[k] / wsum;
      const double sx = px * c, sy = py * c, sz = pz * c;
      f[3 * j] += sx;
      f[3 * j + 1] += sy;
      f[3 * j + 2] += sz;
      gx += sx;
      gy += sy;
      gz += sz;
      reached.push_back(j);
    }
    f[3 * p] -= gx;
    f[3 * p + 1] -= gy;
    f[3 * p + 2] -= gz;
  }
}

double restore_moment(const MatX3& X, const std::vector<int>& a, const std::vector<int>& b_pts, const Vec3& moment,
                      MatX3& F) {
  const size_t n = a.size() + b_pts.size();
  if (n == 0) return 0;
  auto each = [&](auto&& fn) {
    for (int v : a) fn(v);
    for (int v : b_pts) fn(v);
  };
  Vec3 c = Vec3::Zero(), m = Vec3::Zero();
  each([&](int v) { c += row3(X, v); });
  c /= double(n);
  // The moment about c equals the moment about the origin: ΔF sums to zero.
  each([&](int v) { m += row3(X, v).cross(row3(F, v)); });
  const Vec3 dm = moment - m;
  Mat3 J = Mat3::Zero();  // Σ (|r|² I − r rᵀ): the map b ↦ Σ r × (b × r)
  each([&](int v) {
    const Vec3 r = row3(X, v) - c;
    J += r.squaredNorm() * Mat3::Identity() - r * r.transpose();
  });
  Eigen::SelfAdjointEigenSolver<Mat3> es(J);
  const double floor_ev = 1e-12 * std::max(J.trace(), 0.0);
  Vec3 b = Vec3::Zero(), left = Vec3::Zero();
  for (int k = 0; k < 3; ++k) {
    const Vec3 e = es.eigenvectors().col(k);
    const double ev = es.eigenvalues()[k];
    if (ev > floor_ev && ev > 0) b += e * (e.dot(dm) / ev);
    else left += e * e.dot(dm);
  }
  each([&](int v) { F.row(v) += b.cross(row3(X, v) - c).transpose(); });
  return left.norm();
}

}  // namespace sim
