#include "sim/contact/spatial_hash.hpp"

#include <algorithm>
#include <cmath>

namespace sim {

size_t next_prime(size_t n) {
  if (n < 2) return 2;
  for (;; ++n) {
    bool prime = n % 2 != 0 || n == 2;
    for (size_t d = 3; prime && d * d <= n; d += 2)
      if (n % d == 0) prime = false;
    if (prime) return n;
  }
}

void SpatialHash::begin(double cell_size, size_t expected) {
  cell_ = cell_size;
  inv_cell_ = 1.0 / cell_size;
  const size_t want = std::max<size_t>(2 * expected, 97);
  if (table_.size() < want) {
    table_.assign(next_prime(want), Bucket{});
    stamp_ = 0;
  }
  if (++stamp_ == 0) {  // wrapped: old stamps could alias, clear once
    std::fill(table_.begin(), table_.end(), Bucket{});
    stamp_ = 1;
  }
  next_.clear();
  item_.clear();
}

void SpatialHash::insert(const Eigen::Vector3i& c, int item) {
  Bucket& b = table_[hash(c)];
  if (b.stamp != stamp_) {
    b.stamp = stamp_;
    b.head = -1;
  }
  next_.push_back(b.head);
  item_.push_back(item);
  b.head = static_cast<int>(item_.size()) - 1;
}

bool touches_ring(const int* idx, int n, int v, const Adjacency& adj) {
  const auto ring = adj.of(v);  // sorted ascending
  for (int k = 0; k < n; ++k) {
    const int u = idx[k];
    if (u == v || std::binary_search(ring.begin(), ring.end(), u)) return true;
  }
  return false;
}

namespace {
// Pass 1: hash the vertices of XA inside the region; how many.
int hash_points(const MatX3& XA, const Aabb& region, double cell, SpatialHash& hash) {
  const int na = static_cast<int>(XA.rows());
  hash.begin(cell, static_cast<size_t>(na));
  int inserted = 0;
  for (int i = 0; i < na; ++i) {
    Vec3 p = row3(XA, i);
    if (!region.contains(p)) continue;
    hash.insert(hash.cell_of(p), i);
    ++inserted;
  }
  return inserted;
}
}  // namespace

void detect_points_in_tets(const PointsInTetsQuery& q, SpatialHash& hash, PointsInTetsScratch& scratch,
                           std::vector<PointInTet>& out) {
  std::vector<int>& hit_tet = scratch.hit_tet;
  const MatX3 &XA = q.XA, &XB = q.XB;
  const MatX4i& TB = q.TB;
  const Aabb& region = q.region;
  const double vol_eps = q.vol_eps;
  const Adjacency* self_adj = q.self_adj;
  out.clear();
  if (region.empty()) return;
  const int na = static_cast<int>(XA.rows());
  if (!hash_points(XA, region, q.cell_size, hash)) return;
  hit_tet.assign(na, -1);
  std::vector<std::pair<int, Vec4>>& found = scratch.found;
  found.clear();
  // Pass 2: every B tet whose box meets the region looks up the cells of its box.
  for (int t = 0; t < TB.rows(); ++t) {
    Vec3 a = row3(XB, TB(t, 0)), b = row3(XB, TB(t, 1)), c = row3(XB, TB(t, 2)), d = row3(XB, TB(t, 3));
    Aabb box;
    box.add(a);
    box.add(b);
    box.add(c);
    box.add(d);
    if (!box.overlaps(region)) continue;
    box = box.intersect(region);
    Eigen::Vector3i lo = hash.cell_of(box.lo), hi = hash.cell_of(box.hi);
    bool have_inverse = false, degenerate = false;
    Mat3 Minv;
    auto test = [&](int v) {
      if (hit_tet[v] >= 0 && hit_tet[v] <= t) return;  // already inside a lower tet
      if (degenerate) return;
      Vec3 p = row3(XA, v);
      if (!box.contains(p)) return;
      // Self-collision: a tet's own vertices (always in its box) never count; skip them before
      // the inverse, which most tets then never need.
      if (self_adj && (v == TB(t, 0) || v == TB(t, 1) || v == TB(t, 2) || v == TB(t, 3))) return;
      if (!have_inverse) {
        Mat3 M;
        M.col(0) = b - a;
        M.col(1) = c - a;
        M.col(2) = d - a;
        double det = M.determinant();
        if (!(std::abs(det) > vol_eps)) {
          degenerate = true;
          return;
        }
        Minv = M.inverse();
        have_inverse = true;
      }
      Vec3 l = Minv * (p - a);
      Vec4 w(1.0 - l.sum(), l.x(), l.y(), l.z());
      if (!inside_bary(w)) return;
      if (self_adj && tet_touches_ring(TB, t, v, *self_adj)) return;
      hit_tet[v] = t;
      found.emplace_back(v, w);
    };
    // A stretched tet spanning more cells than A has vertices: test the vertices directly (its
    // box lies in the region, so test() skips those outside) — the work stays bounded by the
    // vertex count, whatever the deformation.
    const double cells = double(hi.x() - lo.x() + 1) * double(hi.y() - lo.y() + 1) * double(hi.z() - lo.z() + 1);
    if (cells > double(na)) {
      for (int v = 0; v < na; ++v) test(v);
      continue;
    }
    for (int i = lo.x(); i <= hi.x(); ++i)
      for (int j = lo.y(); j <= hi.y(); ++j)
        for (int k = lo.z(); k <= hi.z(); ++k) hash.for_each(Eigen::Vector3i(i, j, k), test);
  }
  // A vertex is reported once, with its lowest tet: test() skips a vertex already found in a
  // lower tet, and tets go in ascending order, so each vertex is found once and a plain sort (no
  // buffer, unlike stable_sort) orders them as a stable one would.
  std::sort(found.begin(), found.end(), [](auto& x, auto& y) { return x.first < y.first; });
  for (size_t k = 0; k < found.size(); ++k) {
    if (k && found[k].first == found[k - 1].first) continue;
    out.push_back({found[k].first, hit_tet[found[k].first], found[k].second});
  }
}

void detect_points_in_tets_brute(const MatX3& XA, const MatX3& XB, const MatX4i& TB, double vol_eps,
                                 std::vector<PointInTet>& out, const Adjacency* self_adj) {
  out.clear();
  for (int v = 0; v < XA.rows(); ++v)
    for (int t = 0; t < TB.rows(); ++t) {
      if (self_adj && tet_touches_ring(TB, t, v, *self_adj)) continue;
      auto w = barycentric(row3(XA, v), row3(XB, TB(t, 0)), row3(XB, TB(t, 1)), row3(XB, TB(t, 2)), row3(XB, TB(t, 3)),
                           vol_eps);
      if (w && inside_bary(*w)) {
        out.push_back({v, t, *w});
        break;
      }
    }
}

}  // namespace sim
