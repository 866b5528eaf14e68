#include "sim/contact/penetration.hpp"

#include <algorithm>
#include <cmath>

namespace sim {

void probe_contacts(const MatX3& XA, const Vec3& c, double radius, const Vec3& fallback_dir,
                    std::vector<SphereHit>& out, const std::vector<int>* subset) {
  out.clear();
  const double r2 = radius * radius;
  Vec3 fb = fallback_dir.squaredNorm() > 0 ? Vec3(fallback_dir.normalized()) : Vec3::UnitZ();
  auto test = [&](int i) {
    Vec3 d = row3(XA, i) - c;
    double l2 = d.squaredNorm();
    if (!(l2 < r2)) return;
    double l = std::sqrt(l2);
    DepthResult r;
    r.depth = radius - l;
    r.dir = l > 1e-12 * radius ? Vec3(d / l) : fb;
    out.push_back({i, r});
  };
  if (subset)
    for (int i : *subset) test(i);
  else
    for (int i = 0; i < XA.rows(); ++i) test(i);
}

void vertices_within(const MatX3& XA, const Vec3& c, double reach, std::vector<int>& out) {
  out.clear();
  const double r2 = reach * reach;
  for (int i = 0; i < XA.rows(); ++i)
    if ((row3(XA, i) - c).squaredNorm() < r2) out.push_back(i);
}

DepthResult closest_surface_depth(const Vec3& p, const SurfaceView& B, double ell, int self_vertex,
                                  const Adjacency* self_adj) {
  const MatX3& X = *B.X;
  const MatX3i& F = *B.F;
  double best = 1e300;
  int bf = -1;
  Vec3 bq = p;
  for (int f = 0; f < F.rows(); ++f) {
    Vec3 a = row3(X, F(f, 0)), b = row3(X, F(f, 1)), c = row3(X, F(f, 2));
    // Cheap reject by the triangle's box distance.
    Vec3 lo = a.cwiseMin(b).cwiseMin(c), hi = a.cwiseMax(b).cwiseMax(c);
    Vec3 dd = (lo - p).cwiseMax(p - hi).cwiseMax(0.0);
    if (dd.squaredNorm() >= best) continue;
    Vec3 q = closest_point_triangle(p, a, b, c);
    double d2 = (q - p).squaredNorm();
    if (!(d2 < best)) continue;
    if (self_adj) {
      const int idx[3] = {F(f, 0), F(f, 1), F(f, 2)};
      if (touches_ring(idx, 3, self_vertex, *self_adj)) continue;
    }
    best = d2;
    bf = f;
    bq = q;
  }
  DepthResult r;
  if (bf < 0) return r;
  r.depth = std::sqrt(best);
  if (r.depth > 1e-9 * ell) {
    r.dir = (bq - p) / r.depth;
  } else {
    Vec3 a = row3(X, F(bf, 0)), b = row3(X, F(bf, 1)), c = row3(X, F(bf, 2));
    Vec3 n = (b - a).cross(c - a);
    r.dir = n.norm() > 0 ? Vec3(n.normalized()) : Vec3::UnitZ();
  }
  return r;
}

namespace {

// Local index of colliding vertex v in the ascending hit list (binary search); -1 if v is not one.
int local_index(const std::vector<PointInTet>& hits, int v) {
  auto it = std::lower_bound(hits.begin(), hits.end(), v, [](const PointInTet& h, int x) { return h.vertex < x; });
  return (it != hits.end() && it->vertex == v) ? int(it - hits.begin()) : -1;
}

// Hash B's boundary triangles that can meet an intersection edge: those within one edge length
// of the region.
void hash_surface_near(const MatX3& XB, const MatX3i& FB, const Aabb& region, double ell, SpatialHash& th) {
const Aabb reg = region.inflated(2.0 * ell);
const double cell = std::max(ell, 1e-12);
th.begin(cell, static_cast<size_t>(FB.rows()));
for (int f = 0; f < FB.rows(); ++f) {
  Aabb tb;
  for (int k = 0; k < 3; ++k) tb.add(row3(XB, FB(f, k)));
  if (!tb.overlaps(reg)) continue;
  Eigen::Vector3i lo = th.cell_of(tb.lo), hi = th.cell_of(tb.hi);
  for (int i = lo.x(); i <= hi.x(); ++i)
    for (int j = lo.y(); j <= hi.y(); ++j)
      for (int k = lo.z(); k <= hi.z(); ++k) th.insert(Eigen::Vector3i(i, j, k), f);
}
}

// What the passes share: the query, B's surface, the hashed triangles and the points done.
struct DepthPass {
  const CloseFeatureQuery& q;
  const MatX3 &XB, &NB;
  const MatX3i& FB;
  SpatialHash& th;
  double eps2;
  std::vector<int>& seen_stamp;  // per triangle: the last edge query that tested it
  int query = 0;
  std::vector<char>& done;
  std::vector<int>& ring;
  DepthScratch& s;  // propagate_inward's buffers
};

// 1–2. Border point h (if it is one): the weighted average over its intersection edges.
void border_depth(DepthPass& c, int h, std::vector<DepthResult>& out) {
  const MatX3& XA = c.q.XA;
  const Adjacency& adj = c.q.adjA;
  const bool self = c.q.self;
  const MatX3 &XB = c.XB, &NB = c.NB;
  const MatX3i& FB = c.FB;
  SpatialHash& th = c.th;
  int& query = c.query;
  std::vector<int>& seen_stamp = c.seen_stamp;
  const double eps2 = c.eps2;
  const std::vector<PointInTet>& hits = c.q.hits;
  std::vector<char>& done = c.done;
  std::vector<int>& ring = c.ring;
  const int v = hits[h].vertex;
  const Vec3 p = row3(XA, v);
  double wsum = 0, dsum = 0;
  Vec3 nsum = Vec3::Zero();
  for (int u : adj.of(v)) {
    if (local_index(hits, u) >= 0) continue;  // edge to another colliding point
    const Vec3 q = row3(XA, u);
    // The crossing nearest the outside vertex q (largest t).
    Aabb sb;
    sb.add(p);
    sb.add(q);
    Eigen::Vector3i lo = th.cell_of(sb.lo), hi = th.cell_of(sb.hi);
    ++query;
    double best_t = -1;
    Vec3 bx = Vec3::Zero(), bn = Vec3::Zero();
    for (int i = lo.x(); i <= hi.x(); ++i)
      for (int j = lo.y(); j <= hi.y(); ++j)
        for (int k = lo.z(); k <= hi.z(); ++k)
          th.for_each(Eigen::Vector3i(i, j, k), [&](int f) {
            if (seen_stamp[f] == query) return;
            seen_stamp[f] = query;
            if (self) {  // skip the point's own surface patch
              const int idx[3] = {FB(f, 0), FB(f, 1), FB(f, 2)};
              if (touches_ring(idx, 3, v, adj)) return;
            }
            auto hit = segment_triangle(p, q, row3(XB, FB(f, 0)), row3(XB, FB(f, 1)), row3(XB, FB(f, 2)));
            if (!hit || hit->t <= best_t) return;
            best_t = hit->t;
            const double w0 = 1 - hit->u - hit->v;
            bx = w0 * row3(XB, FB(f, 0)) + hit->u * row3(XB, FB(f, 1)) + hit->v * row3(XB, FB(f, 2));
            bn = w0 * row3(NB, FB(f, 0)) + hit->u * row3(NB, FB(f, 1)) + hit->v * row3(NB, FB(f, 2));
          });
    if (best_t < 0 || !(bn.squaredNorm() > 0)) continue;
    bn.normalize();
    const double w = 1.0 / std::max((bx - p).squaredNorm(), eps2);
    wsum += w;
    dsum += w * (bx - p).dot(bn);
    nsum += w * bn;
  }
  if (wsum > 0 && nsum.squaredNorm() > 0) {
    out[h].depth = std::max(0.0, dsum / wsum);
    out[h].dir = nsum.normalized();
    done[h] = 1;
    ring.push_back(h);
  }
}

// 3. Propagate inward ring by ring: each ring uses only the rings before it.
void propagate_inward(DepthPass& c, std::vector<DepthResult>& out) {
  const MatX3& XA = c.q.XA;
  const Adjacency& adj = c.q.adjA;
  const std::vector<PointInTet>& hits = c.q.hits;
  const int nh = static_cast<int>(hits.size());
  const double eps2 = c.eps2;
  std::vector<char>& done = c.done;
  std::vector<int>& ring = c.ring;
  auto local = [&](int v) { return local_index(hits, v); };
  std::vector<int>& next = c.s.next;
  std::vector<char>& in_next = c.s.in_next;
  in_next.assign(nh, 0);
  while (!ring.empty()) {
    next.clear();
    for (int h : ring)
      for (int u : adj.of(hits[h].vertex)) {
        int l = local(u);
        if (l >= 0 && !done[l] && !in_next[l]) {
          in_next[l] = 1;
          next.push_back(l);
        }
      }
    std::sort(next.begin(), next.end());
    std::vector<DepthResult>& vals = c.s.vals;
    vals.assign(next.size(), DepthResult{});
    for (size_t k = 0; k < next.size(); ++k) {
      const int h = next[k];
      const Vec3 p = row3(XA, hits[h].vertex);
      double msum = 0, dsum = 0, mbest = -1;
      Vec3 rsum = Vec3::Zero(), rbest = Vec3::UnitZ();
      for (int u : adj.of(hits[h].vertex)) {
        int l = local(u);
        if (l < 0 || !done[l]) continue;
        const Vec3 pj = row3(XA, u);
        const double m = 1.0 / std::max((pj - p).squaredNorm(), eps2);
        msum += m;
        dsum += m * ((pj - p).dot(out[l].dir) + out[l].depth);
        rsum += m * out[l].dir;
        if (m > mbest) {
          mbest = m;
          rbest = out[l].dir;
        }
      }
      vals[k].depth = std::max(0.0, dsum / msum);
      vals[k].dir = rsum.squaredNorm() > 1e-24 * msum * msum ? Vec3(rsum.normalized()) : rbest;
    }
    for (size_t k = 0; k < next.size(); ++k) {
      out[next[k]] = vals[k];
      done[next[k]] = 1;
      in_next[next[k]] = 0;
    }
    ring.swap(next);
  }
}

}  // namespace

void close_feature_depths(const CloseFeatureQuery& q, SpatialHash& th, DepthScratch& s, std::vector<DepthResult>& out) {
  const std::vector<PointInTet>& hits = q.hits;
  const int nh = static_cast<int>(hits.size());
  out.assign(nh, DepthResult{});
  if (!nh) return;
  const MatX3i& FB = *q.B.F;
  hash_surface_near(*q.B.X, FB, q.region, q.ell, th);
  s.seen_stamp.assign(FB.rows(), -1);
  s.done.assign(nh, 0);
  s.ring.clear();
  DepthPass c{q, *q.B.X, *q.B.N, FB, th, (1e-6 * q.ell) * (1e-6 * q.ell), s.seen_stamp, 0, s.done, s.ring, s};
  for (int h = 0; h < nh; ++h) border_depth(c, h, out);
  propagate_inward(c, out);
  // 4. Points no border reaches (total containment, no crossing found): closest surface.
  for (int h = 0; h < nh; ++h)
    if (!c.done[h]) {
      out[h] = closest_surface_depth(row3(q.XA, hits[h].vertex), q.B, q.ell, q.self ? hits[h].vertex : -1,
                                     q.self ? &q.adjA : nullptr);
      out[h].fallback = true;
    }
}

}  // namespace sim
